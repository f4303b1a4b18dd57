// The event mode (Mode) and its updates: the saturation flags and the
// thrust-axis fallback read from the state, GTC's heading hold and return
// turn, the sign rule's memory h and lift (docs/model.md §10); at the start,
// after a time event and after state events.
#include "sim/closed_loop.hpp"

#include "lie/so3.hpp"

#include <algorithm>
#include <cmath>

namespace quadbench {

Eigen::Quaterniond ClosedLoop::law_target(double t, const State& sensed_x, const Mode& mode,
                                          long* field_evals) const {
  // Rd as the field builds it: the thrust-axis fallback and the held
  // heading of the mode (not its saturation, which Rd does not read).
  ThrustMode applied;
  applied.direction_fallback = mode.thrust_fallback;
  heading_mode(t, mode, applied);
  return law_->sign_rule_target({.t = t,
                                 .segment = mode.segment,
                                 .x = sensed_x,
                                 .applied = applied,
                                 .sign = mode.sign,
                                 .attitude_override = override_active(mode.segment),
                                 .with_outputs = false,
                                 .references = *this,
                                 .vehicle = controller_vehicle_,
                                 .params = scenario_.controller},
                                field_evals);
}

SignedError ClosedLoop::sign_error(double t, const State& x, const Mode& mode, long* field_evals) const {
  State buffer;
  const State& xs = sensed(x, mode.segment, buffer);
  return signed_error(scenario_.controller.sign_mode, mode.sign, law_target(t, xs, mode, field_evals), xs.R);
}

void ClosedLoop::update_sign(double t, const State& x, Mode& mode, long* field_evals) const {
  if (!sign_uses_lift()) return;
  const SignedError se = sign_error(t, x, mode, field_evals);
  // A sampled law (docs/model.md §16) has no chart event: its lift follows
  // the samples, re-anchored at each (qe keeps the side nearest the last
  // sample's, which is continuous as long as qe turns less than 180° a
  // period).
  if (sampled() || se.alignment <= kLiftChartThreshold)
    mode.sign.lift = {se.qe.w(), se.qe.x(), se.qe.y(), se.qe.z()};
  const ControllerParams& c = scenario_.controller;
  if (c.sign_mode == SignMode::hysteresis && mode.sign.h * se.qe.w() <= -c.hysteresis)
    mode.sign.h = se.qe.w() < 0.0 ? -1 : 1;
}

void ClosedLoop::heading_mode(double t, const Mode& mode, ThrustMode& applied) const {
  applied.heading_hold = mode.heading_hold;
  applied.held_heading = Vec3(mode.held_heading[0], mode.held_heading[1], mode.held_heading[2]);
  applied.heading_return = mode.heading_return;
  if (mode.heading_return) {
    const std::array<double, 3> phi = return_twist(t, mode);
    applied.twist = phi[0];
    applied.twist_rate = phi[1];
    applied.twist_accel = phi[2];
  }
}

std::array<double, 3> ClosedLoop::return_twist(double t, const Mode& mode) const {
  // φ = δ (1 − s(τ)), τ = (t − t_r)/T, s = 10τ³ − 15τ⁴ + 6τ⁵ (the smoothstep
  // of the reference profiles): s(0) = 0 so Rd starts at the held one,
  // s(1) = 1 so it ends at Lee's, ṡ = s̈ = 0 at both ends.  τ is clamped to
  // [0, 1] for the ~1e-12 s the heading_returned event's location allows.
  const double T = scenario_.controller.heading_return_seconds;
  const double tau = std::clamp((t - mode.return_start) / T, 0.0, 1.0);
  const double tau2 = tau * tau;
  const double s = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2);
  const double ds = 30.0 * tau2 * (1.0 - 2.0 * tau + tau2) / T;
  const double dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau2) / (T * T);
  const double delta = mode.return_angle;
  return {delta * (1.0 - s), -delta * ds, -delta * dds};
}

void ClosedLoop::enter_heading_hold(double t, const ThrustCommand& c, const State& x, Mode& mode) const {
  // h = the b1 column of the Rd in use just before: Lee's b1d, or during a
  // return turn R_L Z(φ) e1 = cos φ b1_L + sin φ b2_L (controllers.cpp).
  Vec3 b1 = lee_first_axis(c.b3, c.b1c);
  if (mode.heading_return) {
    const double phi = return_twist(t, mode)[0];
    b1 = std::cos(phi) * b1 + std::sin(phi) * c.b3.cross(b1);
  }
  mode.heading_hold = true;
  mode.heading_return = false;
  if (!b1.allFinite()) {
    // b3d exactly along b1c (only reachable at a start or a restart placed
    // right on the singularity): any axis ⊥ b3d keeps Rd defined; take the
    // body x axis projected, which is continuous with the vehicle.
    const Vec3 r1 = x.R.col(0) - x.R.col(0).dot(c.b3) * c.b3;
    b1 = r1.norm() > 0.0 ? Vec3(r1.normalized()) : Vec3(c.b3.unitOrthogonal());
  }
  mode.held_heading = {b1.x(), b1.y(), b1.z()};
}

