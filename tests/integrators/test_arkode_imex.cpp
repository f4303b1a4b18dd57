// arkode-imex: ARKODE ARKStep with the additive pair ARK4(3)6L
// (sundials/cvode_integrator.hpp, docs/model.md §5): order 4 at a fixed step,
// error following the tolerance, agreement with the reference, time events
// landed on and state events located on its interpolant, and its work
// counted honestly (fe is a field evaluation, fi and the Jacobian are not).
#include "analysis/metrics.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sundials/cvode_integrator.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace test_arkode_imex {

using namespace quadbench;

namespace {

using quadbench::testing::shipped_scenario;
const char* const kName = "arkode-imex";

RunResult run(const Scenario& s, const std::string& integrator) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

RunResult run_fixed(double h) {
  const Scenario s = shipped_scenario("helix");
  const ClosedLoop loop(s);
  RunSettings settings = RunSettings::from(s.simulation);
  settings.dt = h;
  return ArkodeImexIntegrator(kName).run_fixed_step(loop, settings);
}

// Helix reference: CVODE Adams at 1e-14, on the 0.01 s grid (as test_dop853.cpp).
const RunResult& helix_reference() {
  static const RunResult ref = run(shipped_scenario("helix", {"simulation.rtol=1e-14", "simulation.atol=1e-14"}), "cvode-adams");
  return ref;
}

std::string sci(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

double position_error(const RunResult& r) { return compare_to_reference(r.samples, helix_reference().samples).pos_max; }

}  // namespace

TEST(ArkodeImex, RegisteredWithItsFacts) {
  const IntegratorInfo& info = find_integrator(kName);
  EXPECT_FALSE(info.fixed_step);
  EXPECT_EQ(info.family, "arkode");
  EXPECT_EQ(info.order, 4);
  EXPECT_EQ(info.order_min, 4);
  EXPECT_EQ(info.embedded_order, 3);
  EXPECT_EQ(info.stages, 6);  // 5 new stages + the end evaluation (the next step's first stage)
  EXPECT_EQ(info.exponentials, 0);
}

// The observed order at a fixed step (ARKStepSetFixedStep, the same tables
// and stepper): ARK4(3)6L is of order 4.
TEST(ArkodeImex, OrderFourAtAFixedStepOnHelix) {
  const std::vector<double> hs = {0.04, 0.02, 0.01, 0.005};
  std::vector<double> errors;
  for (double h : hs) {
    const RunResult r = run_fixed(h);
    ASSERT_TRUE(r.completed()) << r.reason;
    errors.push_back(position_error(r));
  }
  // Measured: 1.08e-4, 6.0e-6, 3.6e-7, 2.2e-8 m (ratios 18.0, 16.9, 16.4): 4.09.
  const double p = std::log2(errors.front() / errors.back()) / 3.0;
  EXPECT_NEAR(p, 4.0, 0.3) << errors[0] << " " << errors[1] << " " << errors[2] << " " << errors[3];
  RecordProperty("fixed_step_order", sci(p));
  for (std::size_t i = 0; i < hs.size(); ++i) RecordProperty("error_h" + sci(hs[i]), sci(errors[i]));
}

// The cost of a step, counted by the field: 6 fe evaluations per step
// (stages 2–6 and the end one, which is the next step's first stage) plus
// the start's; no difference-quotient evaluations.  With d = 0 (the 18
// states) the explicit table runs alone: no Newton iteration, no Jacobian
// (the implicit path's counts are checked with motor states, below).
TEST(ArkodeImex, WorkIsCountedPerStage) {
  const RunResult r = run_fixed(0.01);
  ASSERT_TRUE(r.completed()) << r.reason;
  const Counters& c = r.counters;
  EXPECT_EQ(c.steps, 1000);
  EXPECT_EQ(c.rejected_steps, 0);
  EXPECT_EQ(c.rhs_evals, 6 * c.steps + 1);
  EXPECT_EQ(c.field_evals_total, c.rhs_evals);
  EXPECT_EQ(c.newton_iterations, 0);
  EXPECT_EQ(c.nonlinear_conv_failures, 0);
  EXPECT_EQ(c.jacobian_evals, 0);
  EXPECT_EQ(c.rhs_evals_jacobian, 0);
  EXPECT_EQ(c.dense_output_evals, 0);
}

TEST(ArkodeImex, ErrorFollowsTheToleranceAndAgreesWithTheReference) {
  std::vector<double> errors;
  for (const char* tol : {"1e-6", "1e-8", "1e-10"}) {
    const RunResult r = quadbench::testing::run_at_tolerance("helix", kName, tol);
    ASSERT_TRUE(r.completed()) << r.reason;
    errors.push_back(position_error(r));
    EXPECT_EQ(r.counters.rhs_evals_jacobian, 0) << tol;
    EXPECT_EQ(r.counters.field_evals_total, r.counters.rhs_evals + r.counters.event_field_evals) << tol;
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(errors[i] / errors[i + 1], 10.0) << errors[i] << " " << errors[i + 1];
    EXPECT_LT(errors[i] / errors[i + 1], 1e3) << errors[i] << " " << errors[i + 1];
  }
  // Measured: 1.3e-5, 1.06e-7, 6.2e-10 m.
  EXPECT_LT(errors[2], 5e-9);
  RecordProperty("errors", sci(errors[0]) + " " + sci(errors[1]) + " " + sci(errors[2]));
}

TEST(ArkodeImex, HonoursTimeEventsOnHybridFlip) {
  const RunResult r = run(shipped_scenario("hybrid_flip", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}), kName);
  ASSERT_TRUE(r.completed()) << r.reason;
  ASSERT_EQ(r.events.size(), 3u);
  EXPECT_EQ(r.events[0].t, 1.0);
  EXPECT_EQ(r.events[1].t, 4.0);
  EXPECT_EQ(r.events[2].t, 8.0);
}

