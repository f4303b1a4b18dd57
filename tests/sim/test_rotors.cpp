// The rotor-level vehicle in the closed loop (docs/model.md §15): with no
// clamp active it is §2's plant to round-off; in hover every rotor carries
// m g / 4; its rotor_saturation events are located and agree across rk4,
// rkmk45 and cvode-bdf; clip and prioritized differ as §15 says; the
// outputs carry the rotor columns and totals.
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/trajectory_csv.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace quadbench::test_rotors {
namespace {

using testing::run_scenario;
using testing::ScenarioRun;
using testing::unclamped_rotors;

int rotor_events(const RunResult& r) {
  int n = 0;
  for (const EventRecord& e : r.events) n += e.name == "rotor_saturation";
  return n;
}

double max_state_difference(const RunResult& a, const RunResult& b) {
  EXPECT_EQ(a.samples.size(), b.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.samples.size(), b.samples.size()); ++i) {
    EXPECT_EQ(a.samples[i].t, b.samples[i].t);
    worst = std::max({worst, (a.samples[i].x.p - b.samples[i].x.p).cwiseAbs().maxCoeff(),
                      (a.samples[i].x.v - b.samples[i].x.v).cwiseAbs().maxCoeff(),
                      (a.samples[i].x.R - b.samples[i].x.R).cwiseAbs().maxCoeff(),
                      (a.samples[i].x.w - b.samples[i].x.w).cwiseAbs().maxCoeff()});
  }
  return worst;
}

// docs/model.md §15's check, at a fixed step (an adaptive method would let
// round-off move its steps): helix, and hybrid_flip_geometric_tuned up to
// its cut-off at 4 s (inside the cut-off the request is [0; M], which four
// rotors with T ≥ 0 cannot deliver: they clamp there by construction).
TEST(Rotors, WithNoClampActiveARunIsThePlainPlantsToRoundOff) {
  struct Case {
    const char* name;
    std::vector<std::string> settings;
  };
  for (const Case& c : {Case{"helix", {"simulation.integrator=\"rk4\"", "simulation.dt=0.001"}},
                        Case{"hybrid_flip_geometric_tuned",
                             {"simulation.integrator=\"rk4\"", "simulation.dt=0.001", "simulation.t_final=3.99"}}}) {
    const ScenarioRun plain = run_scenario(c.name, c.settings);
    const ScenarioRun rotors = run_scenario(c.name, unclamped_rotors(c.settings));
    ASSERT_TRUE(plain.result.completed()) << plain.result.reason;
    ASSERT_TRUE(rotors.result.completed()) << rotors.result.reason;
    EXPECT_EQ(rotor_events(rotors.result), 0) << c.name;
    const double d = max_state_difference(plain.result, rotors.result);
    EXPECT_LT(d, 1e-10) << c.name;
    // The applied wrench is the request to round-off, every row.
    for (const Sample& s : rotors.result.samples) {
      ASSERT_TRUE(s.rotors);
      EXPECT_NEAR(s.thrust, s.request[0], 1e-12 * std::max(1.0, std::abs(s.request[0])));
      EXPECT_LT((s.torque - s.request.tail<3>()).cwiseAbs().maxCoeff(), 1e-13);
      EXPECT_EQ(s.rotor_thrust, s.rotor_command);
    }
    ASSERT_TRUE(rotors.result.rotors);
    for (double seconds : rotors.result.rotors->saturated_seconds) EXPECT_EQ(seconds, 0.0);
    EXPECT_LT(rotors.result.rotors->undelivered_wrench, 1e-12);
  }
}

TEST(Rotors, HoverPutsAQuarterOfTheWeightOnEachRotor) {
  // hybrid_flip_geometric_tuned starts at rest at its reference (z = 0 until 1 s).
  for (const char* mixer : {"\"clip\"", "\"prioritized\""}) {
    const Scenario s =
        load_scenario(quadbench::testing::kScenarios + "hybrid_flip_geometric_tuned.toml",
                      unclamped_rotors({std::string("vehicle.rotors.mixer=") + mixer}));
    const ClosedLoop loop(s);
    const State x = loop.initial_state();
    const Mode mode = loop.initial_mode(0.0, x);
    const Evaluation e = loop.evaluate(0.5, x, mode);
    ASSERT_TRUE(e.rotors);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(e.rotor_thrust[i], 0.5 * 9.81 / 4.0, 1e-15) << i;
    EXPECT_NEAR(e.thrust, 0.5 * 9.81, 1e-14);
    EXPECT_LT(e.torque.cwiseAbs().maxCoeff(), 1e-15);
  }
}

RunResult flip(const std::string& mixer, const std::string& integrator, std::vector<std::string> more) {
  more.push_back("vehicle.rotors.mixer=\"" + mixer + "\"");
  more.push_back("simulation.integrator=\"" + integrator + "\"");
  return run_scenario("crazyflie_flip", more).result;
}

std::vector<double> rotor_event_times(const RunResult& r) {
  std::vector<double> t;
  for (const EventRecord& e : r.events)
    if (e.name == "rotor_saturation") t.push_back(e.t);
  return t;
}

// The Crazyflie's flip saturates: its rotor_saturation events, from CVODE
// BDF at 1e-12, agree within 1e-9 s with rk4 (dt 1e-4) and rkmk45 (1e-10)
// — the tolerances of the thrust-clip test (EventsOnTheInterpolant) — for
// both mixers.
TEST(Rotors, SaturationEventsAgreeAcrossIntegrators) {
  for (const std::string mixer : {"clip", "prioritized"}) {
    const RunResult ref = flip(mixer, "cvode-bdf", {"simulation.rtol=1e-12", "simulation.atol=1e-12"});
    ASSERT_TRUE(ref.completed()) << mixer << ": " << ref.reason;
    const std::vector<double> ref_times = rotor_event_times(ref);
    ASSERT_GE(ref_times.size(), 2u) << mixer;
    for (const auto& [m, settings] :
         std::vector<std::pair<std::string, std::vector<std::string>>>{
             {"rk4", {"simulation.dt=1e-4"}}, {"rkmk45", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}}}) {
      const RunResult r = flip(mixer, m, settings);
      ASSERT_TRUE(r.completed()) << mixer << " " << m << ": " << r.reason;
      const std::vector<double> times = rotor_event_times(r);
      ASSERT_EQ(times.size(), ref_times.size()) << mixer << " " << m;
      for (std::size_t i = 0; i < times.size(); ++i)
        EXPECT_NEAR(times[i], ref_times[i], 1e-9) << mixer << " " << m << " event " << i;
    }
  }
}

