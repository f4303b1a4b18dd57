// The fault catalogue of tests/RELIABILITY.md, case by case: each test
// is named Reliability.CaseNN_<what>[_FixedStep|_Cvode]; tests/RELIABILITY.md
// maps every case (1–29) to its tests, here and elsewhere, and says what the
// program does.  Integration cases (13–18) run the same check on the
// fixed-step driver (rk4, dense output) and on CVODE.
#include "methods/registry.hpp"
#include "sim/trajectory_csv.hpp"
#include "integrators/integrator.hpp"
#include "io/format.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <map>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

// POSIX: the environment, passed on to the spawned quadbench.
extern char** environ;

namespace test_reliability {

using namespace quadbench;
namespace fs = std::filesystem;

namespace {

using quadbench::testing::kScenarios;
constexpr double kPi = 3.141592653589793;

// The two drivers every integration case runs on.
const std::vector<std::string> kFixedStep = {"simulation.integrator=\"rk4\"", "simulation.dt=0.001"};
const std::vector<std::string> kCvode = {"simulation.integrator=\"cvode-bdf\"", "simulation.rtol=1e-9",
                                         "simulation.atol=1e-9"};

struct ScenarioRun {
  Scenario scenario;
  RunResult result;
};

ScenarioRun run(const std::string& name, const std::vector<std::string>& method, std::vector<std::string> sets = {}) {
  std::vector<std::string> all = method;
  all.insert(all.end(), sets.begin(), sets.end());
  ScenarioRun r;
  r.scenario = load_scenario(kScenarios + name + ".toml", all);
  const ClosedLoop loop(r.scenario);
  r.result = find_integrator(r.scenario.simulation.integrator).make()->run(loop, RunSettings::from(r.scenario.simulation));
  return r;
}

bool rows_finite(const RunResult& r) {
  for (const Sample& s : r.samples)
    if (!(s.x.p.allFinite() && s.x.v.allFinite() && s.x.R.allFinite() && s.x.w.allFinite() &&
          std::isfinite(s.thrust) && s.torque.allFinite()))
      return false;
  return true;
}

std::string config_error(const std::string& name, const std::vector<std::string>& sets) {
  try {
    load_scenario(kScenarios + name + ".toml", sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadbench_reliability_" + name);
  fs::remove_all(d);
  return d;
}

// --------------------------------------------------------------- cases 11–12

TEST(Reliability, Case11_StepAndHorizonRefusedBeforeIntegrating) {
  for (const auto& [set, key] : std::vector<std::pair<std::string, std::string>>{
           {"simulation.dt=0.0", "simulation.dt"},
           {"simulation.dt=-0.0", "simulation.dt"},
           {"simulation.dt=-1e-3", "simulation.dt"},
           {"simulation.dt=nan", "simulation.dt"},
           {"simulation.dt=11.0", "simulation.dt"},  // > t_final = 10
           {"simulation.t_final=0.0", "simulation.t_final"},
           {"simulation.t_final=-1.0", "simulation.t_final"},
           {"simulation.t_final=inf", "simulation.t_final"},
           {"simulation.output_step=0.0", "simulation.output_step"}}) {
    const std::string msg = config_error("helix", {set});
    EXPECT_NE(msg.find(key), std::string::npos) << set << " → " << msg;
  }
}

TEST(Reliability, Case12_TolerancesRefusedBeforeCvode) {
  for (const auto& [set, key] : std::vector<std::pair<std::string, std::string>>{
           {"simulation.rtol=0.0", "simulation.rtol"},
           {"simulation.rtol=-1e-6", "simulation.rtol"},
           {"simulation.rtol=1e-16", "simulation.rtol"},
           {"simulation.rtol=2.0", "simulation.rtol"},
           {"simulation.atol=0.0", "simulation.atol"},
           {"simulation.atol=-1.0", "simulation.atol"}}) {
    const std::string msg = config_error("helix", {set});
    EXPECT_NE(msg.find(key), std::string::npos) << set << " → " << msg;
  }
}

// ------------------------------------------------------------------ case 13

void expect_nonfinite_failure(const std::vector<std::string>& method) {
  const ScenarioRun r = run("helix", method, {"controller.kx=[1e300, 1e300, 1e300]"});
  EXPECT_EQ(r.result.status, RunStatus::failed);
  EXPECT_NE(r.result.reason.find("nonfinite"), std::string::npos) << r.result.reason;
  EXPECT_NE(r.result.reason.find("t = "), std::string::npos) << r.result.reason;
  EXPECT_FALSE(r.result.samples.empty());
  EXPECT_LT(r.result.failure_time, r.scenario.simulation.t_final);
}

TEST(Reliability, Case13_NonFiniteField_FixedStep) { expect_nonfinite_failure(kFixedStep); }
TEST(Reliability, Case13_NonFiniteField_Cvode) { expect_nonfinite_failure(kCvode); }

// ------------------------------------------------------------------ case 14

// The driver counts steps and reads the clock after every step (CVODE runs
// in one-step mode), so both budgets end a run at the step that passes them.
void expect_step_budget(const std::vector<std::string>& method) {
  const ScenarioRun r = run("helix", method, {"simulation.max_steps=50"});
  EXPECT_EQ(r.result.status, RunStatus::failed);
  EXPECT_NE(r.result.reason.find("step budget exhausted (max_steps = 50)"), std::string::npos) << r.result.reason;
  EXPECT_EQ(r.result.counters.steps, 50);  // the budget is the number of steps taken
  EXPECT_GT(r.result.samples.size(), 1u);
  EXPECT_LT(r.result.samples.back().t, 10.0);
  // Stopped at the end of step 50; the last row is the last output time
  // before it.
  EXPECT_GE(r.result.failure_time, r.result.samples.back().t);
  EXPECT_LT(r.result.failure_time, 1.0);
}

void expect_wall_budget(const std::vector<std::string>& method) {
  const ScenarioRun r = run("helix", method, {"simulation.max_wall_seconds=1e-9"});
  EXPECT_EQ(r.result.status, RunStatus::failed);
  EXPECT_NE(r.result.reason.find("wall-clock budget exhausted (max_wall_seconds = 1e-09)"), std::string::npos)
      << r.result.reason;
  EXPECT_EQ(r.result.counters.steps, 1);
}

TEST(Reliability, Case14_StepBudget_FixedStep) { expect_step_budget(kFixedStep); }
TEST(Reliability, Case14_StepBudget_Cvode) { expect_step_budget(kCvode); }
TEST(Reliability, Case14_WallClockBudget_FixedStep) { expect_wall_budget(kFixedStep); }
TEST(Reliability, Case14_WallClockBudget_Cvode) { expect_wall_budget(kCvode); }

// ------------------------------------------------------------------ case 15

// A cut-off from t0: the event at t0 is not reported (the run starts in its
// mode), the later crossing (thrust back on at 0.5 s) is, at its time.
void expect_event_at_start(const std::vector<std::string>& method) {
  const ScenarioRun r = run("hybrid_flip", method, {"cutoff.start=0.0", "cutoff.end=0.5", "simulation.t_final=0.8"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  ASSERT_EQ(r.result.events.size(), 1u);
  EXPECT_EQ(r.result.events[0].name, "thrust_on");
  EXPECT_EQ(r.result.events[0].t, 0.5);
  EXPECT_TRUE(r.result.samples.front().thrust_cut);
  EXPECT_EQ(r.result.samples.front().thrust, 0.0);
  // Free fall from rest until 0.5 s: v = −g t (exact for both methods: v̇ is constant).
  const auto at = std::find_if(r.result.samples.begin(), r.result.samples.end(),
                               [](const Sample& s) { return s.t == 0.5; });
  ASSERT_NE(at, r.result.samples.end());
  EXPECT_NEAR(at->x.v.z(), -9.81 * 0.5, 1e-9);
  EXPECT_FALSE(r.result.samples.back().thrust_cut);
}

TEST(Reliability, Case15_EventAtStart_FixedStep) { expect_event_at_start(kFixedStep); }
TEST(Reliability, Case15_EventAtStart_Cvode) { expect_event_at_start(kCvode); }

// ------------------------------------------------------------------ case 16

// The take-off step at 1 s is also output time 100: one event, one row
// there (in the mode after the switch), and the run goes on to t_final.
void expect_event_at_output_time(const std::vector<std::string>& method) {
  const ScenarioRun r = run("hybrid_flip", method, {"simulation.t_final=2.0"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  ASSERT_EQ(r.result.events.size(), 1u);
  EXPECT_EQ(r.result.events[0].t, 1.0);
  const long at_one = std::count_if(r.result.samples.begin(), r.result.samples.end(),
                                    [](const Sample& s) { return close_in_time(s.t, 1.0); });
  EXPECT_EQ(at_one, 1);
  EXPECT_EQ(r.result.samples.size(), 201u);  // the grid 0, 0.01, …, 2: the event adds no row
  for (std::size_t i = 1; i < r.result.samples.size(); ++i)
    ASSERT_LT(r.result.samples[i - 1].t, r.result.samples[i].t) << i;
  const auto row = std::find_if(r.result.samples.begin(), r.result.samples.end(),
                                [](const Sample& s) { return close_in_time(s.t, 1.0); });
  EXPECT_EQ(row->mode.segment, 1);
  EXPECT_EQ(r.result.samples.back().t, 2.0);
}

TEST(Reliability, Case16_EventAtOutputTime_FixedStep) { expect_event_at_output_time(kFixedStep); }
TEST(Reliability, Case16_EventAtOutputTime_Cvode) { expect_event_at_output_time(kCvode); }

// ------------------------------------------------------------------ case 17

// Time events: the cut-off starts together with the take-off step (one
// breakpoint, both named), ends 1e-9 s later, and a roll ramp starts and
// ends inside one 0.01 s step: all logged, in time order, at their times.
void expect_simultaneous_time_events(const std::vector<std::string>& method) {
  const ScenarioRun r = run("hybrid_flip", method,
                    {"simulation.t_final=1.5", "cutoff.start=1.0", "cutoff.end=1.000000001",
                     "reference.attitude.roll={terms=[{kind=\"ramp\",start=1.203,end=1.207,amount=0.01}]}"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const std::vector<EventRecord>& ev = r.result.events;
  ASSERT_EQ(ev.size(), 4u);
  EXPECT_EQ(ev[0].t, 1.0);
  EXPECT_NE(ev[0].name.find("reference_z"), std::string::npos) << ev[0].name;
  EXPECT_NE(ev[0].name.find("thrust_off"), std::string::npos) << ev[0].name;
  EXPECT_EQ(ev[1].t, 1.000000001);
  EXPECT_EQ(ev[1].name, "thrust_on");
  EXPECT_EQ(ev[2].t, 1.203);
  EXPECT_EQ(ev[3].t, 1.207);
  for (std::size_t i = 1; i < ev.size(); ++i) EXPECT_LT(ev[i - 1].t, ev[i].t);
}

// State events: torque saturation on attitude_step enters and leaves on
// several axes; every crossing is logged in time order, each limit's
// crossings alternate (enter, leave), and the fixed-step driver and CVODE
// log the same crossings at the same times.
std::vector<EventRecord> state_events_of(const std::vector<std::string>& method) {
  const ScenarioRun r = run("attitude_step", method);
  EXPECT_TRUE(r.result.completed()) << r.result.reason;
  std::vector<EventRecord> out;
  for (const EventRecord& e : r.result.events)
    if (e.kind == EventRecord::Kind::state) out.push_back(e);
  for (std::size_t i = 1; i < r.result.events.size(); ++i)
    EXPECT_LE(r.result.events[i - 1].t, r.result.events[i].t) << i;
  // Between time events a limit's crossings alternate; a time event
  // reclassifies the mode (a torque step can start saturated), so the
  // alternation restarts there.
  std::map<std::string, int> last_direction;
  for (const EventRecord& e : r.result.events) {
    if (e.kind == EventRecord::Kind::time) {
      last_direction.clear();
      continue;
    }
    auto it = last_direction.find(e.name);
    if (it != last_direction.end()) {
      EXPECT_EQ(e.direction, -it->second) << e.name << " at " << e.t;
    }
    last_direction[e.name] = e.direction;
  }
  return out;
}

TEST(Reliability, Case17_SimultaneousAndNearEvents_FixedStep) {
  expect_simultaneous_time_events(kFixedStep);
  const std::vector<EventRecord> fixed = state_events_of(kFixedStep);
  const std::vector<EventRecord> cvode = state_events_of(kCvode);
  ASSERT_GE(fixed.size(), 4u);
  ASSERT_EQ(fixed.size(), cvode.size());
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    EXPECT_EQ(fixed[i].name, cvode[i].name) << i;
    EXPECT_NEAR(fixed[i].t, cvode[i].t, 1e-6) << fixed[i].name;
  }
}

TEST(Reliability, Case17_SimultaneousAndNearEvents_Cvode) {
  expect_simultaneous_time_events(kCvode);
  state_events_of(kCvode);
}

// ------------------------------------------------------------------ case 18

// A grazing event: helix's thrust command f(t) has smooth maxima; a limit
// just under the highest one is crossed briefly (a shallow up-and-down).
// The event function is signed (f_max − f), so a crossing seen at a step
// end is located: the events come in enter/leave pairs and no written row
// exceeds the limit.  A crossing that begins and ends between two step ends
// is not seen (the sign test is at step ends, as in CVODE): then the rows
// exceed the limit by no more than the excursion's depth.  A limit just
// above the peak is never crossed: no event.
double peak_thrust(const std::vector<std::string>& method) {
  const ScenarioRun r = run("helix", method);
  EXPECT_TRUE(r.result.completed()) << r.result.reason;
  double peak = 0.0;
  // After the initial transient (helix starts off the reference).
  for (const Sample& s : r.result.samples)
    if (s.t > 1.5) peak = std::max(peak, s.thrust);
  return peak;
}

// Returns whether the excursion `depth` (relative) below the peak was seen.
bool grazing_seen(const std::vector<std::string>& method, double peak, double depth) {
  const double limit = peak * (1.0 - depth);
  const ScenarioRun r = run("helix", method, {"vehicle.saturation.thrust_max=" + format_number(limit)});
  EXPECT_TRUE(r.result.completed()) << r.result.reason;
  std::vector<EventRecord> ev;
  for (const EventRecord& e : r.result.events)
    if (e.name == "thrust_max" && e.t > 1.5) ev.push_back(e);
  EXPECT_EQ(ev.size() % 2, 0u) << "depth " << depth;
  for (std::size_t i = 0; i + 1 < ev.size(); i += 2) {
    EXPECT_EQ(ev[i].direction, -ev[i + 1].direction) << ev[i].t;
    EXPECT_LT(ev[i].t, ev[i + 1].t);
  }
  double worst = 0.0;
  for (const Sample& s : r.result.samples)
    if (s.t > 1.5) worst = std::max(worst, s.thrust - limit);
  if (!ev.empty()) {
    EXPECT_LE(worst, 1e-12 * limit) << "depth " << depth;
  } else {
    EXPECT_LE(worst, depth * peak * (1.0 + 1e-6)) << "depth " << depth;
  }
  return !ev.empty();
}

void expect_grazing(const std::vector<std::string>& method, bool sees_1e6) {
  const double peak = peak_thrust(method);
  ASSERT_GT(peak, 0.0);
  EXPECT_TRUE(grazing_seen(method, peak, 1e-3));
  // A 1e-6-deep excursion lasts ~1 ms: inside one of CVODE's steps here,
  // across a step end of rk4 at h = 1e-3.
  EXPECT_EQ(grazing_seen(method, peak, 1e-6), sees_1e6);
  const ScenarioRun r = run("helix", method, {"vehicle.saturation.thrust_max=" + format_number(peak * (1.0 + 1e-6))});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  for (const EventRecord& e : r.result.events) EXPECT_FALSE(e.name == "thrust_max" && e.t > 1.5) << e.t;
}

TEST(Reliability, Case18_GrazingEvent_FixedStep) { expect_grazing(kFixedStep, true); }
TEST(Reliability, Case18_GrazingEvent_Cvode) { expect_grazing(kCvode, false); }

// ------------------------------------------------------------- cases 19–21

// A commanded free fall: GTC tracking zd = a·sin(πt) with a·π² = 1.01 g
// from on the reference, so z̈d = −1.01 g at t = 0.5 s and the desired force
// A passes through zero.  The thrust-axis fallback is entered and left as
// located events, the condition is counted and every row is finite.
TEST(Reliability, Case19_ZeroDesiredThrust) {
  const double a = 1.01 * 9.81 / (kPi * kPi);
  const ScenarioRun r = run("helix", {},
                            {"reference.position.x=0.0", "reference.position.y=0.0",
                             "reference.position.z={terms=[{kind=\"sine\",amplitude=" + format_number(a) +
                                 ",omega=" + format_number(kPi) + "}]}",
                             "initial.velocity=[0.0, 0.0, " + format_number(a * kPi) + "]",
                             "simulation.t_final=1.0"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  EXPECT_TRUE(rows_finite(r.result));
  EXPECT_GT(r.result.counters.thrust_singular, 0);
  std::vector<EventRecord> ev;
  for (const EventRecord& e : r.result.events)
    if (e.name == "thrust_singular") ev.push_back(e);
  ASSERT_GE(ev.size(), 2u);
  EXPECT_GT(ev.front().t, 0.4);
  EXPECT_LT(ev.back().t, 0.6);
}

// gtc_flip turns the thrust axis through the horizontal, where it meets the
// heading: finite rows and a rotation on SO(3) throughout.
TEST(Reliability, Case20_HeadingParallelToThrust) {
  const ScenarioRun r = run("gtc_flip", {});
  EXPECT_TRUE(rows_finite(r.result)) << r.result.reason;
  for (const Sample& s : r.result.samples) {
    ASSERT_NEAR(s.qd.norm(), 1.0, 1e-12) << s.t;
    ASSERT_TRUE(s.qd.coeffs().allFinite()) << s.t;
  }
}

// A 180° initial attitude error (exp(π e1)) and the same with the
// quaternion's sign flipped: no NaN, the same commands (sign fix on), and
// the attitude is regulated.
TEST(Reliability, Case21_HalfTurnErrorAndQuaternionSign) {
  const ScenarioRun a = run("attitude_regulation", {}, {"initial.attitude={quaternion=[0.0, 1.0, 0.0, 0.0]}"});
  const ScenarioRun b = run("attitude_regulation", {}, {"initial.attitude={quaternion=[-0.0, -1.0, 0.0, 0.0]}"});
  ASSERT_TRUE(a.result.completed()) << a.result.reason;
  ASSERT_TRUE(b.result.completed()) << b.result.reason;
  EXPECT_TRUE(rows_finite(a.result));
  // The same R (numerically: the signed zeros of −q's matrix may differ).
  ASSERT_EQ(a.result.samples.size(), b.result.samples.size());
  for (std::size_t i = 0; i < a.result.samples.size(); ++i) {
    const Sample& x = a.result.samples[i];
    const Sample& y = b.result.samples[i];
    ASSERT_TRUE(x.x.R == y.x.R && x.x.w == y.x.w && x.torque == y.torque) << x.t;
  }
  const ScenarioRun near = run("attitude_regulation", {}, {"initial.attitude={quaternion=[1e-12, 1.0, 0.0, 0.0]}"});
  ASSERT_TRUE(near.result.completed()) << near.result.reason;
  EXPECT_TRUE(rows_finite(near.result));
}

// ------------------------------------------------------------- cases 23–26

// kill -9 mid-run: nothing under a final name; the next run into the same
// directory removes the dead writer's temp file, takes the lock the dead
// process held, and completes.
TEST(Reliability, Case23_KillMidWriteLeavesNoFinalFile) {
  const fs::path out = fresh_dir("kill9");
  const std::string bin = QUADBENCH_BINARY;
  std::vector<std::string> args = {bin, "run", kScenarios + "helix.toml", "--integrator", "rk4", "--dt", "1e-4",
                                   "--set", "simulation.t_final=1000.0", "--set", "simulation.max_wall_seconds=120.0",
                                   "--out", out.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(::posix_spawn(&pid, bin.c_str(), nullptr, nullptr, argv.data(), environ), 0);
  const fs::path tmp = out / ("trajectory.csv.tmp." + std::to_string(pid));
  for (int i = 0; i < 6000 && !(fs::exists(tmp) && fs::file_size(tmp) > 0); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(tmp)) << "the run never started writing";
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(fs::exists(out / "trajectory.csv"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(fs::exists(tmp));
  const auto again = quadbench::testing::run_quadbench("run " + kScenarios + "helix.toml --out " + out.string());
  ASSERT_EQ(again.status, 0) << again.text;
  EXPECT_NE(again.text.find("removed " + tmp.string()), std::string::npos) << again.text;
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

// A failed run's summary says so in words, and its non-finite numbers are
// strings ("nan", "inf"), never JSON null.
TEST(Reliability, Case24_FailedAndNonFiniteMetricsHaveAnExplicitStatus) {
  const fs::path out = fresh_dir("nonfinite");
  const auto o = quadbench::testing::run_quadbench("run " + kScenarios +
                                                   "helix.toml --set 'controller.kx=[1e300, 1e300, 1e300]' --out " +
                                                   out.string());
  EXPECT_EQ(o.status, 3) << o.text;
  const std::string text = quadbench::testing::slurp(out / "summary.json");
  EXPECT_EQ(text.find("null"), std::string::npos) << text;
  const auto summary = nlohmann::json::parse(text);
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_EQ(summary["complete"], false);
  EXPECT_NE(summary["reason"].get<std::string>().find("nonfinite"), std::string::npos);
}

// The streamed trajectory.csv is byte-identical to the in-memory one and
// to itself on a rerun.
TEST(Reliability, Case25_StreamedCsvIsByteIdenticalToInMemoryAndOnRerun) {
  for (const std::vector<std::string>& method : {kFixedStep, kCvode}) {
    const Scenario sc = load_scenario(kScenarios + "hybrid_flip.toml", method);
    const ClosedLoop loop(sc);
    const auto& info = find_integrator(sc.simulation.integrator);
    const RunResult in_memory = info.make()->run(loop, RunSettings::from(sc.simulation));
    const fs::path dir = fresh_dir("stream_" + sc.simulation.integrator);
    fs::create_directories(dir);
    std::string streamed[2];
    for (int k = 0; k < 2; ++k) {
      TrajectoryFile file(dir / "trajectory.csv");
      RunSettings s = RunSettings::from(sc.simulation);
      s.sink = &file;
      const RunResult r = info.make()->run(loop, s);
      EXPECT_TRUE(r.samples.empty());
      EXPECT_EQ(file.rows(), in_memory.samples.size());
      file.commit();
      streamed[k] = quadbench::testing::slurp(dir / "trajectory.csv");
    }
    EXPECT_EQ(streamed[0], trajectory_csv(in_memory.samples)) << sc.simulation.integrator;
    EXPECT_EQ(streamed[0], streamed[1]);
  }
}

// Absurd output grids are refused before integrating, naming the keys and
// the row count (they were a bad_alloc, exit 1); nothing is written.
TEST(Reliability, Case26_AbsurdOutputGridRefusedBeforeIntegrating) {
  const fs::path out = fresh_dir("absurd");
  for (const std::string set : {"simulation.t_final=1e300", "simulation.output_step=1e-300", "simulation.output_step=1e-9"}) {
    const auto o = quadbench::testing::run_quadbench("run " + kScenarios + "helix.toml --set " + set + " --out " +
                                                     out.string());
    EXPECT_EQ(o.status, 2) << set << ": " << o.text;
    EXPECT_NE(o.text.find("simulation.max_output_rows = 10000000"), std::string::npos) << o.text;
    EXPECT_NE(o.text.find("simulation.t_final / simulation.output_step"), std::string::npos) << o.text;
    EXPECT_NE(o.text.find("output rows"), std::string::npos) << o.text;
    EXPECT_EQ(o.text.find("internal error"), std::string::npos) << o.text;
    EXPECT_FALSE(fs::exists(out)) << set;
  }
  // The count is in the message and the cap is a key.
  const std::string msg = config_error("helix", {"simulation.max_output_rows=1000"});
  EXPECT_NE(msg.find("gives 1001 output rows"), std::string::npos) << msg;
  EXPECT_EQ(config_error("helix", {"simulation.max_output_rows=1001"}), "");
  EXPECT_NE(config_error("helix", {"simulation.max_output_rows=0"}).find("simulation.max_output_rows"),
            std::string::npos);
  // Commands that keep runs in memory have their own, lower bound.
  const auto c = quadbench::testing::run_quadbench("compare " + kScenarios +
                                                   "helix.toml --set simulation.output_step=1e-5 --out " + out.string());
  EXPECT_EQ(c.status, 2) << c.text;
  EXPECT_NE(c.text.find("keeps its runs in memory"), std::string::npos) << c.text;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

}  // namespace test_reliability
