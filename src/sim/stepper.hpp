// The one interface between the integration driver (sim/driver.hpp) and a
// method: fixed-step kernels, rkmk45/dp45, CVODE, ARKODE and the peers'
// adapters all implement it, so the output grid, time events, state-event
// detection and location, budgets and the sample sink are written once
// (STYLE: Drake's IntegratorBase / Simulator split).
//
// Protocol: bind() once; restart() at the start and after every event (the
// driver evaluates the field there, in the new mode, and hands it over: it
// is the first stage of the next step); then step() repeatedly.  After a
// successful step the stepper describes it by [t_begin(), t_end()],
// x_end(), and answers interpolate(t) for t in that interval.
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/field.hpp"
#include "sim/run.hpp"

#include <string>
#include <utility>

namespace quadbench {

class Stepper {
 public:
  virtual ~Stepper() = default;

  virtual void bind(const FieldContext& field, const RunSettings& settings) = 0;
  virtual void restart(double t, const State& x, const Evaluation& at_x) = 0;

  // One step from the current point toward t_limit.  A stepper that
  // lands_on_limit() never passes t_limit and hits it exactly when it gets
  // there; others (odeint's dense-output steppers) may step past it, and the
  // driver then takes the interpolated state at t_limit and restarts.
  // Returns false with the solver's reason on failure.
  virtual bool step(double t_limit, std::string& reason) = 0;
  virtual bool lands_on_limit() const { return true; }

  virtual double t_begin() const = 0;
  virtual double t_end() const = 0;
  virtual const State& x_end() const = 0;
  // The field at the end of the last step in the current mode, when the
  // method computed it anyway (FSAL: the next step's first stage).  The
  // driver reads the event functions and output columns off it.
  virtual const Evaluation* end_evaluation() const { return nullptr; }

  // False: no interpolant; the driver makes every output time a step end
  // and cannot locate a state event inside a step (it fails the run).
  virtual bool has_dense_output() const { return true; }
  virtual void interpolate(double t, State& x) = 0;
  // interpolate()'s ends: at and beyond the step's ends x is the step's own
  // state (exact, not rounded through the interpolant).  Returns true when
  // t lies strictly inside [t0, t1], where the interpolant must answer.
  static bool inside_step(double t, double t0, const State& x0, double t1, const State& x1, State& x) {
    if (t <= t0) {
      x = x0;
      return false;
    }
    if (t >= t1) {
      x = x1;
      return false;
    }
    return true;
  }
  // True when restart() uses the evaluation it is handed (as its first
  // stage).  False (SUNDIALS, the peers: they evaluate the field themselves
  // at a restart): the driver makes none for it, so none is counted twice.
  virtual bool uses_restart_evaluation() const { return true; }

  // Folds the solver's own counters (SUNDIALS' steps, Newton iterations…)
  // into `counters` at the end of the run.
  virtual void finish(Counters& /*counters*/) {}
};

// What every one-step method keeps between steps (fixed-step kernels and
// the adaptive pairs): the step's ends t0/t1, x0/x1 and the field at each.
// The end evaluation of one step is the first stage of the next (docs/model.md §12):
// begin_step() swaps the two buffers instead of copying the ~480-byte
// Evaluation, and the new end is built in place (emplace_end).
class OneStepMethod : public Stepper {
 public:
  OneStepMethod() = default;
  OneStepMethod(const OneStepMethod&) = delete;  // e0_, e1_ point into the object
  OneStepMethod& operator=(const OneStepMethod&) = delete;

  double t_begin() const final { return t0_; }
  double t_end() const final { return t1_; }
  const State& x_end() const final { return x1_; }
  const Evaluation* end_evaluation() const final { return e1_; }

 protected:
  void restart_at(double t, const State& x, const Evaluation& at_x) {
    t1_ = t;
    x1_ = x;
    *e1_ = at_x;
  }
  // The last step's end becomes this step's start.
  void begin_step() {
    t0_ = t1_;
    x0_ = x1_;
    std::swap(e0_, e1_);
  }
  // A failed step: the run ends at the step's start, whose row is written.
  void end_at_start() {
    t1_ = t0_;
    x1_ = x0_;
    *e1_ = *e0_;
  }
  void emplace_end(const FieldContext& field, double t, const State& x) { field.evaluate_into(t, x, *e1_); }

  double t0_ = 0.0, t1_ = 0.0;
  State x0_, x1_;

 private:
  Evaluation buffers_[2];

 protected:
  Evaluation* e0_ = &buffers_[0];  // the field at (t0_, x0_)
  Evaluation* e1_ = &buffers_[1];  // the field at (t1_, x1_); the trial end during an adaptive step
};

}  // namespace quadbench
