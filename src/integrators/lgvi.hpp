// The Lie group variational integrator `lgvi` (docs/model.md §11; Lee, Leok &
// McClamroch, "A Lie group variational integrator for the attitude dynamics
// of a rigid body with applications to the 3D pendulum", IEEE CCA 2005, and
// "Lie group variational integrators for the full body problem", CMAME 196,
// 2007).  With Π = JΩ, J_d = ½tr(J)I − J and F_k = R_kᵀR_{k+1}:
//
//   h Π_k^ + (h²/2) M_k^ = F_k J_d − J_d F_kᵀ                       (1)
//   R_{k+1} = R_k F_k,   Π_{k+1} = F_kᵀ(Π_k + (h/2)M_k) + (h/2)M_{k+1}  (2)
//   x_{k+1} = x_k + h v_k + (h²/2m) F^x_k,
//   v_{k+1} = v_k + (h/2m)(F^x_k + F^x_{k+1})                          (3)
//
// (F^x = −mg e3 + f R e3, z up.)  The forcing is read off the closed-loop
// field's evaluation, so the method integrates exactly what every other one
// does: M is the applied torque the tangent's Ω̇ = J⁻¹(M − Ω × JΩ) was made
// from (Evaluation::torque, docs/model.md §2), F^x/m = v̇ (attitude-only scenarios
// have ṗ = v̇ = 0 and keep p, v).  Reading M there rather than rebuilding it
// as JΩ̇ + Ω × JΩ saves two products with J and a cross product per sweep
// and the rounding of J·J⁻¹.
//
// (1) is implicit in F_k; it is solved by Newton in Cayley coordinates,
// F = cay(f) = (I + f^)(I − f^)⁻¹ = I + 2(f^ + f^²)/(1 + |f|²), for which
// vee(F J_d − J_d Fᵀ) = 2(Jf + f × Jf)/(1 + |f|²), so (1) reads
//   Φ(f) = 2Jf + 2 f × Jf − (1 + |f|²) g = 0,   g = hΠ_k + (h²/2)M_k,
//   ∂Φ/∂f = 2J + 2(f^J − (Jf)^) − 2 g fᵀ,
// from f = (2J)⁻¹g (the leading order).  It converges when the residual of
// (1), |vee(F J_d − J_d Fᵀ) − g| = |Φ|/(1 + |f|²), is at most
// kNewtonTolerance·|g|; kNewtonMaxIterations without that is a run failure
// (e.g. a spherical body, J = jI, has no solution once h|Ω| > 1).  The Newton
// iterations are counted in Counters::newton_iterations; they evaluate no
// field (g holds M_k, known at the step's start).
//
// Under feedback M_{k+1} and F^x_{k+1} depend on the new state through
// Ω_{k+1} and v_{k+1}, so (2)–(3) are implicit too: fixed-point iteration,
// one field evaluation at (t_{k+1}, x^(j)) per sweep, through the
// FieldContext (counted as integration work), from the predictor
// M_{k+1} ≈ M_k, F^x_{k+1} ≈ F^x_k.  It stops at the first sweep whose update
// moves Ω and v by at most kVelocityTolerance·(1 + |·|) (max norms), and the
// step returns that sweep's state x^(j), at which the field was just
// evaluated: that evaluation is the next step's first stage, the
// interpolant's end slope and the event functions' input (docs/model.md §12), so a
// step costs as many evaluations as sweeps (1 for a torque-free body), each
// a stage evaluation (FieldContext::evaluate_into; the driver completes the
// last one's output columns where it writes a row there).  The iteration
// contracts by about (h/2)|∂M/∂Ω|/J (the attitude gain); no convergence in
// kVelocityMaxIterations sweeps is a run failure.
//
// Order 2, symplectic for the free rigid body, R on SO(3) to round-off
// (F is a rotation for any f); the torque-free body keeps its spatial angular
// momentum R_{k+1}Π_{k+1} = R_k F_k F_kᵀ Π_k = R_kΠ_k exactly.  No
// exponential (Cayley); outputs are interpolated on SO(3) like every group
// method's.
#pragma once

#include "integrators/fixed_step.hpp"
#include "lie/so3.hpp"
#include "model/state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace quadbench {

