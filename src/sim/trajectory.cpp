#include "sim/run.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadbench {

RunSettings RunSettings::from(const SimulationSettings& s) {
  RunSettings r;
  r.t0 = 0.0;
  r.t_final = s.t_final;
  r.output_step = s.output_step;
  r.rtol = s.rtol;
  r.atol = s.atol;
  r.dt = s.dt;
  r.events = s.events;
  r.project = s.project;
  r.max_steps = s.max_steps;
  r.max_wall_seconds = s.max_wall_seconds;
  return r;
}

Counters& Counters::operator+=(const Counters& o) {
  steps += o.steps;
  rhs_evals += o.rhs_evals;
  event_field_evals += o.event_field_evals;
  dense_output_evals += o.dense_output_evals;
  output_evals += o.output_evals;
  field_evals_total += o.field_evals_total;
  exponentials += o.exponentials;
  event_iterations += o.event_iterations;
  event_evals += o.event_evals;
  rejected_steps += o.rejected_steps;
  newton_iterations += o.newton_iterations;
  error_test_failures += o.error_test_failures;
  nonlinear_conv_failures += o.nonlinear_conv_failures;
  jacobian_evals += o.jacobian_evals;
  rhs_evals_jacobian += o.rhs_evals_jacobian;
  projections += o.projections;
  thrust_singular += o.thrust_singular;
  heading_hold += o.heading_hold;
  return *this;
}

const char* status_name(RunStatus status) {
  switch (status) {
    case RunStatus::completed: return "completed";
    case RunStatus::failed: return "failed";
    case RunStatus::interrupted: return "interrupted";
  }
  return "failed";
}

bool close_in_time(double a, double b) {
  return std::abs(a - b) <= 1e-12 * std::max(1.0, std::max(std::abs(a), std::abs(b)));
}

OutputGrid::OutputGrid(double t0, double t_final, double output_step)
    : t0_(t0), t_final_(t_final), step_(output_step) {
  // t0 + k·h computed directly (no accumulated sums), so every method and
  // every rerun sees bit-identical output times; points within 1e-12 of
  // t_final are t_final itself.
  const double limit = t_final - 1e-12 * std::max(1.0, std::abs(t_final));
  const double count = output_row_count(t0, t_final, output_step) - 1.0;
  // A count past 2^53 has no exact integer (and past 2^63 no long): refuse
  // it rather than overflow (the loader caps rows long before this).
  if (!(count >= 0.0 && count < 9.0e15))
    throw std::invalid_argument("output grid: (t_final − t0)/output_step is not a usable row count");
  long n = static_cast<long>(count) + 1;
  while (n > 0 && t0 + static_cast<double>(n - 1) * output_step >= limit) --n;
  interior_ = n;
}

std::vector<double> output_grid(double t0, double t_final, double output_step) {
  const OutputGrid g(t0, t_final, output_step);
  std::vector<double> grid;
  grid.reserve(static_cast<std::size_t>(g.size()));
  for (long k = 0; k < g.size(); ++k) grid.push_back(g[k]);
  return grid;
}

namespace {

void copy_rotors(const Evaluation& e, Sample& s) {
  if (!e.rotors) return;
  s.rotors = true;
  s.motors = e.motors;
  s.rotor_thrust = e.rotor_thrust;
  s.rotor_mixed = e.rotor_mixed;
  s.rotor_command = e.rotor_command;
  s.request = ClosedLoop::rotor_request(e);
}

}  // namespace

Sample make_sample(const ClosedLoop& loop, double t, const State& x, const Mode& mode,
                   EventHandling events) {
  Sample s;
  s.t = t;
  s.x = x;
  auto desired = [&s, &x](const Evaluation& e) {
    s.xd = x.p - e.control.ex;
    s.vd = x.v - e.control.ev;
    s.qd = e.control.desired.q;
    s.qe = e.control.qe;
    s.sign = e.control.qe_sign;
    s.wd = e.control.desired.omega;
    s.heading_margin = e.control.heading_margin;
  };
  if (events == EventHandling::naive) {
    const Evaluation e = loop.evaluate_naive(t, x);
    desired(e);
    s.mode.segment = loop.schedule().naive_segment(t);
    const auto code = [](double applied, double raw) { return applied > raw ? -1 : (applied < raw ? 1 : 0); };
    s.mode.thrust_saturation = e.thrust_cut ? 0 : code(e.thrust, e.control.thrust);
    for (int i = 0; i < 3; ++i) s.mode.torque_saturation[i] = code(e.torque[i], e.control.torque[i]);
    s.mode.thrust_fallback = (e.control.conditions & condition_thrust_singular) != 0;
    s.thrust = e.thrust;
    s.torque = e.torque;
    s.thrust_cut = e.thrust_cut;
    copy_rotors(e, s);
  } else {
    return make_sample(t, x, mode, loop.evaluate(t, x, mode));
  }
  return s;
}

