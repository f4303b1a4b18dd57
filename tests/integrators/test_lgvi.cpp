// The Lie group variational integrator `lgvi` (docs/model.md §11): order 2 on the
// helix, R on SO(3) to round-off, the free rigid body's spatial angular
// momentum kept to round-off and its energy bounded without drift over 1e5
// steps, the feedback iteration counted, events honoured, and the two named
// convergence failures.
#include "methods/registry.hpp"
#include "analysis/metrics.hpp"
#include "fixtures.hpp"
#include "integrators/integrator.hpp"
#include "integrators/lgvi.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace test_lgvi {

using namespace quadbench;
using quadbench::testing::same_bits;

namespace {

using quadbench::testing::shipped_scenario;

RunResult run(const Scenario& s, const std::string& integrator, RunSettings settings) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, settings);
}
RunResult run(const Scenario& s, const std::string& integrator = "lgvi") {
  return run(s, integrator, RunSettings::from(s.simulation));
}

const RunResult& helix_reference() {
  static const RunResult ref = run(shipped_scenario("helix", {"simulation.rtol=1e-13", "simulation.atol=1e-13"}), "cvode-bdf");
  return ref;
}

// A free asymmetric rigid body (QOATC with zero gains and no gyroscopic
// term applies M = 0), tumbling about an axis near the unstable middle one
// so that Ω swings through all three axes.
Scenario free_body(double t_final, double dt) {
  Scenario s = quadbench::testing::attitude_regulation_scenario();
  s.vehicle.inertia = Vec3(1.0e-2, 2.0e-2, 3.0e-2).asDiagonal();
  s.controller.kq = 0.0;
  s.controller.kOmega = 0.0;
  s.controller.gyro_compensation = false;
  s.initial.attitude = lie::exp(Vec3(0.3, -0.2, 1.0));
  s.initial.angular_velocity = Vec3(0.2, 2.0, 0.3);
  s.simulation.t_final = t_final;
  s.simulation.dt = dt;
  s.simulation.output_step = 0.1;
  return s;
}

}  // namespace

TEST(Lgvi, ObservedOrderTwoOnHelix) {
  const std::vector<double> hs = {0.02, 0.01, 0.005, 0.0025};
  std::vector<double> errors;
  for (double h : hs) {
    const RunResult r = run(shipped_scenario("helix", {"simulation.dt=" + std::to_string(h)}));
    ASSERT_TRUE(r.completed()) << r.reason;
    const ErrorMetrics m = compare_to_reference(r.samples, helix_reference().samples);
    ASSERT_EQ(m.common_rows, static_cast<long>(helix_reference().samples.size()));
    errors.push_back(m.pos_max);
    // R stays on SO(3) to round-off however long the run.
    EXPECT_LT(m.orth_max, 1e-12) << "h = " << h;
  }
  const double p = least_squares_slope({std::log(hs[0]), std::log(hs[1]), std::log(hs[2]), std::log(hs[3])},
                                       {std::log(errors[0]), std::log(errors[1]), std::log(errors[2]),
                                        std::log(errors[3])});
  EXPECT_NEAR(p, 2.0, 0.15) << "errors " << errors[0] << " " << errors[1] << " " << errors[2] << " " << errors[3];
}

namespace {

// Relative energy error ½ΩᵀJΩ/E0 − 1 at every row.
std::vector<double> energy_error(const RunResult& r, const Scenario& s) {
  const Mat3& J = s.vehicle.inertia;
  const double E0 = 0.5 * s.initial.angular_velocity.dot(J * s.initial.angular_velocity);
  std::vector<double> dE;
  for (const Sample& smp : r.samples) dE.push_back(0.5 * smp.x.w.dot(J * smp.x.w) / E0 - 1.0);
  return dE;
}

double max_abs(const std::vector<double>& v, std::size_t from = 0) {
  double m = 0.0;
  for (std::size_t i = from; i < v.size(); ++i) m = std::max(m, std::abs(v[i]));
  return m;
}

}  // namespace

