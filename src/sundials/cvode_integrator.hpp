// SUNDIALS CVODE (6.4) behind the Integrator interface.  This directory is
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

}  // namespace quadbench
