// rkmk45 and dp45 (SPEC §13): one adaptive Dormand–Prince 5(4) code, on the
// group (Runge–Kutta–Munthe-Kaas: stages in so(3) with the exact dexpinv,
// R = R_n exp(u^)) or on the flat embedding (R as 9 numbers).
#pragma once

#include "integrators/integrator.hpp"

#include <string>

namespace quadbench {

class DormandPrinceIntegrator final : public Integrator {
 public:
  enum class Geometry { group, flat };
  DormandPrinceIntegrator(Geometry g, std::string name) : geometry_(g), name_(std::move(name)) {}
  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override;
  // The same code at a fixed step settings.dt (no error control): for the
  // order check of SPEC §13 ("at fixed step it shows order 5").
  RunResult run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const;

 private:
  RunResult run_with(const ClosedLoop& loop, const RunSettings& settings, double fixed_step) const;
  Geometry geometry_;
  std::string name_;  // the registry's
};

}  // namespace quadbench
