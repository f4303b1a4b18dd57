// Dop853Pair::run (integrators/dop853.hpp): the stepper of
// integrators/dop853_stepper.hpp without motor lag, instantiated here; with
// motor lag it is dop853_motors.cpp's.
#include "integrators/dop853.hpp"

#include "integrators/dop853_stepper.hpp"

namespace quadbench {

RunResult Dop853Pair::run(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                     const std::string& name) {
  if (loop.has_motors()) return run_with_motors(loop, settings, group, fixed_step, name);
  return rk::run_pair<dop853::Dop853Stepper, false>(loop, settings, group, fixed_step, name);
}

}  // namespace quadbench
