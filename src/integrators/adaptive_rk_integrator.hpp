// The adaptive embedded Runge–Kutta pairs as Integrators (docs/model.md §13):
// rkmk45/dp45 (Dormand–Prince 5(4), integrators/dormand_prince.hpp) and
// rkmk853/dp853 (Hairer's DOP853, integrators/dop853.hpp), each on the group
// (Runge–Kutta–Munthe-Kaas: stages in so(3) with the exact dexpinv,
// R = R_n exp(u^)) or on the flat embedding (R as 9 numbers).  A pair
// supplies `Pair::run(loop, settings, group, fixed_step, name)`, which runs
// its stepper (integrators/adaptive_rk.hpp) through the driver.
#pragma once

#include "integrators/integrator.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace quadbench {

enum class RkGeometry { group, flat };

template <class Pair>
class AdaptiveRkIntegrator final : public Integrator {
 public:
  using Geometry = RkGeometry;
  AdaptiveRkIntegrator(Geometry g, std::string name) : geometry_(g), name_(std::move(name)) {}

  RunResult run(const ClosedLoop& loop, const RunSettings& settings) const override {
    if (!(settings.rtol > 0.0) || !(settings.atol > 0.0))
      throw std::invalid_argument(name_ + ": rtol and atol must be > 0");
    if (settings.project) throw std::invalid_argument(name_ + " has no projection option");
    return Pair::run(loop, settings, geometry_ == Geometry::group, 0.0, name_);
  }
  // The same code at a fixed step settings.dt (no error control): for the
  // order checks of docs/model.md §13 (order 5 for rkmk45/dp45, 8 for rkmk853/dp853).
  RunResult run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const {
    if (!(settings.dt > 0.0)) throw std::invalid_argument(name_ + " at a fixed step: dt must be > 0");
    return Pair::run(loop, settings, geometry_ == Geometry::group, settings.dt, name_);
  }

 private:
  Geometry geometry_;
  std::string name_;  // the registry's
};

}  // namespace quadbench
