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
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace quadbench;

namespace {

const std::string kScenarios = std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/";
const char* const kName = "arkode-imex";

Scenario scenario(const std::string& name, const std::vector<std::string>& overrides = {}) {
  return load_scenario(kScenarios + name + ".toml", overrides);
}

RunResult run(const Scenario& s, const std::string& integrator) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

RunResult run_fixed(double h) {
  const Scenario s = scenario("helix");
  const ClosedLoop loop(s);
  RunSettings settings = RunSettings::from(s.simulation);
  settings.dt = h;
  return ArkodeImexIntegrator(kName).run_fixed_step(loop, settings);
}

// Helix reference: CVODE Adams at 1e-14, on the 0.01 s grid (as test_dop853.cpp).
const RunResult& helix_reference() {
  static const RunResult ref = run(scenario("helix", {"simulation.rtol=1e-14", "simulation.atol=1e-14"}), "cvode-adams");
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
// (the implicit path's counts are checked with a diagonal given, below).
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
  const RunResult r = run(scenario("hybrid_flip", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}), kName);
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
  const Scenario s = scenario("gtc_flip", {"simulation.rtol=1e-12", "simulation.atol=1e-12"});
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

// The implicit path, on the 18-state field with a diagonal given: f = fe + fi
// holds for every d, so the method must converge to the same solution at
// order 4 (a wrong hand Jacobian, taken as exact by the one Newton
// iteration of a linear fi, would spoil the stages and the order), with
// the same field evaluations per step plus 5 Newton iterations (one per
// implicit stage: fi is linear), fi and the Jacobian evaluating no field,
// no conv. failures; and the given d is used (the trajectory differs
// from d = 0's).  Measured: errors 3.9e-7, 2.9e-8, 1.9e-9, 1.25e-10 m
// (ratios 13.5, 14.8, 15.4: order 3.86, still approaching 4 from below;
// 2.0 with the Jacobian's sign flipped); 2.6e-10 m adaptive at 1e-10.
std::vector<double> test_diagonal() {
  std::vector<double> d(kStateSize, 0.0);
  for (int i = 3; i < 6; ++i) d[i] = -5.0;    // v
  for (int i = 15; i < 18; ++i) d[i] = -20.0;  // Ω
  return d;
}

TEST(ArkodeImex, ImplicitPathWithAGivenDiagonalConvergesAtOrderFour) {
  const Scenario s = scenario("helix");
  const ClosedLoop loop(s);
  const std::vector<double> hs = {0.01, 0.005, 0.0025, 0.00125};  // the asymptotic range of this split
  std::vector<double> errors;
  for (double h : hs) {
    RunSettings settings = RunSettings::from(s.simulation);
    const RunResult r = ArkodeImexIntegrator(kName).run_with_diagonal(loop, settings, test_diagonal(), h);
    ASSERT_TRUE(r.completed()) << r.reason;
    errors.push_back(position_error(r));
    const Counters& c = r.counters;
    EXPECT_EQ(c.rhs_evals, 6 * c.steps + 1) << h;
    EXPECT_EQ(c.newton_iterations, 5 * c.steps) << h;
    EXPECT_EQ(c.rhs_evals_jacobian, 0) << h;
    EXPECT_GT(c.jacobian_evals, 0) << h;
    EXPECT_EQ(c.nonlinear_conv_failures, 0) << h;
    if (h == 0.01) {
      const RunResult plain = run_fixed(h);
      ASSERT_TRUE(plain.completed()) << plain.reason;
      ASSERT_EQ(plain.samples.size(), r.samples.size());
      double diff = 0.0;
      for (std::size_t i = 0; i < r.samples.size(); ++i)
        diff = std::max(diff, (r.samples[i].x.p - plain.samples[i].x.p).norm());
      EXPECT_GT(diff, 1e-9) << "the given diagonal was not used";
      RecordProperty("difference_from_d0_at_h0.01", sci(diff));
    }
  }
  const double p = std::log2(errors.front() / errors.back()) / 3.0;
  EXPECT_NEAR(p, 4.0, 0.3) << errors[0] << " " << errors[1] << " " << errors[2] << " " << errors[3];
  RecordProperty("fixed_step_order", sci(p));
  for (std::size_t i = 0; i < hs.size(); ++i) RecordProperty("error_h" + sci(hs[i]), sci(errors[i]));
  // Adaptive: the same accuracy as with d = 0 at the same tolerance.
  RunSettings settings = RunSettings::from(s.simulation);
  settings.rtol = settings.atol = 1e-10;
  const RunResult r = ArkodeImexIntegrator(kName).run_with_diagonal(loop, settings, test_diagonal());
  ASSERT_TRUE(r.completed()) << r.reason;
  EXPECT_LT(position_error(r), 5e-9);
  RecordProperty("adaptive_error_1e-10", sci(position_error(r)));
  // A diagonal of the wrong length is refused.
  EXPECT_THROW(ArkodeImexIntegrator(kName).run_with_diagonal(loop, settings, std::vector<double>(3, -1.0)),
               std::invalid_argument);
}

TEST(ArkodeImex, ProjectionAndBadSettingsRefused) {
  Scenario s = scenario("helix", {"simulation.project=true"});
  const ClosedLoop loop(s);
  EXPECT_THROW(find_integrator(kName).make()->run(loop, RunSettings::from(s.simulation)), std::invalid_argument);
  const Scenario plain = scenario("helix");
  const ClosedLoop plain_loop(plain);
  RunSettings settings = RunSettings::from(plain.simulation);
  settings.dt = 0.0;
  EXPECT_THROW(ArkodeImexIntegrator(kName).run_fixed_step(plain_loop, settings), std::invalid_argument);
}
