#include "sim/driver.hpp"

#include "sim/interrupt.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadbench {
namespace {

int sign_of(double v) { return (v > 0.0) - (v < 0.0); }

// State events are located to this width in time.
constexpr double kEventTimeTolerance = 1e-12;
constexpr int kMaxLocalisationIterations = 200;
// The most state events a scenario can declare (thrust_singular, two heading
// events, two thrust limits, six torque limits): fixed arrays, no allocation
// per step.
constexpr int kMaxStateEvents = 24;
using EventValues = std::array<double, kMaxStateEvents>;
using EventSigns = std::array<int, kMaxStateEvents>;
// At most this many rows are reserved ahead when a run keeps its rows in
// memory (65,536 rows ≈ 25 MB); more grow the vector as usual.
constexpr long kReservedRowsCap = 1L << 16;

std::string seconds(double t) {
  std::ostringstream s;
  s.precision(17);
  s << t;
  return s.str();
}

// Where rows go: the settings' sink, or RunResult::samples.
class RowWriter {
 public:
  RowWriter(const ClosedLoop& loop, const RunSettings& settings, RunResult& result)
      : loop_(loop), settings_(settings), result_(result),
        derived_(settings.sink ? settings.sink->wants_derived_columns() : settings.derived_columns) {}

  // A row at (t, x) in `mode`; `e` is the field there in that mode when the
  // caller has it (no evaluation then), evaluated at `t_e` (an output time
  // within round-off of a step's end is the row's t, the step's end t_e).
  // Rows kept in memory are built in place at the end of RunResult::samples
  // (no copy of the Sample, several hundred bytes).
  void write(double t, const State& x, const Mode& mode, const Evaluation* e) { write(t, x, mode, e, t); }
  void write(double t, const State& x, const Mode& mode, const Evaluation* e, double t_e) {
    if (settings_.sink) {
      Sample s;
      fill(s, t, x, mode, e, t_e);
      add_rotor_totals(s);
      settings_.sink->write(s);
    } else {
      fill(result_.samples.emplace_back(), t, x, mode, e, t_e);
      add_rotor_totals(result_.samples.back());
    }
  }

  // controller.rate with [vehicle.rotors] (docs/model.md §16): at a control
  // sample, called in the mode before it (closing the held period that ends
  // there) and in the mode after it (opening the next).  Within a period the
  // thrusts and the request are constant, so with both points the totals are
  // exact per held period, whether or not a row falls on the sample.
  void held_period_boundary(double t, const Mode& mode) {
    if (!derived_ || loop_.mixer() == nullptr || !mode.held.rotors) return;
    const HeldControl& h = mode.held;
    add_rotor_totals(t, mode.rotors,
                     Vec4(h.rotor_thrust[0], h.rotor_thrust[1], h.rotor_thrust[2], h.rotor_thrust[3]),
                     ClosedLoop::rotor_request(h));
  }

 private:
  void fill(Sample& s, double t, const State& x, const Mode& mode, const Evaluation* e, double t_e) {
    if (!derived_) {
      s.t = t;
      s.x = x;
      s.mode = mode;
    } else if (settings_.events == EventHandling::naive) {
      ++result_.counters.output_evals;
      s = make_sample(loop_, t, x, mode, EventHandling::naive);
    } else if (e != nullptr && e->has_outputs) {
      s = make_sample(t, x, mode, *e);
    } else if (e != nullptr) {
      // A step's end evaluation is a stage evaluation (FieldContext::
      // evaluate_into): its output columns are computed here, for the row
      // only, in a copy (the stepper's is its next first stage).
      Evaluation whole = *e;
      loop_.complete_outputs(t_e, x, mode, whole);
      s = make_sample(t, x, mode, whole);
    } else {
      ++result_.counters.output_evals;
      s = make_sample(t, x, mode, loop_.evaluate(t, x, mode));
    }
  }

