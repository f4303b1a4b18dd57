// The state-event functions g(t, x) of docs/model.md §4: thrust and torque
// limits, the thrust-axis fallback and the heading events (the laws that
// own the thrust axis), the lift chart and the hysteresis jump (the laws
// that own the sign rule).  Each is O(1) near its root and changes sign
// where its event fires.
#include "sim/closed_loop.hpp"

#include <algorithm>

namespace quadbench {

bool ClosedLoop::hysteresis_jump_fired(const int* fired) const {
  for (std::size_t i = 0; i < state_events_.size(); ++i)
    if (fired[i] != 0 && state_events_[i].kind == StateEventInfo::Kind::hysteresis_jump) return true;
  return false;
}

ThrustCommand ClosedLoop::thrust_command(double t, const State& x_true, const Mode& mode) const {
  const int segment = mode.segment;
  if (!law_->has_thrust_command()) {  // the raw command of the whole law (callers count it)
    ThrustCommand c;
    c.thrust = control(t, x_true, segment, override_active(segment), ThrustMode{}, mode.sign, true).thrust;
    return c;
  }
  State buffer;
  ThrustMode applied;
  applied.direction_fallback = mode.thrust_fallback;
  return law_->thrust_command({.t = t,
                               .segment = segment,
                               .x = sensed(x_true, segment, buffer),  // what the controller sees
                               .applied = applied,
                               .sign = mode.sign,
                               .attitude_override = override_active(segment),
                               .with_outputs = false,
                               .references = *this,
                               .vehicle = controller_vehicle_,  // the law's model, as in the field
                               .params = scenario_.controller});
}

void ClosedLoop::thrust_event_values(double t, const ThrustCommand& c, const Mode& mode, double* g) const {
  const ControllerParams& k = scenario_.controller;
  const Saturation& sat = scenario_.vehicle.saturation;
  // Scaled to O(1): thrust by the hover thrust m·g (or m).
  const double thrust_scale =
      1.0 / (scenario_.vehicle.mass * std::max(scenario_.vehicle.gravity, 1.0));
  for (std::size_t i = 0; i < state_events_.size(); ++i) {
    switch (state_events_[i].kind) {
      case StateEventInfo::Kind::thrust_min:
        g[i] = (c.thrust - *sat.thrust_min) * thrust_scale;
        break;
      case StateEventInfo::Kind::thrust_max:
        g[i] = (c.thrust - *sat.thrust_max) * thrust_scale;
        break;
      case StateEventInfo::Kind::thrust_singular:
        // |A|/A_min − 1: O(1) near the root, positive in normal flight.
        g[i] = c.force_norm / singular_force() - 1.0;
        break;
      // |b3d × b1c| − ε: already O(1) (a sine).  Each heading event is
      // watched only in its own mode and reads a constant on the side it
      // crossed to in the other, so a switch never flips its sign.
      case StateEventInfo::Kind::heading_singular:
        g[i] = mode.heading_hold ? -1.0 : c.heading_margin - k.heading_margin;
        break;
      case StateEventInfo::Kind::heading_release:
        g[i] = mode.heading_hold ? c.heading_margin - k.heading_release_margin : 1.0;
        break;
      case StateEventInfo::Kind::heading_returned:  // τ − 1 of the return turn
        g[i] = mode.heading_return ? (t - mode.return_start) / k.heading_return_seconds - 1.0 : 1.0;
        break;
      default:
        break;
    }
  }
}

void ClosedLoop::state_event_functions(double t, const Evaluation& e, const Mode& mode, double* g) const {
  if (state_events_.empty()) return;
  const Saturation& sat = scenario_.vehicle.saturation;
  ThrustCommand c;
  c.thrust = e.control.thrust;
  c.force_norm = e.control.force_norm;
  c.heading_margin = e.control.heading_margin;
  thrust_event_values(t, c, mode, g);
  for (std::size_t i = 0; i < state_events_.size(); ++i) {
    const StateEventInfo& ev = state_events_[i];
    if (ev.kind == StateEventInfo::Kind::torque_upper)
      g[i] = e.control.torque[ev.axis] / (*sat.torque_max)[ev.axis] - 1.0;
    if (ev.kind == StateEventInfo::Kind::torque_lower)
      g[i] = e.control.torque[ev.axis] / (*sat.torque_max)[ev.axis] + 1.0;
  }
  sign_event_values(e.control.qe, e.control.qe_sign, e.control.lift_alignment, g);
  if (mixer_) {
    double margins[kMixerMargins];
    mixer_->margins(mode.rotors, rotor_request(e), margins);
    for (std::size_t i = 0; i < state_events_.size(); ++i)
      if (state_events_[i].kind == StateEventInfo::Kind::rotor_saturation) g[i] = margins[state_events_[i].axis];
  }
}

void ClosedLoop::sign_event_values(const Eigen::Quaterniond& qe, double s, double alignment, double* g) const {
  for (std::size_t i = 0; i < state_events_.size(); ++i) {
    // docs/model.md §10: g = h·η + δ (O(1), falling into the jump set) and the
    // chart's ⟨qe, lift⟩ − ½.
    if (state_events_[i].kind == StateEventInfo::Kind::hysteresis_jump)
      g[i] = s * qe.w() + scenario_.controller.hysteresis;
    if (state_events_[i].kind == StateEventInfo::Kind::lift_chart) g[i] = alignment - kLiftChartThreshold;
  }
}

void ClosedLoop::state_event_functions(double t, const State& x, const Mode& mode, double* g,
                                       long* field_evals) const {
  if (state_events_.empty()) return;
  if (events_need_field_) {
    if (field_evals) ++*field_evals;
    state_event_functions(t, evaluate(t, x, mode), mode, g);
    return;
  }
  thrust_event_values(t, thrust_command(t, x, mode), mode, g);
  if (sign_uses_lift()) {
    const SignedError se = sign_error(t, x, mode, field_evals);
    sign_event_values(se.qe, se.s, se.alignment, g);
  }
}

}  // namespace quadbench
