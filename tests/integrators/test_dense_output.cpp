// The one driver's dense output and event location (docs/model.md §12) and the
// adaptive Dormand–Prince pair rkmk45/dp45 (docs/model.md §13).
#include "methods/registry.hpp"
#include "integrators/dormand_prince.hpp"
#include "integrators/integrator.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/dense.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace test_dense_output {

using namespace quadbench;

namespace {

using quadbench::testing::shipped_scenario;

RunResult run(const Scenario& s, const std::string& integrator) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

double max_position_error(const RunResult& a, const RunResult& ref) {
  EXPECT_EQ(a.samples.size(), ref.samples.size());
  double e = 0.0;
  for (std::size_t i = 0; i < std::min(a.samples.size(), ref.samples.size()); ++i)
    e = std::max(e, (a.samples[i].x.p - ref.samples[i].x.p).norm());
  return e;
}

const RunResult& helix_reference() {
  static const RunResult ref = run(shipped_scenario("helix", {"simulation.rtol=1e-13", "simulation.atol=1e-13"}), "cvode-bdf");
  return ref;
}

// A smooth test motion on SO(3) × R^9 with known derivatives:
// R(t) = exp(a t + b t²/2 ...) is awkward; use p, v, Ω polynomials and R
// from a time-varying body rate integrated exactly by a fine rkmk reference.
struct Motion {
  static State at(double t) {
    State x;
    x.p = Vec3(std::sin(t), std::cos(2 * t), t * t);
    x.v = Vec3(std::cos(t), -2 * std::sin(2 * t), 2 * t);
    x.w = Vec3(0.3 + 0.2 * t, -0.5 * t * t, 0.7);
    // R(t) = exp(t·u0)·exp(t²·u1): smooth, body rate from its derivative.
    x.R = lie::exp(t * Vec3(0.4, -0.2, 0.9)) * lie::exp(t * t * Vec3(0.1, 0.3, -0.2));
    return x;
  }
  static Tangent rate(double t) {
    const double eps = 1e-6;
    Tangent d;
    const State a = at(t - eps), b = at(t + eps), x = at(t);
    d.p_dot = (b.p - a.p) / (2 * eps);
    d.v_dot = (b.v - a.v) / (2 * eps);
    d.w_dot = (b.w - a.w) / (2 * eps);
    d.omega = lie::vee(x.R.transpose() * (b.R - a.R) / (2 * eps));
    return d;
  }
};

double mid_step_error(double h, HermiteInterpolant::Geometry g) {
  const double t0 = 0.3;
  const State x0 = Motion::at(t0), x1 = Motion::at(t0 + h);
  const Tangent f0 = Motion::rate(t0), f1 = Motion::rate(t0 + h);
  HermiteInterpolant dense(g);
  dense.set(t0, x0, f0, t0 + h, x1, f1);
  State mid;
  dense.evaluate(t0 + 0.5 * h, mid);
  const State exact = Motion::at(t0 + 0.5 * h);
  return std::max({(mid.p - exact.p).norm(), (mid.v - exact.v).norm(), (mid.w - exact.w).norm(),
                   (mid.R - exact.R).norm()});
}

}  // namespace

TEST(HermiteInterpolant, MidStepErrorShrinksAtOrderThreeOrMore) {
  for (auto g : {HermiteInterpolant::Geometry::group, HermiteInterpolant::Geometry::flat}) {
    const double e1 = mid_step_error(0.08, g), e2 = mid_step_error(0.04, g), e3 = mid_step_error(0.02, g);
    // Local error O(h⁴) at mid-step: ratios ≈ 16 per halving; ≥ 8 is order ≥ 3.
    EXPECT_GT(e1 / e2, 8.0) << e1 << " " << e2;
    EXPECT_GT(e2 / e3, 8.0) << e2 << " " << e3;
  }
}

TEST(HermiteInterpolant, ExactOnTheRotationForAConstantBodyRate) {
  const Vec3 w(0.7, -1.9, 2.6);
  const double h = 0.25;
  State x0, x1;
  x0.R = lie::exp(Vec3(0.3, 0.2, -0.1));
  x0.w = x1.w = w;
  x1.R = x0.R * lie::exp(h * w);
  Tangent f0, f1;
  f0.omega = f1.omega = w;
  HermiteInterpolant dense(HermiteInterpolant::Geometry::group);
  dense.set(0.0, x0, f0, h, x1, f1);
  for (double th : {0.1, 0.37, 0.5, 0.81}) {
    State x;
    dense.evaluate(th * h, x);
    EXPECT_LT((x.R - x0.R * lie::exp(th * h * w)).norm(), 1e-14) << th;
    EXPECT_LT(lie::orthonormality_error(x.R), 1e-14);
  }
}

