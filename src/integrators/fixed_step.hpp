// Fixed-step integrators: step kernels behind the one driver (sim/driver.hpp).
//
// FixedStepper adapts a kernel to the driver's Stepper interface: steps
// t_origin + k·h (no accumulated sums; the origin moves to each event), the
// last one before a breakpoint shortened to land on it exactly; the field at
// each step end is evaluated once and is the next step's first stage, the
// interpolant's end slope and the event functions' input (docs/model.md §12), so N
// steps of an s-stage method cost s·N + 1 evaluations when no event fires.
// Outputs inside a step come from the cubic Hermite interpolant (on SO(3)
// for methods that keep R there); a located state event is re-stepped
// exactly from the step start.  With --events naive the steps are uniform
// and the field reads its mode off t (ClosedLoop::evaluate_naive).
#pragma once

#include "integrators/integrator.hpp"
#include "lie/so3.hpp"
#include "sim/closed_loop.hpp"
#include "sim/field.hpp"

#include <memory>
#include <string>

namespace quadbench {

// One step of a method: x(t) → x1 = x(t + h).  Kernels are stateless.  `f0`
// is the field at (t, x) — every kernel's first stage (c1 = 0, Y1 = x) —
// which the driver already has: the previous step's end evaluation (docs/model.md
// §12), so a kernel evaluates stages 2..s only.  x1 is written in place (a
// returned State would be copied once more every step) and must not be x.
class StepKernel {
 public:
  virtual ~StepKernel() = default;
  virtual void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                    State& x1) const = 0;

  // What the driver calls.  An explicit kernel just steps (the default).
  // An implicit one (lgvi) may fail to converge — `failed`, with the reason
  // naming the method and the residual — and its iteration evaluates the
  // field at the step's end anyway: it leaves that evaluation, at exactly
  // the returned state, in `e1` and says `done_with_end_field`, so the driver
  // does not evaluate there again (docs/model.md §12: one evaluation per stage).
  enum class Outcome { done, done_with_end_field, failed };
  // The step is [t, t1] (h = t1 − t); the end evaluation is at t1 exactly.
  virtual Outcome advance(const FieldContext& f, double t, double t1, const State& x, const Evaluation& e0,
                          State& x1, Evaluation& /*e1*/, std::string& /*reason*/) const {
    step(f, t, t1 - t, x, e0.tangent, x1);
    return Outcome::done;
  }

  // A whole step as the driver takes it: advance(), then the end-of-step
  // evaluation (the next step's first stage, docs/model.md §12) unless the kernel
  // made it.  A non-finite end state is the driver's to report (it checks
  // every step's).
  // The one definition of a step for the driver, the benchmarks and the
  // allocation tests.
  bool full_step(const FieldContext& f, double t, double t1, const State& x, const Evaluation& e0, State& x1,
                 Evaluation& e1, std::string& reason) const;

  // Field evaluations per step (the first one included); kVariableCount
  // when an iteration decides (lgvi: one per fixed-point sweep).
  virtual int stages() const = 0;
  virtual int exponentials() const = 0;  // SO(3) exponentials per step
  // True when the method keeps R on SO(3) (group methods, the projected and
  // quaternion ones): its outputs are interpolated on the group.
  virtual bool keeps_rotation() const = 0;
};

class FixedStepIntegrator final : public Integrator {
 public:
  FixedStepIntegrator(std::string name, std::unique_ptr<StepKernel> kernel)
      : name_(std::move(name)), kernel_(std::move(kernel)) {}
  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override;
  const StepKernel& kernel() const { return *kernel_; }

 private:
  std::string name_;
  std::unique_ptr<StepKernel> kernel_;
};

// A registered fixed-step method's kernel (methods/registry.cpp);
// nullptr for an unknown or adaptive name.
std::unique_ptr<StepKernel> make_step_kernel(const std::string& name);

}  // namespace quadbench