TEST(Lgvi, FreeRigidBodyKeepsSpatialMomentumAndEnergyOver1e5Steps) {
  const Scenario s = free_body(1000.0, 0.01);  // 1e5 steps; Ω tumbles through (±2, ±2, 0.3..1.2) rad/s
  RunSettings settings = RunSettings::from(s.simulation);
  settings.derived_columns = false;
  const RunResult r = run(s, "lgvi", settings);
  ASSERT_TRUE(r.completed()) << r.reason;
  ASSERT_EQ(r.counters.steps, 100000);
  // Torque-free: the predictor M_{k+1} = M_k = 0 is the fixed point, one
  // sweep (one evaluation) per step.
  EXPECT_EQ(r.counters.rhs_evals, r.counters.steps + 1);

  const Mat3& J = s.vehicle.inertia;
  const Vec3 L0 = s.initial.attitude * (J * s.initial.angular_velocity);
  double momentum = 0.0, orth = 0.0, w_min = 1e300, w_max = -1e300;
  for (const Sample& smp : r.samples) {
    momentum = std::max(momentum, (smp.x.R * (J * smp.x.w) - L0).norm() / L0.norm());
    orth = std::max(orth, lie::orthonormality_error(smp.x.R));
    w_min = std::min(w_min, smp.x.w.x());
    w_max = std::max(w_max, smp.x.w.x());
  }
  EXPECT_LT(momentum, 1e-12);
  EXPECT_LT(orth, 1e-12);
  EXPECT_LT(w_min, -1.5);  // the body does tumble: Ωx swings through ±1.9 rad/s
  EXPECT_GT(w_max, 1.5);

  // Measured: momentum 8.3e-14, |RᵀR − I| 4.0e-14, energy 1.7e-13.
  // Energy: for the free rigid body (1)–(2) are the Moser–Veselov
  // discretisation, which keeps ½ΠᵀJ⁻¹Π exactly; what is left is round-off,
  // bounded far below any O(h²) oscillation, and no larger in the last
  // tenth of the run than ε·N.
  const std::vector<double> dE = energy_error(r, s);
  EXPECT_LT(max_abs(dE), 1e-11);
  EXPECT_LT(max_abs(dE, dE.size() - dE.size() / 10), 1e-11);
  // The same check sees a secular drift where there is one: flat RK4 on the
  // same body and steps drifts steadily (2.4e-10 in the first tenth,
  // 1.6e-9 in the last, measured).
  const RunResult rk4 = run(s, "rk4", settings);
  ASSERT_TRUE(rk4.completed()) << rk4.reason;
  const std::vector<double> dE_rk4 = energy_error(rk4, s);
  const double rk4_first = max_abs(std::vector<double>(dE_rk4.begin(), dE_rk4.begin() + static_cast<long>(dE_rk4.size() / 10)));
  const double rk4_last = max_abs(dE_rk4, dE_rk4.size() - dE_rk4.size() / 10);
  EXPECT_GT(rk4_last, 5.0 * rk4_first);
  EXPECT_GT(rk4_last, 100.0 * max_abs(dE));
}

TEST(Lgvi, FeedbackIsIteratedAndCounted) {
  // Under GTC the torque depends on Ω_{k+1}: more than one sweep per step,
  // each one evaluation, and none for outputs inside the steps.
  const RunResult coarse_rows = run(shipped_scenario("helix", {"simulation.dt=0.04", "simulation.output_step=0.04"}));
  const RunResult fine_rows = run(shipped_scenario("helix", {"simulation.dt=0.04", "simulation.output_step=0.01"}));
  ASSERT_TRUE(coarse_rows.completed()) << coarse_rows.reason;
  ASSERT_TRUE(fine_rows.completed()) << fine_rows.reason;
  EXPECT_EQ(fine_rows.counters.steps, 250);
  EXPECT_EQ(fine_rows.counters.rhs_evals, coarse_rows.counters.rhs_evals);
  EXPECT_EQ(fine_rows.counters.field_evals_total, fine_rows.counters.rhs_evals);
  EXPECT_GT(fine_rows.counters.rhs_evals, 2 * fine_rows.counters.steps + 1);
  EXPECT_LE(fine_rows.counters.rhs_evals,
            LieGroupVariational::kVelocityMaxIterations * fine_rows.counters.steps + 1);
  EXPECT_GE(fine_rows.counters.newton_iterations, fine_rows.counters.steps);
  EXPECT_EQ(fine_rows.counters.exponentials, 0);
  EXPECT_EQ(fine_rows.samples.size(), 1001u);
}

TEST(Lgvi, HonoursTimeEvents) {
  // Time events landed on: hybrid_flip's ballistic interval 4–8 s (steps of
  // 0.007 s do not divide it) is a quadratic, which an order-2 method
  // integrates exactly.
  const RunResult flip = run(shipped_scenario("hybrid_flip", {"simulation.dt=0.007"}));
  ASSERT_TRUE(flip.completed()) << flip.reason;
  const Sample *s4 = nullptr, *s8 = nullptr;
  for (const Sample& smp : flip.samples) {
    if (smp.t == 4.0) s4 = &smp;
    if (smp.t == 8.0) s8 = &smp;
  }
  ASSERT_NE(s4, nullptr);
  ASSERT_NE(s8, nullptr);
  const double T = 4.0, g = 9.81;
  const Vec3 p = s4->x.p + T * s4->x.v - 0.5 * g * T * T * Vec3::UnitZ();
  EXPECT_LT((s8->x.p - p).norm() / p.norm(), 1e-8);
  EXPECT_LT((s8->x.v - (s4->x.v - g * T * Vec3::UnitZ())).norm(), 1e-8);

  // State events located on the interpolant (gtc_flip's thrust_min
  // crossings against CVODE): the typed suite's
  // FixedStepMethod.LocatesThrustSaturationEventsLikeCvode/lgvi, which every
  // fixed-step registry entry runs.
}

