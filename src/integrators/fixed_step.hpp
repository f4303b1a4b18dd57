// Fixed-step integrators: step kernels behind the one driver (sim/driver.hpp).
//
// FixedStepper adapts a kernel to the driver's Stepper interface: steps
// t_origin + k·h (no accumulated sums; the origin moves to each event), the
// last one before a breakpoint shortened to land on it exactly; the field at
// each step end is evaluated once and is the next step's first stage, the
// interpolant's end slope and the event functions' input (SPEC §12), so N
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

// One step of a method: x(t) → x(t + h).  Kernels are stateless.  `f0` is
// the field at (t, x) — every kernel's first stage (c1 = 0, Y1 = x) — which
// the driver already has: the previous step's end evaluation (SPEC §12), so
// a kernel evaluates stages 2..s only.
class StepKernel {
 public:
  virtual ~StepKernel() = default;
  virtual State step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0) const = 0;
  virtual int stages() const = 0;        // field evaluations per step (the first one included)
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

// Kernels by registry name ("euler", "rk4", "cf4", ...); nullptr if unknown.
std::unique_ptr<StepKernel> make_step_kernel(const std::string& name);

}  // namespace quadbench
