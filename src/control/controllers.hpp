// Controllers: pure functions of (t, state, mode) → raw commands (docs/model.md §3).
//
// "Raw" means before the thrust cut-off and before input saturation: those
// are applied by the closed loop according to the event mode (docs/model.md §4), so
// that the saturation boundaries can be located as state events.
#pragma once

#include "model/scenario.hpp"
#include "model/state.hpp"
#include "reference/profile.hpp"

#include <Eigen/Geometry>

namespace quadbench {

// Conditions a controller hit while computing its command (tests/RELIABILITY.md case 19–20).
enum ControlCondition : unsigned {
  condition_none = 0,
  condition_thrust_singular = 1u << 0,   // |A| ≈ 0: b3d undefined, fallback R e3
  // GTC's heading held at its singularity (controller.heading_singularity
  // = "hold", docs/model.md §3.1, issue 14): Rd built from the held b1d, not from b1c.
  condition_heading_hold = 1u << 1,
};

// The desired translational motion at one instant (xd and derivatives).
struct PositionTarget {
  // x[k] = k-th derivative of xd, k = 0..4 (Eigen leaves vectors
  // uninitialised by default, hence the explicit zeros).
  std::array<Vec3, 5> x{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  Jet heading;  // ψd and derivatives
};

// Everything a controller computed, for the inputs and for the analyses
// (Lyapunov functions need the errors; the report plots Rd and qe).
struct ControlOutput {
  double thrust = 0.0;        // raw f (N)
  double force_norm = 0.0;    // |A| of GTC's desired force (GTC, hybrid_geometric)
  // |b3d × b1c| with the commanded heading b1c (GTC, hybrid_geometric; 1
  // elsewhere): what the heading_singular event reads (heading_margin()).
  double heading_margin = 1.0;
  Vec3 torque = Vec3::Zero(); // raw M (N·m), body frame
  // Tracking errors (docs/model.md §3.1 / §3.2); zero where a law does not define one.
  Vec3 ex = Vec3::Zero(), ev = Vec3::Zero();
  Vec3 eR = Vec3::Zero(), eOmega = Vec3::Zero();
  Eigen::Quaterniond qe = Eigen::Quaterniond::Identity();  // qd* ⊗ q
  double qe_sign = 1.0;                                     // s of docs/model.md §3.2 (h of §10)
  double lift_alignment = 1.0;                              // ⟨qe, lift⟩ (SignedError)
  AttitudeTarget desired;  // Rd, Ωd, Ω̇d actually used by the attitude law
  unsigned conditions = condition_none;
};

// The sign rule's part of the event mode (docs/model.md §10).  `h` is Mayhew's memory
// (hysteresis only); `lift` is the reference of the continuous lift of the
// error quaternion (none, hysteresis): qe = ±(qd* ⊗ q) with the sign that
// makes ⟨qe, lift⟩ > 0.  The lift is reset by a located chart event when
// ⟨qe, lift⟩ falls to ½, so the lifted qe is a continuous function of the
// state inside each chart.  Why qe and not q: both the state's q (from R)
// and the geometric hybrid's qd = quat(Rd) come from hemisphere lifts that
// jump where their angle passes 180°; only the product matters for h·qe.w.
struct QuaternionSign {
  int h = 1;
  std::array<double, 4> lift{1.0, 0.0, 0.0, 0.0};  // (w, x, y, z)
  bool operator==(const QuaternionSign&) const = default;
};

// The chart event fires when ⟨qe, lift⟩ falls to this value.
inline constexpr double kLiftChartThreshold = 0.5;

// The error quaternion qd* ⊗ q of the sign rule (lifted for none and
// hysteresis), the sign s it applies, and the event values that rule needs.
struct SignedError {
  Eigen::Quaterniond qe = Eigen::Quaterniond::Identity();
  double s = 1.0;
  double alignment = 1.0;  // ⟨qe, lift⟩ (lifting rules; 1 for memoryless)
};
SignedError signed_error(SignMode mode, const QuaternionSign& sign, const Eigen::Quaterniond& qd,
                         const Mat3& R);
// qd* ⊗ q with q = quat(R) in the hemisphere w ≥ 0 (no lift).
Eigen::Quaterniond raw_error_quaternion(const Eigen::Quaterniond& qd, const Mat3& R);

// What the event mode says about thrust.  GTC's exact feed-forward
// differentiates the *applied* thrust (docs/model.md §3.1: v̇ uses f).
struct ThrustMode {
  bool follows_command = true;  // f = raw A·Re3 (so ḟ = d/dt(A·Re3))
  double value = 0.0;           // when !follows_command: constant f (cut or saturated)
  // |A| below kThrustSingularFraction·m·g (a located state event): b3d = A/|A|
  // is ill-conditioned there, so the thrust axis is held at R e3 with no
  // feed-forward (tests/RELIABILITY.md case 19's "defined fallback direction").
  bool direction_fallback = false;
  // controller.heading_singularity = "hold" after the heading_singular
  // event: Rd is built with `held_heading` (b1d at the event, constant) in
  // place of b1c, until the heading_release event.
  bool heading_hold = false;
  Vec3 held_heading = Vec3::Zero();
  // After heading_release: Rd = R_L Z(φ), R_L Lee's Rd and Z(φ) the rotation
  // by φ about e3 (so b3d is Lee's), φ turning from the held heading's
  // angle to 0 (ClosedLoop supplies φ, φ̇, φ̈ at t).
  bool heading_return = false;
  double twist = 0.0, twist_rate = 0.0, twist_accel = 0.0;
};

// The heading geometry of Lee's construction (docs/model.md §3.1), shared by the
// controller and the cheap event functions so that both read the same bits.
// b3d: A/|A|, or R e3 in the thrust-axis fallback.
inline Vec3 desired_thrust_axis(const Vec3& A, double force_norm, const Vec3& Re3, bool direction_fallback) {
  return direction_fallback ? Re3 : Vec3(A / force_norm);
}
// b1c = (cos ψd, sin ψd, 0).
Vec3 heading_axis(double psi);
// |b3d × b1c|: the heading_singular event's margin (0 at the singularity).
inline double heading_margin(const Vec3& b3, const Vec3& b1c) { return b3.cross(b1c).norm(); }
// Lee's b1d = b2d × b3d, b2d = (b3d × b1c)/|b3d × b1c|: what `hold` keeps.
inline Vec3 lee_first_axis(const Vec3& b3, const Vec3& b1c) {
  const Vec3 C = b3.cross(b1c);
  return Vec3(C / C.norm()).cross(b3);
}

// The |A| threshold of the fallback, as a fraction of the hover thrust m·g.
inline constexpr double kThrustSingularFraction = 1e-3;
// |A| below this (in newtons) leaves b3d = A/|A| undefined even outside the
// fallback mode (docs/model.md §3.1 notes the assumption |A| > 0; tests/RELIABILITY.md case 19).
inline constexpr double kThrustSingularNewtons = 1e-9;

// Geometric desired attitude with exact first and second derivatives.
struct GeometricAttitude {
  Vec3 A = Vec3::Zero();  // desired force (world)
  AttitudeTarget desired;
  double thrust = 0.0;    // A·Re3
  unsigned conditions = condition_none;
};

// GTC position loop: A, Rd and (when `exact`) Ωd, Ω̇d from the state.
GeometricAttitude geometric_attitude(const ControllerParams& c, const Vehicle& vehicle,
                                     const PositionTarget& ref, const State& x,
                                     const ThrustMode& applied, bool exact);

// The four laws.  `attitude_ref` is the Euler-angle attitude reference at t
// (used by QOATC, the hybrids and by GTC inside its attitude-override window).
// With `with_outputs` false (a stage evaluation, FieldContext::operator())
// the members of ControlOutput that only output columns read and the law
// itself does not — GTC's qe and qd, the hybrids' eR (and eΩ where Ω itself
// is damped) — are left at their defaults; thrust, torque, the conditions
// and everything an event function reads are the same numbers.
ControlOutput control_gtc(const ControllerParams& c, const Vehicle& vehicle,
                          const PositionTarget& ref, const State& x,
                          const ThrustMode& applied, const AttitudeTarget* attitude_override,
                          bool with_outputs = true);
// `sign` is the mode's memory and lift (docs/model.md §10; read only by the sign
// rules that use them).
ControlOutput control_qoatc(const ControllerParams& c, const Vehicle& vehicle,
                            const AttitudeTarget& attitude_ref, const State& x,
                            const QuaternionSign& sign = QuaternionSign{}, bool with_outputs = true);
ControlOutput control_hybrid_paper(const ControllerParams& c, const Vehicle& vehicle,
                                   const PositionTarget& ref, const AttitudeTarget& attitude_ref,
                                   const State& x, const QuaternionSign& sign = QuaternionSign{},
                                   bool with_outputs = true);
// use_omega_feedforward: controller.omega_feedforward, a key of this law's
// own (control/laws/hybrid_geometric.cpp), read once by the law.
ControlOutput control_hybrid_geometric(const ControllerParams& c, bool use_omega_feedforward,
                                       const Vehicle& vehicle, const PositionTarget& ref, const State& x,
                                       const ThrustMode& applied,
                                       const AttitudeTarget* attitude_override,
                                       const QuaternionSign& sign = QuaternionSign{},
                                       bool with_outputs = true);

// What control_*(…, with_outputs = false) left at its defaults, filled in
// (ControlLaw::complete_outputs): afterwards `out` is bit for bit the
// with_outputs = true result at the same state `x` (the state the law saw,
// i.e. sensed), through the same functions.
// GTC: qd = quat(Rd) when Rd is the position loop's (an override target
// carries its own qd) and qe = qd* ⊗ q, which GTC's law on SO(3) does not
// read.
void gtc_output_quaternions(bool rd_from_position_loop, const State& x, ControlOutput& out);
// The quaternion laws: eR, and eΩ when the law damps Ω itself rather than
// Ω − RᵀRd Ωd (`damps_omega_error` false: the paper hybrid, Eq. 43 as
// printed; the geometric hybrid without omega_feedforward).  The paper
// hybrid's caller sets out.desired.R first (its stage evaluation skips it).
void quaternion_law_outputs(bool damps_omega_error, const State& x, ControlOutput& out);

// QOATC torque toward a target (docs/model.md §3.2), shared by QOATC and the hybrids.
// damping_reference: Ωd expressed in the body frame (R(qe)ᵀ Ωd), or zero.
void quaternion_attitude_law(double kq, double kOmega, SignMode sign_mode, const QuaternionSign& sign,
                             bool gyro_compensation, const Mat3& inertia, const AttitudeTarget& target,
                             const State& x, bool use_omega_feedforward, ControlOutput& out,
                             bool with_outputs = true);

}  // namespace quadbench