// The written-out Newton increment is the solve with the Jacobian of (1),
// ∂Φ/∂c = 2J + 2(ĉJ − (Jc)^) − 2gcᵀ, built and factorised by Eigen: for
// diagonal and full inertias and Cayley coordinates from 1e-6 to 0.5.
TEST(Lgvi, NewtonIncrementIsTheJacobianSolve) {
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto random_vector = [&] { return Vec3(u(rng), u(rng), u(rng)); };
  const Mat3 diagonal = Vec3(0.558e-2, 0.557e-2, 1.05e-2).asDiagonal();
  const Mat3 rotate = lie::exp(Vec3(0.4, -0.7, 0.2));
  const Mat3 full = rotate * Vec3(1.0e-2, 2.0e-2, 3.0e-2).asDiagonal() * rotate.transpose();
  double worst = 0.0;
  for (const Mat3& J : {diagonal, full}) {
    for (int i = 0; i < 2000; ++i) {
      const Vec3 c = std::pow(10.0, -6.0 + 5.7 * (0.5 + 0.5 * u(rng))) * random_vector().normalized();
      const Vec3 g = 2.0 * J * c + 1e-3 * J.norm() * c.norm() * random_vector();
      const Vec3 phi = 1e-2 * J.norm() * c.norm() * random_vector();
      const Mat3 jacobian = 2.0 * J + 2.0 * (lie::hat(c) * J - lie::hat(J * c)) - 2.0 * g * c.transpose();
      const Vec3 expected = jacobian.partialPivLu().solve(phi);
      const Vec3 got = LieGroupVariational::newton_increment(J, c, J * c, g, phi);
      worst = std::max(worst, (got - expected).norm() / expected.norm());
    }
  }
  EXPECT_LT(worst, 1e-13);
}

// Ω = J⁻¹Π through ClosedLoop::inertia_solve: the LU solve's bits, by the
// division for a diagonal J and by the factorisation for a full one.
TEST(Lgvi, InertiaSolveIsTheLuSolveBitForBit) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Mat3 rotate = lie::exp(Vec3(0.4, -0.7, 0.2));
  Scenario s = free_body(1.0, 0.01);
  const Mat3 diagonal = s.vehicle.inertia;
  for (const Mat3& J : {diagonal, Mat3(rotate * diagonal * rotate.transpose())}) {
    s.vehicle.inertia = J;
    const ClosedLoop loop(s);
    for (int i = 0; i < 1000; ++i) {
      const Vec3 b(u(rng), u(rng), u(rng));
      const Vec3 expected = J.partialPivLu().solve(b);
      ASSERT_TRUE(same_bits(loop.inertia_solve(b), expected)) << "J =\n" << J << "\nb = " << b.transpose();
    }
  }
}

