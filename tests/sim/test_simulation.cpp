// Closed-loop runs with CVODE on the canonical scenarios (docs/model.md §3, §4, §6):
// the figures a correct implementation shows, events, failures, determinism.
#include "methods/registry.hpp"
#include "sim/trajectory_csv.hpp"
#include "sundials/cvode_integrator.hpp"
#include "fixtures.hpp"
#include "integrators/integrator.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace test_simulation {

using namespace quadbench;
using quadbench::testing::same_bits;

namespace {

using quadbench::testing::kScenarios;
using quadbench::testing::run_scenario;
using quadbench::testing::ScenarioRun;

const Sample& sample_at(const RunResult& r, double t) {
  const auto it = std::min_element(r.samples.begin(), r.samples.end(), [t](const Sample& a, const Sample& b) {
    return std::abs(a.t - t) < std::abs(b.t - t);
  });
  return *it;
}

Vec3 helix_reference(double t) {
  const double pi = 3.141592653589793;
  return Vec3(0.4 * t, 0.4 * std::sin(pi * t), 0.6 * std::cos(pi * t));
}

Vec3 helix_reference_rate(double t) {
  const double pi = 3.141592653589793;
  return Vec3(0.4, 0.4 * pi * std::cos(pi * t), -0.6 * pi * std::sin(pi * t));
}

}  // namespace