  // [vehicle.rotors]: the summary's totals (RotorTotals), from rows that
  // carry the rotor columns.
  void add_rotor_totals(const Sample& s) {
    if (loop_.mixer() == nullptr || !s.rotors) return;
    add_rotor_totals(s.t, s.mode.rotors, s.rotor_mixed, s.request);
  }
  // One point of the totals at t: the mode's piece, the mixer's thrusts (not
  // the lagging rotors', docs/model.md §15: the wrench the mixer could not
  // deliver) and the law's request there.
  void add_rotor_totals(double t, const MixerPiece& piece, const Vec4& mixed, const Vec4& request) {
    const Mixer* mixer = loop_.mixer();
    // Located: the piece's rotors at a bound, and where one rotor's bound
    // sets λ or δ, any rotor tied with it by symmetry (its mixer thrust
    // within 1e-9 of the range of that bound).  Naive: the rotors clipped.
    std::array<int, 4> bound{0, 0, 0, 0};
    const double near = 1e-9 * (mixer->thrust_max() - mixer->thrust_min());
    auto at = [&](int i, int side) {
      const double limit = side < 0 ? mixer->thrust_min() : mixer->thrust_max();
      return std::abs(mixed[i] - limit) <= near;
    };
    if (settings_.events == EventHandling::naive) {
      for (int i = 0; i < 4; ++i) bound[static_cast<std::size_t>(i)] = at(i, -1) ? -1 : (at(i, 1) ? 1 : 0);
    } else {
      bound = mixer->at_bound(piece);
      if (piece.bound_rotor >= 0)
        for (int i = 0; i < 4; ++i)
          if (at(i, piece.bound_side)) bound[static_cast<std::size_t>(i)] = piece.bound_side;
    }
    if (!result_.rotors) result_.rotors.emplace();
    result_.rotors->add(t, bound, mixer->wrench(mixed) - request);
  }

  const ClosedLoop& loop_;
  const RunSettings& settings_;
  RunResult& result_;
  bool derived_;
};


// One run of integrate(): the driver's state between steps, and its
// phases.  run() is the whole protocol (sim/stepper.hpp):
//   start; then, until every output row is written or the run ends,
//     a time event due now,                                  or
//     one step (to the next breakpoint, t_final, or — for a stepper without
//     dense output — the next output time),
//     the state events over it, located on the interpolant, and either
//       the events taken at their root (rows up to it, the mode switch, a
//       restart), or
//       the step accepted (rows up to its end, a time event at its end),
//     the budgets;
//   finish.
// Every buffer a step uses is a member, so a step allocates nothing.
class Driver {
 public:
  Driver(const ClosedLoop& loop, const RunSettings& settings, Stepper& stepper, const std::string& name,
         std::chrono::steady_clock::time_point wall_start, bool located, int n_events)
      : loop_(loop), settings_(settings), stepper_(stepper), name_(name), wall_start_(wall_start),
        located_(located), n_events_(n_events), rows_(loop, settings, result_), x_(loop.initial_state()),
        mode_(loop.initial_mode(settings.t0, x_, &result_.counters.event_field_evals)),
        field_(loop, mode_, !located, result_.counters),
        grid_(settings.t0, settings.t_final, settings.output_step),
        breakpoints_(loop.schedule().times()),
        next_breakpoint_(static_cast<std::size_t>(mode_.segment)) {
    result_.integrator = name;
    result_.settings = settings;
    if (loop.sampled()) result_.control_samples = 1;  // initial_mode's, at the start
    stepper_.bind(field_, settings);
    // Rows kept in memory: one per output time plus one per event; reserved
    // up to a cap (a long run's rows belong in a sink, RunSettings::sink).
    if (!settings.sink)
      result_.samples.reserve(static_cast<std::size_t>(std::min<long>(grid_.size() + 16, kReservedRowsCap)));
  }

  RunResult run() {
    start();
    while (rows_remain()) {
      if (ended_already_past_terminal()) break;
      Limit limit = time_event_limit();
      if (limit.is_breakpoint && close_in_time(limit.t, t_)) {
        // A state event landed within round-off of a breakpoint: take the
        // breakpoint here rather than step ~1e-16 s.
        take_breakpoint();
        continue;
      }
      if (!stepper_.has_dense_output()) limit = next_output_limit(limit);
      if (!take_step(limit.t)) break;
      const Crossing crossing = locate_state_events();
      if (crossing == Crossing::undetectable) {
        fail_undetectable_event();
        break;
      }
      if (crossing == Crossing::located) {
        if (!take_state_events()) break;
      } else {
        accept_step(limit);
      }
      if (budget_exhausted()) break;
    }
    return finish();
  }

