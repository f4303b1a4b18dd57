// The peers (bench/peers/) integrate quadbench's own closed loop: they must
// agree with quadbench's integrators on it.  Boost.Odeint's rk4 at the same
// fixed step is quadbench's rk4 to round-off, GSL's rk4 (step doubling) is
// quadbench's rk4 at half its step; the adaptive peers agree with
// CVODE to their tolerances; every peer honours the time events (restarts at
// each breakpoint, mode switched there); the SciPy re-implementation of the
// helix agrees with quadbench's trajectory to 1e-6 m.
#include "methods/registry.hpp"
#include "analysis/metrics.hpp"
#include "integrators/integrator.hpp"
#include "peers/peer.hpp"
#include "peers/scipy_peer.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <unistd.h>

using namespace quadbench;

namespace {

const std::string kScenarios = std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/";

struct Problem {
  Scenario scenario;
  std::unique_ptr<ClosedLoop> loop;
};

const Problem& problem(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Problem>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot = std::make_unique<Problem>();
    slot->scenario = load_scenario(kScenarios + name + ".toml");
    slot->loop = std::make_unique<ClosedLoop>(slot->scenario);
  }
  return *slot;
}

// The settings the benchmark and the perf driver run every method with
// (bench/support.cpp), so that the peers are checked as they are timed;
// but with the derived columns, whose thrust_cut the event test reads at
// the breakpoints (the timed runs leave them out).
RunSettings settings(const std::string& name, bool fixed_step, double value) {
  RunSettings s = bench::settings_for(problem(name).scenario, fixed_step, value);
  s.derived_columns = true;
  return s;
}

RunResult run_quadbench(const std::string& name, const std::string& integrator, bool fixed_step, double value) {
  return find_integrator(integrator).make()->run(*problem(name).loop, settings(name, fixed_step, value));
}

RunResult run_peer(const std::string& name, const std::string& peer, double value) {
  const peers::PeerInfo& info = peers::find_peer(peer);
  return info.run(*problem(name).loop, settings(name, info.fixed_step, value));
}

// CVODE Adams at 1e-12 (docs/model.md §7's reference), once per scenario.
const RunResult& reference(const std::string& name) {
  static std::map<std::string, RunResult> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, run_quadbench(name, "cvode-adams", false, 1e-12)).first;
  return it->second;
}

// max |p − p_ref| over the common grid; every reference row must be matched.
double position_difference(const RunResult& run, const RunResult& ref) {
  EXPECT_TRUE(run.completed()) << run.integrator << ": " << run.reason;
  const ErrorMetrics m = compare_to_reference(run.samples, ref.samples);
  EXPECT_TRUE(m.finite) << run.integrator;
  EXPECT_EQ(m.common_rows, static_cast<long>(ref.samples.size())) << run.integrator;
  return m.pos_max;
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}

double max_position_norm(const RunResult& run) {
  double n = 1.0;
  for (const Sample& s : run.samples) n = std::max(n, s.x.p.norm());
  return n;
}

}  // namespace

// ----------------------------------------------------- odeint rk4 = rk4 --

class SameFixedStep : public ::testing::TestWithParam<const char*> {};

TEST_P(SameFixedStep, OdeintRk4IsQuadbenchRk4ToRoundOff) {
  // dt divides the output step, so both take the same steps (odeint lands on
  // each output time; quadbench's steps land there too): the same arithmetic
  // up to the order of the sums and t accumulated vs t0 + k·h.
  const std::string name = GetParam();
  const double dt = 0.0025;
  const RunResult ours = run_quadbench(name, "rk4", true, dt);
  const RunResult peer = run_peer(name, "odeint-rk4", dt);
  ASSERT_TRUE(ours.completed()) << ours.reason;
  ASSERT_TRUE(peer.completed()) << peer.reason;
  EXPECT_EQ(peer.counters.steps, ours.counters.steps);
  // odeint's do_step evaluates the start of every step; quadbench reuses the
  // end-of-step evaluation as the next first stage (docs/model.md §12) and pays one
  // extra evaluation per smooth segment (the last step's end): s·N + 1.
  EXPECT_EQ(ours.counters.rhs_evals,
            peer.counters.rhs_evals + static_cast<long>(ours.events.size()) + 1);
  EXPECT_EQ(ours.counters.dense_output_evals, 0);
  const double scale = max_position_norm(ours);
  const double diff = position_difference(peer, ours);
  EXPECT_LT(diff, 1e-12 * scale) << name << ": |p| up to " << scale << " m";
  RecordProperty("max_position_difference_m", sci(diff));
}

