// What CVODE and ARKODE share (internal to src/sundials/): the C callbacks, the
// RAII guards, and SundialsStepper, which puts a SUNDIALS solver behind the
// one driver's Stepper interface (sim/stepper.hpp).  The solver runs in
// one-step mode with a stop time at every event, the driver reads outputs
// and locates state events on the solver's own interpolant (CVodeGetDky /
// ERKStepGetDky), and a restart is a ReInit, never a re-creation: no
// per-output returns, no root functions that re-evaluate the whole field.
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/field.hpp"
#include "sim/run.hpp"
#include "sim/stepper.hpp"

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>

#include <exception>
#include <string>

namespace quadbench::sundials {

struct ContextGuard {
  SUNContext ctx = nullptr;
  ContextGuard();
  ~ContextGuard();
  ContextGuard(const ContextGuard&) = delete;
  ContextGuard& operator=(const ContextGuard&) = delete;
};

struct VectorGuard {
  N_Vector v = nullptr;
  ~VectorGuard() {
    if (v) N_VDestroy(v);
  }
};

// What the C callbacks see.  Exceptions never cross into SUNDIALS: they are
// caught, stored here, and rethrown after the solver call returns.
struct CallbackData {
  const FieldContext* field = nullptr;
  std::exception_ptr error;
  bool nonfinite = false;
  double nonfinite_time = 0.0;
  std::string last_message;
};

// The State of a flat vector (18 numbers, or 22 with the rotor speeds in
// entries 18..21: docs/model.md §15), and the packing into one of either size.
State state_of(N_Vector y);
void set_state(const State& x, N_Vector y);

// The callbacks (CVRhsFn/ARKRhsFn, the error handlers).
int field_callback(realtype t, N_Vector y, N_Vector ydot, void* user_data);
void error_callback(int error_code, const char* module, const char* function, char* msg,
                    void* user_data);

// A SUNDIALS solver as a Stepper.  Subclasses supply the solver calls.
class SundialsStepper : public Stepper {
 public:
  SundialsStepper(bool project_outputs);
  ~SundialsStepper() override = default;

  // Allocates the vectors, of the loop's state_size().
  void bind(const FieldContext& field, const RunSettings& settings) override;
  void restart(double t, const State& x, const Evaluation& at_x) override;
  bool step(double t_limit, std::string& reason) override;
  double t_begin() const override { return t0_; }
  double t_end() const override { return t1_; }
  const State& x_end() const override { return x1_; }
  void interpolate(double t, State& x) override;
  void finish(Counters& counters) override;
  bool uses_restart_evaluation() const override { return false; }

 protected:
  // Called once, at the first restart, with y holding the initial state.
  virtual void create(double t, N_Vector y) = 0;
  virtual int reinit(double t, N_Vector y) = 0;
  virtual int set_stop_time(double t) = 0;
  virtual int one_step(double t_out, N_Vector y, double* t_ret) = 0;
  virtual int dky(double t, N_Vector out) = 0;
  virtual double current_time() = 0;
  // Adds the solver's counters since the last (re)initialisation (they are
  // reset by ReInit) — everything but steps and field evaluations, which
  // the driver and the field count themselves.
  virtual void harvest(Counters& into) = 0;
  virtual std::string flag_name(int flag) = 0;
  void check(int flag, const char* what);

  ContextGuard context_;
  VectorGuard y_, scratch_;
  CallbackData data_;
  const RunSettings* settings_ = nullptr;

 private:
  bool created_ = false;
  bool project_;
  double t0_ = 0.0, t1_ = 0.0;
  State x1_;
  Counters solver_;
};

}  // namespace quadbench::sundials