 private:
  // Where the next step must stop: t_final, the next breakpoint of the
  // schedule (a time event) before it, or — for a stepper without dense
  // output — the next output time before either.
  struct Limit {
    double t;
    bool is_breakpoint;
  };
  // The step just taken as the driver uses it: [t_a, t_b] with t_b at most
  // the limit, the state and (when the stepper has it) the field at t_b.
  struct StepEnd {
    double t_a = 0.0, t_b = 0.0;
    const State* x_b = nullptr;
    const Evaluation* e_b = nullptr;
    bool must_restart = false;  // t_b was clipped back to the limit
  };
  enum class Crossing { none, located, undetectable };

  // ---- start and restart

  // The run's first point: the restart at t0 and its row.
  void start() {
    t_ = settings_.t0;
    restart(t_, x_);
    rows_.write(t_, x_, mode_, restart_row());
    sample_terminal_ = loop_.sampled_terminal(mode_);
    zeno_since_ = t_;
    zeno_count_ = 0;
  }

  // The field at each restart: the next step's first stage, the event
  // functions' new sides and the row's derived columns.  Steppers that
  // evaluate the field themselves get none (`have_restart_` false) unless
  // the event functions need the whole field (then counted as event work).
  void restart(double t, const State& s) {
    ++result_.restarts;
    const bool first_stage = stepper_.uses_restart_evaluation();
    have_restart_ = first_stage || (n_events_ > 0 && loop_.events_need_field());
    if (first_stage) {
      at_restart_ = field_.evaluate(t, s);
    } else if (have_restart_) {
      const FieldContext::EventScope scope(field_);
      at_restart_ = field_.evaluate(t, s);
    }
    stepper_.restart(t, s, at_restart_);
    refresh_sides(t, s, have_restart_ ? &at_restart_ : nullptr);
  }
  const Evaluation* restart_row() const { return have_restart_ ? &at_restart_ : nullptr; }

  // After a restart the functions are re-read in the new mode (from `e`
  // when the driver has the field there); components that just fired keep
  // the side they crossed to (their value is ~0 there).
  // A terminal event (StateEventInfo::terminal) found already past at a
  // start or restart — e.g. a run that starts inside the heading margin —
  // ends the run there, as a crossing would (ended_already_past_terminal).
  void refresh_sides(double t, const State& s, const Evaluation* e) {
    if (n_events_ == 0) return;
    event_values(t, s, e, g_start_);
    for (int i = 0; i < n_events_; ++i) {
      if (event(i).is_mode_margin()) {
        side_[i] = 1;
      } else if (fired_[i] != 0 && !event(i).resets_own_function()) {
        side_[i] = fired_[i];
      } else if (sign_of(g_start_[i]) != 0) {
        side_[i] = sign_of(g_start_[i]);
      }
      fired_[i] = 0;
      if (terminal_past_ < 0 && event(i).terminal && g_start_[i] < 0.0) terminal_past_ = i;
    }
  }

  bool ended_already_past_terminal() {
    if (sample_terminal_ != nullptr) {
      // A sampled law found its heading singularity at a sample (docs/model.md §16).
      result_.events.push_back({sample_terminal_->name, t_, EventRecord::Kind::state, -1});
      fail(sample_terminal_->name + " at t = " + seconds(t_) + " s: " + sample_terminal_->why, t_,
           FailureCause::terminal_event);
      result_.terminal_event = sample_terminal_->name;
      return true;
    }
    if (terminal_past_ < 0) return false;
    fail(terminal_reason(terminal_past_, t_, " (already past where the run (re)started)"), t_,
         FailureCause::terminal_event);
    result_.terminal_event = event(terminal_past_).name;
    return true;
  }

  // ---- time events

