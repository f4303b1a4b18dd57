// rkmk45 and dp45 (docs/model.md §13): one adaptive Dormand–Prince 5(4) code, on the
// group or on the flat embedding (integrators/adaptive_rk_integrator.hpp).
#pragma once

#include "integrators/adaptive_rk_integrator.hpp"

#include <string>

namespace quadbench {

struct DormandPrincePair {
  // fixed_step > 0: that fixed step, no error control.
  static RunResult run(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                       const std::string& name);
  // The same with motor lag (the loop's has_motors()): run() calls it.
  static RunResult run_with_motors(const ClosedLoop& loop, const RunSettings& settings, bool group,
                                   double fixed_step, const std::string& name);
};

using DormandPrinceIntegrator = AdaptiveRkIntegrator<DormandPrincePair>;

}  // namespace quadbench