void ClosedLoop::leave_heading_hold(double t, const ThrustCommand& c, Mode& mode) const {
  // The held Rd's b1 (b2 = b3 × h/|b3 × h|, b1 = b2 × b3) as Lee's rotated
  // by δ about b3: b1_h = cos δ b1_L + sin δ b2_L, b2_L = b3 × b1_L.  The
  // return turn starts at φ = δ, so Rd is continuous at the release.
  const Vec3 h(mode.held_heading[0], mode.held_heading[1], mode.held_heading[2]);
  const Vec3 b1h = lee_first_axis(c.b3, h);
  const Vec3 b1L = lee_first_axis(c.b3, c.b1c);
  const Vec3 b2L = c.b3.cross(b1L);
  mode.heading_hold = false;
  mode.heading_return = true;
  mode.return_start = t;
  mode.return_angle = std::atan2(b1h.dot(b2L), b1h.dot(b1L));
}

Mode ClosedLoop::classify(double t, const State& x, Mode mode, long* field_evals) const {
  mode = classify_limits(t, x, mode, field_evals);
  // A sampled law's sample takes the mixer's decision itself
  // (take_control_sample, docs/model.md §16).
  if (mixer_ && !sampled()) {
    // The law's request does not depend on the mixer's piece (the law sees
    // no rotor): one evaluation in the mode as classified so far.
    if (field_evals) ++*field_evals;
    mode.rotors = mixer_->piece_of(rotor_request(evaluate(t, x, mode)));
  }
  return mode;
}

Mode ClosedLoop::classify_limits(double t, const State& x, Mode mode, long* field_evals) const {
  const Saturation& sat = scenario_.vehicle.saturation;
  // The raw thrust and |A| do not depend on the mode (thrust_command); the
  // torque depends on the applied thrust through GTC's feed-forward, so it
  // is read last, in the mode with the thrust flags already decided.
  if (!law_->has_thrust_command()) {
    if (!sat.any()) return mode;
    if (field_evals) ++*field_evals;  // the law's thrust is a whole evaluation
  }
  ThrustCommand command = thrust_command(t, x, mode);
  if (uses_geometric_thrust_axis()) {
    const bool fallback = command.force_norm < singular_force();
    if (fallback != mode.thrust_fallback) {
      mode.thrust_fallback = fallback;
      command = thrust_command(t, x, mode);  // b3d, hence the heading margin, follow it
    }
  }
  if (uses_geometric_thrust_axis() && scenario_.controller.heading_singularity == HeadingSingularity::hold) {
    // Hysteresis: enter below the margin, leave above the release margin;
    // the return turn ends after heading_return_seconds.
    const ControllerParams& k = scenario_.controller;
    if (mode.heading_return && t - mode.return_start >= k.heading_return_seconds) mode.heading_return = false;
    if (!mode.heading_hold && command.heading_margin < k.heading_margin) {
      enter_heading_hold(t, command, x, mode);
    } else if (mode.heading_hold && command.heading_margin > k.heading_release_margin) {
      leave_heading_hold(t, command, mode);
    }
  }
  if (!sat.any()) return mode;
  const double f = command.thrust;
  mode.thrust_saturation = 0;
  if (sat.thrust_min && f < *sat.thrust_min) mode.thrust_saturation = -1;
  if (sat.thrust_max && f > *sat.thrust_max) mode.thrust_saturation = +1;
  if (sat.torque_max) {
    Mode thrust_only = mode;
    thrust_only.torque_saturation = {0, 0, 0};
    if (field_evals) ++*field_evals;
    const Vec3 M = evaluate_law(t, x, thrust_only, /*with_outputs=*/true).control.torque;
    for (int i = 0; i < 3; ++i) {
      const double limit = (*sat.torque_max)[i];
      mode.torque_saturation[i] = M[i] > limit ? 1 : (M[i] < -limit ? -1 : 0);
    }
  }
  return mode;
}

Mode ClosedLoop::initial_mode(double t0, const State& x, long* field_evals) const {
  Mode mode;
  // Breakpoints at t0 count as passed: the run lives in t > t0.
  mode.segment = static_cast<int>(
      std::upper_bound(schedule_.times().begin(), schedule_.times().end(), t0) -
      schedule_.times().begin());
  mode = classify(t0, x, mode, field_evals);
  if (sign_uses_lift()) {
    // The lift starts at qe(0) itself, in the sign of the file's quaternion
    // when it gave one (q and −q: the same R, opposite h0); h0 = sgn(η(0))
    // (docs/model.md §10, sgn 0 := +1).
    State buffer;
    const State& xs = sensed(x, mode.segment, buffer);
    Eigen::Quaterniond qe = raw_error_quaternion(law_target(t0, xs, mode, field_evals), xs.R);
    if (const auto& given = scenario_.initial.attitude_quaternion) {
      Eigen::Quaterniond q = lie::quat_from_matrix(xs.R);
      if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // raw_error_quaternion's hemisphere
      const double agree = q.w() * (*given)[0] + q.x() * (*given)[1] + q.y() * (*given)[2] + q.z() * (*given)[3];
      if (agree < 0.0) qe.coeffs() = -qe.coeffs();
    }
    mode.sign.lift = {qe.w(), qe.x(), qe.y(), qe.z()};
    mode.sign.h = qe.w() < 0.0 ? -1 : 1;
  }
  if (sampled()) take_control_sample(t0, x, mode, field_evals);  // the first sample: the start
  return mode;
}

