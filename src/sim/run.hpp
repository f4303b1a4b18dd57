// What every integrator takes and returns: run settings, work counters,
// events, the recorded trajectory and a status (docs/model.md §7; STYLE: "termination
// is a result; failure is an exception").
#pragma once

#include "model/scenario.hpp"
#include "model/state.hpp"
#include "sim/closed_loop.hpp"

#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace quadbench {

class SampleSink;

struct RunSettings {
  double t0 = 0.0;
  double t_final = 0.0;
  double output_step = 0.01;
  double rtol = 1e-8;
  double atol = 1e-8;
  double dt = 1e-3;
  EventHandling events = EventHandling::located;
  bool project = false;
  long max_steps = 10'000'000;
  double max_wall_seconds = 600.0;
  // Where output rows go.  Null: they are kept in RunResult::samples.  Not
  // owned; must outlive the run.
  SampleSink* sink = nullptr;
  // Rows kept in RunResult::samples carry the derived columns (f, M, xd,
  // qd, qe; each costs one counted output evaluation where the driver has
  // none at hand).  False: t, state and mode only — what the timing
  // comparison records for every method and peer alike.
  bool derived_columns = true;

  static RunSettings from(const SimulationSettings& s);
};

// Work, counted the same way for every method (STYLE: "count work in one
// place").  CVODE fills the same fields from its own counters.
struct Counters {
  long steps = 0;             // accepted steps
  // Field evaluations, by purpose (docs/model.md §12).  Every evaluation any part of
  // a run makes is counted in exactly one of these:
  long rhs_evals = 0;          // the method's own: stages, the end-of-step (FSAL) one, Jacobians
  long event_field_evals = 0;  // event detection/location and mode classification
  long dense_output_evals = 0; // evaluations made only to interpolate (contd8's 3 stages per interpolated
                               // step of rkmk853/dp853; 0 for every other method: docs/model.md §12)
  long output_evals = 0;       // derived output columns (f, M, desired and error attitude), apart
  // rhs_evals + event_field_evals + dense_output_evals: what integrating cost
  // (set by the driver at the end of a run; output_evals are not in it).
  long field_evals_total = 0;
  long exponentials = 0;      // SO(3) exponentials (group methods)
  long event_iterations = 0;  // root-localisation iterations (probes on the interpolant)
  long event_evals = 0;       // state-event function evaluations (cheap ones included)
  long rejected_steps = 0;    // adaptive methods: steps refused by the error test
  // CVODE only (zero elsewhere), but newton_iterations, which lgvi also
  // fills (its Newton iterations for F_k, docs/model.md §11; they evaluate no field).
  long newton_iterations = 0;
  long error_test_failures = 0;
  long nonlinear_conv_failures = 0;
  long jacobian_evals = 0;
  long rhs_evals_jacobian = 0;  // field evaluations spent on difference-quotient Jacobians
  long projections = 0;
  // Controller conditions met while evaluating the field (tests/RELIABILITY.md case 19–20).
  long thrust_singular = 0;
  long heading_hold = 0;  // evaluations with the heading held (controller.heading_singularity = "hold")

  Counters& operator+=(const Counters& o);
};

struct EventRecord {
  std::string name;
  double t = 0.0;
  enum class Kind { time, state } kind = Kind::time;
  int direction = 0;  // state events: +1 rising, −1 falling
};

// One row of trajectory.csv.
struct Sample {
  double t = 0.0;
  State x;
  Mode mode;
  double thrust = 0.0;
  Vec3 torque = Vec3::Zero();
  bool thrust_cut = false;
  // What the controller was asked to do at this instant (for the figures).
  Vec3 xd = Vec3::Zero();                                   // desired position
  Vec3 vd = Vec3::Zero();                                   // desired velocity ẋd (the reference's, as the law used it)
  Eigen::Quaterniond qd = Eigen::Quaterniond::Identity();  // desired attitude used
  Eigen::Quaterniond qe = Eigen::Quaterniond::Identity();  // error quaternion qd* ⊗ q (lifted: docs/model.md §10)
  double sign = 1.0;  // the s the attitude law applied to qe.xyz (h with hysteresis)
  // Not trajectory.csv columns; read by the sweep metrics (certification's
  // borderline test and the work-verdict mechanism, docs/sweeps.md):
  Vec3 wd = Vec3::Zero();      // Ωd, the desired body rate the attitude law used
  double heading_margin = 1.0; // |b3d × b1c| the law saw (1 where the law has no heading singularity)
  // [vehicle.rotors] (docs/model.md §15): applied and commanded rotor
  // thrusts (trajectory.csv's rotor1..4, rotor_cmd1..4), the mixer's
  // thrusts (Evaluation::rotor_mixed: the applied ones at τ = 0) and the
  // law's request [f; M] (summary.json's time saturated and undelivered
  // wrench).  With motor lag the rotor speeds are x.rotor_speed.
  bool rotors = false;
  bool motors = false;  // with motor lag: trajectory.csv's omega1..4 (x.rotor_speed)
  Vec4 rotor_thrust = Vec4::Zero();
  Vec4 rotor_mixed = Vec4::Zero();
  Vec4 rotor_command = Vec4::Zero();
  Vec4 request = Vec4::Zero();
};