class LieGroupVariational final : public StepKernel {
 public:
  static constexpr double kNewtonTolerance = 1e-14;  // residual of (1), relative to |g|
  static constexpr int kNewtonMaxIterations = 20;
  // Per sweep, relative to 1 + |Ω|, 1 + |v|: four units of round-off, i.e. (2)–(3)
  // solved to round-off.  The step returns the state x^(j) the last sweep
  // evaluated, whose distance from the fixed point is about that sweep's
  // change; that error has the sign of the predictor's (M_{k+1} ≈ M_k), so
  // it adds up over the T/h steps rather than averaging out, and a fixed
  // tolerance makes the global error grow like tolerance·T²/h as h → 0.
  // Worse, once the predictor's own error, O(h²), falls below a fixed
  // tolerance the predictor is accepted unchanged and the step is no longer
  // the solution of (2)–(3): order 1 instead of 2.  At four units of
  // round-off what is left is below the rounding of the update itself.
  static constexpr double kVelocityTolerance = 4.0 * std::numeric_limits<double>::epsilon();
  static constexpr int kVelocityMaxIterations = 50;
  Outcome advance(const FieldContext& f, double t, double t1, const State& x, const Evaluation& e0, State& x1,
                  Evaluation& e1, std::string& reason) const override;

  // The plain interface (tests of the kernel alone): a failed step returns a
  // NaN state, which the driver would report as non-finite; runs go through
  // advance(), which names the failure.  Only the tangent is given, so the
  // torque is rebuilt from it (JΩ̇ + Ω × JΩ, docs/model.md §2).
  void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
            State& x1) const override;
  int stages() const override { return kVariableCount; }
  int exponentials() const override { return 0; }
  bool keeps_rotation() const override { return true; }

  // The Newton increment (∂Φ/∂c)⁻¹Φ by Cramer's rule on the columns
  // a_k = J e_k + c × J e_k − Jc × e_k − c_k g of ½∂Φ/∂c (above): for a
  // 3×3 matrix with columns a0, a1, a2, A⁻¹ has the rows a1 × a2, a2 × a0,
  // a0 × a1 over det A = a0 · (a1 × a2).  Written out rather than Eigen's
  // `jacobian.inverse() * phi` (the Jacobian built as a product of matrices,
  // then its cofactor inverse and a product with Φ), because that did more
  // arithmetic per Newton iteration and every hybrid_flip step makes one
  // (bench/FIELD_SPEEDUP.md, 'lgvi').
  // Jc = J·c (cayley_residual has it).
  static Vec3 newton_increment(const Mat3& J, const Vec3& c, const Vec3& Jc, const Vec3& g, const Vec3& phi) {
    const Vec3 a0 = J.col(0) + c.cross(J.col(0)) - Vec3(0.0, Jc.z(), -Jc.y()) - c.x() * g;
    const Vec3 a1 = J.col(1) + c.cross(J.col(1)) - Vec3(-Jc.z(), 0.0, Jc.x()) - c.y() * g;
    const Vec3 a2 = J.col(2) + c.cross(J.col(2)) - Vec3(Jc.y(), -Jc.x(), 0.0) - c.z() * g;
    const Vec3 r0 = a1.cross(a2), r1 = a2.cross(a0), r2 = a0.cross(a1);
    const double half_over_det = 0.5 / a0.dot(r0);
    return half_over_det * Vec3(r0.dot(phi), r1.dot(phi), r2.dot(phi));
  }

 private:
  // advance() with or without motor lag (docs/model.md §15), chosen once a
  // step: without it the rotor speeds are not touched at all.
  template <bool Motors>
  Outcome advance_with(const FieldContext& f, double t, double t1, const State& x, const Evaluation& e0, State& x1,
                       Evaluation& e1, std::string& reason) const;
  // Φ(f) above; leaves J·c in Jc.
  static Vec3 cayley_residual(const Mat3& J, const Vec3& c, const Vec3& g, Vec3& Jc) {
    Jc = J * c;
    return 2.0 * Jc + 2.0 * c.cross(Jc) - (1.0 + c.squaredNorm()) * g;
  }
};

}  // namespace quadbench
