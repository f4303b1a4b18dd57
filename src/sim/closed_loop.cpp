#include "sim/closed_loop.hpp"

#include "control/registry.hpp"
#include "io/format.hpp"
#include "lie/so3.hpp"
#include "random/counter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace quadbench {
namespace {

const Vec3 e3 = Vec3::UnitZ();

void append_name(std::string& names, const std::string& name) {
  if (!names.empty()) names += '+';
  names += name;
}

}  // namespace

ClosedLoop::ClosedLoop(const Scenario& scenario) : ClosedLoop(scenario, nullptr) {}

ClosedLoop::ClosedLoop(const Scenario& scenario, std::shared_ptr<const Controller> controller)
    : scenario_(scenario), custom_(std::move(controller)) {
  if (custom_) {
    law_ = law_from_controller(custom_);
    law_info_ = controller_law_info(scenario_);
  } else {
    law_info_ = controller_info(scenario_.controller.type);
    law_ = law_info_.make(scenario_);
  }
  law_info_.make = nullptr;  // built: the copy keeps the facts only
  if (law_info_.thrust_axis && !law_->has_thrust_command())
    throw std::invalid_argument("controller type \"" + law_info_.name +
                                "\" owns the thrust-axis events but has no thrust command (control/law.hpp)");
  const char* axis_names[3] = {"x", "y", "z"};
  const char* angle_names[3] = {"roll", "pitch", "yaw"};
  const auto& pos = scenario_.position_reference;
  const auto& att = scenario_.attitude_reference;
  const ScalarProfile* angle_profiles[3] = {&att.roll, &att.pitch, &att.yaw};

  std::vector<double> times;
  for (const auto& p : pos.axis) collect_breakpoints(p, times);
  collect_breakpoints(pos.yaw, times);
  for (const auto* p : angle_profiles) collect_breakpoints(*p, times);
  if (scenario_.thrust_cutoff) {
    times.push_back(scenario_.thrust_cutoff->start);
    times.push_back(scenario_.thrust_cutoff->end);
  }
  if (scenario_.controller.attitude_override) {
    times.push_back(scenario_.controller.attitude_override->start);
    times.push_back(scenario_.controller.attitude_override->end);
  }
  // [sensor]: every sample instant k/rate inside (0, t_final) is a time
  // event (the measurement is constant in between).
  std::vector<double> sample_times;
  if (scenario_.sensor) {
    for (long k = 1;; ++k) {
      const double ts = static_cast<double>(k) / scenario_.sensor->sample_rate;
      if (!(ts < scenario_.simulation.t_final)) break;
      sample_times.push_back(ts);
      times.push_back(ts);
    }
  }
  schedule_ = Schedule(std::move(times));

  for (int i = 0; i < 3; ++i) {
    position_[i] = CompiledProfile(pos.axis[i], schedule_);
    attitude_[i] = CompiledProfile(*angle_profiles[i], schedule_);
  }
  heading_ = CompiledProfile(pos.yaw, schedule_);

  // Names of the time events, for summaries and plots.
  breakpoint_names_.assign(schedule_.size(), "");
  auto name_profile = [&](const ScalarProfile& p, const std::string& label) {
    for (const auto& term : p.terms) {
      if (term.kind == ProfileTerm::Kind::sine || term.kind == ProfileTerm::Kind::cosine) continue;
      append_name(breakpoint_names_[schedule_.index_of(term.start)], "reference_" + label);
      if (term.kind == ProfileTerm::Kind::ramp || term.kind == ProfileTerm::Kind::smoothstep)
        append_name(breakpoint_names_[schedule_.index_of(term.end)], "reference_" + label + "_end");
    }
  };
  for (int i = 0; i < 3; ++i) {
    name_profile(pos.axis[i], axis_names[i]);
    name_profile(*angle_profiles[i], angle_names[i]);
  }
  name_profile(pos.yaw, "heading");
  if (scenario_.thrust_cutoff) {
    cutoff_start_ = schedule_.index_of(scenario_.thrust_cutoff->start);
    cutoff_end_ = schedule_.index_of(scenario_.thrust_cutoff->end);
    append_name(breakpoint_names_[cutoff_start_], "thrust_off");
    append_name(breakpoint_names_[cutoff_end_], "thrust_on");
  }
  if (scenario_.controller.attitude_override) {
    override_start_ = schedule_.index_of(scenario_.controller.attitude_override->start);
    override_end_ = schedule_.index_of(scenario_.controller.attitude_override->end);
    append_name(breakpoint_names_[override_start_], "attitude_override_start");
    append_name(breakpoint_names_[override_end_], "attitude_override_end");
  }

  if (scenario_.sensor) {
    // The noise of sample k is a pure function of (seed, k) (docs/model.md §14's
    // generator): n = σ·(N, N, N) from draws 0–5, rotation exp(n^).
    const Sensor& sensor = *scenario_.sensor;
    const double sigma = sensor.attitude_noise_deg * std::numbers::pi / 180.0;
    auto noise = [&](long k) {
      const SampleStream stream(sensor.seed, static_cast<std::uint64_t>(k));
      const Vec3 n(stream.normal(0), stream.normal(2), stream.normal(4));
      return lie::exp(sigma * n);
    };
    std::vector<long> sample_at(schedule_.size(), -1);
    for (std::size_t k = 0; k < sample_times.size(); ++k) {
      const int index = schedule_.index_of(sample_times[k]);
      sample_at[static_cast<std::size_t>(index)] = static_cast<long>(k + 1);
      append_name(breakpoint_names_[static_cast<std::size_t>(index)], "sensor_sample");
    }
    // Segment s lies after breakpoints 0 … s−1: the last sample among them.
    sensor_noise_.reserve(schedule_.size() + 1);
    long current = 0;
    Mat3 held = noise(0);
    sensor_noise_.push_back(held);
    for (std::size_t i = 0; i < static_cast<std::size_t>(schedule_.size()); ++i) {
      if (sample_at[i] >= 0 && sample_at[i] != current) {
        current = sample_at[i];
        held = noise(current);
      }
      sensor_noise_.push_back(held);
    }
  }

  inertia_inverse_ = scenario_.vehicle.inertia.inverse();
  inertia_lu_.compute(scenario_.vehicle.inertia);
  inertia_diagonal_ = scenario_.vehicle.inertia.isDiagonal(0.0);
  controller_vehicle_ = scenario_.vehicle;
  if (scenario_.controller.nominal_mass) controller_vehicle_.mass = *scenario_.controller.nominal_mass;
  if (scenario_.controller.nominal_inertia) controller_vehicle_.inertia = *scenario_.controller.nominal_inertia;

  const Saturation& sat = scenario_.vehicle.saturation;
  using K = StateEventInfo::Kind;
  if (uses_geometric_thrust_axis()) {
    state_events_.push_back({K::thrust_singular, 0, "thrust_singular"});
    // GTC's heading singularity (docs/model.md §3.1, issue 14): |b3d × b1c| falls
    // to controller.heading_margin.  `fail` ends the run there; `hold`
    // holds b1d until the margin exceeds heading_release_margin (a second
    // located event: hysteresis, so the two cannot chatter).
    const ControllerParams& c = scenario_.controller;
    if (c.heading_singularity == HeadingSingularity::fail) {
      state_events_.push_back(
          {K::heading_singular, 0, "heading_singular", true,
           "the desired thrust axis b3d became parallel to the heading axis b1c (|b3d x b1c| = "
           "controller.heading_margin = " + format_number(c.heading_margin) +
               "): Lee's desired attitude (docs/model.md section 3.1) is undefined there and its feed-forward grows like "
               "1/|b3d x b1c|; controller.heading_singularity = \"fail\""});
    } else {
      // hold: the held heading, the release, then the end of the turn back
      // to Lee's heading (ClosedLoop::return_twist).
      state_events_.push_back({K::heading_singular, 0, "heading_singular"});
      state_events_.push_back({K::heading_release, 0, "heading_release"});
      state_events_.push_back({K::heading_returned, 0, "heading_returned"});
    }
  }
  if (sat.thrust_min) state_events_.push_back({K::thrust_min, 0, "thrust_min"});
  if (sat.thrust_max) state_events_.push_back({K::thrust_max, 0, "thrust_max"});
  if (sat.torque_max) {
    for (int i = 0; i < 3; ++i) {
      state_events_.push_back({K::torque_upper, i, std::string("torque_") + axis_names[i] + "_max"});
      state_events_.push_back({K::torque_lower, i, std::string("torque_") + axis_names[i] + "_min"});
    }
    events_need_field_ = true;
  }
  // A law without a thrust command has its thrust only from the whole
  // law: its thrust events cost (and count) a field evaluation.
  if (!law_->has_thrust_command() && (sat.thrust_min || sat.thrust_max)) events_need_field_ = true;
  // docs/model.md §10: the lift's chart event (none, hysteresis) and the jump.
  if (sign_uses_lift()) state_events_.push_back({K::lift_chart, 0, "lift_chart"});
  if (uses_sign_rule() && scenario_.controller.sign_mode == SignMode::hysteresis)
    state_events_.push_back({K::hysteresis_jump, 0, kHysteresisJumpName});
}