// The rows carry the reference the controller was given: xd and its
// derivative vd (trajectory.csv's vxd, vyd, vzd, which the figures use for
// ev = v − ẋd instead of evaluating the profiles again).
TEST(Simulation, RowsCarryDesiredPositionAndVelocity) {
  const ScenarioRun r = run_scenario("helix", {"simulation.t_final=2"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  ASSERT_GT(r.result.samples.size(), 100u);
  for (const Sample& s : r.result.samples) {
    EXPECT_LT((s.xd - helix_reference(s.t)).norm(), 1e-14) << s.t;
    EXPECT_LT((s.vd - helix_reference_rate(s.t)).norm(), 1e-14) << s.t;
  }
  // Not the state's own velocity: the run starts 0.6 m off the helix at rest.
  EXPECT_GT((r.result.samples.front().vd - r.result.samples.front().x.v).norm(), 1.0);
}

TEST(Simulation, HelixTracksToBelow1em7) {
  // The setting, rtol = 1e-10 (the file itself uses 1e-12).
  const ScenarioRun r = run_scenario("helix", {"simulation.rtol=1e-10", "simulation.atol=1e-10"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const Sample& end = r.result.samples.back();
  EXPECT_DOUBLE_EQ(end.t, 10.0);
  EXPECT_NEAR((r.result.samples.front().x.p - helix_reference(0.0)).norm(), 0.6, 1e-15);
  EXPECT_LT((end.x.p - helix_reference(10.0)).norm(), 1e-7);
  // At the file's own 1e-12 the tracking error is below docs/model.md §3.1's 1e-8 m.
  const ScenarioRun tight = run_scenario("helix");
  EXPECT_LT((tight.result.samples.back().x.p - helix_reference(10.0)).norm(), 1e-8);
  // Exponential decay: each 2 s the error falls by more than 10× (up to 8 s;
  // beyond, the rtol = 1e-10 solution error, ~2e-8 m, dominates).
  for (double t = 2.0; t <= 6.0; t += 2.0) {
    const double e0 = (sample_at(r.result, t).x.p - helix_reference(t)).norm();
    const double e1 = (sample_at(r.result, t + 2).x.p - helix_reference(t + 2)).norm();
    EXPECT_LT(e1, e0 / 10) << t;
  }
  // BDF without projection: R stays orthonormal to the tolerance level.
  EXPECT_LT(lie::orthonormality_error(end.x.R), 1e-7);
}

TEST(Simulation, HelixRecoversFrom178Degrees) {
  const ScenarioRun r = run_scenario("helix_recovery", {"simulation.rtol=1e-10", "simulation.atol=1e-10"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  EXPECT_NEAR(lie::geodesic_angle(r.result.samples.front().x.R, Mat3::Identity()),
              178.0 * 3.141592653589793 / 180.0, 1e-12);
  EXPECT_LT((r.result.samples.back().x.p - helix_reference(10.0)).norm(), 1e-7);
}

TEST(Simulation, HybridFlipHoversFallsBallisticallyAndRecovers) {
  const ScenarioRun r = run_scenario("hybrid_flip");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const Sample& s4 = sample_at(r.result, 4.0);
  const Sample& s8 = sample_at(r.result, 8.0);
  ASSERT_EQ(s4.t, 4.0);
  ASSERT_EQ(s8.t, 8.0);
  EXPECT_LT((s4.x.p - Vec3(0, 0, 1)).norm(), 1e-4);
  // docs/model.md §4: while thrust is off the flight is ballistic.
  const double T = 4.0, g = 9.81;
  const Vec3 p_expected = s4.x.p + T * s4.x.v - 0.5 * g * T * T * Vec3::UnitZ();
  const Vec3 v_expected = s4.x.v - g * T * Vec3::UnitZ();
  EXPECT_LT((s8.x.p - p_expected).norm() / p_expected.norm(), 1e-8);
  EXPECT_LT((s8.x.v - v_expected).norm() / v_expected.norm(), 1e-8);
  EXPECT_NEAR(s4.x.p.z() - s8.x.p.z(), 78.48, 0.01);  // ½ g 4² (docs/paper.md §6)
  // Roll at thrust return ≈ −47° (docs/model.md §6 S4).
  const lie::EulerZYX e8 = lie::euler_zyx_from_matrix(s8.x.R);
  EXPECT_NEAR(e8.roll * 180 / 3.141592653589793, -47.0, 1.0);
  // Back near 1 m by t = 9 s, and far sideways at the end.
  EXPECT_NEAR(sample_at(r.result, 9.0).x.p.z(), 1.0, 0.05);
  EXPECT_GT(std::abs(r.result.samples.back().x.p.y()), 100.0);
  // The events are the time events, located exactly where the file says.
  ASSERT_EQ(r.result.events.size(), 3u);
  EXPECT_EQ(r.result.events[0].t, 1.0);
  EXPECT_EQ(r.result.events[1].t, 4.0);
  EXPECT_EQ(r.result.events[2].t, 8.0);
  EXPECT_NE(r.result.events[1].name.find("thrust_off"), std::string::npos);
  EXPECT_NE(r.result.events[2].name.find("thrust_on"), std::string::npos);
  // The rows are strictly increasing in time: the event at an output time
  // gives one row (tests/RELIABILITY.md case 16).
  for (std::size_t i = 1; i < r.result.samples.size(); ++i)
    ASSERT_LT(r.result.samples[i - 1].t, r.result.samples[i].t) << i;
  // Thrust is exactly zero strictly inside the window, and back after it.
  EXPECT_EQ(sample_at(r.result, 6.0).thrust, 0.0);
  EXPECT_TRUE(s4.thrust_cut);  // the row at 4.0 is written after the switch
  EXPECT_FALSE(s8.thrust_cut);
}

TEST(Simulation, GeometricHybridWithPaperGainsNeverSettles) {
  const ScenarioRun r = run_scenario("hybrid_flip_geometric");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  double worst = 0.0;
  for (const Sample& s : r.result.samples)
    if (s.t >= 15.0 && s.t <= 20.0) worst = std::max(worst, (s.x.p - Vec3(0, 0, 1)).norm());
  EXPECT_GT(worst, 0.5);
}

TEST(Simulation, TunedGeometricHybridHolds) {
  const ScenarioRun r = run_scenario("hybrid_flip_geometric_tuned");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  EXPECT_NEAR(sample_at(r.result, 8.0).x.p.z(), 1.0 - 78.48, 0.1);
  EXPECT_LT((r.result.samples.back().x.p - Vec3(0, 0, 1)).norm(), 1e-3);
}

TEST(Simulation, GtcFlipCompletesRollLosesAltitudeAndReturns) {
  const ScenarioRun r = run_scenario("gtc_flip");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  EXPECT_NEAR(sample_at(r.result, 3.0).x.p.z(), -2.1, 0.1);
  EXPECT_LT((sample_at(r.result, 5.5).x.p - Vec3(0, 0, 1)).norm(), 0.05);
  // The thrust clip at f_min = 0 is a located state event, both ways.
  std::vector<EventRecord> sat;
  for (const auto& e : r.result.events)
    if (e.name == "thrust_min") sat.push_back(e);
  ASSERT_EQ(sat.size(), 2u);
  EXPECT_EQ(sat[0].direction, -1);
  EXPECT_EQ(sat[1].direction, +1);
  // At each located root the raw command A·Re3 is f_min to ~solver precision.
  const ClosedLoop loop(r.scenario);
  for (const auto& e : sat) {
    const Sample& s = sample_at(r.result, e.t);
    ASSERT_EQ(s.t, e.t);
    const double raw = loop.evaluate(s.t, s.x, s.mode).control.thrust;
    EXPECT_LT(std::abs(raw), 1e-6) << "raw thrust at the located event " << e.t;
  }
}

TEST(Simulation, AttitudeRegulationLyapunovFallsMonotonically) {
  const ScenarioRun r = run_scenario("attitude_regulation");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const Mat3& J = r.scenario.vehicle.inertia;
  auto Vq = [&](const Sample& s) {
    const Eigen::Quaterniond q = lie::quat_from_matrix(s.x.R);
    return 2 * 0.025 * (1 - std::abs(q.w())) + 0.5 * s.x.w.dot(J * s.x.w);
  };
  EXPECT_NEAR(Vq(r.result.samples.front()), 4.68e-2, 0.005e-2);
  EXPECT_LT(Vq(r.result.samples.back()), 1e-10);
  for (std::size_t i = 1; i < r.result.samples.size(); ++i)
    ASSERT_LE(Vq(r.result.samples[i]), Vq(r.result.samples[i - 1]) + 1e-14) << r.result.samples[i].t;
  // Attitude-only: position and velocity are not integrated.
  EXPECT_EQ(r.result.samples.back().x.p, Vec3::Zero());
}

TEST(Simulation, AttitudeStepSaturatesTorqueAsLocatedEvents) {
  const ScenarioRun r = run_scenario("attitude_step");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  bool saw_saturation = false;
  for (const Sample& s : r.result.samples) {
    ASSERT_LE(s.torque.cwiseAbs().maxCoeff(), 1.5e-3 * (1 + 1e-15));
    if (s.mode.torque_saturation != std::array<int, 3>{0, 0, 0}) saw_saturation = true;
  }
  EXPECT_TRUE(saw_saturation);
  // The final attitude is the last commanded one: φ 30°, θ −20°, ψ 45°.
  const double d = 3.141592653589793 / 180;
  const Mat3 Rd = lie::matrix_from_euler_zyx(30 * d, -20 * d, 45 * d);
  // With kq = 0.025, kΩ = 0.007 the yaw step at 7 s has not settled by 12 s
  // (ζ ≈ 0.3, ωn ≈ 1.1 rad/s): the error must have fallen well below 45°.
  EXPECT_LT(lie::geodesic_angle(r.result.samples.back().x.R, Rd), 0.3);
  EXPECT_LT(lie::geodesic_angle(r.result.samples.back().x.R, Rd),
            0.5 * lie::geodesic_angle(sample_at(r.result, 7.5).x.R, Rd));
}

TEST(Simulation, NonFiniteFieldFailsWithTimeAndKeepsPartialTrajectory) {
  // tests/RELIABILITY.md case 13: an overflowing gain makes the field non-finite.
  const ScenarioRun r = run_scenario("helix", {"controller.kx=[1e300, 1e300, 1e300]"});
  EXPECT_FALSE(r.result.completed());
  EXPECT_NE(r.result.reason.find("nonfinite"), std::string::npos) << r.result.reason;
  EXPECT_NE(r.result.reason.find("t = "), std::string::npos) << r.result.reason;
  EXPECT_FALSE(r.result.samples.empty());
}

TEST(Simulation, StepBudgetGivesBoundedFailureWithFlagName) {
  const ScenarioRun r = run_scenario("helix", {"simulation.max_steps=50", "simulation.rtol=1e-6", "simulation.atol=1e-6"});
  EXPECT_FALSE(r.result.completed());
  EXPECT_TRUE(r.result.reason.find("CV_TOO_MUCH_WORK") != std::string::npos ||
              r.result.reason.find("step budget") != std::string::npos)
      << r.result.reason;
  EXPECT_GT(r.result.samples.size(), 1u);
  EXPECT_LT(r.result.samples.back().t, 10.0);
}

TEST(Simulation, EventAtStartIsNotReportedButItsModeHolds) {
  // tests/RELIABILITY.md case 15: a cut-off that starts at t0 is already in force at t0+.
  const ScenarioRun r = run_scenario("hybrid_flip", {"cutoff.start=0.0", "cutoff.end=0.5",
                                             "simulation.t_final=1.0"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  // The cut-off's end fires (so the loop below has something to check) and
  // its start, at t0, is not reported.
  bool thrust_on_fired = false;
  for (const auto& e : r.result.events) {
    EXPECT_GT(e.t, 0.0) << e.name;
    EXPECT_EQ(e.name.find("thrust_off"), std::string::npos) << "the cut-off's start at t0 was reported at t = " << e.t;
    if (e.t == 0.5 && e.name.find("thrust_on") != std::string::npos) thrust_on_fired = true;
  }
  EXPECT_TRUE(thrust_on_fired) << "no thrust_on event at t = 0.5";
  EXPECT_TRUE(r.result.samples.front().thrust_cut);
  EXPECT_NEAR(sample_at(r.result, 0.5).x.v.z(), -9.81 * 0.5, 1e-9);
}

TEST(Simulation, AdamsAndBdfAgreeOnHybridFlip) {
  const ScenarioRun bdf = run_scenario("hybrid_flip");
  const ScenarioRun adams = run_scenario("hybrid_flip", {"simulation.integrator=\"cvode-adams\""});
  ASSERT_TRUE(adams.result.completed()) << adams.result.reason;
  ASSERT_EQ(bdf.result.samples.size(), adams.result.samples.size());
  const Sample& a = sample_at(adams.result, 9.0);
  const Sample& b = sample_at(bdf.result, 9.0);
  EXPECT_LT((a.x.p - b.x.p).norm(), 1e-5 * std::max(1.0, b.x.p.norm()));
}

TEST(Simulation, ProjectionKeepsRotationOnSO3) {
  const ScenarioRun r = run_scenario("helix", {"simulation.project=true", "simulation.rtol=1e-6",
                                       "simulation.atol=1e-6"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  EXPECT_GT(r.result.counters.projections, 0);
  double worst = 0.0;
  for (const Sample& s : r.result.samples) worst = std::max(worst, lie::orthonormality_error(s.x.R));
  EXPECT_LT(worst, 1e-12);
  // Adams cannot project: refused with a message that says so.
  Scenario sc = load_scenario(kScenarios + "helix.toml", {"simulation.project=true"});
  const ClosedLoop loop(sc);
  try {
    find_integrator("cvode-adams").make()->run(loop, RunSettings::from(sc.simulation));
    FAIL() << "Adams with projection must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("BDF only"), std::string::npos);
  }
}

TEST(Simulation, RerunsAreByteIdentical) {
  // tests/RELIABILITY.md case 25.
  const ScenarioRun a = run_scenario("gtc_flip");
  const ScenarioRun b = run_scenario("gtc_flip");
  EXPECT_EQ(trajectory_csv(a.result.samples), trajectory_csv(b.result.samples));
}

TEST(Simulation, CountersAreFilled) {
  const ScenarioRun r = run_scenario("hybrid_flip");
  const Counters& c = r.result.counters;
  EXPECT_GT(c.steps, 100);
  EXPECT_GE(c.rhs_evals, c.steps);
  EXPECT_GT(c.newton_iterations, 0);
  EXPECT_GT(c.rhs_evals_jacobian, 0);
  EXPECT_EQ(c.rhs_evals_jacobian % kStateSize, 0);  // DQ Jacobian: one column per evaluation
}

// A stage evaluation (with_outputs = false, what FieldContext::operator()
// asks for) skips only what output columns read: along every shipped
// scenario's run, at every row and in its mode, the tangent, the applied
// thrust and torque, the conditions and what event functions read are the
// same bits as the whole evaluation's.  A law that read a skipped member
// would differ here.
TEST(Simulation, StageEvaluationsGiveTheWholeEvaluationsTangentBitForBit) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(kScenarios))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  ASSERT_GE(names.size(), 10u);
  for (const std::string& name : names) {
    const ScenarioRun r = run_scenario(name);
    const ClosedLoop loop(r.scenario);
    ASSERT_GT(r.result.samples.size(), 10u) << name;
    long compared = 0;
    for (const Sample& s : r.result.samples) {
      const Evaluation whole = loop.evaluate(s.t, s.x, s.mode, /*with_outputs=*/true);
      const Evaluation stage = loop.evaluate(s.t, s.x, s.mode, /*with_outputs=*/false);
      const auto where = [&] { return name + " at t = " + std::to_string(s.t); };
      ASSERT_TRUE(same_bits(whole.tangent.p_dot, stage.tangent.p_dot)) << where();
      ASSERT_TRUE(same_bits(whole.tangent.v_dot, stage.tangent.v_dot)) << where();
      ASSERT_TRUE(same_bits(whole.tangent.omega, stage.tangent.omega)) << where();
      ASSERT_TRUE(same_bits(whole.tangent.w_dot, stage.tangent.w_dot)) << where();
      ASSERT_TRUE(same_bits(whole.thrust, stage.thrust)) << where();
      ASSERT_TRUE(same_bits(whole.torque, stage.torque)) << where();
      ASSERT_EQ(whole.thrust_cut, stage.thrust_cut) << where();
      ASSERT_EQ(whole.control.conditions, stage.control.conditions) << where();
      ASSERT_TRUE(same_bits(whole.control.thrust, stage.control.thrust)) << where();
      ASSERT_TRUE(same_bits(whole.control.torque, stage.control.torque)) << where();
      ASSERT_TRUE(same_bits(whole.control.force_norm, stage.control.force_norm)) << where();
      ASSERT_TRUE(same_bits(whole.control.heading_margin, stage.control.heading_margin)) << where();
      ++compared;
    }
    EXPECT_EQ(compared, static_cast<long>(r.result.samples.size()));
  }
}

namespace {
// Every member of two evaluations, bit for bit.
::testing::AssertionResult same_evaluation(const Evaluation& a, const Evaluation& b) {
  const ControlOutput &p = a.control, &q = b.control;
  const std::pair<const char*, bool> members[] = {
      {"tangent", same_bits(a.tangent.p_dot, b.tangent.p_dot) && same_bits(a.tangent.v_dot, b.tangent.v_dot) &&
                      same_bits(a.tangent.omega, b.tangent.omega) && same_bits(a.tangent.w_dot, b.tangent.w_dot)},
      {"applied inputs",
       same_bits(a.thrust, b.thrust) && same_bits(a.torque, b.torque) && a.thrust_cut == b.thrust_cut},
      {"raw commands", same_bits(p.thrust, q.thrust) && same_bits(p.torque, q.torque) &&
                           same_bits(p.force_norm, q.force_norm) && same_bits(p.heading_margin, q.heading_margin)},
      {"ex, ev", same_bits(p.ex, q.ex) && same_bits(p.ev, q.ev)},
      {"eR", same_bits(p.eR, q.eR)},
      {"eOmega", same_bits(p.eOmega, q.eOmega)},
      {"qe", same_bits(p.qe.coeffs(), q.qe.coeffs())},
      {"sign, lift", same_bits(p.qe_sign, q.qe_sign) && same_bits(p.lift_alignment, q.lift_alignment)},
      {"Rd", same_bits(p.desired.R, q.desired.R)},
      {"qd", same_bits(p.desired.q.coeffs(), q.desired.q.coeffs())},
      {"Omega_d", same_bits(p.desired.omega, q.desired.omega) && same_bits(p.desired.omega_dot, q.desired.omega_dot)},
      {"conditions", p.conditions == q.conditions},
      {"has_outputs", a.has_outputs == b.has_outputs},
  };
  for (const auto& [what, same] : members)
    if (!same) return ::testing::AssertionFailure() << what << " differ";
  return ::testing::AssertionSuccess();
}
}  // namespace

// A step's end evaluation is a stage evaluation, completed
// (ClosedLoop::complete_outputs) only where a row with derived columns is
// written there: along every shipped scenario's run — and with the
// measured attitude of a [sensor], and through hold's heading hold and
// return — at every row and in its mode, the completed stage evaluation is
// the whole one bit for bit, every member; and the event functions read off
// the stage evaluation (as the driver does at every step's end) are the
// whole one's.
TEST(Simulation, CompletedStageEvaluationIsTheWholeOne) {
  std::vector<std::pair<std::string, std::vector<std::string>>> cases;
  for (const auto& e : std::filesystem::directory_iterator(kScenarios))
    if (e.path().extension() == ".toml") cases.push_back({e.path().stem().string(), {}});
  std::sort(cases.begin(), cases.end());
  ASSERT_GE(cases.size(), 10u);
  const std::vector<std::string> sensor = {"sensor.attitude_noise_deg=5", "sensor.sample_rate=100", "sensor.seed=3"};
  for (const char* name : {"helix", "hybrid_flip", "hybrid_flip_geometric", "attitude_step", "gtc_flip"})
    cases.push_back({name, sensor});
  cases.push_back({"helix_fast_start", {"controller.heading_singularity=\"hold\""}});
  unsigned seen_conditions = 0;
  for (const auto& [name, overrides] : cases) {
    const ScenarioRun r = run_scenario(name, overrides);
    const ClosedLoop loop(r.scenario);
    ASSERT_GT(r.result.samples.size(), 10u) << name;
    const int n = loop.num_state_events();
    std::vector<double> g_whole(static_cast<std::size_t>(n)), g_stage(static_cast<std::size_t>(n));
    for (const Sample& s : r.result.samples) {
      const Evaluation whole = loop.evaluate(s.t, s.x, s.mode, /*with_outputs=*/true);
      Evaluation stage = loop.evaluate(s.t, s.x, s.mode, /*with_outputs=*/false);
      const auto where = [&] {
        return name + (overrides.empty() ? "" : " (" + overrides[0] + "…)") + " at t = " + std::to_string(s.t);
      };
      ASSERT_TRUE(whole.has_outputs) << where();
      ASSERT_FALSE(stage.has_outputs) << where();
      loop.state_event_functions(s.t, whole, s.mode, g_whole.data());
      loop.state_event_functions(s.t, stage, s.mode, g_stage.data());
      for (std::size_t i = 0; i < g_whole.size(); ++i)
        ASSERT_TRUE(same_bits(g_whole[i], g_stage[i])) << where() << ", event " << i;
      loop.complete_outputs(s.t, s.x, s.mode, stage);
      ASSERT_TRUE(same_evaluation(whole, stage)) << where();
      seen_conditions |= whole.control.conditions;
    }
  }
  EXPECT_NE(seen_conditions & condition_heading_hold, 0u);  // hold's hold was reached
}

// Rows at step ends read the step's end evaluation, a stage evaluation the
// driver completes for the row (RowWriter): with a row at every step end
// (dt = output step, before the first breakpoint, so that the steps' ends
// are the grid's times to the bit; lgvi's end evaluation is its last
// sweep's), every row's derived columns are the whole evaluation's at the
// row, bit for bit — GTC's qd and qe too, which the stage evaluation leaves
// at identity.
TEST(Simulation, RowsAtStepEndsCarryTheWholeEvaluationsColumns) {
  for (const char* name : {"helix", "hybrid_flip", "gtc_flip"}) {
    for (const char* method : {"rk4", "lgvi", "cf4"}) {
      const Scenario s = load_scenario(kScenarios + name + ".toml");
      RunSettings settings = RunSettings::from(s.simulation);
      settings.dt = settings.output_step;
      settings.t_final = 0.95;  // hybrid_flip's first breakpoint (its zd step) is at 1 s, gtc_flip's at 2 s
      const ClosedLoop loop(s);
      const RunResult r = find_integrator(method).make()->run(loop, settings);
      ASSERT_TRUE(r.completed()) << name << " " << method << ": " << r.reason;
      ASSERT_GT(r.samples.size(), 90u);
      ASSERT_EQ(r.counters.output_evals, 0) << name << " " << method;  // every row at a step end
      for (const Sample& row : r.samples) {
        const Sample whole = make_sample(row.t, row.x, row.mode, loop.evaluate(row.t, row.x, row.mode));
        const auto where = [&] { return std::string(name) + " " + method + " at t = " + std::to_string(row.t); };
        ASSERT_TRUE(same_bits(row.xd, whole.xd) && same_bits(row.vd, whole.vd)) << where();
        ASSERT_TRUE(same_bits(row.qd.coeffs(), whole.qd.coeffs())) << where();
        ASSERT_TRUE(same_bits(row.qe.coeffs(), whole.qe.coeffs())) << where();
        ASSERT_TRUE(same_bits(row.sign, whole.sign) && same_bits(row.thrust, whole.thrust) &&
                    same_bits(row.torque, whole.torque))
            << where();
      }
    }
  }
}

}  // namespace test_simulation
