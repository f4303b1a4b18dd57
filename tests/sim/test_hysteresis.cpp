// Hysteretic quaternion feedback (docs/model.md §10; Mayhew, Sanfelice & Teel 2011):
// the memory h in the mode, its located jump `hysteresis_jump`, the
// continuous lift of qe, the Lyapunov function V = 2kq(1 − hη) + ½ΩᵀJΩ on
// attitude_hysteresis (S6), the well-posed hybrid_flip_geometric, and the
// [sensor] noise model.
#include "methods/registry.hpp"
#include "analysis/lyapunov.hpp"
#include "sim/trajectory_csv.hpp"
#include "integrators/integrator.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "lie/so3.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>
#include <unistd.h>

namespace test_hysteresis {

using namespace quadbench;

namespace {

using quadbench::testing::kScenarios;
using quadbench::testing::run_scenario;
using quadbench::testing::ScenarioRun;

std::vector<double> jump_times(const RunResult& r) {
  std::vector<double> t;
  for (const EventRecord& e : r.events)
    if (e.name == kHysteresisJumpName) {
      EXPECT_EQ(e.kind, EventRecord::Kind::state);
      EXPECT_EQ(e.direction, -1);
      t.push_back(e.t);
    }
  return t;
}

// The reference jump time: CVODE BDF at the file's rtol = atol = 1e-12.
double reference_jump_time() {
  static const double t = [] {
    const ScenarioRun r = run_scenario("attitude_hysteresis", {"simulation.t_final=2"});
    const std::vector<double> j = jump_times(r.result);
    return j.size() == 1 ? j.front() : std::nan("");
  }();
  return t;
}

double dot4(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.coeffs().dot(b.coeffs()); }

}  // namespace

TEST(Hysteresis, ExactlyOneJumpForCvodeAt1em12) {
  const ScenarioRun r = run_scenario("attitude_hysteresis");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const std::vector<double> j = jump_times(r.result);
  ASSERT_EQ(j.size(), 1u);
  // docs/model.md §10: t ≈ 0.385 s.
  EXPECT_NEAR(j.front(), 0.385, 0.005);
  // The 2 s reference run steps differently near its end: the same root to 1e-12 s.
  EXPECT_NEAR(j.front(), reference_jump_time(), 1e-12);
  // The only other events are the lift's charts (no change in the field).
  for (const EventRecord& e : r.result.events) EXPECT_TRUE(e.name == "hysteresis_jump" || e.name == "lift_chart");
  // At the root h·η = −δ (the event function is located to 1e-12 s).
  for (const Sample& s : r.result.samples) {
    if (s.t != j.front()) continue;
    EXPECT_NEAR(-s.sign * s.qe.w(), -0.4, 1e-10);  // h⁻ = −h⁺
  }
  // Ends near the identity (docs/model.md §10).
  EXPECT_GT(std::abs(r.result.samples.back().qe.w()), 1.0 - 1e-6);
}

TEST(Hysteresis, JumpAgreesAcrossIntegrators) {
  const double t_ref = reference_jump_time();
  ASSERT_TRUE(std::isfinite(t_ref));
  // Adaptive methods at tight tolerances: within 1e-10 s of CVODE BDF.
  struct Case {
    const char* integrator;
    std::vector<std::string> set;
    double tolerance;
  };
  const std::vector<Case> cases = {
      {"cvode-adams", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}, 1e-10},
      {"arkode-erk", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}, 1e-10},
      {"arkode-imex", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}, 1e-10},
      {"rkmk45", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}, 1e-10},
      {"dp45", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}, 1e-10},
      // Fixed-step methods within their accuracy at h = 1e-3 s (order 4: the
      // state error ~1e-11, order 1: ~1e-4; the time error follows it).
      {"rk4", {"simulation.dt=1e-3"}, 1e-9},
      {"rkmk4", {"simulation.dt=1e-3"}, 1e-9},
      {"cf4", {"simulation.dt=1e-3"}, 1e-9},
      {"cg3", {"simulation.dt=1e-3"}, 1e-7},
      {"lie-euler", {"simulation.dt=1e-4"}, 1e-3},
      {"euler", {"simulation.dt=1e-4"}, 1e-3},
  };
  for (const Case& c : cases) {
    std::vector<std::string> set = c.set;
    set.push_back(std::string("simulation.integrator=\"") + c.integrator + "\"");
    set.push_back("simulation.t_final=2");
    const ScenarioRun r = run_scenario("attitude_hysteresis", set);
    ASSERT_TRUE(r.result.completed()) << c.integrator << ": " << r.result.reason;
    const std::vector<double> j = jump_times(r.result);
    ASSERT_EQ(j.size(), 1u) << c.integrator;
    EXPECT_NEAR(j.front(), t_ref, c.tolerance) << c.integrator;
  }
}