  Limit time_event_limit() const {
    if (located_ && next_breakpoint_ < breakpoints_.size() && breakpoints_[next_breakpoint_] < settings_.t_final)
      return {breakpoints_[next_breakpoint_], true};
    return {settings_.t_final, false};
  }
  // A stepper without dense output must end a step on every output time.
  Limit next_output_limit(Limit limit) const {
    if (grid_[next_output_] < limit.t) return {grid_[next_output_], false};
    return limit;
  }
  // The next breakpoint's time event at t_: the mode it switches to, a
  // restart and the row there.
  // A quiet control sample (ClosedLoop::is_quiet_sample) writes a row only
  // where an output time falls on it (docs/outputs.md).
  void take_breakpoint() {
    const bool quiet = loop_.is_quiet_sample(static_cast<int>(next_breakpoint_));
    const bool sample = loop_.is_control_sample(static_cast<int>(next_breakpoint_));
    if (sample) rows_.held_period_boundary(t_, mode_);
    mode_ = take_time_event(loop_, static_cast<int>(next_breakpoint_), t_, x_, mode_, result_.events,
                            &result_.counters.event_field_evals, &result_.control_samples);
    if (sample) rows_.held_period_boundary(t_, mode_);
    ++next_breakpoint_;
    restart(t_, x_);
    if (!quiet || (rows_remain() && close_in_time(grid_[next_output_], t_))) row_at(t_, x_, restart_row());
    sample_terminal_ = loop_.sampled_terminal(mode_);
  }

  // ---- one step

  // One step of the stepper toward `limit`, described in step_.  False: the
  // run failed (the solver's reason, or a non-finite state).
  bool take_step(double limit) {
    std::string reason;
    if (!stepper_.step(limit, reason)) {
      fail(reason, stepper_.t_end());
      return false;
    }
    ++result_.counters.steps;
    step_.t_a = stepper_.t_begin();
    step_.t_b = stepper_.t_end();
    step_.x_b = &stepper_.x_end();
    step_.e_b = stepper_.end_evaluation();
    step_.must_restart = false;
    if (step_.t_b > limit && !close_in_time(step_.t_b, limit)) {
      // A stepper that steps past its limit: the state at the limit comes
      // from its interpolant, and it restarts there.
      stepper_.interpolate(limit, clipped_);
      step_.x_b = &clipped_;
      step_.e_b = nullptr;
      step_.t_b = limit;
      step_.must_restart = true;
    } else if (close_in_time(step_.t_b, limit)) {
      step_.t_b = limit;
    }
    if (!all_finite(*step_.x_b)) {
      std::ostringstream s;
      s << "nonfinite: the state became NaN/Inf in the step from t = " << step_.t_a << " to " << step_.t_b;
      fail(s.str(), step_.t_a);
      return false;
    }
    return true;
  }

  // ---- state events: sign change over the step, located on the interpolant

  // Reads the event functions at the step's end (g_end_).  A component
  // that left its side crossed; with dense output each crossing's root is
  // located (theta_of_, the earliest theta_root_, as fractions of the
  // step); without it the first crossing is undetectable.
  Crossing locate_state_events() {
    if (n_events_ == 0 || !(step_.t_b > step_.t_a)) return Crossing::none;
    event_values(step_.t_b, *step_.x_b, step_.e_b, g_end_);
    theta_root_ = 2.0;
    bool crossed = false;
    for (int i = 0; i < n_events_; ++i) {
      theta_of_[i] = 2.0;
      const int s_end = sign_of(g_end_[i]);
      if (s_end == 0 || s_end == side_[i]) continue;
      crossed = true;
      if (!stepper_.has_dense_output()) break;
      theta_of_[i] = locate_root(i);
      theta_root_ = std::min(theta_root_, theta_of_[i]);
    }
    if (crossed && !stepper_.has_dense_output()) return Crossing::undetectable;
    return crossed ? Crossing::located : Crossing::none;
  }

