// The controller registry: the one list of control laws, their facts and
// their factories (control/law.hpp), as methods/registry.hpp is for the
// integrators.  The loader takes controller.type's choices and each key's
// applicability from it, ClosedLoop builds the law with it, the Lyapunov
// analysis asks it which functions apply, and `quadbench list` prints it.
//
// The built-in laws are listed once, in registry.cpp; a law written outside
// src/ joins with register_controller() before its scenarios are loaded
// (examples/custom_controller, docs/extending.md "A control law").
#pragma once

#include "control/law.hpp"

#include <string_view>
#include <deque>
#include <vector>

namespace quadbench {

// Every law, the built-in ones first in a fixed order, then the registered
// ones in the order they were registered.
const std::deque<ControlLawInfo>& controller_registry();
// The entry named `name`, or null.
const ControlLawInfo* find_controller(std::string_view name);
// The entry named `name`; throws std::invalid_argument listing the names.
const ControlLawInfo& controller_info(std::string_view name);
// Adds a law.  Throws std::invalid_argument when its name is empty or
// taken, its factory is missing or an own key is not a one-level generic
// controller.* row (an optional one needs its owned_default).  Its keys
// are checked against the schema when a scenario selects it.  Not thread-safe: register before
// loading scenarios or starting sweeps.
void register_controller(ControlLawInfo info);

}  // namespace quadbench
