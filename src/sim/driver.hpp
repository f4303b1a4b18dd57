// The one integration driver (docs/model.md §4, §12): output grid, time events (a
// step is made to land on each breakpoint), state events (detected by a
// sign change of the event functions over a step and located on the
// method's interpolant by Illinois false position, to 1e-12 s, then one
// exact re-step to the root), mode switches and restarts, budgets (steps
// and wall clock, checked after every step, so they hold inside a solver's
// run), event chattering (Zeno) guard, the sample sink, and the counters.
// Every method — fixed-step kernels, rkmk45/dp45, CVODE, ARKODE and the
// peers' adapters — plugs in as a Stepper, so no method can be favoured or
// penalised by its bookkeeping.
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/run.hpp"
#include "sim/stepper.hpp"

#include <string>

namespace quadbench {

// Integrates the closed loop with `stepper` over [settings.t0,
// settings.t_final].  Never throws for a numerical failure: the result says
// `failed` with the reason and keeps what was computed.  Throws
// std::invalid_argument for settings no method could run.
RunResult integrate(const ClosedLoop& loop, const RunSettings& settings, Stepper& stepper,
                    const std::string& name);

// An event firing more often than this within kZenoWindow seconds (relative
// to max(1, |t|)) ends the run as chattering (issue 14): never a grind.
inline constexpr int kZenoEvents = 64;
inline constexpr double kZenoWindow = 1e-9;

}  // namespace quadbench