// Within each mode the applied thrusts are the mixer's own at the request,
// and at every row each rotor is within its bounds: the mode follows the
// mixer (no piece left in place past its margins).
TEST(Rotors, TheModesPieceIsTheMixersAtEveryRow) {
  for (const std::string mixer : {"clip", "prioritized"}) {
    const Scenario s = load_scenario(quadbench::testing::kScenarios + "crazyflie_flip.toml",
                                     {"vehicle.rotors.mixer=\"" + mixer + "\""});
    const ClosedLoop loop(s);
    const RunResult r = find_integrator("rkmk45").make()->run(loop, RunSettings::from(s.simulation));
    ASSERT_TRUE(r.completed()) << r.reason;
    const Mixer& m = *loop.mixer();
    int saturated_rows = 0;
    const std::vector<double> switches = rotor_event_times(r);
    for (const Sample& row : r.samples) {
      // At a switch the prioritized mixer itself may jump (step 2 to 3):
      // there the mode is the one after it, which mix() cannot decide.
      if (std::find(switches.begin(), switches.end(), row.t) != switches.end()) continue;
      const Vec4 exact = m.mix(row.request[0], row.request.tail<3>()).thrust;
      EXPECT_LT((row.rotor_thrust - exact).cwiseAbs().maxCoeff(), 1e-9 * m.thrust_max()) << mixer << " t " << row.t;
      // Past a bound by the margins' slack and the root's location at most.
      EXPECT_GE(row.rotor_thrust.minCoeff(), m.thrust_min() - 1e-9 * m.thrust_max());
      EXPECT_LE(row.rotor_thrust.maxCoeff(), m.thrust_max() * (1 + 1e-9));
      saturated_rows += !(row.mode.rotors == MixerPiece{});
    }
    EXPECT_GT(saturated_rows, 5) << mixer;
    ASSERT_TRUE(r.rotors);
    double total = 0.0;
    for (double seconds : r.rotors->saturated_seconds) total += seconds;
    EXPECT_GT(total, 0.0);
    EXPECT_GT(r.rotors->undelivered_wrench, 0.0);
  }
}