void RotorTotals::add(double t_row, const std::array<int, 4>& at_bound, const Vec4& undelivered) {
  const double w = undelivered.norm(), f = std::abs(undelivered[0]), m = undelivered.tail<3>().norm();
  if (started) {
    const double dt = t_row - t;
    for (std::size_t i = 0; i < 4; ++i)
      if (bound[i] != 0) saturated_seconds[i] += dt;
    undelivered_wrench += 0.5 * dt * (wrench + w);
    undelivered_force += 0.5 * dt * (force + f);
    undelivered_torque += 0.5 * dt * (torque + m);
  }
  started = true;
  t = t_row;
  bound = at_bound;
  wrench = w;
  force = f;
  torque = m;
}

Sample make_sample(double t, const State& x, const Mode& mode, const Evaluation& e) {
  Sample s;
  s.t = t;
  s.x = x;
  if (mode.held.active) {
    // controller.rate (docs/model.md §16): what the law used at its last
    // sample, constant until the next (e's control part is the same).
    const HeldControl& h = mode.held;
    s.xd = Vec3(h.xd[0], h.xd[1], h.xd[2]);
    s.vd = Vec3(h.vd[0], h.vd[1], h.vd[2]);
  } else {
    s.xd = x.p - e.control.ex;
    s.vd = x.v - e.control.ev;
  }
  s.qd = e.control.desired.q;
  s.qe = e.control.qe;
  s.sign = e.control.qe_sign;
  s.wd = e.control.desired.omega;
  s.heading_margin = e.control.heading_margin;
  s.mode = mode;
  s.thrust = e.thrust;
  s.torque = e.torque;
  s.thrust_cut = e.thrust_cut;
  copy_rotors(e, s);
  return s;
}

namespace {

// The law's and the mixer's decisions a control sample changed (docs/model.md §16), recorded
// as the state events that switch them in continuous control, with the
// direction those would have crossed in, at the sample's time.
void record_sampled_decisions(const ClosedLoop& loop, const Mode& before, const Mode& after, double t,
                              std::vector<EventRecord>& events) {
  auto record = [&](std::string name, int direction) {
    events.push_back({std::move(name), t, EventRecord::Kind::state, direction});
  };
  if (before.thrust_saturation != after.thrust_saturation) {
    if (before.thrust_saturation < 0 || after.thrust_saturation < 0) record("thrust_min", after.thrust_saturation < 0 ? -1 : 1);
    if (before.thrust_saturation > 0 || after.thrust_saturation > 0) record("thrust_max", after.thrust_saturation > 0 ? 1 : -1);
  }
  const char* axes[3] = {"x", "y", "z"};
  for (std::size_t i = 0; i < 3; ++i) {
    const int b = before.torque_saturation[i], a = after.torque_saturation[i];
    if (b == a) continue;
    if (b > 0 || a > 0) record(std::string("torque_") + axes[i] + "_max", a > 0 ? 1 : -1);
    if (b < 0 || a < 0) record(std::string("torque_") + axes[i] + "_min", a < 0 ? -1 : 1);
  }
  if (before.thrust_fallback != after.thrust_fallback) record("thrust_singular", after.thrust_fallback ? -1 : 1);
  if (!before.heading_hold && after.heading_hold) record("heading_singular", -1);
  if (before.heading_hold && !after.heading_hold) record("heading_release", 1);
  if (before.heading_return && !after.heading_return && !after.heading_hold) record("heading_returned", 1);
  // [vehicle.rotors]: a sample that changed the mixer's piece (a branch or a
  // rotor's clamp), as the margins of the previous piece that the new
  // request lies past, each a rotor_saturation event that would have fallen
  // through zero (the piece changes only where one does: take_control_sample).
  if (before.rotors != after.rotors) {
    const int crossed = loop.mixer()->margins_crossed(before.rotors, ClosedLoop::rotor_request(after.held));
    for (int i = 0; i < crossed; ++i) record(kRotorSaturationName, -1);
  }
}

}  // namespace

Mode take_time_event(const ClosedLoop& loop, int index, double t, const State& x, const Mode& mode,
                     std::vector<EventRecord>& events, long* field_evals, long* control_samples) {
  // A control sample that is nothing else is counted, not listed (docs/outputs.md).
  if (control_samples && loop.is_control_sample(index)) ++*control_samples;
  if (!loop.is_quiet_sample(index)) events.push_back({loop.time_event_name(index), t, EventRecord::Kind::time, 0});
  Mode next = loop.after_time_event(t, x, mode, field_evals);
  if (loop.is_control_sample(index)) record_sampled_decisions(loop, mode, next, t, events);
  // A time event can carry the state into the jump set (the target or, with
  // [sensor], the measured attitude jumps there): the jump is taken at once
  // and recorded as the state event it is (docs/model.md §10).
  if (next.sign.h != mode.sign.h)
    events.push_back({std::string(kHysteresisJumpName), t, EventRecord::Kind::state, -1});
  return next;
}

bool all_finite(const FlatState& y) { return y.allFinite(); }

}  // namespace quadbench
