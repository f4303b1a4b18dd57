// The runtime interface every integrator implements: fixed-step kernels
// (integrators/), the SUNDIALS solvers (sundials/) and the peers' adapters
// all run behind it.  Which integrators exist is the registry's business
// (methods/registry.hpp), one folder above both implementations.
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

namespace quadbench {

// A count per step that the method does not fix (an iteration or the
// solver decides): stages of lgvi and of the SUNDIALS solvers.
inline constexpr int kVariableCount = -1;

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Integrates the closed loop over [settings.t0, settings.t_final], honouring
  // the scenario's events as settings.events says, recording the output grid
  // and every event.  Never throws for a numerical failure: the result says
  // `failed` with the reason and keeps what was computed.
  virtual RunResult run(const ClosedLoop& loop, const RunSettings& settings) const = 0;
};

}  // namespace quadbench