Mode ClosedLoop::after_time_event(double t, const State& x, const Mode& mode,
                                  long* field_evals) const {
  Mode next = mode;
  next.segment = mode.segment + 1;
  if (sampled()) {
    // docs/model.md §16: the law's decisions and its output change at its
    // samples only; another time event moves the segment (the reference,
    // the windows, the sensor's sample), which the next sample reads.
    if (!is_control_sample(mode.segment)) return next;
  }
  next = classify(t, x, next, field_evals);
  update_sign(t, x, next, field_evals);
  if (sampled()) take_control_sample(t, x, next, field_evals);
  return next;
}

const StateEventInfo* ClosedLoop::sampled_terminal(const Mode& mode) const {
  if (sampled_terminal_.empty() || !mode.held.active) return nullptr;
  return mode.held.heading_margin < scenario_.controller.heading_margin ? &sampled_terminal_.front() : nullptr;
}

Mode ClosedLoop::after_state_events(double t, const State& x, const Mode& mode, const int* fired,
                                    long* field_evals) const {
  // Re-read every limit from the state, then let the events that fired
  // decide their own variable by crossing direction: at the root the raw
  // command equals the limit, where a comparison cannot decide.
  Mode next = classify(t, x, mode, field_evals);
  int rotor_fired = -1;
  for (std::size_t i = 0; i < state_events_.size(); ++i) {
    if (fired[i] == 0) continue;
    const StateEventInfo& ev = state_events_[i];
    switch (ev.kind) {
      case StateEventInfo::Kind::thrust_min:
        next.thrust_saturation = fired[i] < 0 ? -1 : 0;
        break;
      case StateEventInfo::Kind::thrust_max:
        next.thrust_saturation = fired[i] > 0 ? +1 : 0;
        break;
      case StateEventInfo::Kind::torque_upper:
        next.torque_saturation[ev.axis] = fired[i] > 0 ? +1 : 0;
        break;
      case StateEventInfo::Kind::torque_lower:
        next.torque_saturation[ev.axis] = fired[i] < 0 ? -1 : 0;
        break;
      case StateEventInfo::Kind::thrust_singular:
        next.thrust_fallback = fired[i] < 0;
        break;
      case StateEventInfo::Kind::heading_singular:
        // Falling into the singularity: hold Lee's b1d there (hold policy;
        // under `fail` the driver ends the run before this mode is used).
        // (classify above has entered it when the root is inside the margin).
        if (fired[i] < 0 && !next.heading_hold) enter_heading_hold(t, thrust_command(t, x, next), x, next);
        break;
      case StateEventInfo::Kind::heading_release:
        if (fired[i] > 0 && next.heading_hold) leave_heading_hold(t, thrust_command(t, x, next), next);
        break;
      case StateEventInfo::Kind::heading_returned:
        if (fired[i] > 0) next.heading_return = false;
        break;
      case StateEventInfo::Kind::rotor_saturation:
        // At the root the comparison cannot decide: the piece past the
        // margin that fired (the first, when several did) replaces the one
        // classify read.
        if (rotor_fired < 0) rotor_fired = static_cast<int>(i);
        break;
      case StateEventInfo::Kind::hysteresis_jump:
      case StateEventInfo::Kind::lift_chart: {
        // At the root the comparison cannot decide: the event that fired
        // does.  The chart takes the lifted qe as its new reference (the
        // field does not change); the jump sets h⁺ = sgn(η) (docs/model.md §10).
        const SignedError se = sign_error(t, x, next, field_evals);
        if (ev.kind == StateEventInfo::Kind::lift_chart) {
          next.sign.lift = {se.qe.w(), se.qe.x(), se.qe.y(), se.qe.z()};
        } else {
          next.sign.h = se.qe.w() < 0.0 ? -1 : 1;
        }
        break;
      }
    }
  }
  if (rotor_fired >= 0) {
    if (field_evals) ++*field_evals;
    next.rotors = mixer_->piece_across(mode.rotors, rotor_request(evaluate(t, x, next)),
                                       state_events_[static_cast<std::size_t>(rotor_fired)].axis);
  }
  // Another event can move qe discontinuously (GTC's Rd when the thrust axis
  // falls back or returns): re-anchor the lift and take a jump that is due,
  // as after a time event.  After a sign event of its own this changes
  // nothing (⟨qe, lift⟩ = 1, h·η = |η| > −δ).
  update_sign(t, x, next, field_evals);
  return next;
}

}  // namespace quadbench
