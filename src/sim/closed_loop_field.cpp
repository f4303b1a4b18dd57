// The closed-loop field (docs/model.md §2, §4): the law's raw command,
// the cut-off and saturation applied by mode, and the plant's tangent;
// the paper's naive evaluation (mode read off t, limits as clips); and the
// completion of a stage evaluation's output columns.
#include "sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>

namespace quadbench {

namespace {

const Vec3 e3 = Vec3::UnitZ();

}  // namespace

ControlOutput ClosedLoop::control(double t, const State& x_true, int segment, bool attitude_override,
                                  const ThrustMode& applied, const QuaternionSign& sign,
                                  bool with_outputs) const {
  State buffer;
  // The controller's model of the vehicle ([controller.nominal] or the
  // plant's own values, docs/model.md §14 (c)), built once in the constructor.
  return law_->compute({.t = t,
                        .segment = segment,
                        .x = sensed(x_true, segment, buffer),
                        .applied = applied,
                        .sign = sign,
                        .attitude_override = attitude_override,
                        .with_outputs = with_outputs,
                        .references = *this,
                        .vehicle = controller_vehicle_,
                        .params = scenario_.controller});
}

Evaluation ClosedLoop::assemble(double t, const State& x, double thrust, const Vec3& torque, bool cut,
                                const ControlOutput& ctl) const {
  Evaluation e{.tangent = {},
               .thrust = 0.0,
               .torque = Vec3::Zero(),
               .thrust_cut = false,
               .has_outputs = true,
               .control = ctl};
  complete(t, x, thrust, torque, cut, e);
  return e;
}

Vec3 ClosedLoop::wind(double t) const {
  // docs/model.md §17: w(t) = wind + Σ_j a_j sin(ω_j t + φ_j) per axis.
  Vec3 w = scenario_.environment ? scenario_.environment->wind : Vec3::Zero();
  for (int i = 0; i < 3; ++i)
    for (const GustWave& g : gust_[static_cast<std::size_t>(i)]) w[i] += g.amplitude * std::sin(g.omega * t + g.phase);
  return w;
}

Vec3 ClosedLoop::drag_acceleration(double t, const State& x) const {
  // docs/model.md §17: −R D Rᵀ (v − w) / m, D = diag(vehicle.drag).
  const Vec3 airspeed_body = x.R.transpose() * (x.v - wind(t));
  return -(x.R * scenario_.vehicle.drag->cwiseProduct(airspeed_body)) / scenario_.vehicle.mass;
}

void ClosedLoop::complete(double t, const State& x, double thrust, const Vec3& torque, bool cut,
                          Evaluation& e) const {
  e.thrust = thrust;
  e.torque = torque;
  e.thrust_cut = cut;
  const Vehicle& vehicle = scenario_.vehicle;
  if (scenario_.model == Model::full) {
    // docs/model.md §2: ṗ = v,  m v̇ = −m g e3 + f R e3.
    e.tangent.p_dot = x.v;
    e.tangent.v_dot = -vehicle.gravity * e3 + (thrust / vehicle.mass) * x.R.col(2);
    // + the drag of §17 when the vehicle has one (none: §2's sum, untouched).
    if (vehicle.drag) e.tangent.v_dot += drag_acceleration(t, x);
  } else {
    e.thrust = 0.0;  // attitude-only: p and v are not integrated
  }
  // Ṙ = R Ω^,  J Ω̇ = M − Ω × JΩ.
  e.tangent.omega = x.w;
  e.tangent.w_dot = inertia_inverse_ * (torque - x.w.cross(vehicle.inertia * x.w));
}

Evaluation ClosedLoop::evaluate_law(double t, const State& x, const Mode& mode, bool with_outputs) const {
  const Saturation& sat = scenario_.vehicle.saturation;
  const bool cut = thrust_cut(mode.segment);
  ThrustMode applied;
  if (cut) {
    applied = {false, 0.0};
  } else if (mode.thrust_saturation < 0) {
    applied = {false, *sat.thrust_min};
  } else if (mode.thrust_saturation > 0) {
    applied = {false, *sat.thrust_max};
  }
  applied.direction_fallback = mode.thrust_fallback;
  heading_mode(t, mode, applied);
  // The controller's output is built in place in the result (no copy of
  // the ~340-byte ControlOutput: guaranteed elision of the member's init).
  // Every member named: -Wmissing-field-initializers warns otherwise.
  Evaluation e{.tangent = {},
               .thrust = 0.0,
               .torque = Vec3::Zero(),
               .thrust_cut = false,
               .has_outputs = with_outputs || !law_->skips_outputs_in_stages(),
               .control = control(t, x, mode.segment, override_active(mode.segment), applied, mode.sign,
                                  with_outputs)};
  if (mixer_) {
    apply_rotors(t, x, mode, cut, e);
    return e;
  }
  const double thrust = applied.follows_command ? e.control.thrust : applied.value;
  Vec3 torque = e.control.torque;
  if (sat.torque_max) {
    for (int i = 0; i < 3; ++i) {
      if (mode.torque_saturation[i] > 0) torque[i] = (*sat.torque_max)[i];
      if (mode.torque_saturation[i] < 0) torque[i] = -(*sat.torque_max)[i];
    }
  }
  complete(t, x, thrust, torque, cut, e);
  return e;
}

Evaluation ClosedLoop::evaluate_held(double t, const State& x, const Mode& mode) const {
  // docs/model.md §16: f and M as the last sample left them; the control
  // part is the law's at that sample (the output columns read it there:
  // make_sample), so an evaluation is whole and costs no law.
  const HeldControl& h = mode.held;
  Evaluation e{.tangent = {},
               .thrust = 0.0,
               .torque = Vec3::Zero(),
               .thrust_cut = false,
               .has_outputs = true,
               .control = {}};
  e.control.thrust = h.raw_thrust;
  e.control.torque = Vec3(h.raw_torque[0], h.raw_torque[1], h.raw_torque[2]);
  e.control.force_norm = h.force_norm;
  e.control.heading_margin = h.heading_margin;
  e.control.qe = Eigen::Quaterniond(h.qe[0], h.qe[1], h.qe[2], h.qe[3]);
  e.control.qe_sign = h.sign;
  e.control.desired.q = Eigen::Quaterniond(h.qd[0], h.qd[1], h.qd[2], h.qd[3]);
  e.control.desired.omega = Vec3(h.wd[0], h.wd[1], h.wd[2]);
  e.control.conditions = h.conditions;
  if (h.rotors) {
    // [vehicle.rotors]: the mixer's thrusts held since t_k are the rotors'
    // commands; at τ = 0 each rotor applies its command, with motors the
    // speeds relax to it (apply_rotor_thrusts), and the plant gets B·T
    // (docs/model.md §15, §16).
    e.rotors = true;
    e.rotor_command = Vec4(h.rotor_command[0], h.rotor_command[1], h.rotor_command[2], h.rotor_command[3]);
    e.rotor_mixed = Vec4(h.rotor_thrust[0], h.rotor_thrust[1], h.rotor_thrust[2], h.rotor_thrust[3]);
    apply_rotor_thrusts(t, x, h.thrust_cut, e);
    return e;
  }
  complete(t, x, h.thrust, Vec3(h.torque[0], h.torque[1], h.torque[2]), h.thrust_cut, e);
  return e;
}

void ClosedLoop::take_control_sample(double t, const State& x, Mode& mode, long* field_evals) const {
  if (field_evals) ++*field_evals;
  const Evaluation e = evaluate_law(t, x, mode, /*with_outputs=*/true);
  HeldControl& h = mode.held;
  h.active = true;
  h.thrust = e.thrust;
  h.torque = {e.torque[0], e.torque[1], e.torque[2]};
  h.thrust_cut = e.thrust_cut;
  h.raw_thrust = e.control.thrust;
  h.raw_torque = {e.control.torque[0], e.control.torque[1], e.control.torque[2]};
  h.force_norm = e.control.force_norm;
  h.heading_margin = e.control.heading_margin;
  // The desired values as a continuous run's rows compute them (make_sample).
  const Vec3 xd = x.p - e.control.ex, vd = x.v - e.control.ev;
  h.xd = {xd[0], xd[1], xd[2]};
  h.vd = {vd[0], vd[1], vd[2]};
  h.wd = {e.control.desired.omega[0], e.control.desired.omega[1], e.control.desired.omega[2]};
  const Eigen::Quaterniond& qd = e.control.desired.q;
  const Eigen::Quaterniond& qe = e.control.qe;
  h.qd = {qd.w(), qd.x(), qd.y(), qd.z()};
  h.qe = {qe.w(), qe.x(), qe.y(), qe.z()};
  h.sign = e.control.qe_sign;
  h.conditions = e.control.conditions;
  if (e.rotors) {
    // The mixer's decision at the sample (apply_rotors: Mixer::mix), held
    // with its thrusts.  The mode records its piece (a change is listed as
    // rotor_saturation, sim/trajectory.cpp; the piece gives summary.json's
    // time at a bound): the previous sample's piece while every margin of
    // it still holds at the new request, as in continuous control (the
    // thrusts it gives are mix()'s there to within the margins' slack;
    // rotors tied by symmetry would otherwise swap the binding rotor on
    // round-off from sample to sample), else the mixer's own.
    const Vec4 request = rotor_request(e);
    if (!h.rotors || mixer_->margins_crossed(mode.rotors, request) > 0) mode.rotors = mixer_->piece_of(request);
    h.rotors = true;
    for (int i = 0; i < 4; ++i) {
      h.rotor_thrust[static_cast<std::size_t>(i)] = e.rotor_mixed[i];
      h.rotor_command[static_cast<std::size_t>(i)] = e.rotor_command[i];
    }
  }
}

void ClosedLoop::apply_rotors(double t, const State& x, const Mode& mode, bool cut, Evaluation& e) const {
  // docs/model.md §15: the law's request r = [f; M] (f = 0 in the cut-off),
  // T_d = B⁻¹r, the thrusts of the mode's mixer piece (affine in r, so the
  // field stays smooth within the mode), and the plant gets the wrench B·T.
  // Under controller.rate this runs at a sample only (take_control_sample),
  // where the whole mixer decides every branch and clamp for the period it
  // holds (docs/model.md §16): its thrusts are mix()'s, not a piece's, and
  // no margin is located.
  e.thrust_cut = cut;
  const Vec4 request = rotor_request(e);
  e.rotors = true;
  e.rotor_command = mixer_->allocation_inverse() * request;
  e.rotor_mixed = sampled() ? mixer_->mix(request[0], request.tail<3>()).thrust
                            : mixer_->thrust_in(mode.rotors, request);
  apply_rotor_thrusts(t, x, cut, e);
}

void ClosedLoop::apply_rotor_thrusts(double t, const State& x, bool cut, Evaluation& e) const {
  if (!has_motors()) {
    // τ = 0: the rotors deliver the mixer's thrusts at once.
    e.rotor_thrust = e.rotor_mixed;
    const Vec4 wrench = mixer_->wrench(e.rotor_thrust);
    complete(t, x, wrench[0], wrench.tail<3>(), cut, e);
    return;
  }
  // Motor lag: the rotors deliver k_f ω² of the rotor-speed states, and the
  // speeds relax to the mixer's command, ω̇ = (ω_cmd − ω)/τ with
  // ω_cmd = √(T/k_f) ∈ [ω_min, ω_max] (linear in ω: the stiff part, with
  // eigenvalue −1/τ).  The law never reads ω (docs/model.md §15).
  e.motors = true;
  e.rotor_thrust = scenario_.vehicle.rotors->thrust_coefficient * x.rotor_speed.array().square();
  const Vec4 wrench = mixer_->wrench(e.rotor_thrust);
  complete(t, x, wrench[0], wrench.tail<3>(), cut, e);
  e.tangent.rotor_speed_dot = (rotor_speed_command(e) - x.rotor_speed) / motor_time_constant_;
}

void ClosedLoop::complete_outputs(double t, const State& x_true, const Mode& mode, Evaluation& e) const {
  if (e.has_outputs) return;
  State buffer;
  const ThrustMode unused;  // what the outputs add does not depend on the thrust mode
  law_->complete_outputs({.t = t,
                          .segment = mode.segment,
                          .x = sensed(x_true, mode.segment, buffer),  // what the law saw (control())
                          .applied = unused,
                          .sign = mode.sign,
                          .attitude_override = override_active(mode.segment),
                          .with_outputs = true,
                          .references = *this,
                          .vehicle = controller_vehicle_,
                          .params = scenario_.controller},
                         e.control);
  e.has_outputs = true;
}

Evaluation ClosedLoop::evaluate_naive(double t, const State& x) const {
  // The paper's Algorithm 4: `if 4 < t < 8 then F = 0`, limits as clips.
  const Saturation& sat = scenario_.vehicle.saturation;
  // Windows are the open intervals start < t < end, read off t directly (a
  // segment count cannot say "not yet passed" at both ends).
  const int segment = schedule_.naive_segment(t);
  auto inside = [t](const std::optional<TimeWindow>& w) { return w && w->start < t && t < w->end; };
  const bool cut = inside(scenario_.thrust_cutoff);
  const bool attitude_override = inside(scenario_.controller.attitude_override);
  ThrustMode applied;
  if (cut) applied = {false, 0.0};
  // No mode: the sign rule's memory and lift keep their initial defaults
  // (h = 1, lift = identity); hysteresis needs located events (the driver
  // refuses it with naive events).
  const QuaternionSign sign;
  ControlOutput ctl = control(t, x, segment, attitude_override, applied, sign, true);
  if (uses_geometric_thrust_axis() && ctl.force_norm < singular_force()) {
    applied.direction_fallback = true;
    ctl = control(t, x, segment, attitude_override, applied, sign, true);
  }
  double thrust = applied.follows_command ? ctl.thrust : applied.value;
  if (!cut) {
    const double clipped = std::clamp(thrust, sat.thrust_min.value_or(-HUGE_VAL),
                                      sat.thrust_max.value_or(HUGE_VAL));
    if (clipped != thrust) {
      // GTC's feed-forward differentiates the applied thrust: recompute.
      applied.follows_command = false;
      applied.value = clipped;
      ctl = control(t, x, segment, attitude_override, applied, sign, true);
      thrust = clipped;
    }
  }
  if (mixer_) {
    // The rotors' clamp inside the field, as the limits above (the law is
    // not re-run: it uses its own commanded f, docs/model.md §15).
    Evaluation e = assemble(t, x, thrust, ctl.torque, cut, ctl);
    const Vec4 request = rotor_request(e);
    e.rotors = true;
    e.rotor_command = mixer_->allocation_inverse() * request;
    e.rotor_mixed = mixer_->mix(request[0], request.tail<3>()).thrust;
    apply_rotor_thrusts(t, x, cut, e);
    return e;
  }
  Vec3 torque = ctl.torque;
  if (sat.torque_max) torque = torque.cwiseMax(-*sat.torque_max).cwiseMin(*sat.torque_max);
  return assemble(t, x, thrust, torque, cut, ctl);
}

}  // namespace quadbench