bool ClosedLoop::hysteresis_jump_fired(const int* fired) const {
  for (std::size_t i = 0; i < state_events_.size(); ++i)
    if (fired[i] != 0 && state_events_[i].kind == StateEventInfo::Kind::hysteresis_jump) return true;
  return false;
}

// The sign rule's and the thrust axis's events belong to the laws that
// declare them (ControlLawInfo).
bool ClosedLoop::uses_sign_rule() const { return law_info_.sign_rule; }

bool ClosedLoop::sign_uses_lift() const {
  return uses_sign_rule() && scenario_.controller.sign_mode != SignMode::memoryless;
}

const State& ClosedLoop::sensed(const State& x, int segment, State& buffer) const {
  if (sensor_noise_.empty()) return x;
  buffer = x;
  buffer.R = x.R * sensor_noise_[static_cast<std::size_t>(segment)];
  return buffer;
}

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
  if (se.alignment <= kLiftChartThreshold) mode.sign.lift = {se.qe.w(), se.qe.x(), se.qe.y(), se.qe.z()};
  const ControllerParams& c = scenario_.controller;
  if (c.sign_mode == SignMode::hysteresis && mode.sign.h * se.qe.w() <= -c.hysteresis)
    mode.sign.h = se.qe.w() < 0.0 ? -1 : 1;
}

