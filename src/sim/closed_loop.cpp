// ClosedLoop's construction and what it reads from the scenario: the
// schedule of time events (reference breakpoints, the cut-off and override
// windows, sensor samples) and their names, the list of state events the
// law's declarations call for, the compiled references, and the sensed
// state.  The field is in closed_loop_field.cpp, the event functions in
// closed_loop_events.cpp, the mode updates in closed_loop_modes.cpp.
#include "sim/closed_loop.hpp"

#include "control/registry.hpp"
#include "io/format.hpp"
#include "lie/so3.hpp"
#include "random/counter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace quadbench {

namespace {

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
  // controller.rate (docs/model.md §16): every sample k/rate inside
  // (0, t_final) is a time event; the sample at the start is taken by
  // initial_mode.
  std::vector<double> control_times;
  if (scenario_.controller.rate) {
    for (long k = 1;; ++k) {
      const double tk = static_cast<double>(k) / *scenario_.controller.rate;
      if (!(tk < scenario_.simulation.t_final)) break;
      control_times.push_back(tk);
      times.push_back(tk);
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

  if (!control_times.empty()) {
    control_sample_.assign(static_cast<std::size_t>(schedule_.size()), 0);
    for (double tk : control_times) {
      const auto index = static_cast<std::size_t>(schedule_.index_of(tk));
      control_sample_[index] = 1;
      append_name(breakpoint_names_[index], kControlSampleName);
    }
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

  if (scenario_.environment)
    for (std::size_t i = 0; i < 3; ++i)
      for (const GustTerm& g : scenario_.environment->gust[i])
        gust_[i].push_back({g.amplitude, 2.0 * std::numbers::pi * g.frequency_hz, g.phase});

  inertia_inverse_ = scenario_.vehicle.inertia.inverse();
  inertia_lu_.compute(scenario_.vehicle.inertia);
  inertia_diagonal_ = scenario_.vehicle.inertia.isDiagonal(0.0);
  controller_vehicle_ = scenario_.vehicle;
  if (scenario_.controller.nominal_mass) controller_vehicle_.mass = *scenario_.controller.nominal_mass;
  if (scenario_.controller.nominal_inertia) controller_vehicle_.inertia = *scenario_.controller.nominal_inertia;

  const Saturation& sat = scenario_.vehicle.saturation;
  using K = StateEventInfo::Kind;
  if (scenario_.vehicle.rotors) {
    mixer_.emplace(*scenario_.vehicle.rotors);
    motor_time_constant_ = scenario_.vehicle.rotors->time_constant;
  }
  if (sampled()) {
    // docs/model.md §16: every state event below exists to switch one of the
    // law's decisions or the mixer's piece, which a sampled law takes at its
    // samples (after_time_event) — none is located between them.  The heading
    // singularity's `fail` ends the run at the sample that finds it.
    if (uses_geometric_thrust_axis() && scenario_.controller.heading_singularity == HeadingSingularity::fail)
      sampled_terminal_.push_back(
          {K::heading_singular, 0, "heading_singular", true,
           "at a control sample the desired thrust axis b3d was within controller.heading_margin = " +
               format_number(scenario_.controller.heading_margin) +
               " of the heading axis b1c (|b3d x b1c| below it): Lee's desired attitude (docs/model.md section "
               "3.1) is undefined there; controller.heading_singularity = \"fail\""});
    return;
  }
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
  // [vehicle.rotors] (docs/model.md §15): the margins of the mixer's piece,
  // every one a located rotor_saturation event; they read the law's torque,
  // hence the whole field.  (A sampled law's mixer decides at its samples:
  // none of them is declared above.)
  if (mixer_) {
    for (int slot = 0; slot < mixer_->margin_count(); ++slot)
      state_events_.push_back({K::rotor_saturation, slot, kRotorSaturationName});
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
  // docs/model.md §15: the rotor speeds start where initial.rotor_speeds
  // puts them, by default at hover, T_i = m g / 4, within [ω_min, ω_max].
  if (has_motors()) {
    if (scenario_.initial.rotor_speeds) {
      const auto& w0 = *scenario_.initial.rotor_speeds;
      x.rotor_speed = Vec4(w0[0], w0[1], w0[2], w0[3]);
    } else {
      x.rotor_speed.setConstant(hover_rotor_speed(scenario_.vehicle));
    }
  }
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

}  // namespace quadbench
