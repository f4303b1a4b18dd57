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

// More than kZenoEvents state events within kZenoWindow seconds (relative to
// max(1, |t|)) of the first of them end the run as chattering: never a
// grind.  A window of 1e-6 s, 64 events in it, is a switching rate above
// 64 MHz: far beyond any of the loop's own time scales (the fastest, a
// motor lag, is 1e-4 s), so only a run stuck on a switching surface meets
// it, and long enough to stop the slower chatter of an unstable run sliding
// along a rotor clamp (docs/hybrid.md, "Chattering").
inline constexpr int kZenoEvents = 64;
inline constexpr double kZenoWindow = 1e-6;

}  // namespace quadbench