TEST(Lgvi, NewtonFailureIsANamedRunFailure) {
  // A spherical body (J = jI): (1) reads h JΩ = j sin θ · axis, no solution
  // once h|Ω| > 1.  Here h|Ω| = 2.
  Scenario s = free_body(1.0, 0.01);
  s.vehicle.inertia = Mat3::Identity() * 1e-2;
  s.initial.angular_velocity = Vec3(0.0, 0.0, 200.0);
  const RunResult r = run(s);
  ASSERT_FALSE(r.completed());
  EXPECT_NE(r.reason.find("lgvi"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("Newton"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("residual"), std::string::npos) << r.reason;
  EXPECT_EQ(r.failure_time, 0.0);
  EXPECT_EQ(r.samples.size(), 1u);  // the row at t0 is kept
  EXPECT_EQ(r.counters.newton_iterations, LieGroupVariational::kNewtonMaxIterations);

  // Just below the limit (h|Ω| = 0.9) Newton converges.
  s.initial.angular_velocity = Vec3(0.0, 0.0, 90.0);
  EXPECT_TRUE(run(s).completed());
}

TEST(Lgvi, VelocityIterationFailureIsANamedRunFailure) {
  // A stiff attitude loop (kΩ/J·h/2 ≈ 10): the fixed-point sweeps diverge.
  Scenario s = quadbench::testing::attitude_regulation_scenario();
  s.controller.kOmega = 10.0;
  s.simulation.t_final = 1.0;
  s.simulation.dt = 0.01;
  const RunResult r = run(s);
  ASSERT_FALSE(r.completed());
  EXPECT_NE(r.reason.find("lgvi"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("velocity update"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("residual"), std::string::npos) << r.reason;
  // With a step inside the contraction range the same loop runs.
  s.simulation.dt = 1e-4;
  s.simulation.t_final = 0.1;
  EXPECT_TRUE(run(s).completed()) << run(s).reason;
}

namespace {

struct Taken {
  State x1;
  Evaluation e1;
  long evaluations = 0, whole = 0;
};

// One lgvi step from (t, x) in `mode`, as the driver takes it.
Taken take_step(const StepKernel& kernel, const ClosedLoop& loop, const Sample& at, double h) {
  Counters counters;
  const FieldContext field(loop, at.mode, false, counters);
  const Evaluation e0 = field.evaluate(at.t, at.x);
  const long evals = counters.rhs_evals, whole = field.whole_evaluations();
  Taken out;
  std::string reason;
  EXPECT_TRUE(kernel.full_step(field, at.t, at.t + h, at.x, e0, out.x1, out.e1, reason)) << reason;
  out.evaluations = counters.rhs_evals - evals;
  out.whole = field.whole_evaluations() - whole;
  return out;
}

// The same state and end evaluation, bit for bit (tangent, applied torque
// and thrust, and the output columns, which only a whole evaluation has).
::testing::AssertionResult same_step(const Taken& a, const Taken& b) {
  if (!(same_bits(a.x1.p, b.x1.p) && same_bits(a.x1.v, b.x1.v) && same_bits(a.x1.R, b.x1.R) &&
        same_bits(a.x1.w, b.x1.w)))
    return ::testing::AssertionFailure() << "the states differ";
  if (!(same_bits(a.e1.tangent.v_dot, b.e1.tangent.v_dot) && same_bits(a.e1.tangent.w_dot, b.e1.tangent.w_dot) &&
        same_bits(a.e1.torque, b.e1.torque) && same_bits(a.e1.thrust, b.e1.thrust)))
    return ::testing::AssertionFailure() << "the end evaluations' tangent or forcing differ";
  if (!(same_bits(a.e1.control.eR, b.e1.control.eR) && same_bits(a.e1.control.eOmega, b.e1.control.eOmega) &&
        same_bits(a.e1.control.qe, b.e1.control.qe) && same_bits(a.e1.control.desired.R, b.e1.control.desired.R)))
    return ::testing::AssertionFailure() << "the end evaluations' output columns differ";
  return ::testing::AssertionSuccess();
}

}  // namespace

TEST(Lgvi, EverySweepIsAStageEvaluationAndTheEndCompletesToTheWholeOne) {
  // lgvi's fixed-point sweeps are stage evaluations (without the output
  // columns), the last one its end evaluation; completed where a row is
  // written (ClosedLoop::complete_outputs) it is the whole evaluation at the
  // end state bit for bit.  From every row of a hybrid_flip run (the flip,
  // the ballistic phase, the recovery): one evaluation a sweep, none whole.
  const Scenario s = shipped_scenario("hybrid_flip");
  const ClosedLoop loop(s);
  const RunResult r = find_integrator("lgvi").make()->run(loop, RunSettings::from(s.simulation));
  ASSERT_TRUE(r.completed()) << r.reason;
  const auto kernel = make_step_kernel("lgvi");
  const double h = s.simulation.dt;
  long steps = 0, sweeps = 0;
  for (const Sample& smp : r.samples) {
    Taken step = take_step(*kernel, loop, smp, h);
    const auto where = [&] { return "t = " + std::to_string(smp.t); };
    EXPECT_EQ(step.whole, 0) << where();
    ASSERT_FALSE(step.e1.has_outputs) << where();
    loop.complete_outputs(smp.t + h, step.x1, smp.mode, step.e1);
    const Taken whole_at_end{step.x1, loop.evaluate(smp.t + h, step.x1, smp.mode)};
    ASSERT_TRUE(same_step(step, whole_at_end)) << where();
    ++steps;
    sweeps += step.evaluations;
  }
  EXPECT_GT(sweeps, 2 * steps);  // under feedback: more than two sweeps a step (4,491 in 1,501, measured)

  // The torque-free body converges in one sweep: one evaluation a step.
  const Scenario free = free_body(1.0, 0.01);
  const ClosedLoop free_loop(free);
  const RunResult fr = find_integrator("lgvi").make()->run(free_loop, RunSettings::from(free.simulation));
  ASSERT_TRUE(fr.completed()) << fr.reason;
  for (const Sample& smp : fr.samples) EXPECT_EQ(take_step(*kernel, free_loop, smp, free.simulation.dt).evaluations, 1);
}

}  // namespace test_lgvi