TEST(Hysteresis, HAndTheLiftNeverFlipBetweenJumps) {
  const ScenarioRun r = run_scenario("attitude_hysteresis", {"simulation.output_step=0.001"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const std::vector<double> j = jump_times(r.result);
  ASSERT_EQ(j.size(), 1u);
  int h_changes = 0;
  int charts = 0;
  for (std::size_t i = 1; i < r.result.samples.size(); ++i) {
    const Sample& a = r.result.samples[i - 1];
    const Sample& b = r.result.samples[i];
    // The lifted qe is continuous: consecutive rows are on the same side.
    EXPECT_GT(dot4(a.qe, b.qe), 0.9) << "t = " << b.t;
    if (b.sign != a.sign) {
      ++h_changes;
      EXPECT_EQ(b.t, j.front());
      EXPECT_EQ(b.mode.sign.h, -a.mode.sign.h);
    }
    EXPECT_EQ(b.sign, b.mode.sign.h);
    if (b.mode.sign.lift != a.mode.sign.lift) {
      ++charts;
      // A new chart starts at the lifted qe itself, next to the old one.
      const Eigen::Quaterniond lift(b.mode.sign.lift[0], b.mode.sign.lift[1], b.mode.sign.lift[2],
                                    b.mode.sign.lift[3]);
      EXPECT_NEAR(dot4(lift, b.qe), 1.0, 1e-12);
      const Eigen::Quaterniond old(a.mode.sign.lift[0], a.mode.sign.lift[1], a.mode.sign.lift[2],
                                   a.mode.sign.lift[3]);
      EXPECT_NEAR(dot4(old, b.qe), 0.5, 1e-9);
    }
  }
  EXPECT_EQ(h_changes, 1);
  EXPECT_GE(charts, 1);  // the body turns more than 120° in qe: the lift is exercised
  // And the trajectory's own quaternion columns are sign-continuous: the
  // state carries R, so that is the writer's job (tested in test_simulation).
}

TEST(Hysteresis, QAndMinusQGiveTheSameTorqueHistory) {
  // q0 = 150° about (1,2,3)/√14 as a quaternion, and its negative.
  const Vec3 n = Vec3(1, 2, 3).normalized();
  const double half = 75.0 * 3.141592653589793 / 180.0;
  const Eigen::Quaterniond q(std::cos(half), std::sin(half) * n.x(), std::sin(half) * n.y(), std::sin(half) * n.z());
  auto set_q = [](const Eigen::Quaterniond& qq, double sign) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "initial.attitude={quaternion=[%.17g,%.17g,%.17g,%.17g]}", sign * qq.w(),
                  sign * qq.x(), sign * qq.y(), sign * qq.z());
    return std::string(buf);
  };
  const ScenarioRun plus = run_scenario("attitude_hysteresis", {set_q(q, 1.0), "simulation.t_final=3"});
  const ScenarioRun minus = run_scenario("attitude_hysteresis", {set_q(q, -1.0), "simulation.t_final=3"});
  ASSERT_TRUE(plus.result.completed() && minus.result.completed());
  ASSERT_EQ(plus.result.samples.size(), minus.result.samples.size());
  // The same R: the runs differ only in the lift's sign, so (q, h) ↔ (−q, −h).
  EXPECT_EQ(plus.result.samples.front().x.R, minus.result.samples.front().x.R);
  EXPECT_EQ(plus.result.samples.front().mode.sign.h, -minus.result.samples.front().mode.sign.h);
  for (std::size_t i = 0; i < plus.result.samples.size(); ++i) {
    const Sample& a = plus.result.samples[i];
    const Sample& b = minus.result.samples[i];
    ASSERT_EQ(a.t, b.t);
    EXPECT_EQ(a.torque, b.torque) << "t = " << a.t;
    EXPECT_EQ(a.mode.sign.h, -b.mode.sign.h);
  }
  ASSERT_EQ(jump_times(plus.result).size(), 1u);
  EXPECT_EQ(jump_times(plus.result), jump_times(minus.result));
}

