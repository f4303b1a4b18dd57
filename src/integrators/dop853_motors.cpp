// Dop853Pair::run_with_motors (integrators/dop853.hpp): the stepper of
// integrators/dop853_stepper.hpp with the four rotor speeds (docs/model.md
// §15), in a file of its own (the stepper header says why).
#include "integrators/dop853.hpp"

#include "integrators/dop853_stepper.hpp"

namespace quadbench {

RunResult Dop853Pair::run_with_motors(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                                  const std::string& name) {
  return rk::run_pair<dop853::Dop853Stepper, true>(loop, settings, group, fixed_step, name);
}

}  // namespace quadbench
