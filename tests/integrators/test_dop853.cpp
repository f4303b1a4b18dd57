// rkmk853 and dp853: Hairer's DOP853 8(5,3) on SO(3) × R⁹ (RKMK, exact
// dexpinv) and on the flat embedding (integrators/dop853.hpp): order 8 at a
// fixed step, a 7th-order dense output, error ∝ tolerance under control,
// R on SO(3), time and state events, and field evaluations counted honestly
// (contd8's three extra stages as dense_output_evals).
#include "analysis/metrics.hpp"
#include "integrators/dop853.hpp"
#include "lie/so3.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

namespace test_dop853 {

using namespace quadbench;

namespace {

using quadbench::testing::shipped_scenario;
const char* const kMethods[] = {"rkmk853", "dp853"};

RunResult run(const Scenario& s, const std::string& integrator) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

RunResult run_fixed(const std::string& name, double h, double output_step) {
  const Scenario s = shipped_scenario("helix", {"simulation.output_step=" + std::to_string(output_step)});
  const ClosedLoop loop(s);
  RunSettings settings = RunSettings::from(s.simulation);
  settings.dt = h;
  const Dop853Integrator dop(name == "rkmk853" ? Dop853Integrator::Geometry::group : Dop853Integrator::Geometry::flat,
                             name);
  return dop.run_fixed_step(loop, settings);
}

// Helix reference: CVODE Adams at 1e-14 (results/PERF.md: 4.5e-13 m from
// cf4 at h = 1.25e-4), on the 0.01 s grid.
const RunResult& helix_reference() {
  static const RunResult ref = run(shipped_scenario("helix", {"simulation.rtol=1e-14", "simulation.atol=1e-14"}), "cvode-adams");
  return ref;
}

double position_error(const RunResult& r) { return compare_to_reference(r.samples, helix_reference().samples).pos_max; }

double max_drift(const RunResult& r) {
  double drift = 0.0;
  for (const Sample& s : r.samples) drift = std::max(drift, lie::orthonormality_error(s.x.R));
  return drift;
}

}  // namespace

TEST(Dop853, RegisteredWithItsFacts) {
  for (const char* m : kMethods) {
    const IntegratorInfo& info = find_integrator(m);
    EXPECT_FALSE(info.fixed_step) << m;
    EXPECT_EQ(info.order, 8) << m;
    EXPECT_EQ(info.embedded_order, 5) << m;
    EXPECT_EQ(info.stages, 12) << m;  // 11 new stages + the end (FSAL) evaluation
  }
  EXPECT_EQ(find_integrator("rkmk853").family, "group");
  EXPECT_EQ(find_integrator("dp853").family, "flat");
}

// Order 8 at a fixed step, at the step points (rows only there) and on the
// whole 0.01 s grid, i.e. from the 7th-order contd8 interpolant inside the
// steps (its local error O(h⁸) adds to a global error O(h⁸)): an
// interpolant of order < 7 would show its own lower order here.
TEST(Dop853, OrderEightAtFixedStepAndDenseOutputOfOrderSevenOrMore) {
  const std::vector<double> hs = {0.2, 0.1, 0.05};
  for (const char* m : kMethods) {
    std::vector<double> at_steps, on_grid;
    for (double h : hs) {
      const RunResult steps = run_fixed(m, h, h);
      ASSERT_TRUE(steps.completed()) << m << ": " << steps.reason;
      at_steps.push_back(position_error(steps));
      const RunResult grid = run_fixed(m, h, 0.01);
      ASSERT_TRUE(grid.completed()) << m << ": " << grid.reason;
      on_grid.push_back(position_error(grid));
      EXPECT_EQ(steps.counters.steps, grid.counters.steps) << m;
      EXPECT_GT(grid.counters.dense_output_evals, 0) << m;
    }
    const double p_steps = 0.5 * std::log2(at_steps[0] / at_steps[2]);
    const double p_grid = 0.5 * std::log2(on_grid[0] / on_grid[2]);
    EXPECT_GE(p_steps, 7.5) << m << " " << at_steps[0] << " " << at_steps[1] << " " << at_steps[2];
    EXPECT_LE(p_steps, 9.5) << m;
    EXPECT_GE(p_grid, 7.0) << m << " " << on_grid[0] << " " << on_grid[1] << " " << on_grid[2];
    // Measured: rkmk853 7.87 at the steps, 7.32 on the grid (its grid error
    // is 6.5×, 8.9×, 13.9× its step error: its steps are 10× more accurate
    // than dp853's, and contd8's local error shows); dp853 9.13 and 7.97.
    RecordProperty(std::string(m) + "_fixed_step_order", std::to_string(p_steps));
    RecordProperty(std::string(m) + "_dense_order", std::to_string(p_grid));
  }
}

// The interpolant alone: one step of size h from the exact initial state,
// the row at mid-step against CVODE Adams at 1e-14.  contd8 is of order 7
// (local error O(h⁸)), so the mid-step error shrinks ~256× per halving;
// order ≥ 7 is required, on p and on R (the algebra interpolant of rkmk853).
TEST(Dop853, MidStepErrorOfTheDenseOutputShrinksAtOrderSevenOrMore) {
  const std::vector<double> hs = {0.4, 0.2, 0.1};
  for (const char* m : kMethods) {
    std::vector<double> errors;
    for (double h : hs) {
      const std::vector<std::string> span = {"simulation.t_final=" + std::to_string(h),
                                             "simulation.output_step=" + std::to_string(0.5 * h)};
      std::vector<std::string> ref_settings = span;
      ref_settings.push_back("simulation.rtol=1e-14");
      ref_settings.push_back("simulation.atol=1e-14");
      const RunResult ref = run(shipped_scenario("helix", ref_settings), "cvode-adams");
      const Scenario s = shipped_scenario("helix", span);
      const ClosedLoop loop(s);
      RunSettings settings = RunSettings::from(s.simulation);
      settings.dt = h;
      const Dop853Integrator dop(std::string(m) == "rkmk853" ? Dop853Integrator::Geometry::group
                                                             : Dop853Integrator::Geometry::flat,
                                 m);
      const RunResult r = dop.run_fixed_step(loop, settings);
      ASSERT_TRUE(r.completed() && ref.completed()) << m;
      ASSERT_EQ(r.counters.steps, 1) << m;
      ASSERT_EQ(r.samples.size(), 3u) << m;
      ASSERT_EQ(ref.samples.size(), 3u) << m;
      EXPECT_EQ(r.counters.dense_output_evals, 3) << m;
      const Sample& mid = r.samples[1];
      const Sample& exact = ref.samples[1];
      ASSERT_EQ(mid.t, exact.t);
      errors.push_back(std::max((mid.x.p - exact.x.p).norm(), (mid.x.R - exact.x.R).norm()));
    }
    const double p = std::log2(errors[0] / errors[2]) / 2.0;
    EXPECT_GE(p, 7.0) << m << " " << errors[0] << " " << errors[1] << " " << errors[2];
    RecordProperty(std::string(m) + "_mid_step_dense_order", std::to_string(p));
  }
}

TEST(Dop853, ErrorFollowsTheToleranceAndRkmk853StaysOnSO3) {
  for (const char* m : kMethods) {
    std::vector<double> errors;
    for (const char* tol : {"1e-6", "1e-8", "1e-10"}) {
      const RunResult r = quadbench::testing::run_at_tolerance("helix", m, tol);
      ASSERT_TRUE(r.completed()) << r.reason;
      errors.push_back(position_error(r));
      if (std::string(m) == "rkmk853") {
        EXPECT_LT(max_drift(r), 1e-13) << tol;
      }
    }
    // Error ∝ tol: two decades of tolerance give between one and three
    // decades of error.
    for (int i = 0; i < 2; ++i) {
      EXPECT_GT(errors[i] / errors[i + 1], 10.0) << m << " " << errors[i] << " " << errors[i + 1];
      EXPECT_LT(errors[i] / errors[i + 1], 1e3) << m << " " << errors[i] << " " << errors[i + 1];
    }
  }
}

TEST(Dop853, HonoursTimeEventsOnHybridFlip) {
  for (const char* m : kMethods) {
    const RunResult r = run(shipped_scenario("hybrid_flip", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}), m);
    ASSERT_TRUE(r.completed()) << m << ": " << r.reason;
    ASSERT_EQ(r.events.size(), 3u) << m;
    EXPECT_EQ(r.events[0].t, 1.0) << m;
    EXPECT_EQ(r.events[1].t, 4.0) << m;
    EXPECT_EQ(r.events[2].t, 8.0) << m;
    if (std::string(m) == "rkmk853") {
      EXPECT_LT(max_drift(r), 1e-13);
    }
  }
}