bool ClosedLoop::uses_geometric_thrust_axis() const {
  return law_info_.thrust_axis && scenario_.model == Model::full;
}

double ClosedLoop::singular_force() const {
  return kThrustSingularFraction * scenario_.vehicle.mass * std::max(scenario_.vehicle.gravity, 1.0);
}

State ClosedLoop::initial_state() const {
  State x;
  x.p = scenario_.initial.position;
  x.v = scenario_.initial.velocity;
  x.R = scenario_.initial.attitude;
  x.w = scenario_.initial.angular_velocity;
  return x;
}

bool ClosedLoop::window_active(int segment, int start_index, int end_index) const {
  // Open window start < t < end: active after passing `start`, until `end`.
  return start_index >= 0 && segment > start_index && segment <= end_index;
}
bool ClosedLoop::thrust_cut(int segment) const {
  return window_active(segment, cutoff_start_, cutoff_end_);
}
bool ClosedLoop::override_active(int segment) const {
  return window_active(segment, override_start_, override_end_);
}

PositionTarget ClosedLoop::position_target(double t, int segment) const {
  PositionTarget ref;
  TrigMemo trig;  // the axes' sine and cosine terms at one t
  for (int i = 0; i < 3; ++i) {
    const Jet j = position_[i].evaluate(t, segment, trig);
    for (int k = 0; k < 5; ++k) ref.x[k][i] = j.d[k];
  }
  ref.heading = heading_.evaluate(t, segment, trig);
  return ref;
}