// docs/model.md §15's priorities in the closed loop: a large roll and yaw
// request the rotors cannot meet.  prioritized delivers roll and pitch as
// asked and gives up yaw; clip clamps each rotor, losing roll as well.
TEST(Rotors, PrioritizedKeepsRollAndPitchWhereClipLosesThem) {
  std::vector<Vec4> delivered, requested;
  for (const std::string mixer : {"clip", "prioritized"}) {
    const Scenario s = load_scenario(quadbench::testing::kScenarios + "crazyflie_flip.toml",
                                     {"vehicle.rotors.mixer=\"" + mixer + "\""});
    const ClosedLoop loop(s);
    State x = loop.initial_state();
    // Rolling at 20 rad/s, 1 rad off in yaw, in hover: the damping asks for a
    // roll torque (ΔT ≈ ±0.063 N about f/4 ≈ 0.074 N) that fits alone, and
    // the yaw error for a yaw torque (ΔT ≈ ±0.018 N) that does not fit with it.
    x.w = Vec3(-20.0, 0.0, 0.0);
    x.R = Eigen::AngleAxisd(1.0, Vec3::UnitZ()).toRotationMatrix();
    const Mode mode = loop.initial_mode(0.0, x);
    const Evaluation e = loop.evaluate(0.0, x, mode);
    const Vec4 r = ClosedLoop::rotor_request(e);
    ASSERT_FALSE(mode.rotors == MixerPiece{}) << "the case must saturate";
    requested.push_back(r);
    delivered.push_back(Vec4(e.thrust, e.torque.x(), e.torque.y(), e.torque.z()));
  }
  ASSERT_EQ(requested[0], requested[1]);  // the law does not see the mixer
  const Vec4& r = requested[0];
  // prioritized: roll and pitch exactly, yaw reduced (same sign, smaller).
  EXPECT_NEAR(delivered[1][1], r[1], 1e-12 * std::abs(r[1]));
  EXPECT_NEAR(delivered[1][2], r[2], 1e-12 * std::max(1e-6, std::abs(r[2])));
  EXPECT_LT(std::abs(delivered[1][3]), std::abs(r[3]));
  EXPECT_GE(delivered[1][3] * r[3], 0.0);
  // clip: the roll torque is not what was asked.
  EXPECT_GT(std::abs(delivered[0][1] - r[1]), 1e-3 * std::abs(r[1]));
}

TEST(Rotors, TrajectoryHasRotorColumnsOnlyWithRotors) {
  const ScenarioRun plain = run_scenario("helix", {"simulation.t_final=0.05"});
  const ScenarioRun rotors = run_scenario("helix", unclamped_rotors({"simulation.t_final=0.05"}));
  const std::string a = trajectory_csv(plain.result.samples), b = trajectory_csv(rotors.result.samples);
  EXPECT_EQ(a.find("rotor1"), std::string::npos);
  const std::string header = b.substr(0, b.find('\n'));
  EXPECT_NE(header.find(",h,rotor1,rotor2,rotor3,rotor4,rotor_cmd1,rotor_cmd2,rotor_cmd3,rotor_cmd4"),
            std::string::npos)
      << header;
  // Every row has the header's number of fields.
  const auto fields = [](const std::string& line) { return std::count(line.begin(), line.end(), ',') + 1; };
  const std::string second = b.substr(b.find('\n') + 1, b.find('\n', b.find('\n') + 1) - b.find('\n') - 1);
  EXPECT_EQ(fields(second), fields(header));
}

// Naive events clip inside the field: no rotor_saturation events, and the
// rows' thrusts are the mixer's.
TEST(Rotors, NaiveEventsClipInsideTheField) {
  const RunResult r = flip("clip", "rk4", {"simulation.events=\"naive\"", "simulation.dt=1e-4"});
  ASSERT_TRUE(r.completed()) << r.reason;
  EXPECT_EQ(rotor_events(r), 0);
  ASSERT_TRUE(r.rotors);
  double total = 0.0;
  for (double seconds : r.rotors->saturated_seconds) total += seconds;
  EXPECT_GT(total, 0.0);
}

}  // namespace
}  // namespace quadbench::test_rotors
