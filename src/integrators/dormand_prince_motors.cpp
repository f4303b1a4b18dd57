// DormandPrincePair::run_with_motors (integrators/dormand_prince.hpp): the stepper of
// integrators/dormand_prince_stepper.hpp with the four rotor speeds (docs/model.md
// §15), in a file of its own (the stepper header says why).
#include "integrators/dormand_prince.hpp"

#include "integrators/dormand_prince_stepper.hpp"

namespace quadbench {

RunResult DormandPrincePair::run_with_motors(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                                  const std::string& name) {
  return rk::run_pair<dopri5::DormandPrinceStepper, true>(loop, settings, group, fixed_step, name);
}

}  // namespace quadbench