// State events located on contd8: gtc_flip's thrust-clip times agree with
// CVODE at 1e-12 within 1e-9 s.
TEST(Dop853, ThrustClipTimesAgreeWithCvode) {
  std::string why;
  const std::vector<double> ref_times = quadbench::testing::cvode_thrust_clip_times(&why);
  ASSERT_GE(ref_times.size(), 2u) << why;
  for (const char* m : kMethods) {
    const RunResult r = quadbench::testing::run_at_tolerance("gtc_flip", m, "1e-10");
    ASSERT_TRUE(r.completed()) << m << ": " << r.reason;
    const std::vector<double> times = quadbench::testing::state_event_times(r);
    ASSERT_EQ(times.size(), ref_times.size()) << m;
    for (std::size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(times[i], ref_times[i], 1e-9) << m << " event " << i;
    EXPECT_GT(r.counters.event_iterations, 0) << m;
    EXPECT_GT(r.counters.dense_output_evals, 0) << m;  // location needs contd8
  }
}

// Every evaluation is counted, and by purpose: the stages (12 per accepted
// step, 11 per rejected one: the end evaluation is made on acceptance), the
// driver's one at the start and at each restart after an event, the one
// probe of the starting-step estimate; contd8's 3 stages once per
// interpolated step, as dense_output_evals; and outputs do not change the
// integration.
TEST(Dop853, EveryFieldEvaluationIsCountedByPurpose) {
  for (const char* m : kMethods) {
    const RunResult r = run(shipped_scenario("hybrid_flip", {"simulation.rtol=1e-9", "simulation.atol=1e-9"}), m);
    ASSERT_TRUE(r.completed()) << m << ": " << r.reason;
    const Counters& c = r.counters;
    std::set<double> restarts;
    for (const auto& e : r.events) restarts.insert(e.t);
    EXPECT_EQ(c.rhs_evals, 12 * c.steps + 11 * c.rejected_steps + 2 + static_cast<long>(restarts.size())) << m;
    EXPECT_EQ(c.field_evals_total, c.rhs_evals + c.event_field_evals + c.dense_output_evals) << m;
    EXPECT_EQ(c.dense_output_evals % 3, 0) << m;
    EXPECT_GT(c.dense_output_evals, 0) << m;
    EXPECT_LE(c.dense_output_evals, 3 * c.steps) << m;

    // The same run with rows only at t0 and t_final: same steps, same
    // stages, no interpolation.
    const RunResult ends =
        run(shipped_scenario("hybrid_flip", {"simulation.rtol=1e-9", "simulation.atol=1e-9", "simulation.output_step=15"}), m);
    ASSERT_TRUE(ends.completed()) << m << ": " << ends.reason;
    EXPECT_EQ(ends.counters.steps, c.steps) << m;
    EXPECT_EQ(ends.counters.rhs_evals, c.rhs_evals) << m;
    EXPECT_EQ(ends.counters.dense_output_evals, 0) << m;
    EXPECT_EQ(ends.samples.back().x.p, r.samples.back().x.p) << m;
  }
}

// What the higher order buys: at 1e-10 on helix, fewer evaluations than
// rkmk45 needs for the same error (rkmk45 at a tolerance giving no smaller
// error costs more).
TEST(Dop853, FewerEvaluationsThanRkmk45AtTightTolerance) {
  const RunResult r853 = run(shipped_scenario("helix", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}), "rkmk853");
  const RunResult r45 = run(shipped_scenario("helix", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}), "rkmk45");
  ASSERT_TRUE(r853.completed() && r45.completed());
  EXPECT_LE(position_error(r853), 3.0 * position_error(r45));
  EXPECT_LT(r853.counters.field_evals_total, r45.counters.field_evals_total)
      << r853.counters.field_evals_total << " vs " << r45.counters.field_evals_total;
}

}  // namespace test_dop853
