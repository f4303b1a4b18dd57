// SUNDIALS CVODE and ARKODE (6.4) behind the Integrator interface.  This directory is
// the only place that includes SUNDIALS headers.
#pragma once

#include "integrators/integrator.hpp"

#include <string>

namespace quadbench {

class CvodeIntegrator final : public Integrator {
 public:
  enum class Method { bdf, adams };
  CvodeIntegrator(Method method, std::string name) : method_(method), name_(std::move(name)) {}
  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override;

 private:
  Method method_;
  std::string name_;  // the registry's
};

}  // namespace quadbench

namespace quadbench {

// SUNDIALS ARKODE ERKStep with the Dormand–Prince 5(4) table (FSAL, 7 stages,
// 6 new field evaluations per accepted step): adaptive explicit Runge–Kutta,
// so adaptive explicit stepping is represented next to CVODE's multistep
// methods.  Same driver, events and counters as CVODE.
class ArkodeErkIntegrator final : public Integrator {
 public:
  explicit ArkodeErkIntegrator(std::string name) : name_(std::move(name)) {}
  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override;

 private:
  std::string name_;  // the registry's
};

// SUNDIALS ARKODE ARKStep with Kennedy & Carpenter's additive pair
// ARK4(3)6L[2]SA (ARKODE_ARK436L2SA_ERK_6_3_4 + _DIRK_6_3_4; order 4, an
// embedded order 3, 6 stages, the implicit table an L-stable ESDIRK): an
// IMEX method (docs/model.md §5).  The closed loop names its stiff
// relaxation entries, f_i = d_i·y_i + g_i(the others) with a constant
// d_i < 0 (the motor lag, d = −1/τ on the rotor speeds); their whole rates
// are integrated implicitly, everything else explicitly.  The Newton
// matrix's Jacobian diag(d) is given by hand (no difference quotients), and
// each implicit stage is one Newton iteration with one diagonal
// (zero-bandwidth band) solve.  Without such entries (the 18-state field)
// the explicit table runs alone.  Same driver, events and interpolant
// (cubic Hermite) as arkode-erk.
class ArkodeImexIntegrator final : public Integrator {
 public:
  explicit ArkodeImexIntegrator(std::string name) : name_(std::move(name)) {}
  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override;
  // The same method at the fixed step settings.dt (ARKStepSetFixedStep, no
  // error control): for the observed-order check of docs/model.md §5.
  RunResult run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const;

 private:
  RunResult run_with(const ClosedLoop& loop, const RunSettings& settings, double fixed_step) const;
  std::string name_;  // the registry's
};

}  // namespace quadbench