TEST_P(SameFixedStep, GslRk4IsQuadbenchRk4AtHalfTheStep) {
  // GSL's rk4 estimates its error by step doubling: a step of h returns two
  // classical RK4 steps of h/2 (11 evaluations: 1 + 3 for the full step,
  // 3 + 1 + 3 for the halves).
  const std::string name = GetParam();
  const double dt = 0.005;
  const RunResult ours = run_quadbench(name, "rk4", true, dt / 2);
  const RunResult peer = run_peer(name, "gsl-rk4", dt);
  ASSERT_TRUE(ours.completed()) << ours.reason;
  ASSERT_TRUE(peer.completed()) << peer.reason;
  EXPECT_EQ(2 * peer.counters.steps, ours.counters.steps);
  EXPECT_EQ(peer.counters.rhs_evals, 11 * peer.counters.steps);
  const double scale = max_position_norm(ours);
  const double diff = position_difference(peer, ours);
  EXPECT_LT(diff, 1e-12 * scale) << name << ": |p| up to " << scale << " m";
  RecordProperty("max_position_difference_m", sci(diff));
}

INSTANTIATE_TEST_SUITE_P(Peers, SameFixedStep, ::testing::Values("helix", "hybrid_flip"));

// --------------------------------------------- adaptive peers vs CVODE --

struct AdaptiveCase {
  const char* peer;
  const char* scenario;
  double tol;
  double bound;  // max |p − p_ref| allowed (m)
};

void PrintTo(const AdaptiveCase& c, std::ostream* os) { *os << c.peer << "/" << c.scenario; }

class AdaptivePeer : public ::testing::TestWithParam<AdaptiveCase> {};

TEST_P(AdaptivePeer, AgreesWithCvodeToItsTolerance) {
  // Global error of a tolerance-controlled method: a modest multiple of tol
  // times the solution's scale (helix |p| ≲ 5 m; hybrid_flip drifts ~1e3 m
  // sideways after the thrust returns, which amplifies every error).
  const AdaptiveCase c = GetParam();
  const RunResult run = run_peer(c.scenario, c.peer, c.tol);
  ASSERT_TRUE(run.completed()) << run.reason;
  const double diff = position_difference(run, reference(c.scenario));
  EXPECT_LT(diff, c.bound) << c.peer << " on " << c.scenario << " at tol " << c.tol;
  EXPECT_GT(run.counters.rhs_evals, 0);
  EXPECT_GT(run.counters.steps, 0);
  RecordProperty("max_position_difference_m", sci(diff));
}

INSTANTIATE_TEST_SUITE_P(
    Peers, AdaptivePeer,
    ::testing::Values(AdaptiveCase{"odeint-dopri5", "helix", 1e-10, 1e-8},
                      AdaptiveCase{"odeint-dopri5-dense", "helix", 1e-10, 1e-8},
                      AdaptiveCase{"odeint-bs", "helix", 1e-10, 1e-8},
                      AdaptiveCase{"odeint-bs-dense", "helix", 1e-10, 1e-8},
                      AdaptiveCase{"gsl-rk8pd", "helix", 1e-10, 1e-8},
                      AdaptiveCase{"gsl-msbdf", "helix", 1e-10, 1e-7},
                      AdaptiveCase{"odeint-dopri5", "hybrid_flip", 1e-10, 1e-5},
                      AdaptiveCase{"odeint-dopri5-dense", "hybrid_flip", 1e-10, 1e-5},
                      AdaptiveCase{"odeint-bs", "hybrid_flip", 1e-10, 1e-5},
                      AdaptiveCase{"odeint-bs-dense", "hybrid_flip", 1e-10, 1e-5},
                      AdaptiveCase{"gsl-rk8pd", "hybrid_flip", 1e-10, 1e-5},
                      AdaptiveCase{"gsl-msbdf", "hybrid_flip", 1e-10, 3e-4}),
    [](const ::testing::TestParamInfo<AdaptiveCase>& info) {
      std::string n = std::string(info.param.peer) + "_" + info.param.scenario;
      for (char& ch : n)
        if (ch == '-') ch = '_';
      return n;
    });

// --------------------------------------------------------------- events --

