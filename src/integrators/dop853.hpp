// rkmk853 and dp853: one adaptive Dormand–Prince 8(5,3) code (Hairer's
// DOP853), on the group or on the flat embedding
// (integrators/adaptive_rk_integrator.hpp) — as rkmk45/dp45 are for DP5(4).
#pragma once

#include "integrators/adaptive_rk_integrator.hpp"

#include <string>

namespace quadbench {

struct Dop853Pair {
  // fixed_step > 0: that fixed step, no error control.
  static RunResult run(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                       const std::string& name);
  // The same with motor lag (the loop's has_motors()): run() calls it.
  static RunResult run_with_motors(const ClosedLoop& loop, const RunSettings& settings, bool group,
                                   double fixed_step, const std::string& name);
};

using Dop853Integrator = AdaptiveRkIntegrator<Dop853Pair>;

}  // namespace quadbench