TEST(Hysteresis, LyapunovDropsBy4kqDeltaAndFlowsAsMinusKOmegaOmega2) {
  const ScenarioRun r = run_scenario("attitude_hysteresis", {"simulation.output_step=0.001"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const ClosedLoop loop(r.scenario);
  const LyapunovAnalysis a = analyse_lyapunov(loop, r.result);
  ASSERT_TRUE(a.hysteresis.has_value());
  const HysteresisCheck& h = *a.hysteresis;
  EXPECT_DOUBLE_EQ(h.expected_drop, 4.0 * 0.025 * 0.4);
  ASSERT_EQ(h.jumps.size(), 1u);
  EXPECT_NEAR(h.jumps.front().drop, h.expected_drop, 1e-9);
  // During flow V̇ = −kΩ|Ω|² (from the model, to round-off).
  EXPECT_LT(h.flow_residual, 1e-12 * h.flow_scale);
  // And along the integrated run: V(0) − V(T) − 4kqδ = ∫ kΩ|Ω|² dt (the
  // trapezoid rule on a 1 ms grid is good to ~1e-7 of the dissipation).
  EXPECT_NEAR(h.balance_V, h.balance_dissipated, 1e-6 * h.balance_dissipated);
  // V never rises between rows except at the jump row, where it falls.
  const FunctionAnalysis* vq = a.find(LyapunovFunction::V_q);
  ASSERT_NE(vq, nullptr);
  for (std::size_t i = 1; i < vq->V.size(); ++i) EXPECT_LE(vq->V[i], vq->V[i - 1] + 1e-15) << a.t[i];
}

TEST(Hysteresis, MemorylessAndHysteresisDiffer) {
  const ScenarioRun hyst = run_scenario("attitude_hysteresis", {"simulation.t_final=3"});
  const ScenarioRun memo = run_scenario("attitude_hysteresis", {"controller.sign_mode=\"memoryless\"", "simulation.t_final=3"});
  ASSERT_TRUE(hyst.result.completed() && memo.result.completed());
  EXPECT_TRUE(jump_times(memo.result).empty());  // no memory, no jump event
  // Memoryless switches where η crosses 0 (before the hysteretic jump at
  // η = −δ): the torque histories part there.
  // Rows on the common output grid (event rows differ between the two).
  double first_difference = -1.0;
  std::size_t k = 0;
  for (const Sample& a : hyst.result.samples) {
    while (k < memo.result.samples.size() && memo.result.samples[k].t < a.t) ++k;
    if (k == memo.result.samples.size()) break;
    if (memo.result.samples[k].t != a.t) continue;
    if ((a.torque - memo.result.samples[k].torque).norm() > 1e-6) {
      first_difference = a.t;
      break;
    }
  }
  EXPECT_GT(first_difference, 0.0);
  EXPECT_LT(first_difference, reference_jump_time());
  // On the sign-continuous qe of trajectory.csv each rule switches once
  // here (memoryless at qe.w = 0, hysteresis at qe.w = −δ).
  EXPECT_EQ(sign_switches(memo.result.samples), 1);
  EXPECT_EQ(sign_switches(hyst.result.samples), 1);
}

TEST(Hysteresis, HybridFlipGeometricWithHysteresisCompletesAt1em12) {
  const ScenarioRun r = run_scenario("hybrid_flip_geometric_hysteresis",
                                     {"simulation.rtol=1e-12", "simulation.atol=1e-12"});
  EXPECT_TRUE(r.result.completed()) << r.result.reason;
  EXPECT_DOUBLE_EQ(r.result.samples.back().t, r.scenario.simulation.t_final);
}

TEST(Hysteresis, HysteresisNeedsLocatedEvents) {
  const Scenario s = load_scenario(kScenarios + "attitude_hysteresis.toml", {"simulation.events=\"naive\""});
  const ClosedLoop loop(s);
  EXPECT_THROW(find_integrator("rk4").make()->run(loop, RunSettings::from(s.simulation)), std::invalid_argument);
}

TEST(Sensor, SameSeedSameBytesOtherSeedOtherBytes) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("qb_sensor_" + std::to_string(::getpid()));
  auto run = [&](const std::string& sub, int seed) {
    const std::string cmd = "run " + kScenarios + "attitude_hysteresis.toml --set simulation.t_final=2 " +
                            "--set 'sensor={attitude_noise_deg=5.0,sample_rate=100.0,seed=" + std::to_string(seed) +
                            "}' --out " + (dir / sub).string();
    const quadbench::testing::CommandOutput out = quadbench::testing::run_quadbench(cmd);
    EXPECT_EQ(out.status, 0) << out.text;
    return quadbench::testing::slurp(dir / sub / "trajectory.csv");
  };
  const std::string a = run("a", 7), b = run("b", 7), c = run("c", 8);
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  fs::remove_all(dir);
}

TEST(Sensor, NoiseIsHeldOverEachSamplePeriodAndSamplesAreTimeEvents) {
  const Scenario s = load_scenario(kScenarios + "attitude_hysteresis.toml",
                                   {"sensor={attitude_noise_deg=2.0,sample_rate=50.0,seed=3}", "simulation.t_final=1"});
  const ClosedLoop loop(s);
  // 49 samples inside (0, 1): every one a breakpoint named sensor_sample.
  int samples = 0;
  for (int i = 0; i < loop.schedule().size(); ++i) samples += loop.time_event_name(i) == "sensor_sample";
  EXPECT_EQ(samples, 49);
  // The measured attitude differs from R by the held noise: the same inside
  // a segment, different between segments, of the stated size.
  State x = loop.initial_state();
  State b1, b2, b3;
  const Mat3 n0 = x.R.transpose() * loop.sensed(x, 0, b1).R;
  const Mat3 n0_again = x.R.transpose() * loop.sensed(x, 0, b2).R;
  const Mat3 n1 = x.R.transpose() * loop.sensed(x, 1, b3).R;
  EXPECT_EQ(n0, n0_again);
  EXPECT_GT((n0 - n1).norm(), 1e-6);
  const double angle = lie::log(n0).norm() * 180.0 / 3.141592653589793;
  EXPECT_GT(angle, 0.0);
  EXPECT_LT(angle, 5.0 * 2.0 * std::sqrt(3.0));
}

}  // namespace test_hysteresis
