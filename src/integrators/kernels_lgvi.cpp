// lgvi's step (integrators/lgvi.hpp, docs/model.md §11), compiled in this
// file only.
#include "integrators/lgvi.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace quadbench {

StepKernel::Outcome LieGroupVariational::advance(const FieldContext& f, double t, double t1, const State& x,
                                                 const Evaluation& e0, State& x1, Evaluation& e1,
                                                 std::string& reason) const {
  return f.loop().has_motors() ? advance_with<true>(f, t, t1, x, e0, x1, e1, reason)
                               : advance_with<false>(f, t, t1, x, e0, x1, e1, reason);
}

template <bool Motors>
StepKernel::Outcome LieGroupVariational::advance_with(const FieldContext& f, double t, double t1, const State& x,
                                                      const Evaluation& e0, State& x1, Evaluation& e1,
                                                      std::string& reason) const {
  const double h = t1 - t;
  const Mat3& J = f.loop().scenario().vehicle.inertia;
  // Newton's start from J⁻¹ of the closed loop (computed once per run) and
  // its 3×3 solves by Cramer's rule (newton_increment), because the LU
  // factorisations of 2J and of each Newton Jacobian were a large part of
  // lgvi's step overhead (bench/FIELD_SPEEDUP.md, 'lgvi').  J and the
  // Jacobian (≈ 2J) are well conditioned, and the iteration stops on the
  // residual of (1), not on a solve.
  const Mat3& J_inv = f.loop().inertia_inverse();
  const Vec3 Pi = J * x.w;
  const Vec3& M0 = e0.torque;
  const Vec3 g = h * Pi + (0.5 * h * h) * M0;

  // (1) by Newton in Cayley coordinates.
  Vec3 c = 0.5 * (J_inv * g);
  // The test |Φ|/(1 + |c|²) ≤ tol·|g|, squared: no square root or division
  // between an iterate and the decision whether to take another.
  const double tolerance_squared = kNewtonTolerance * kNewtonTolerance * g.squaredNorm();
  Vec3 Jc;                              // J·c, shared by Φ(c) and the Newton increment at c
  Vec3 phi = cayley_residual(J, c, g, Jc);  // Φ(c), kept for the next update
  double scale = 1.0 + c.squaredNorm();
  int it = 0;
  while (!(phi.squaredNorm() <= tolerance_squared * (scale * scale))) {
    if (it == kNewtonMaxIterations || !std::isfinite(phi.squaredNorm())) {
      std::ostringstream s;
      s << "lgvi: Newton for F_k (docs/model.md §11 (1)) did not converge in " << it << " iterations at t = " << t
        << " (h = " << h << "): residual " << phi.norm() / scale << " > " << kNewtonTolerance << " * |g| = "
        << kNewtonTolerance * g.norm();
      reason = s.str();
      f.counters().newton_iterations += it;
      return Outcome::failed;
    }
    c -= newton_increment(J, c, Jc, g, phi);
    phi = cayley_residual(J, c, g, Jc);
    scale = 1.0 + c.squaredNorm();
    ++it;
  }
  f.counters().newton_iterations += it;
  // F = I + D with D = O(h): R_k + R_k D and Π + DᵀΠ round only the
  // small increment, which keeps R on SO(3) and RΠ to round-off over
  // long runs; the product R_k F rounds O(1) terms every step and drifts
  // off SO(3) faster (bench/FIELD_SPEEDUP.md, 'lgvi').
  const Mat3 D = lie::cayley_increment(c);

  // The explicit parts of (2)–(3).
  x1.R.noalias() = x.R * D;  // R_k + R_k D (x1 is not x: StepKernel::step)
  x1.R += x.R;
  x1.p = x.p + h * e0.tangent.p_dot + (0.5 * h * h) * e0.tangent.v_dot;
  const Vec3 Pi_half = Pi + (0.5 * h) * M0;
  const Vec3 Pi_base = Pi_half + D.transpose() * Pi_half;
  const Vec3 v_base = x.v + (0.5 * h) * e0.tangent.v_dot;

  // (2)–(3) under feedback: fixed-point sweeps from the predictor.
  //
  // Every sweep is a stage evaluation (without the output columns,
  // FieldContext::evaluate_into); the last one is the step's end
  // evaluation (events, the next step's M_k), which the driver completes
  // where it writes a row there.
  //
  // Ω_{k+1} = J⁻¹Π_base + (h/2)J⁻¹M_{k+1} (Π_base = F_kᵀ(Π_k + (h/2)M_k)):
  // the first term is one solve a step, by J's LU factorisation
  // (ClosedLoop::inertia_solve), because a product with the rounded J⁻¹
  // biases JΩ against Π by the same sign every step, and the torque-free
  // body's spatial momentum drifts (bench/FIELD_SPEEDUP.md, 'lgvi').  The
  // torque's O(h) term is a product with J⁻¹ (zero for the torque-free
  // body, so its momentum is untouched), because solving
  // J⁻¹(Π_base + (h/2)M) in every sweep put a chain of dependent divisions
  // between each field evaluation and the next.
  const Vec3 w_base = f.loop().inertia_solve(Pi_base);
  const Mat3 half_h_J_inv = (0.5 * h) * J_inv;
  x1.w = w_base + half_h_J_inv * M0;
  x1.v = v_base + (0.5 * h) * e0.tangent.v_dot;
  // Motor lag (docs/model.md §11, §15): the rotor speeds by the trapezoidal
  // rule, ω_{k+1} = ω_k + (h/2)(ω̇_k + (ω_cmd,k+1 − ω_{k+1})/τ), solved
  // exactly in its linear part, ω_{k+1} = (ω_base + a ω_cmd,k+1)/(1 + a) with
  // a = h/(2τ), so that a stiff τ ≪ h costs the sweeps nothing; ω_cmd,k+1
  // (the mixer's, from the law, which reads no ω) is iterated with Ω and v.
  // The predictor takes ω_cmd,k = ω_k + τ ω̇_k.
  [[maybe_unused]] Vec4 r_base;
  [[maybe_unused]] double a = 0.0;
  if constexpr (Motors) {
    const double tau = f.loop().motor_time_constant();
    a = 0.5 * h / tau;
    r_base = x.rotor_speed + (0.5 * h) * e0.tangent.rotor_speed_dot;
    x1.rotor_speed = (r_base + a * (x.rotor_speed + tau * e0.tangent.rotor_speed_dot)) / (1.0 + a);
  }
  double change = 0.0;
  int sweep = 1;
  for (; sweep <= kVelocityMaxIterations; ++sweep) {
    if (!(x1.v.allFinite() && x1.w.allFinite())) break;  // diverged
    if constexpr (Motors)
      if (!x1.rotor_speed.allFinite()) break;
    f.evaluate_into(t1, x1, e1);  // built in place, not copied (FieldContext::evaluate_into)
    const Vec3 w_next = w_base + half_h_J_inv * e1.torque;
    const Vec3 v_next = v_base + (0.5 * h) * e1.tangent.v_dot;
    const double dw = (w_next - x1.w).lpNorm<Eigen::Infinity>() / (1.0 + w_next.lpNorm<Eigen::Infinity>());
    const double dv = (v_next - x1.v).lpNorm<Eigen::Infinity>() / (1.0 + v_next.lpNorm<Eigen::Infinity>());
    change = std::max(dw, dv);
    [[maybe_unused]] Vec4 r_next;
    if constexpr (Motors) {
      r_next = (r_base + a * f.loop().rotor_speed_command(e1)) / (1.0 + a);
      const double dr =
          (r_next - x1.rotor_speed).lpNorm<Eigen::Infinity>() / (1.0 + r_next.lpNorm<Eigen::Infinity>());
      change = std::max(change, dr);
    }
    if (change <= kVelocityTolerance) return Outcome::done_with_end_field;  // e1 is at x1
    x1.w = w_next;
    x1.v = v_next;
    if constexpr (Motors) x1.rotor_speed = r_next;
  }
  std::ostringstream s;
  s << "lgvi: the velocity update under feedback (docs/model.md §11 (2)-(3)) did not converge in "
    << std::min(sweep, kVelocityMaxIterations) << " sweeps at t = " << t << " (h = " << h << "): residual "
    << (sweep > kVelocityMaxIterations ? change : HUGE_VAL) << " > " << kVelocityTolerance;
  reason = s.str();
  return Outcome::failed;
}

void LieGroupVariational::step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                               State& x1) const {
  const Mat3& J = f.loop().scenario().vehicle.inertia;
  Evaluation e0;
  e0.tangent = f0;
  e0.torque = J * f0.w_dot + x.w.cross(J * x.w);
  Evaluation e1;
  std::string reason;
  if (advance(f, t, t + h, x, e0, x1, e1, reason) == Outcome::failed) {
    const double nan = std::nan("");
    x1.p.setConstant(nan);
    x1.v.setConstant(nan);
    x1.R.setConstant(nan);
    x1.w.setConstant(nan);
    x1.rotor_speed.setConstant(nan);
  }
}

}  // namespace quadbench