  // Illinois false position on component i over the step, in θ ∈ [0, 1],
  // to kEventTimeTolerance in time: the bracket's far end b (g across).
  double locate_root(int i) {
    const double h = step_.t_b - step_.t_a;
    // Bracket [a, b] in θ with g(a) on `side`, g(b) across.
    double a = 0.0, b = 1.0;
    double ga = side_[i] * std::max(std::abs(g_start_[i]), 1e-300);
    if (sign_of(g_start_[i]) == side_[i]) ga = g_start_[i];
    double gb = g_end_[i];
    int stuck = 0;
    for (int it = 0; it < kMaxLocalisationIterations && (b - a) * h > kEventTimeTolerance; ++it) {
      double theta = (a * gb - b * ga) / (gb - ga);
      if (!(theta > a && theta < b)) theta = 0.5 * (a + b);
      const double min_width = 0.01 * (b - a);  // keep the bracket shrinking from both sides
      theta = std::clamp(theta, a + min_width, b - min_width);
      stepper_.interpolate(step_.t_a + theta * h, interpolated_);
      ++result_.counters.event_iterations;
      event_values(step_.t_a + theta * h, interpolated_, nullptr, g_probe_);
      const double gp = g_probe_[i];
      if (sign_of(gp) == side_[i] || gp == 0.0) {
        a = theta;
        ga = gp == 0.0 ? ga : gp;
        if (stuck == -1) gb *= 0.5;  // Illinois modification
        stuck = -1;
      } else {
        b = theta;
        gb = gp;
        if (stuck == 1) ga *= 0.5;
        stuck = 1;
      }
    }
    return b;
  }

  // A crossing in a step of a stepper without dense output ends the run:
  // the event cannot be located.
  void fail_undetectable_event() {
    for (int i = 0; i < n_events_; ++i) {
      const int s_end = sign_of(g_end_[i]);
      if (s_end == 0 || s_end == side_[i]) continue;
      fail("state event '" + event(i).name + "' fired in (" + seconds(step_.t_a) + ", " + seconds(step_.t_b) +
               "] s: " + name_ + " has no dense output, so it cannot locate state events",
           step_.t_a);
      break;
    }
  }

  // The located events taken at their root: the rows before it, the
  // records, then the end of the run (a terminal event, chattering) or the
  // mode switch and restart there.  False: the run ended.
  bool take_state_events() {
    const int terminal = record_state_events();
    if (terminal >= 0) {
      end_at_terminal_event(terminal);
      return false;
    }
    if (chattering()) return false;
    switch_mode_at_root();
    return true;
  }

  // Every component whose root lies within the location tolerance of the
  // first one fires together (as CVodeGetRootInfo reports); t_root_ and
  // x_root_ are the root's; the rows strictly before it are written and one
  // EventRecord a firing component.  Returns the first terminal component
  // that fired, or -1.
  int record_state_events() {
    const double h = step_.t_b - step_.t_a;
    t_root_ = theta_root_ >= 1.0 ? step_.t_b : step_.t_a + theta_root_ * h;
    for (int i = 0; i < n_events_; ++i) {
      const bool fires = theta_of_[i] <= 1.0 && (theta_of_[i] - theta_root_) * h <= 2.0 * kEventTimeTolerance;
      fired_[i] = fires ? -side_[i] : 0;
    }
    // The state at the root is the interpolant's (where g was found to
    // vanish), as CVODE's root finding does; the interpolant is third
    // order, so a restart from it keeps every method's order.
    if (theta_root_ >= 1.0) {
      x_root_ = *step_.x_b;
    } else {
      stepper_.interpolate(t_root_, x_root_);
    }
    rows_between(step_.t_a, t_root_);
    int terminal = -1;
    for (int i = 0; i < n_events_; ++i) {
      if (fired_[i] == 0) continue;
      EventRecord ev;
      ev.name = event(i).name;
      ev.t = t_root_;
      ev.kind = EventRecord::Kind::state;
      ev.direction = fired_[i];
      result_.events.push_back(ev);
      if (terminal < 0 && event(i).terminal) terminal = i;
    }
    return terminal;
  }

  // The run ends at the root: its last row is the state there, in the mode
  // before the event (the only one defined at it).
  void end_at_terminal_event(int terminal) {
    t_ = t_root_;
    x_ = x_root_;
    row_at(t_, x_, nullptr);
    fail(terminal_reason(terminal, t_root_, ""), t_root_, FailureCause::terminal_event);
    result_.terminal_event = event(terminal).name;
  }