class EveryPeer : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryPeer, HonoursTimeEventsOnHybridFlip) {
  // Breakpoints at 1, 4, 8 s: the peer stops at each, switches the mode and
  // restarts.  While the thrust is cut (4 < t < 8) the flight is ballistic,
  // which every method of order ≥ 2 integrates exactly (docs/model.md §4's check);
  // a solver stepping across t = 4 s or 8 s in the wrong mode fails it.
  const std::string peer = GetParam();
  const peers::PeerInfo& info = peers::find_peer(peer);
  const RunResult run = run_peer("hybrid_flip", peer, info.fixed_step ? 0.005 : 1e-9);
  ASSERT_TRUE(run.completed()) << run.reason;
  const RunResult ours = run_quadbench("hybrid_flip", "rk4", true, 0.005);
  ASSERT_EQ(run.events.size(), ours.events.size());
  for (std::size_t i = 0; i < run.events.size(); ++i) {
    EXPECT_EQ(run.events[i].name, ours.events[i].name);
    EXPECT_EQ(run.events[i].t, ours.events[i].t);
  }
  const Sample *off = nullptr, *on = nullptr;
  for (const Sample& s : run.samples) {
    if (s.t == 4.0 && !off) off = &s;
    if (s.t == 8.0 && !on) on = &s;
  }
  ASSERT_NE(off, nullptr);
  ASSERT_NE(on, nullptr);
  EXPECT_TRUE(on->thrust_cut == false && off->thrust_cut == true) << "mode rows at the breakpoints";
  const double g = problem("hybrid_flip").scenario.vehicle.gravity;
  const double T = 4.0;
  const Vec3 p_expected = off->x.p + T * off->x.v - 0.5 * g * T * T * Vec3::UnitZ();
  const Vec3 v_expected = off->x.v - g * T * Vec3::UnitZ();
  // Explicit Runge–Kutta and extrapolation are exact on the quadratic; a
  // BDF restarts at order 1 after the breakpoint (error ~ tol, not ~ 1 m).
  const bool bdf = peer == "gsl-msbdf";
  EXPECT_LT((on->x.p - p_expected).norm(), bdf ? 1e-7 : 1e-9) << peer;
  EXPECT_LT((on->x.v - v_expected).norm(), bdf ? 1e-8 : 1e-10) << peer;
}

INSTANTIATE_TEST_SUITE_P(Peers, EveryPeer, ::testing::ValuesIn([] {
                           std::vector<std::string> names;
                           for (const auto& p : peers::peer_registry()) names.push_back(p.name);
                           return names;
                         }()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

TEST(PeerCounters, MsbdfCountsItsFiniteDifferenceJacobians) {
  const RunResult run = run_peer("helix", "gsl-msbdf", 1e-8);
  ASSERT_TRUE(run.completed()) << run.reason;
  EXPECT_GT(run.counters.jacobian_evals, 0);
  // 2·18 columns + 2 for ∂f/∂t per Jacobian, all in rhs_evals too.
  EXPECT_EQ(run.counters.rhs_evals_jacobian, 38 * run.counters.jacobian_evals);
  EXPECT_GT(run.counters.rhs_evals, run.counters.rhs_evals_jacobian);
}

TEST(PeerBudgets, AStepBudgetStopsARunAndSaysWhy) {
  RunSettings s = settings("helix", true, 1e-4);
  s.max_steps = 100;  // → at most 4000 evaluations
  const RunResult run = peers::find_peer("odeint-rk4").run(*problem("helix").loop, s);
  EXPECT_FALSE(run.completed());
  EXPECT_NE(run.reason.find("budget"), std::string::npos) << run.reason;
  EXPECT_FALSE(run.samples.empty());
}

// ---------------------------------------------------------------- SciPy --

TEST(ScipyPeer, AgreesWithQuadbenchOnHelixTo1e6) {
  std::string why;
  if (!peers::scipy_available(&why)) GTEST_SKIP() << "SciPy peer skipped: " << why;
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tag = std::to_string(::getpid());
  const std::string ref_csv = (dir / ("quadbench_peer_test_ref_" + tag + ".csv")).string();
  const std::string traj_csv = (dir / ("quadbench_peer_test_traj_" + tag + ".csv")).string();
  const RunResult& ref = reference("helix");
  peers::write_position_csv(ref_csv, ref.samples);
  peers::ScipyOptions o;
  o.methods = {"DOP853"};
  o.tols = {1e-10};
  o.reference_csv = ref_csv;
  o.trajectory_out = traj_csv;
  const nlohmann::json doc = peers::run_scipy(o);
  const std::vector<Sample> traj = peers::read_trajectory_csv(traj_csv);
  std::filesystem::remove(ref_csv);
  std::filesystem::remove(traj_csv);

  // The script's own report, against the reference we gave it.
  const nlohmann::json& row = doc.at("results").at(0);
  EXPECT_EQ(row.at("name"), "scipy-DOP853");
  EXPECT_EQ(row.at("scenario"), "helix");
  EXPECT_EQ(row.at("setting"), "tol=1e-10");
  EXPECT_TRUE(row.at("completed").get<bool>()) << row.at("reason");
  EXPECT_EQ(row.at("common_rows").get<long>(), static_cast<long>(ref.samples.size()));
  EXPECT_GT(row.at("rhs_evals").get<long>(), 0);
  EXPECT_GT(row.at("wall_s").get<double>(), 0.0);

  // Our own comparison of its trajectory, on the output grid.
  ASSERT_EQ(traj.size(), ref.samples.size());
  const ErrorMetrics m = compare_to_reference(traj, ref.samples);
  EXPECT_EQ(m.common_rows, static_cast<long>(ref.samples.size())) << "grid times must coincide bit for bit";
  EXPECT_LT(m.pos_max, 1e-6);
  EXPECT_LT(m.att_max, 1e-6);
  EXPECT_NEAR(row.at("err_pos_max").get<double>(), m.pos_max, 1e-12);
  RecordProperty("max_position_difference_m", sci(m.pos_max));
}