// Events on the interpolant: gtc_flip's thrust-clip times agree with CVODE
// at 1e-12 within 1e-9 s (rk4, rkmk4, cf4 at dt 1e-3; rkmk45 at 1e-10).
TEST(EventsOnTheInterpolant, ThrustClipTimesAgreeWithCvode) {
  std::string why;
  const std::vector<double> ref_times = quadbench::testing::cvode_thrust_clip_times(&why);
  ASSERT_GE(ref_times.size(), 2u) << why;
  for (const char* m : {"rk4", "rkmk4", "cf4", "rkmk45"}) {
    const RunResult r = run(shipped_scenario("gtc_flip", {"simulation.dt=0.001", "simulation.rtol=1e-10",
                                                  "simulation.atol=1e-10"}),
                            m);
    ASSERT_TRUE(r.completed()) << m << ": " << r.reason;
    const std::vector<double> times = quadbench::testing::state_event_times(r);
    ASSERT_EQ(times.size(), ref_times.size()) << m;
    for (std::size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(times[i], ref_times[i], 1e-9) << m << " event " << i;
  }
}

TEST(DormandPrince, ObservedOrderFiveAtFixedStep) {
  for (bool group : {true, false}) {
    std::vector<double> errors;
    const std::vector<double> hs = {0.1, 0.05, 0.025};
    for (double h : hs) {
      const Scenario s = shipped_scenario("helix");
      const ClosedLoop loop(s);
      RunSettings settings = RunSettings::from(s.simulation);
      settings.dt = h;
      const DormandPrinceIntegrator dp(group ? DormandPrinceIntegrator::Geometry::group
                                               : DormandPrinceIntegrator::Geometry::flat,
                                         group ? "rkmk45" : "dp45");
      const RunResult r = dp.run_fixed_step(loop, settings);
      ASSERT_TRUE(r.completed()) << r.reason;
      errors.push_back(max_position_error(r, helix_reference()));
    }
    const double p1 = std::log2(errors[0] / errors[1]), p2 = std::log2(errors[1] / errors[2]);
    // At least order 5.  On helix DP5's error falls faster than h⁵ over
    // 0.04…0.01 s (measured 6.3 and 6.26: its leading error term is small
    // there and the next one shows), so the bound above is loose.
    EXPECT_GE(0.5 * (p1 + p2), 4.6) << (group ? "rkmk45" : "dp45") << " " << errors[0] << " " << errors[1]
                                    << " " << errors[2];
    EXPECT_LE(0.5 * (p1 + p2), 6.8) << (group ? "rkmk45" : "dp45");
    RecordProperty(group ? "rkmk45_fixed_step_order" : "dp45_fixed_step_order", std::to_string(0.5 * (p1 + p2)));
  }
}

TEST(DormandPrince, ErrorFollowsTheToleranceAndStaysOnSO3) {
  for (const char* m : {"rkmk45", "dp45"}) {
    std::vector<double> errors;
    for (const char* tol : {"1e-6", "1e-8", "1e-10"}) {
      const RunResult r = quadbench::testing::run_at_tolerance("helix", m, tol);
      ASSERT_TRUE(r.completed()) << r.reason;
      errors.push_back(max_position_error(r, helix_reference()));
      if (std::string(m) == "rkmk45") {
        double drift = 0.0;
        for (const Sample& s : r.samples) drift = std::max(drift, lie::orthonormality_error(s.x.R));
        EXPECT_LT(drift, 1e-12) << tol;
      }
    }
    // Error ∝ tol: two decades of tolerance give between one and three
    // decades of error.
    for (int i = 0; i < 2; ++i) {
      EXPECT_GT(errors[i] / errors[i + 1], 10.0) << m;
      EXPECT_LT(errors[i] / errors[i + 1], 1e3) << m;
    }
  }
}

// docs/model.md §13's target: rkmk45 at rtol = atol = 1e-9 on helix: max position
// error ≤ 1e-6 m and |RᵀR − I| ≤ 1e-12.
TEST(DormandPrince, Rkmk45MeetsTheHelixTarget) {
  const RunResult r = run(shipped_scenario("helix", {"simulation.rtol=1e-9", "simulation.atol=1e-9"}), "rkmk45");
  ASSERT_TRUE(r.completed()) << r.reason;
  EXPECT_LE(max_position_error(r, helix_reference()), 1e-6);
  double drift = 0.0;
  for (const Sample& s : r.samples) drift = std::max(drift, lie::orthonormality_error(s.x.R));
  EXPECT_LE(drift, 1e-12);
}

TEST(DormandPrince, HonoursTimeEventsOnHybridFlip) {
  for (const char* m : {"rkmk45", "dp45"}) {
    const RunResult r = run(shipped_scenario("hybrid_flip", {"simulation.rtol=1e-10", "simulation.atol=1e-10"}), m);
    ASSERT_TRUE(r.completed()) << m << ": " << r.reason;
    std::vector<double> times;
    for (const auto& e : r.events) times.push_back(e.t);
    ASSERT_EQ(times.size(), 3u) << m;
    EXPECT_EQ(times[0], 1.0);
    EXPECT_EQ(times[1], 4.0);
    EXPECT_EQ(times[2], 8.0);
  }
}

TEST(Driver, EveryFieldEvaluationIsCounted) {
  for (const char* m : {"rk4", "rkmk45", "cvode-bdf", "cvode-adams", "arkode-erk", "arkode-imex"}) {
    const RunResult r = run(shipped_scenario("gtc_flip", {"simulation.dt=0.01"}), m);
    ASSERT_TRUE(r.completed()) << m << ": " << r.reason;
    const Counters& c = r.counters;
    EXPECT_EQ(c.field_evals_total, c.rhs_evals + c.event_field_evals + c.dense_output_evals) << m;
    EXPECT_EQ(c.dense_output_evals, 0) << m;
    EXPECT_GT(c.event_iterations, 0) << m;  // the thrust clips were located
  }
}

}  // namespace test_dense_output