  // More than kZenoEvents roots within kZenoWindow (relative) of the first
  // of them end the run as chattering (driver.hpp).
  bool chattering() {
    if (t_root_ - zeno_since_ <= kZenoWindow * std::max(1.0, std::abs(t_root_))) {
      if (++zeno_count_ > kZenoEvents) {
        fail("event chattering (Zeno): '" + result_.events.back().name + "' and others fired " +
                 std::to_string(zeno_count_) + " times within " + seconds(t_root_ - zeno_since_) +
                 " s at t = " + seconds(t_root_),
             t_root_);
        return true;
      }
    } else {
      zeno_since_ = t_root_;
      zeno_count_ = 1;
    }
    return false;
  }

  // The closed loop's mode after the fired events, a restart at the root
  // and its row.
  void switch_mode_at_root() {
    const int h_before = mode_.sign.h;
    mode_ = loop_.after_state_events(t_root_, x_root_, mode_, fired_.data(), &result_.counters.event_field_evals);
    if (mode_.sign.h != h_before && !loop_.hysteresis_jump_fired(fired_.data())) {
      // A jump made due by another event's discontinuity (docs/model.md §10):
      // recorded like the located one.
      result_.events.push_back({kHysteresisJumpName, t_root_, EventRecord::Kind::state, -1});
    }
    x_ = x_root_;
    t_ = t_root_;
    restart(t_, x_);
    row_at(t_, x_, restart_row());
  }

  // ---- a step without events

  // The rows inside the step, the step's end as the new current point (its
  // event values the next step's start), then the time event at its end,
  // or the row on an output time there (and a restart after a clipped
  // step).
  void accept_step(const Limit& limit) {
    rows_between(step_.t_a, step_.t_b);
    t_ = step_.t_b;
    x_ = *step_.x_b;
    if (n_events_ > 0) {
      for (int i = 0; i < n_events_; ++i) {
        g_start_[i] = g_end_[i];
        if (sign_of(g_start_[i]) != 0) side_[i] = sign_of(g_start_[i]);
      }
    }
    if (limit.is_breakpoint && t_ == limit.t) {
      take_breakpoint();
    } else {
      if (rows_remain() && close_in_time(grid_[next_output_], t_)) row_at(t_, x_, step_.e_b);
      if (step_.must_restart && rows_remain()) restart(t_, x_);
    }
  }

  // ---- output rows

  bool rows_remain() const { return next_output_ < grid_.size(); }
  // Rows strictly inside (t_a, t_b), from the interpolant.
  void rows_between(double t_a, double t_b) {
    while (rows_remain()) {
      const double t_out = grid_[next_output_];
      if (t_out > t_b || close_in_time(t_out, t_b)) return;
      if (!close_in_time(t_out, t_a) || t_out > t_a) {
        stepper_.interpolate(t_out, interpolated_);
        rows_.write(t_out, interpolated_, mode_, nullptr);
      }
      ++next_output_;
    }
  }
  // The row at a step end or event instant; an output time within
  // round-off of t is this row.
  void row_at(double t, const State& s, const Evaluation* e) {
    if (rows_remain() && close_in_time(grid_[next_output_], t)) {
      rows_.write(grid_[next_output_], s, mode_, e, t);
      ++next_output_;
    } else {
      rows_.write(t, s, mode_, e);
    }
  }

  // ---- budgets