// State events located on the solver's interpolant: gtc_flip's two thrust
// clips, where the raw command crosses f_min = 0, agree with CVODE at 1e-12
// to 1e-10 s at the same tolerance (measured: 3.7e-12 and 9.4e-13 s).
TEST(ArkodeImex, ThrustClipTimesAgreeWithCvode) {
  std::string why;
  const std::vector<double> ref_times = quadbench::testing::cvode_thrust_clip_times(&why);
  ASSERT_GE(ref_times.size(), 2u) << why;
  const Scenario s = shipped_scenario("gtc_flip", {"simulation.rtol=1e-12", "simulation.atol=1e-12"});
  const RunResult r = run(s, kName);
  ASSERT_TRUE(r.completed()) << r.reason;
  const std::vector<double> times = quadbench::testing::state_event_times(r);
  ASSERT_EQ(times.size(), ref_times.size());
  for (std::size_t i = 0; i < times.size(); ++i) {
    EXPECT_NEAR(times[i], ref_times[i], 1e-10) << "event " << i;
    RecordProperty("event" + std::to_string(i) + "_offset", sci(times[i] - ref_times[i]));
  }
  EXPECT_GT(r.counters.event_iterations, 0);
  // At each located time the raw command is f_min (|ḟ| ≈ 20 N/s: 1e-10 s is 2e-9 N).
  const ClosedLoop loop(s);
  int checked = 0;
  for (const EventRecord& e : r.events) {
    if (e.name != "thrust_min") continue;
    for (const Sample& smp : r.samples) {
      if (smp.t != e.t) continue;
      EXPECT_LT(std::abs(loop.evaluate(smp.t, smp.x, smp.mode).control.thrust), 2e-9) << e.t;
      ++checked;
      break;
    }
  }
  EXPECT_EQ(checked, 2);
}

namespace {

// hummingbird_flip (docs/model.md §15: rotor-level, motor lag) at τ, with
// `integrator` at rtol = atol = tol.
RunResult flip_with_lag(const std::string& tau, const std::string& integrator, const std::string& tol) {
  return quadbench::testing::run_scenario("hummingbird_flip", {"vehicle.rotors.time_constant=" + tau,
                                                              "simulation.integrator=\"" + integrator + "\"",
                                                              "simulation.rtol=" + tol, "simulation.atol=" + tol})
      .result;
}

}  // namespace

// The stiff motor lag implicit: as τ shrinks tenfold, arkode-erk's steps
// (stability-bound, h ≈ 3.3τ) grow about tenfold and arkode-imex's do not.
// Measured at 1e-6, τ = 5, 0.5, 0.05 ms: arkode-erk 592, 3517, 30949 steps;
// arkode-imex 590, 1195, 2082 (with the motors' forcing ω_cmd/τ left
// explicit, fi = d ⊙ y alone, it took 1178, 5622, 26818).
TEST(ArkodeImex, MotorLagIsImplicitItsStepsDoNotShrinkWithTau) {
  std::vector<long> erk, imex;
  for (const char* tau : {"5e-3", "5e-4", "5e-5"}) {
    const RunResult e = flip_with_lag(tau, "arkode-erk", "1e-6");
    const RunResult i = flip_with_lag(tau, kName, "1e-6");
    ASSERT_TRUE(e.completed()) << e.reason;
    ASSERT_TRUE(i.completed()) << i.reason;
    ASSERT_TRUE(i.samples.back().motors);
    erk.push_back(e.counters.steps);
    imex.push_back(i.counters.steps);
    // The implicit stages: one Newton iteration each, the Jacobian by hand.
    EXPECT_GT(i.counters.newton_iterations, 0) << tau;
    EXPECT_GT(i.counters.jacobian_evals, 0) << tau;
    EXPECT_EQ(i.counters.rhs_evals_jacobian, 0) << tau;
    EXPECT_EQ(i.counters.nonlinear_conv_failures, 0) << tau;
    RecordProperty(std::string("steps_tau_") + tau, std::to_string(e.counters.steps) + " erk, " +
                                                        std::to_string(i.counters.steps) + " imex");
  }
  for (int k = 1; k < 3; ++k) {
    EXPECT_GT(static_cast<double>(erk[k]) / erk[k - 1], 5.0) << "arkode-erk " << erk[k - 1] << " -> " << erk[k];
    EXPECT_LT(static_cast<double>(imex[k]) / imex[k - 1], 2.5) << kName << " " << imex[k - 1] << " -> " << imex[k];
  }
  EXPECT_LT(imex[1], erk[1] / 2);
  EXPECT_LT(imex[2], erk[2] / 10);
}

