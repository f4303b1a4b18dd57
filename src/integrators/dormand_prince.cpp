// DormandPrincePair::run (integrators/dormand_prince.hpp): the stepper of
// integrators/dormand_prince_stepper.hpp without motor lag, instantiated here; with
// motor lag it is dormand_prince_motors.cpp's.
#include "integrators/dormand_prince.hpp"

#include "integrators/dormand_prince_stepper.hpp"

namespace quadbench {

RunResult DormandPrincePair::run(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                     const std::string& name) {
  if (loop.has_motors()) return run_with_motors(loop, settings, group, fixed_step, name);
  return rk::run_pair<dopri5::DormandPrinceStepper, false>(loop, settings, group, fixed_step, name);
}

}  // namespace quadbench