  // After every step: exactly max_steps steps, then the named failure
  // (unless that step finished the run); the wall clock; SIGINT/SIGTERM
  // (sim/interrupt.hpp), which stops the run as a budget would, keeping the
  // rows written so far.  True: the run ended.
  bool budget_exhausted() {
    if (result_.counters.steps >= settings_.max_steps && rows_remain()) {
      fail("step budget exhausted (max_steps = " + std::to_string(settings_.max_steps) + ")", t_,
           FailureCause::budget);
      return true;
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
    if (elapsed > settings_.max_wall_seconds) {
      std::ostringstream s;
      s << "wall-clock budget exhausted (max_wall_seconds = " << settings_.max_wall_seconds << ")";
      fail(s.str(), t_, FailureCause::budget);
      return true;
    }
    if (const int sig = interrupt_signal(); sig != 0) {
      fail("interrupted by " + signal_name(sig) + " at t = " + seconds(t_) + " s", t_, FailureCause::interrupted);
      result_.status = RunStatus::interrupted;
      return true;
    }
    return false;
  }

  // ---- finish

  // The solver's own counters folded in, the total, the wall time.
  RunResult finish() {
    Counters& counters = result_.counters;
    stepper_.finish(counters);
    counters.field_evals_total = counters.rhs_evals + counters.event_field_evals + counters.dense_output_evals;
    result_.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
    return std::move(result_);
  }

  // ---- shared by the phases

  const StateEventInfo& event(int i) const { return loop_.state_events()[static_cast<std::size_t>(i)]; }

  void event_values(double t, const State& s, const Evaluation* e, EventValues& g) {
    ++result_.counters.event_evals;
    if (e != nullptr) {
      loop_.state_event_functions(t, *e, mode_, g.data());
    } else {
      loop_.state_event_functions(t, s, mode_, g.data(), &result_.counters.event_field_evals);
    }
  }

  std::string terminal_reason(int i, double when, const char* how) const {
    const StateEventInfo& info = event(i);
    return info.name + " at t = " + seconds(when) + " s" + how + ": " + info.why;
  }

  void fail(const std::string& reason, double when, FailureCause cause = FailureCause::solver) {
    result_.status = RunStatus::failed;
    result_.reason = reason;
    result_.failure_time = when;
    result_.cause = cause;
  }

  const ClosedLoop& loop_;
  const RunSettings& settings_;
  Stepper& stepper_;
  const std::string& name_;
  const std::chrono::steady_clock::time_point wall_start_;
  const bool located_;
  const int n_events_;

  RunResult result_;
  RowWriter rows_;
  // The current point and mode (field_ reads mode_).
  double t_ = 0.0;
  State x_;
  Mode mode_;
  const FieldContext field_;

  const OutputGrid grid_;
  const std::vector<double>& breakpoints_;
  long next_output_ = 1;
  std::size_t next_breakpoint_;

  // The event functions at the current point (g_start_), the step's end and
  // a location probe; the side each component is on, and the direction of
  // the components that just fired (0: did not).
  EventValues g_start_{}, g_end_{}, g_probe_{};
  EventSigns side_{}, fired_{};
  int terminal_past_ = -1;
  const StateEventInfo* sample_terminal_ = nullptr;  // set by a sample inside the heading margin
  // The located roots of the step (fractions of it) and the earliest.
  std::array<double, kMaxStateEvents> theta_of_{};
  double theta_root_ = 2.0;
  double t_root_ = 0.0;
  double zeno_since_ = 0.0;
  int zeno_count_ = 0;

  Evaluation at_restart_;
  bool have_restart_ = false;
  StepEnd step_;
  State interpolated_, clipped_, x_root_;
};

}  // namespace

RunResult integrate(const ClosedLoop& loop, const RunSettings& settings, Stepper& stepper,
                    const std::string& name) {
  const auto wall_start = std::chrono::steady_clock::now();
  if (!(settings.t_final > settings.t0) || !std::isfinite(settings.t_final) || !std::isfinite(settings.t0))
    throw std::invalid_argument(name + ": t_final must be finite and > t0");
  if (!(settings.output_step > 0.0) || !std::isfinite(settings.output_step))
    throw std::invalid_argument(name + ": output_step must be finite and > 0");
  const bool located = settings.events == EventHandling::located;
  if (!located && loop.scenario().controller.sign_mode == SignMode::hysteresis && loop.law_info().sign_rule)
    throw std::invalid_argument(name + ": sign_mode = \"hysteresis\" needs located events (its memory h "
                                       "jumps at a located state event, docs/model.md §10); events = naive has no mode");
  if (!located && loop.sampled())
    throw std::invalid_argument(name + ": controller.rate needs located events (the held output lives in the "
                                       "event mode, docs/model.md §16); events = naive has no mode");
  const int n_events = located ? loop.num_state_events() : 0;
  if (n_events > kMaxStateEvents) throw std::logic_error("more state events than the driver holds");

  Driver driver(loop, settings, stepper, name, wall_start, located, n_events);
  return driver.run();
}

}  // namespace quadbench
