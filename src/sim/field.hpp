// What an integrator sees of the closed loop: the field at (t, x) in the
// driver's current mode, with every evaluation counted by purpose (docs/model.md §12:
// "every field evaluation is counted, whoever asked for it").  No
// allocation, no virtual call: kernels call it directly in their stage loops.
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

#include <new>
#include <type_traits>

namespace quadbench {

class FieldContext {
 public:
  // Why an evaluation was made; each purpose has its own counter and
  // Counters::field_evals_total is their sum.  dense_output: stages a
  // method's interpolant needs beyond the step's own (rkmk853/dp853's three
  // contd8 stages); every other method's interpolant needs none.
  enum class Purpose { integration, events, dense_output };

  FieldContext(const ClosedLoop& loop, const Mode& mode, bool naive, Counters& counters)
      : loop_(loop), mode_(mode), naive_(naive), counters_(counters) {}

  // The whole evaluation (inputs and controller outputs as well as the
  // tangent), counted under the current purpose.
  Evaluation evaluate(double t, const State& x) const { return counted_evaluation(t, x, /*with_outputs=*/true); }
  // A stage's evaluation: only the tangent is returned, so the controller
  // skips what only output columns read (ClosedLoop::evaluate: GTC's qe and
  // qd, the paper hybrid's Rd, eR and eΩ; the saving is in
  // bench/FIELD_SPEEDUP.md, 'sim/field.hpp').  The same numbers as
  // evaluate()'s tangent; counted like any other evaluation.
  Tangent operator()(double t, const State& x) const { return counted_evaluation(t, x, /*with_outputs=*/false).tangent; }
  // A stage evaluation (operator()'s, the output columns skipped) kept whole
  // in its other members — the applied torque and thrust, the conditions,
  // everything the event functions read — built in place in `slot`
  // (guaranteed elision into the placement new), because an assignment
  // would copy the Evaluation member by member every step.  How a step's
  // end evaluation is made (docs/model.md §12: the next step's first stage,
  // the interpolant's end slope, the event functions' input); the driver
  // completes it (ClosedLoop::complete_outputs) only where it writes a row
  // with derived columns there, so a step costs stages × the stage
  // evaluation, not the whole one.
  void evaluate_into(double t, const State& x, Evaluation& slot) const {
    static_assert(std::is_trivially_destructible_v<Evaluation>);
    ::new (&slot) Evaluation(counted_evaluation(t, x, /*with_outputs=*/false));
  }

  void count_exponentials(long n) const { counters_.exponentials += n; }
  // Evaluations made while a scope lives are counted under its purpose:
  // EventScope for event work (location probes, the exact re-step to a
  // root), DenseOutputScope for stages made only to interpolate.
  template <Purpose P>
  class Scope {
   public:
    explicit Scope(const FieldContext& f) : f_(f), saved_(f.active_counter_) {
      f_.active_counter_ = &f_.counter_of(P);
    }
    ~Scope() { f_.active_counter_ = saved_; }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    const FieldContext& f_;
    long* saved_;
  };
  using EventScope = Scope<Purpose::events>;
  using DenseOutputScope = Scope<Purpose::dense_output>;

  const ClosedLoop& loop() const { return loop_; }
  const Mode& mode() const { return mode_; }
  bool naive() const { return naive_; }
  Counters& counters() const { return counters_; }
  // How many of the evaluations asked for the output columns (whole ones):
  // a statistic for the step probes (bench/support.hpp), which divide a
  // step's cost by what its evaluations cost; not a Counters field, since
  // the results count evaluations, whole or not, alike.
  long whole_evaluations() const { return whole_evaluations_; }

 private:
  Evaluation counted_evaluation(double t, const State& x, bool with_outputs) const {
    ++*active_counter_;
    whole_evaluations_ += with_outputs;
    Evaluation e = naive_ ? loop_.evaluate_naive(t, x) : loop_.evaluate(t, x, mode_, with_outputs);  // NRVO: no copy
    if (e.control.conditions & condition_thrust_singular) ++counters_.thrust_singular;
    if (e.control.conditions & condition_heading_hold) ++counters_.heading_hold;
    return e;
  }

  const ClosedLoop& loop_;
  const Mode& mode_;  // the driver's: a switch is seen by the next evaluation
  bool naive_;
  Counters& counters_;
  long& counter_of(Purpose p) const {
    return p == Purpose::integration ? counters_.rhs_evals
           : p == Purpose::events    ? counters_.event_field_evals
                                     : counters_.dense_output_evals;
  }
  // The counter of the current purpose: a pointer, so an evaluation
  // increments it without choosing among the three (the choice moves to
  // the Scope, made once per event or dense-output episode).
  mutable long* active_counter_ = &counters_.rhs_evals;
  mutable long whole_evaluations_ = 0;
};

}  // namespace quadbench