// summary.json's rotor totals (docs/outputs.md), accumulated over the
// output rows as they are written.  Time saturated: each interval between
// consecutive rows counts for a rotor when the earlier row's mode holds it
// at a bound (with a rotor tied by symmetry to the one whose bound sets λ or
// δ) — exact with located events, whose every mode switch writes a row at
// its instant (the row after the switch); a left Riemann sum of the clipped
// rotors with naive events.  The undelivered wrench ∫|B·T − [f; M]|
// dt, and its force and torque parts, by the trapezoid rule on the rows
// (the rule of the sweep's ∫|Ω| dt, docs/sweeps.md).
struct RotorTotals {
  std::array<double, 4> saturated_seconds{0.0, 0.0, 0.0, 0.0};
  double undelivered_wrench = 0.0;  // ∫|B·T − [f; M]| dt (N and N·m together, as a 4-vector)
  double undelivered_force = 0.0;   // ∫|Σ T_i − f| dt (N·s)
  double undelivered_torque = 0.0;  // ∫|M_applied − M| dt (N·m·s)
  // The previous row.
  bool started = false;
  double t = 0.0;
  std::array<int, 4> bound{0, 0, 0, 0};
  double wrench = 0.0, force = 0.0, torque = 0.0;
  void add(double t_row, const std::array<int, 4>& at_bound, const Vec4& undelivered);
};

// Receives the output rows of a run as the driver produces them, in time
// order (one row per output time, plus one per event).  A sink that keeps
// only what it needs (a streaming CSV writer, running metrics) bounds the
// memory of a run whatever its length.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void write(const Sample& row) = 0;
  // False: rows carry t, the state and the mode only; the derived columns
  // (f, M, xd, vd, qd, qe) are left at their defaults and cost no evaluation.
  virtual bool wants_derived_columns() const { return true; }
};

// interrupted: SIGINT/SIGTERM stopped the run at a step (sim/interrupt.hpp);
// like `failed`, the rows up to there are kept and marked incomplete.
enum class RunStatus { completed, failed, interrupted };

// What ended a run that did not complete, for callers that classify
// failures (a sweep's failure_kind): the solver or the field (a solver flag,
// a non-finite state, chattering), a terminal state event (its name in
// RunResult::terminal_event), a step or wall-clock budget, or a signal.
enum class FailureCause { none, solver, terminal_event, budget, interrupted };

// "completed", "failed" or "interrupted" (summary.json, compare.csv).
const char* status_name(RunStatus status);

struct RunResult {
  std::string integrator;
  RunSettings settings;
  RunStatus status = RunStatus::completed;
  std::string reason;          // failed: the solver's own reason (flag name and message); interrupted: the signal
  double failure_time = 0.0;   // failed or interrupted: where it stopped
  FailureCause cause = FailureCause::none;
  std::string terminal_event;  // cause terminal_event: the event's name (e.g. heading_singular)
  std::vector<Sample> samples; // kept even when failed (marked incomplete)
  std::vector<EventRecord> events;
  // controller.rate (docs/model.md §16): the samples the law ran at (the
  // start's included) and the stepper restarts of the run (the start and
  // one at every event taken).  Kept out of Counters, so summary.json
  // shows them only for a sampled run (docs/outputs.md).
  long control_samples = 0;
  long restarts = 0;
  // [vehicle.rotors] and rows with derived columns: the rotor totals.
  std::optional<RotorTotals> rotors;
  Counters counters;
  double wall_seconds = 0.0;
  bool completed() const { return status == RunStatus::completed; }
};

// The output grid of docs/model.md §7: t0 + k·h for k = 0..m−1, then t_final,
// computed on demand (a run never stores it: its size is unbounded).
class OutputGrid {
 public:
  OutputGrid(double t0, double t_final, double output_step);
  long size() const { return interior_ + 1; }
  double operator[](long k) const {
    return k < interior_ ? t0_ + static_cast<double>(k) * step_ : t_final_;
  }

 private:
  double t0_, t_final_, step_;
  long interior_ = 0;  // grid points t0 + k·h strictly before t_final
};

// The grid as a vector (for analyses that need it whole).
std::vector<double> output_grid(double t0, double t_final, double output_step);

// Two instants equal within round-off (1e-12 relative).
bool close_in_time(double a, double b);

// Builds a Sample at (t, x) in `mode`, evaluating the field for the inputs.
// With naive event handling the inputs come from evaluate_naive.
Sample make_sample(const ClosedLoop& loop, double t, const State& x, const Mode& mode,
                   EventHandling events);
// The same from an evaluation at (t, x, mode) the caller already has.
Sample make_sample(double t, const State& x, const Mode& mode, const Evaluation& e);

// Takes the time event at breakpoint `index`, reached at (t, x): records it
// in `events` and returns the mode after it.  Every driver calls this.
// A control sample (controller.rate, docs/model.md §16) adds one to
// `control_samples`; one that is no other event is not recorded in `events`.
Mode take_time_event(const ClosedLoop& loop, int index, double t, const State& x, const Mode& mode,
                     std::vector<EventRecord>& events, long* field_evals = nullptr,
                     long* control_samples = nullptr);

// True when every entry of a flat state is finite.
bool all_finite(const FlatState& y);

}  // namespace quadbench
