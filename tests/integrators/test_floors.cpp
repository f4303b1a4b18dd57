// Issue 27 item 5, "the floors": the error of a fixed-step method must keep
// falling as h → 0 until it meets the reference's uncertainty or the
// round-off of the state's own update, never turn upward because of an
// iteration tolerance or of rounding the kernel adds.
//
// lgvi: the velocity update (docs/model.md §11, the Π and v lines) is solved to round-off at
// every step, so the method stays order 2 at small steps on hybrid_flip.
// cg3: the update of p, v, Ω is x + Δ with the increment Δ = h Σ b_j F_j
// summed first, one rounding at the size of x a step, like the other
// group methods' (the floor below 1e-9 m came from three).
#include "analysis/metrics.hpp"
#include "integrators/fixed_step.hpp"
#include "integrators/methods.hpp"
#include "methods/registry.hpp"
#include "fixtures.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/field.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace test_floors {

using namespace quadbench;
using quadbench::testing::same_bits;

namespace {

using quadbench::testing::shipped_scenario;

RunResult run(const ClosedLoop& loop, const std::string& integrator, double dt_or_tol) {
  RunSettings settings = RunSettings::from(loop.scenario().simulation);
  settings.derived_columns = false;
  settings.dt = dt_or_tol;
  settings.rtol = settings.atol = dt_or_tol;
  return find_integrator(integrator).make()->run(loop, settings);
}

}  // namespace

TEST(Floors, LgviStaysOrderTwoAtSmallStepsOnHybridFlip) {
  // hybrid_flip to 9 s (the flip, the ballistic fall, the recovery), against
  // CVODE Adams at 1e-14: halving h from 2e-5 to 1e-5 must divide the
  // velocity error by ~4.  With a fixed iteration tolerance (1e-12) the
  // predictor was accepted in most steps there and the error fell by ~2
  // (order 1); 4.42e-6 -> 1.10e-6 m/s once solved to round-off.
  const Scenario s = shipped_scenario("hybrid_flip", {"simulation.t_final=9.0"});
  const ClosedLoop loop(s);
  const RunResult ref = run(loop, "cvode-adams", 1e-14);
  ASSERT_TRUE(ref.completed()) << ref.reason;
  std::vector<double> err;
  for (const double h : {2e-5, 1e-5}) {
    const RunResult r = run(loop, "lgvi", h);
    ASSERT_TRUE(r.completed()) << r.reason;
    const ErrorMetrics m = compare_to_reference(r.samples, ref.samples);
    ASSERT_EQ(m.common_rows, static_cast<long>(ref.samples.size()));
    err.push_back(m.vel_max);
  }
  const double order = std::log2(err[0] / err[1]);
  EXPECT_GT(order, 1.8) << "velocity errors " << err[0] << " (h = 2e-5), " << err[1] << " (h = 1e-5)";
}

TEST(Floors, CrouchGrossmanRoundsTheRnUpdateOnce) {
  // On p, v, Ω cg3 is its Runge–Kutta tableau; its update is x + Δ with
  // Δ = Σ_j (h b_j) F_j summed in j order first, then added to x once (the
  // group sums' rounding, weighted_increment).  Adding each term to x in
  // turn rounds at the size of x three times a step, and b = (13/51, −2/3,
  // 24/17) makes those roundings large against the increment.  Bit for bit,
  // from every row of a hybrid_flip run.
  const Scenario s = shipped_scenario("hybrid_flip");
  const ClosedLoop loop(s);
  const RunResult r = find_integrator("rk4").make()->run(loop, RunSettings::from(s.simulation));
  ASSERT_TRUE(r.completed()) << r.reason;
  const auto kernel = make_step_kernel("cg3");
  const auto& tab = kCrouchGrossman3Tableau;
  const double h = 1e-3;
  for (const Sample& smp : r.samples) {
    Counters counters;
    const FieldContext field(loop, smp.mode, false, counters);
    const Tangent f0 = field(smp.t, smp.x);
    State x1;
    kernel->step(field, smp.t, h, smp.x, f0, x1);
    // The stages again, as the kernel forms them (R by its own composition:
    // only the R^n parts are checked here).
    State y2 = smp.x, y3 = smp.x;
    const auto increment = [&](const std::vector<std::pair<double, const Tangent*>>& terms, State& y) {
      Vec3 dp = (h * terms[0].first) * terms[0].second->p_dot, dv = (h * terms[0].first) * terms[0].second->v_dot,
           dw = (h * terms[0].first) * terms[0].second->w_dot;
      for (std::size_t j = 1; j < terms.size(); ++j) {
        dp += (h * terms[j].first) * terms[j].second->p_dot;
        dv += (h * terms[j].first) * terms[j].second->v_dot;
        dw += (h * terms[j].first) * terms[j].second->w_dot;
      }
      y.p = smp.x.p + dp;
      y.v = smp.x.v + dv;
      y.w = smp.x.w + dw;
    };
    increment({{tab.a[1][0], &f0}}, y2);
    y2.R = smp.x.R * lie::exp((h * tab.a[1][0]) * f0.omega);
    const Tangent f1 = field(smp.t + tab.c[1] * h, y2);
    increment({{tab.a[2][0], &f0}, {tab.a[2][1], &f1}}, y3);
    y3.R = smp.x.R;
    lie::right_multiply(y3.R, lie::quat_exp((h * tab.a[2][0]) * f0.omega) *
                                  lie::quat_exp((h * tab.a[2][1]) * f1.omega));
    const Tangent f2 = field(smp.t + tab.c[2] * h, y3);
    State expected = smp.x;
    increment({{tab.b[0], &f0}, {tab.b[1], &f1}, {tab.b[2], &f2}}, expected);
    ASSERT_TRUE(same_bits(x1.p, expected.p) && same_bits(x1.v, expected.v) && same_bits(x1.w, expected.w))
        << "t = " << smp.t;
  }
}

}  // namespace test_floors
