#include "control/controllers.hpp"

#include "lie/so3.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace quadbench {
namespace {

using lie::hat;
using lie::vee;

const Vec3 e3 = Vec3::UnitZ();


// A unit vector u = a/|a| with its first two time derivatives (docs/model.md §3.1):
//   u̇ = ȧ/|a| − a (a·ȧ)/|a|³
//   ü = ä/|a| − 2ȧ(a·ȧ)/|a|³ − a(|ȧ|² + a·ä)/|a|³ + 3a(a·ȧ)²/|a|⁵
// `n` = |a|, which every caller already has (the singularity tests need it),
// so it is passed in rather than recomputed.
struct UnitJet {
  Vec3 u, du, ddu;
};
UnitJet unit_jet(const Vec3& a, double n, const Vec3& da, const Vec3& dda) {
  // Kept term by term as written: factoring out 1/|a| (one division instead
  // of twelve) moves results by round-off, and the adaptive runs amplify
  // that to ~1e-10 (bench/FIELD_SPEEDUP.md).
  const double n3 = n * n * n;
  const double n5 = n3 * n * n;
  const double a_da = a.dot(da);
  UnitJet j;
  j.u = a / n;
  j.du = da / n - a * (a_da / n3);
  j.ddu = dda / n - 2.0 * da * (a_da / n3) - a * ((da.squaredNorm() + a.dot(dda)) / n3) +
          3.0 * a * (a_da * a_da / n5);
  return j;
}

// vee(M) (docs/model.md §1) of M = Aᵀ B for A = [a0 a1 a2], B = [b0 b1 b2], from the
// six off-diagonal coefficients M(i,j) = ai·bj instead of the whole product.
// Eigen forms each coefficient of a transposed product as the same
// left-to-right dot product, so this is bit-identical to vee(Aᵀ * B).
// `sym` (i,j) = (2,1), (0,2), (1,0) is subtracted from both coefficients of
// a pair first: the symmetric Ωd^Ωd^ of Ω̇d below.
Vec3 vee_of_transposed_product(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0,
                               const Vec3& b1, const Vec3& b2, const Vec3& sym = Vec3::Zero()) {
  return Vec3((a2.dot(b1) - sym.x()) - (a1.dot(b2) - sym.x()),
              (a0.dot(b2) - sym.y()) - (a2.dot(b0) - sym.y()),
              (a1.dot(b0) - sym.z()) - (a0.dot(b1) - sym.z())) *
         0.5;
}

// eR = ½ vee(Rdᵀ R − Rᵀ Rd) (docs/model.md §3.1, Eq. 16) from Q = Rᵀ Rd alone: the
// bracket is Qᵀ − Q, whose coefficients are exact negatives of each other,
// so ½ vee(Qᵀ − Q) = ½ (Q12 − Q21, Q20 − Q02, Q01 − Q10) with the same
// roundings as the two full products it replaces.
Vec3 attitude_error(const Mat3& Q) {
  return 0.5 * Vec3(Q(1, 2) - Q(2, 1), Q(2, 0) - Q(0, 2), Q(0, 1) - Q(1, 0));
}

// Quaternion of the current attitude in the hemisphere w ≥ 0.  The state
// carries R, not q, so this is the only lift available; with the sign fix
// the law is independent of it (tests/RELIABILITY.md case 21).
Eigen::Quaterniond state_quaternion(const Mat3& R) {
  Eigen::Quaterniond q = lie::quat_from_matrix(R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

// What the position loop hands to the attitude laws besides the target.
struct PositionLoop {
  Vec3 A = Vec3::Zero();   // desired force (world)
  double force_norm = 0.0; // |A|
  double thrust = 0.0;     // A·Re3
  double heading_margin = 1.0;  // |b3d × b1c|, commanded b1c
  unsigned conditions = condition_none;
};

// The position loop's part of a controller's output: errors and thrust.
void take_position_loop(const PositionLoop& p, const State& x, const PositionTarget& ref, ControlOutput& out) {
  out.ex = x.p - ref.x[0];
  out.ev = x.v - ref.x[1];
  out.thrust = p.thrust;
  out.force_norm = p.force_norm;
  out.heading_margin = p.heading_margin;
  out.conditions = p.conditions;
}

// GTC's position loop and desired attitude (docs/model.md §3.1), writing the target
// straight into `desired` (a ControlOutput's, so the big struct is not
// copied on the way).  With `need_target` false only A, |A|, f and the
// conditions are computed: GTC inside an attitude-override window discards
// Rd, so building it (and its quaternion) would be wasted.  With
// `need_quaternion` false qd = quat(Rd) is left at identity: GTC's law does
// not read it, only its output columns do (Evaluation::control).
PositionLoop position_loop(const ControllerParams& c, const Vehicle& vehicle, const PositionTarget& ref,
                           const State& x, const ThrustMode& applied, bool exact, bool need_target,
                           AttitudeTarget& desired, bool need_quaternion = true) {
  const double m = vehicle.mass;
  const double g = vehicle.gravity;
  const Vec3 ex = x.p - ref.x[0];
  const Vec3 ev = x.v - ref.x[1];
  PositionLoop out;
  // The same expressions as ClosedLoop::thrust_command, which must agree
  // bit for bit (its thrust events read that one).
  const Vec3 A = -c.kx.cwiseProduct(ex) - c.kv.cwiseProduct(ev) + m * g * e3 + m * ref.x[2];
  out.A = A;
  out.force_norm = A.norm();
  const Vec3 Re3 = x.R.col(2);
  out.thrust = A.dot(Re3);
  const bool thrust_fallback = applied.direction_fallback || out.force_norm < kThrustSingularNewtons;
  if (thrust_fallback) out.conditions |= condition_thrust_singular;
  if (!need_target) {
    // Only the heading margin is left (the events read it); it needs b3d and b1c.
    out.heading_margin = heading_margin(desired_thrust_axis(A, out.force_norm, Re3, thrust_fallback),
                                        heading_axis(ref.heading.d[0]));
    // |A| overflowed: b3d is undefined, so is the margin (NaN, not the 0 of
    // A/inf, which would fire the heading event; the non-finite field is
    // reported as such).  The same in ClosedLoop::thrust_command.
    if (!std::isfinite(out.force_norm)) out.heading_margin = std::numeric_limits<double>::quiet_NaN();
    return out;
  }

  // Derivatives of A along the closed-loop flow (no dependence on M, so no
  // algebraic loop): v̇ from the *applied* thrust.
  Vec3 dA = Vec3::Zero(), ddA = Vec3::Zero();
  if (exact) {
    const double f = applied.follows_command ? out.thrust : applied.value;
    const Vec3 R_w_x_e3 = x.R * x.w.cross(e3);  // d/dt (R e3) = R (Ω × e3)
    const Vec3 dv = -g * e3 + (f / m) * Re3;
    const Vec3 dev = dv - ref.x[2];
    dA = -c.kx.cwiseProduct(ev) - c.kv.cwiseProduct(dev) + m * ref.x[3];
    const double df = applied.follows_command ? dA.dot(Re3) + A.dot(R_w_x_e3) : 0.0;
    const Vec3 ddv = (df * Re3 + f * R_w_x_e3) / m;
    const Vec3 ddev = ddv - ref.x[3];
    ddA = -c.kx.cwiseProduct(dev) - c.kv.cwiseProduct(ddev) + m * ref.x[4];
  }

  UnitJet b3;
  if (thrust_fallback) {
    // Fallback: keep the current thrust axis; no feed-forward.
    b3 = {Re3, Vec3::Zero(), Vec3::Zero()};
  } else {
    b3 = unit_jet(A, out.force_norm, dA, ddA);
  }

  const double dpsi = ref.heading.d[1], ddpsi = ref.heading.d[2];
  const Vec3 h = heading_axis(ref.heading.d[0]);
  const Vec3 h_perp(-h.y(), h.x(), 0.0);
  Vec3 b1c = h;
  Vec3 db1c = dpsi * h_perp;
  Vec3 ddb1c = ddpsi * h_perp - dpsi * dpsi * h;
  Vec3 C = b3.u.cross(b1c);
  double C_norm = C.norm();
  // The same bits as heading_margin(desired_thrust_axis(...), b1c), which
  // the cheap event functions compute (b3.u = A/|A| or R e3 above).
  out.heading_margin = std::isfinite(out.force_norm) ? C_norm : std::numeric_limits<double>::quiet_NaN();
  if (applied.heading_hold) {
    // controller.heading_singularity = "hold" (issue 14): b1c is replaced by
    // the constant h = b1d(t_s) held at the heading_singular event, so
    //   C = b3d × h,  Ċ = ḃ3d × h,  C̈ = b̈3d × h          (ḣ = ḧ = 0)
    // and b2d = C/|C|, b1d = b2d × b3d with their derivatives, Ωd and Ω̇d
    // follow from the same formulas below: the feed-forward is the exact
    // derivative of the held Rd (docs/model.md §3.1 with b1c := h).  At t_s, h ⊥
    // b3d, so |C| = 1, b2d = b3d × b1d(t_s) and b1d = b1d(t_s): Rd is
    // continuous through the switch; |C| stays O(1) until b3d turns ~90°.
    b1c = applied.held_heading;
    db1c.setZero();
    ddb1c.setZero();
    out.conditions |= condition_heading_hold;
    C = b3.u.cross(b1c);
    C_norm = C.norm();
  }
  const Vec3 dC = b3.du.cross(b1c) + b3.u.cross(db1c);
  const Vec3 ddC = b3.ddu.cross(b1c) + 2.0 * b3.du.cross(db1c) + b3.u.cross(ddb1c);
  const UnitJet b2 = unit_jet(C, C_norm, dC, ddC);
  const Vec3 b1 = b2.u.cross(b3.u);

  desired.R.col(0) = b1;
  desired.R.col(1) = b2.u;
  desired.R.col(2) = b3.u;
  if (need_quaternion) desired.q = state_quaternion(desired.R);
  if (exact) {
    const Vec3 db1 = b2.du.cross(b3.u) + b2.u.cross(b3.du);
    const Vec3 ddb1 = b2.ddu.cross(b3.u) + 2.0 * b2.du.cross(b3.du) + b2.u.cross(b3.ddu);
    // Ωd = vee(Rdᵀ Ṙd),  Ω̇d = vee(Rdᵀ R̈d − Ωd^ Ωd^)  (docs/model.md §3.1), with
    // Ṙd = [ḃ1d ḃ2d ḃ3d], R̈d = [b̈1d b̈2d b̈3d] never formed as matrices.
    // Ωd^Ωd^ = ΩdΩdᵀ − |Ωd|²I is symmetric: both of its coefficients (i,j),
    // (j,i) are the product ω_i ω_j (plus exact zeros), which is what the
    // full form subtracts from Rdᵀ R̈d before vee's difference.
    const Vec3 w = vee_of_transposed_product(b1, b2.u, b3.u, db1, b2.du, b3.du);
    desired.omega = w;
    const Vec3 ww(w.y() * w.z(), w.x() * w.z(), w.x() * w.y());
    desired.omega_dot = vee_of_transposed_product(b1, b2.u, b3.u, ddb1, b2.ddu, b3.ddu, ww);
  } else {
    desired.omega.setZero();
    desired.omega_dot.setZero();
  }
  if (applied.heading_return) {
    // Rd = R_L Z(φ) (hold's return, issue 14).  Rdᵀ Ṙd = Zᵀ Ω_L^ Z + Zᵀ Ż
    // with Ż = Z φ̇ e3^, so
    //   Ωd = Zᵀ Ω_L + φ̇ e3,
    //   Ω̇d = Zᵀ Ω̇_L − φ̇ e3 × (Zᵀ Ω_L) + φ̈ e3       (Żᵀ = −φ̇ e3^ Zᵀ),
    // Ω_L, Ω̇_L Lee's feed-forward above (docs/model.md §3.1).  Z(φ) = [c −s 0; s c 0;
    // 0 0 1]: Rd's columns are c b1 + s b2, −s b1 + c b2, b3.
    const double c = std::cos(applied.twist), s = std::sin(applied.twist);
    const Vec3 b1L = desired.R.col(0), b2L = desired.R.col(1);
    desired.R.col(0) = c * b1L + s * b2L;
    desired.R.col(1) = -s * b1L + c * b2L;
    if (need_quaternion) desired.q = state_quaternion(desired.R);
    if (exact) {
      auto Zt = [c, s](const Vec3& v) { return Vec3(c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z()); };
      const Vec3 w = Zt(desired.omega);
      desired.omega = w + applied.twist_rate * e3;
      desired.omega_dot = Zt(desired.omega_dot) - applied.twist_rate * e3.cross(w) + applied.twist_accel * e3;
    }
  }
  return out;
}

// eΩ = Ω − RᵀRd Ωd (Ωd in the body frame: R(qe)ᵀ Ωd = Rᵀ Rd Ωd) and eR =
// attitude_error(RᵀRd), each when asked, from one Q = Rᵀ Rd: the one place
// they are computed, by the laws and by quaternion_law_outputs, so a
// completed stage evaluation is the whole one bit for bit.
void attitude_errors(const AttitudeTarget& target, const State& x, bool omega_error, bool rotation_error,
                     ControlOutput& out) {
  const Mat3 Q = x.R.transpose() * target.R;
  if (omega_error) out.eOmega = x.w - Q * target.omega;
  if (rotation_error) out.eR = attitude_error(Q);
}

// QOATC (docs/model.md §3.2, §10) toward `target`, which may be out.desired itself.
// With `with_outputs` false (a stage evaluation) eR, and eΩ where the law
// damps Ω itself, are left at zero: only the output columns read them.
void attitude_law(double kq, double kOmega, SignMode sign_mode, const QuaternionSign& sign,
                  bool gyro_compensation, const Mat3& inertia, const AttitudeTarget& target, const State& x,
                  bool use_omega_feedforward, ControlOutput& out, bool with_outputs) {
  // qe = qd* ⊗ q and the sign s of the rule (signed_error).
  const SignedError se = signed_error(sign_mode, sign, target.q, x.R);
  out.qe = se.qe;
  out.qe_sign = se.s;
  out.lift_alignment = se.alignment;
  if (with_outputs || use_omega_feedforward) attitude_errors(target, x, /*omega_error=*/true, with_outputs, out);
  const Vec3 damping = use_omega_feedforward ? out.eOmega : x.w;
  out.torque = -kq * out.qe_sign * out.qe.vec() - kOmega * damping;
  if (gyro_compensation) out.torque += x.w.cross(inertia * x.w);
}

}  // namespace

// GTC's output-only columns: qd = quat(Rd) when Rd is the position loop's
// (an override target carries its own qd) and qe = qd* ⊗ q — two Shepperd
// conversions and a product, which GTC's law (on SO(3)) does not read.
void gtc_output_quaternions(bool rd_from_position_loop, const State& x, ControlOutput& out) {
  if (rd_from_position_loop) out.desired.q = state_quaternion(out.desired.R);
  out.qe = raw_error_quaternion(out.desired.q, x.R);
}

void quaternion_law_outputs(bool damps_omega_error, const State& x, ControlOutput& out) {
  // eΩ where the law damps Ω itself (then only the outputs read it).
  attitude_errors(out.desired, x, /*omega_error=*/!damps_omega_error, /*rotation_error=*/true, out);
}

// b1c = (cos ψd, sin ψd, 0) (docs/model.md §3.1).  ψd = 0, the heading of every
// shipped full-vehicle scenario, skips the libm call: sin(±0) = ±0 and
// cos(±0) = 1 exactly, so the result is the same.
Vec3 heading_axis(double psi) {
  if (psi == 0.0) return Vec3(1.0, psi, 0.0);
  return Vec3(std::cos(psi), std::sin(psi), 0.0);
}

Eigen::Quaterniond raw_error_quaternion(const Eigen::Quaterniond& qd, const Mat3& R) {
  return qd.conjugate() * state_quaternion(R);
}

SignedError signed_error(SignMode mode, const QuaternionSign& sign, const Eigen::Quaterniond& qd,
                         const Mat3& R) {
  SignedError out;
  out.qe = raw_error_quaternion(qd, R);
  switch (mode) {
    case SignMode::memoryless:
      // s = sign(qe.w), 1 at qe.w = 0: s·qe does not depend on the lift.
      out.s = out.qe.w() < 0.0 ? -1.0 : 1.0;
      return out;
    case SignMode::none:
    case SignMode::hysteresis: {
      // The continuous lift (docs/model.md §10): the sign of qe nearest the mode's
      // reference.  Inside a chart |⟨qe, lift⟩| > ½, so the choice is never
      // near a tie.
      const Eigen::Vector4d ref(sign.lift[1], sign.lift[2], sign.lift[3], sign.lift[0]);  // Eigen's (x,y,z,w)
      out.alignment = out.qe.coeffs().dot(ref);
      if (out.alignment < 0.0) {
        out.qe.coeffs() = -out.qe.coeffs();
        out.alignment = -out.alignment;
      }
      out.s = mode == SignMode::hysteresis ? static_cast<double>(sign.h) : 1.0;
      return out;
    }
  }
  return out;
}

GeometricAttitude geometric_attitude(const ControllerParams& c, const Vehicle& vehicle,
                                     const PositionTarget& ref, const State& x,
                                     const ThrustMode& applied, bool exact) {
  GeometricAttitude out;
  const PositionLoop p = position_loop(c, vehicle, ref, x, applied, exact, /*need_target=*/true, out.desired);
  out.A = p.A;
  out.thrust = p.thrust;
  out.conditions = p.conditions;
  return out;
}

ControlOutput control_gtc(const ControllerParams& c, const Vehicle& vehicle,
                          const PositionTarget& ref, const State& x,
                          const ThrustMode& applied, const AttitudeTarget* attitude_override, bool with_outputs) {
  const bool exact = c.feedforward == Feedforward::exact && attitude_override == nullptr;
  ControlOutput out;
  // Without feed-forward the target carries Ωd = Ω̇d = 0 (Eq. 19 as printed).
  const PositionLoop p = position_loop(c, vehicle, ref, x, applied, exact,
                                       /*need_target=*/attitude_override == nullptr, out.desired,
                                       /*need_quaternion=*/false);
  if (attitude_override) out.desired = *attitude_override;
  take_position_loop(p, x, ref, out);
  const AttitudeTarget& d = out.desired;
  const Mat3& J = vehicle.inertia;
  // Q = Rᵀ Rd serves eR (attitude_error), eΩ and the feed-forward.
  const Mat3 Q = x.R.transpose() * d.R;
  out.eR = attitude_error(Q);
  const Vec3 omega_d_body = Q * d.omega;  // Rᵀ Rd Ωd
  out.eOmega = x.w - omega_d_body;         // Eq. 17
  // M = −kR eR − kΩ eΩ + Ω×JΩ − J(Ω^ RᵀRd Ωd − RᵀRd Ω̇d)   (docs/model.md §3.1).
  // (Ω^ Q) Ωd stays a matrix product: Ω × (Q Ωd) is cheaper but rounds
  // differently, which the adaptive runs amplify (FIELD_SPEEDUP.md).
  out.torque = -c.kR * out.eR - c.kOmega * out.eOmega + x.w.cross(J * x.w) -
               J * (hat(x.w) * Q * d.omega - Q * d.omega_dot);
  if (with_outputs) gtc_output_quaternions(/*rd_from_position_loop=*/attitude_override == nullptr, x, out);
  return out;
}

void quaternion_attitude_law(double kq, double kOmega, SignMode sign_mode, const QuaternionSign& sign,
                             bool gyro_compensation, const Mat3& inertia, const AttitudeTarget& target,
                             const State& x, bool use_omega_feedforward, ControlOutput& out, bool with_outputs) {
  out.desired = target;
  attitude_law(kq, kOmega, sign_mode, sign, gyro_compensation, inertia, out.desired, x, use_omega_feedforward,
               out, with_outputs);
}

ControlOutput control_qoatc(const ControllerParams& c, const Vehicle& vehicle,
                            const AttitudeTarget& attitude_ref, const State& x, const QuaternionSign& sign,
                            bool with_outputs) {
  ControlOutput out;
  // docs/model.md §3.2: damping on Ω − Ωd_body (zero Ωd for a constant reference).
  quaternion_attitude_law(c.kq, c.kOmega, c.sign_mode, sign, c.gyro_compensation, vehicle.inertia,
                          attitude_ref, x, /*use_omega_feedforward=*/true, out, with_outputs);
  return out;
}

ControlOutput control_hybrid_paper(const ControllerParams& c, const Vehicle& vehicle,
                                   const PositionTarget& ref, const AttitudeTarget& attitude_ref,
                                   const State& x, const QuaternionSign& sign, bool with_outputs) {
  ControlOutput out;
  out.ex = x.p - ref.x[0];
  out.ev = x.v - ref.x[1];
  const double m = vehicle.mass;
  // Eq. 42, z row (docs/model.md §3.3, §9.1): f = m(z̈d + g (Re3)·e3) − kx,z ez − kv,z ev,z.
  out.thrust = m * (ref.x[2].z() + vehicle.gravity * x.R(2, 2)) - c.kx.z() * out.ex.z() -
               c.kv.z() * out.ev.z();
  // Eq. 43 as printed: damping on Ω itself, no Ωd, no gyro compensation.
  quaternion_attitude_law(c.kq, c.kOmega, c.sign_mode, sign, /*gyro_compensation=*/false, vehicle.inertia,
                          attitude_ref, x, /*use_omega_feedforward=*/false, out, with_outputs);
  return out;
}

ControlOutput control_hybrid_geometric(const ControllerParams& c, bool use_omega_feedforward, const Vehicle& vehicle,
                                       const PositionTarget& ref, const State& x,
                                       const ThrustMode& applied,
                                       const AttitudeTarget* attitude_override,
                                       const QuaternionSign& sign, bool with_outputs) {
  ControlOutput out;
  const PositionLoop p = position_loop(c, vehicle, ref, x, applied, /*exact=*/attitude_override == nullptr,
                                       /*need_target=*/attitude_override == nullptr, out.desired);
  if (attitude_override) out.desired = *attitude_override;
  take_position_loop(p, x, ref, out);
  // docs/model.md §3.4: thrust from full GTC, torque from QOATC toward quat(Rd).
  attitude_law(c.kq, c.kOmega, c.sign_mode, sign, c.gyro_compensation, vehicle.inertia, out.desired, x,
               use_omega_feedforward, out, with_outputs);
  return out;
}

}  // namespace quadbench
