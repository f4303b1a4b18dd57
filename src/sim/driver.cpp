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
constexpr int kMaxStateEvents = 16;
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
  // (no copy of the ~380-byte Sample).
  void write(double t, const State& x, const Mode& mode, const Evaluation* e) { write(t, x, mode, e, t); }
  void write(double t, const State& x, const Mode& mode, const Evaluation* e, double t_e) {
    if (settings_.sink) {
      Sample s;
      fill(s, t, x, mode, e, t_e);
      settings_.sink->write(s);
    } else {
      fill(result_.samples.emplace_back(), t, x, mode, e, t_e);
    }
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

  const ClosedLoop& loop_;
  const RunSettings& settings_;
  RunResult& result_;
  bool derived_;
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
  const int n_events = located ? loop.num_state_events() : 0;
  if (n_events > kMaxStateEvents) throw std::logic_error("more state events than the driver holds");

  RunResult result;
  result.integrator = name;
  result.settings = settings;
  Counters& counters = result.counters;
  RowWriter rows(loop, settings, result);

  State x = loop.initial_state();
  Mode mode = loop.initial_mode(settings.t0, x, &counters.event_field_evals);
  const FieldContext field(loop, mode, !located, counters);
  stepper.bind(field, settings);

  const OutputGrid grid(settings.t0, settings.t_final, settings.output_step);
  // Rows kept in memory: one per output time plus one per event; reserved up
  // to a cap (a long run's rows belong in a sink, RunSettings::sink).
  if (!settings.sink)
    result.samples.reserve(static_cast<std::size_t>(std::min<long>(grid.size() + 16, kReservedRowsCap)));
  const std::vector<double>& breakpoints = loop.schedule().times();
  long next_output = 1;
  std::size_t next_breakpoint = static_cast<std::size_t>(mode.segment);

  EventValues g_start{}, g_end{}, g_probe{};
  EventSigns side{}, fired{};
  auto event_values = [&](double t, const State& s, const Evaluation* e, EventValues& g) {
    ++counters.event_evals;
    if (e != nullptr) {
      loop.state_event_functions(t, *e, mode, g.data());
    } else {
      loop.state_event_functions(t, s, mode, g.data(), &counters.event_field_evals);
    }
  };
  // After a restart the functions are re-read in the new mode (from `e`
  // when the driver has the field there); components that just fired keep
  // the side they crossed to (their value is ~0 there).
  // A terminal event (StateEventInfo::terminal) found already past at a
  // start or restart — e.g. a run that starts inside the heading margin —
  // ends the run there, as a crossing would.
  int terminal_past = -1;
  auto refresh_sides = [&](double t, const State& s, const Evaluation* e) {
    if (n_events == 0) return;
    event_values(t, s, e, g_start);
    for (int i = 0; i < n_events; ++i) {
      if (fired[i] != 0 && !loop.state_events()[static_cast<std::size_t>(i)].resets_own_function()) {
        side[i] = fired[i];
      } else if (sign_of(g_start[i]) != 0) {
        side[i] = sign_of(g_start[i]);
      }
      fired[i] = 0;
      if (terminal_past < 0 && loop.state_events()[static_cast<std::size_t>(i)].terminal && g_start[i] < 0.0)
        terminal_past = i;
    }
  };
  auto terminal_reason = [&](int i, double when, const char* how) {
    const StateEventInfo& info = loop.state_events()[static_cast<std::size_t>(i)];
    return info.name + " at t = " + seconds(when) + " s" + how + ": " + info.why;
  };
  // The field at each restart: the next step's first stage, the event
  // functions' new sides and the row's derived columns.  Steppers that
  // evaluate the field themselves get none (`have_restart` false) unless
  // the event functions need the whole field (then counted as event work).
  Evaluation at_restart;
  bool have_restart = false;
  auto restart = [&](double t, const State& s) {
    const bool first_stage = stepper.uses_restart_evaluation();
    have_restart = first_stage || (n_events > 0 && loop.events_need_field());
    if (first_stage) {
      at_restart = field.evaluate(t, s);
    } else if (have_restart) {
      const FieldContext::EventScope scope(field);
      at_restart = field.evaluate(t, s);
    }
    stepper.restart(t, s, at_restart);
    refresh_sides(t, s, have_restart ? &at_restart : nullptr);
  };
  auto restart_row = [&]() { return have_restart ? &at_restart : nullptr; };
  auto fail = [&](const std::string& reason, double when, FailureCause cause = FailureCause::solver) {
    result.status = RunStatus::failed;
    result.reason = reason;
    result.failure_time = when;
    result.cause = cause;
  };
  // Rows strictly inside (t_a, t_b), from the interpolant.
  State interpolated;
  auto rows_between = [&](double t_a, double t_b) {
    while (next_output < grid.size()) {
      const double t_out = grid[next_output];
      if (t_out > t_b || close_in_time(t_out, t_b)) return;
      if (!close_in_time(t_out, t_a) || t_out > t_a) {
        stepper.interpolate(t_out, interpolated);
        rows.write(t_out, interpolated, mode, nullptr);
      }
      ++next_output;
    }
  };
  // The row at a step end or event instant; an output time within
  // round-off of t is this row.
  auto row_at = [&](double t, const State& s, const Evaluation* e) {
    if (next_output < grid.size() && close_in_time(grid[next_output], t)) {
      rows.write(grid[next_output], s, mode, e, t);
      ++next_output;
    } else {
      rows.write(t, s, mode, e);
    }
  };

  double t = settings.t0;
  restart(t, x);
  rows.write(t, x, mode, restart_row());
  double zeno_since = t;
  int zeno_count = 0;

  while (next_output < grid.size()) {
    if (terminal_past >= 0) {
      fail(terminal_reason(terminal_past, t, " (already past where the run (re)started)"), t,
           FailureCause::terminal_event);
      result.terminal_event = loop.state_events()[static_cast<std::size_t>(terminal_past)].name;
      break;
    }
    double limit = settings.t_final;
    bool limit_is_breakpoint = false;
    if (located && next_breakpoint < breakpoints.size() && breakpoints[next_breakpoint] < settings.t_final) {
      limit = breakpoints[next_breakpoint];
      limit_is_breakpoint = true;
    }
    if (limit_is_breakpoint && close_in_time(limit, t)) {
      // A state event landed within round-off of a breakpoint: take the
      // breakpoint here rather than step ~1e-16 s.
      mode = take_time_event(loop, static_cast<int>(next_breakpoint), t, x, mode, result.events,
                             &counters.event_field_evals);
      ++next_breakpoint;
      restart(t, x);
      row_at(t, x, restart_row());
      continue;
    }
    if (!stepper.has_dense_output() && grid[next_output] < limit) {
      limit = grid[next_output];
      limit_is_breakpoint = false;
    }

    std::string reason;
    if (!stepper.step(limit, reason)) {
      fail(reason, stepper.t_end());
      break;
    }
    ++counters.steps;
    const double t_a = stepper.t_begin();
    double t_b = stepper.t_end();
    const State* x_b = &stepper.x_end();
    const Evaluation* e_b = stepper.end_evaluation();
    State clipped;
    bool must_restart = false;
    if (t_b > limit && !close_in_time(t_b, limit)) {
      // A stepper that steps past its limit: the state at the limit comes
      // from its interpolant, and it restarts there.
      stepper.interpolate(limit, clipped);
      x_b = &clipped;
      e_b = nullptr;
      t_b = limit;
      must_restart = true;
    } else if (close_in_time(t_b, limit)) {
      t_b = limit;
    }
    if (!all_finite(*x_b)) {
      std::ostringstream s;
      s << "nonfinite: the state became NaN/Inf in the step from t = " << t_a << " to " << t_b;
      fail(s.str(), t_a);
      break;
    }

    // ---- state events: sign change over the step, located on the interpolant.
    bool event_taken = false;
    if (n_events > 0 && t_b > t_a) {
      event_values(t_b, *x_b, e_b, g_end);
      double theta_root = 2.0;
      std::array<double, kMaxStateEvents> theta_of{};
      const double h = t_b - t_a;
      bool crossed = false;
      for (int i = 0; i < n_events; ++i) {
        theta_of[i] = 2.0;
        const int s_end = sign_of(g_end[i]);
        if (s_end == 0 || s_end == side[i]) continue;
        crossed = true;
        if (!stepper.has_dense_output()) break;
        // Bracket [a, b] in θ with g(a) on `side`, g(b) across.
        double a = 0.0, b = 1.0;
        double ga = side[i] * std::max(std::abs(g_start[i]), 1e-300);
        if (sign_of(g_start[i]) == side[i]) ga = g_start[i];
        double gb = g_end[i];
        int stuck = 0;
        for (int it = 0; it < kMaxLocalisationIterations && (b - a) * h > kEventTimeTolerance; ++it) {
          double theta = (a * gb - b * ga) / (gb - ga);
          if (!(theta > a && theta < b)) theta = 0.5 * (a + b);
          const double min_width = 0.01 * (b - a);  // keep the bracket shrinking from both sides
          theta = std::clamp(theta, a + min_width, b - min_width);
          stepper.interpolate(t_a + theta * h, interpolated);
          ++counters.event_iterations;
          event_values(t_a + theta * h, interpolated, nullptr, g_probe);
          const double gp = g_probe[i];
          if (sign_of(gp) == side[i] || gp == 0.0) {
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
        theta_of[i] = b;
        theta_root = std::min(theta_root, b);
      }
      if (crossed && !stepper.has_dense_output()) {
        for (int i = 0; i < n_events; ++i) {
          const int s_end = sign_of(g_end[i]);
          if (s_end == 0 || s_end == side[i]) continue;
          fail("state event '" + loop.state_events()[static_cast<std::size_t>(i)].name + "' fired in (" +
                   seconds(t_a) + ", " + seconds(t_b) + "] s: " + name +
                   " has no dense output, so it cannot locate state events",
               t_a);
          break;
        }
        break;
      }
      if (crossed) {
        // Every component whose root lies within the location tolerance of
        // the first one fires together (as CVodeGetRootInfo reports).
        const double t_root = theta_root >= 1.0 ? t_b : t_a + theta_root * h;
        for (int i = 0; i < n_events; ++i) {
          const bool fires = theta_of[i] <= 1.0 && (theta_of[i] - theta_root) * h <= 2.0 * kEventTimeTolerance;
          fired[i] = fires ? -side[i] : 0;
        }
        // The state at the root is the interpolant's (where g was found to
        // vanish), as CVODE's root finding does; the interpolant is third
        // order, so a restart from it keeps every method's order.
        State x_root;
        if (theta_root >= 1.0) {
          x_root = *x_b;
        } else {
          stepper.interpolate(t_root, x_root);
        }
        rows_between(t_a, t_root);
        int terminal = -1;
        for (int i = 0; i < n_events; ++i) {
          if (fired[i] == 0) continue;
          EventRecord ev;
          ev.name = loop.state_events()[static_cast<std::size_t>(i)].name;
          ev.t = t_root;
          ev.kind = EventRecord::Kind::state;
          ev.direction = fired[i];
          result.events.push_back(ev);
          if (terminal < 0 && loop.state_events()[static_cast<std::size_t>(i)].terminal) terminal = i;
        }
        if (terminal >= 0) {
          // The run ends at the root: its last row is the state there, in
          // the mode before the event (the only one defined at it).
          t = t_root;
          x = x_root;
          row_at(t, x, nullptr);
          fail(terminal_reason(terminal, t_root, ""), t_root, FailureCause::terminal_event);
          result.terminal_event = loop.state_events()[static_cast<std::size_t>(terminal)].name;
          break;
        }
        if (t_root - zeno_since <= kZenoWindow * std::max(1.0, std::abs(t_root))) {
          if (++zeno_count > kZenoEvents) {
            fail("event chattering (Zeno): '" + result.events.back().name + "' and others fired " +
                     std::to_string(zeno_count) + " times within " + seconds(t_root - zeno_since) +
                     " s at t = " + seconds(t_root),
                 t_root);
            break;
          }
        } else {
          zeno_since = t_root;
          zeno_count = 1;
        }
        const int h_before = mode.sign.h;
        mode = loop.after_state_events(t_root, x_root, mode, fired.data(), &counters.event_field_evals);
        if (mode.sign.h != h_before && !loop.hysteresis_jump_fired(fired.data())) {
          // A jump made due by another event's discontinuity (docs/model.md §10):
          // recorded like the located one.
          result.events.push_back({kHysteresisJumpName, t_root, EventRecord::Kind::state, -1});
        }
        x = x_root;
        t = t_root;
        restart(t, x);
        row_at(t, x, restart_row());
        event_taken = true;
      }
    }

    if (!event_taken) {
      rows_between(t_a, t_b);
      t = t_b;
      x = *x_b;
      if (n_events > 0) {
        for (int i = 0; i < n_events; ++i) {
          g_start[i] = g_end[i];
          if (sign_of(g_start[i]) != 0) side[i] = sign_of(g_start[i]);
        }
      }
      if (limit_is_breakpoint && t == limit) {
        mode = take_time_event(loop, static_cast<int>(next_breakpoint), t, x, mode, result.events,
                               &counters.event_field_evals);
        ++next_breakpoint;
        restart(t, x);
        row_at(t, x, restart_row());
      } else {
        if (next_output < grid.size() && close_in_time(grid[next_output], t)) row_at(t, x, e_b);
        if (must_restart && next_output < grid.size()) restart(t, x);
      }
    }

    // Exactly max_steps steps, then the named failure (unless that step
    // finished the run).
    if (counters.steps >= settings.max_steps && next_output < grid.size()) {
      fail("step budget exhausted (max_steps = " + std::to_string(settings.max_steps) + ")", t, FailureCause::budget);
      break;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    if (elapsed > settings.max_wall_seconds) {
      std::ostringstream s;
      s << "wall-clock budget exhausted (max_wall_seconds = " << settings.max_wall_seconds << ")";
      fail(s.str(), t, FailureCause::budget);
      break;
    }
    // SIGINT/SIGTERM (sim/interrupt.hpp): stop here, as a budget would, and
    // keep the rows written so far.
    if (const int sig = interrupt_signal(); sig != 0) {
      fail("interrupted by " + signal_name(sig) + " at t = " + seconds(t) + " s", t, FailureCause::interrupted);
      result.status = RunStatus::interrupted;
      break;
    }
  }

  stepper.finish(counters);
  counters.field_evals_total = counters.rhs_evals + counters.event_field_evals + counters.dense_output_evals;
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace quadbench
