// rkmk853 and dp853: one adaptive Dormand–Prince 8(5,3) code (Hairer's
// DOP853), on the group (Runge–Kutta–Munthe-Kaas: stages in so(3) with the
// exact dexpinv, R = R_n exp(u^)) or on the flat embedding (R as 9 numbers)
// — as rkmk45/dp45 are for DP5(4) (integrators/dormand_prince.hpp).
#pragma once

#include "integrators/integrator.hpp"

#include <string>

namespace quadbench {

class Dop853Integrator final : public Integrator {
 public:
  enum class Geometry { group, flat };
  Dop853Integrator(Geometry g, std::string name) : geometry_(g), name_(std::move(name)) {}
  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override;
  // The same code at a fixed step settings.dt (no error control): for the
  // order check ("at fixed step it shows order 8").
  RunResult run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const;

 private:
  RunResult run_with(const ClosedLoop& loop, const RunSettings& settings, double fixed_step) const;
  Geometry geometry_;
  std::string name_;  // the registry's
};

}  // namespace quadbench