AttitudeTarget ClosedLoop::attitude_target(double t, int segment, bool need_matrix) const {
  TrigMemo trig;  // the angles' sine and cosine terms at one t
  const Jet roll = attitude_[0].evaluate(t, segment, trig);
  const Jet pitch = attitude_[1].evaluate(t, segment, trig);
  return attitude_from_euler(roll, pitch, attitude_[2].evaluate(t, segment, trig), need_matrix);
}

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

Evaluation ClosedLoop::assemble(const State& x, double thrust, const Vec3& torque, bool cut,
                                const ControlOutput& ctl) const {
  Evaluation e{.tangent = {},
               .thrust = 0.0,
               .torque = Vec3::Zero(),
               .thrust_cut = false,
               .has_outputs = true,
               .control = ctl};
  complete(x, thrust, torque, cut, e);
  return e;
}

void ClosedLoop::complete(const State& x, double thrust, const Vec3& torque, bool cut, Evaluation& e) const {
  e.thrust = thrust;
  e.torque = torque;
  e.thrust_cut = cut;
  const Vehicle& vehicle = scenario_.vehicle;
  if (scenario_.model == Model::full) {
    // docs/model.md §2: ṗ = v,  m v̇ = −m g e3 + f R e3.
    e.tangent.p_dot = x.v;
    e.tangent.v_dot = -vehicle.gravity * e3 + (thrust / vehicle.mass) * x.R.col(2);
  } else {
    e.thrust = 0.0;  // attitude-only: p and v are not integrated
  }
  // Ṙ = R Ω^,  J Ω̇ = M − Ω × JΩ.
  e.tangent.omega = x.w;
  e.tangent.w_dot = inertia_inverse_ * (torque - x.w.cross(vehicle.inertia * x.w));
}

Evaluation ClosedLoop::evaluate(double t, const State& x, const Mode& mode, bool with_outputs) const {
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
  const double thrust = applied.follows_command ? e.control.thrust : applied.value;
  Vec3 torque = e.control.torque;
  if (sat.torque_max) {
    for (int i = 0; i < 3; ++i) {
      if (mode.torque_saturation[i] > 0) torque[i] = (*sat.torque_max)[i];
      if (mode.torque_saturation[i] < 0) torque[i] = -(*sat.torque_max)[i];
    }
  }
  complete(x, thrust, torque, cut, e);
  return e;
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
  Vec3 torque = ctl.torque;
  if (sat.torque_max) torque = torque.cwiseMax(-*sat.torque_max).cwiseMin(*sat.torque_max);
  return assemble(x, thrust, torque, cut, ctl);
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
                               .vehicle = scenario_.vehicle,
                               .params = scenario_.controller});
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

Mode ClosedLoop::classify(double t, const State& x, Mode mode, long* field_evals) const {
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
    const Vec3 M = evaluate(t, x, thrust_only).control.torque;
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
  return mode;
}

Mode ClosedLoop::after_time_event(double t, const State& x, const Mode& mode,
                                  long* field_evals) const {
  Mode next = mode;
  next.segment = mode.segment + 1;
  next = classify(t, x, next, field_evals);
  update_sign(t, x, next, field_evals);
  return next;
}

Mode ClosedLoop::after_state_events(double t, const State& x, const Mode& mode, const int* fired,
                                    long* field_evals) const {
  // Re-read every limit from the state, then let the events that fired
  // decide their own variable by crossing direction: at the root the raw
  // command equals the limit, where a comparison cannot decide.
  Mode next = classify(t, x, mode, field_evals);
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
  // Another event can move qe discontinuously (GTC's Rd when the thrust axis
  // falls back or returns): re-anchor the lift and take a jump that is due,
  // as after a time event.  After a sign event of its own this changes
  // nothing (⟨qe, lift⟩ = 1, h·η = |η| > −δ).
  update_sign(t, x, next, field_evals);
  return next;
}

}  // namespace quadbench