// At τ = 0.5 ms the IMEX solution converges to CVODE BDF's at 1e-11.
// Measured: 4.0e-5 m at 1e-6, 1.0e-7 m at 1e-8.
TEST(ArkodeImex, MotorLagAgreesWithTheReference) {
  const RunResult ref = flip_with_lag("5e-4", "cvode-bdf", "1e-11");
  ASSERT_TRUE(ref.completed()) << ref.reason;
  std::vector<double> errors;
  for (const char* tol : {"1e-6", "1e-8"}) {
    const RunResult r = flip_with_lag("5e-4", kName, tol);
    ASSERT_TRUE(r.completed()) << r.reason;
    const ErrorMetrics m = compare_to_reference(r.samples, ref.samples);
    ASSERT_TRUE(m.finite);
    errors.push_back(m.pos_max);
    std::map<double, const Sample*> at;  // the reference's rows by time (event rows differ)
    for (const Sample& row : ref.samples) at[row.t] = &row;
    double speed = 0.0;
    for (const Sample& row : r.samples) {
      const auto it = at.find(row.t);
      if (it != at.end()) speed = std::max(speed, (row.x.rotor_speed - it->second->x.rotor_speed).cwiseAbs().maxCoeff());
    }
    RecordProperty(std::string("error_") + tol, sci(m.pos_max) + " m, rotor speed " + sci(speed) + " rad/s");
  }
  EXPECT_LT(errors[0], 2e-4);
  EXPECT_LT(errors[1], 1e-6);
  EXPECT_LT(errors[1], errors[0] / 10);
}

// L-stable where RK4 is not: hummingbird_flip's first second at τ = 0.5 ms
// from rotor speeds of 400 rad/s (hover is about 469), at the fixed step
// h = 5 ms = 10τ, far past RK4's stability limit of 2.78τ.  Measured:
// arkode-imex 2.4e-4 m from CVODE BDF at 1e-11 (the rotors' first
// transient, over τ, is not resolved by a step of 10τ, only damped), final
// rotor speeds within 5.8e-3 rad/s; rk4 fails, nonfinite, within 0.03 s.
TEST(ArkodeImex, FixedStepsOfTenTauStayStableAndAccurate) {
  const std::vector<std::string> set = {"vehicle.rotors.time_constant=5e-4", "initial.rotor_speeds=[400.0, 400.0, 400.0, 400.0]",
                                        "simulation.t_final=1.0", "simulation.dt=5e-3"};
  std::vector<std::string> tight = set;
  tight.insert(tight.end(), {"simulation.rtol=1e-11", "simulation.atol=1e-11"});
  const Scenario ref_scenario = shipped_scenario("hummingbird_flip", tight);
  const RunResult ref = run(ref_scenario, "cvode-bdf");
  ASSERT_TRUE(ref.completed()) << ref.reason;
  const Scenario s = shipped_scenario("hummingbird_flip", set);
  const ClosedLoop loop(s);
  const RunResult imex = ArkodeImexIntegrator(kName).run_fixed_step(loop, RunSettings::from(s.simulation));
  ASSERT_TRUE(imex.completed()) << imex.reason;
  const ErrorMetrics m = compare_to_reference(imex.samples, ref.samples);
  const double speed = (imex.samples.back().x.rotor_speed - ref.samples.back().x.rotor_speed).cwiseAbs().maxCoeff();
  RecordProperty("fixed_step_10tau", sci(m.pos_max) + " m, final rotor speed " + sci(speed) + " rad/s");
  EXPECT_LT(m.pos_max, 1e-3);
  EXPECT_LT(speed, 0.1);
  const RunResult rk4 = run(s, "rk4");
  const double rk4_speed = rk4.samples.empty() ? 0.0 : (rk4.samples.back().x.rotor_speed - ref.samples.back().x.rotor_speed).cwiseAbs().maxCoeff();
  RecordProperty("rk4_10tau", std::string(rk4.completed() ? "completed" : "failed: " + rk4.reason) + ", " + sci(rk4_speed));
  EXPECT_TRUE(!rk4.completed() || !(rk4_speed < 1e3)) << "rk4 at 10 tau should be unstable";
}

TEST(ArkodeImex, ProjectionAndBadSettingsRefused) {
  Scenario s = shipped_scenario("helix", {"simulation.project=true"});
  const ClosedLoop loop(s);
  EXPECT_THROW(find_integrator(kName).make()->run(loop, RunSettings::from(s.simulation)), std::invalid_argument);
  const Scenario plain = shipped_scenario("helix");
  const ClosedLoop plain_loop(plain);
  RunSettings settings = RunSettings::from(plain.simulation);
  settings.dt = 0.0;
  EXPECT_THROW(ArkodeImexIntegrator(kName).run_fixed_step(plain_loop, settings), std::invalid_argument);
}

}  // namespace test_arkode_imex
