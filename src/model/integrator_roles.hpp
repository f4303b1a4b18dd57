// The integrators other code picks by role rather than by property.  Their
// names are spelled here once (no other file under src/ spells an
// integrator's name but the registry, methods/registry.cpp, whose lines
// for these three use the constants); model/ holds them so that the
// scenario's default needs no arrow up to integrators/.
#pragma once

namespace quadbench {

// What a scenario file that names no integrator runs (SCHEMA.md).
inline constexpr const char* kScenarioDefaultIntegrator = "cvode-bdf";
// compare's reference solution (docs/model.md §7) and its independent cross-check
// (their disagreement is the reference's uncertainty).
inline constexpr const char* kReferenceIntegrator = "cvode-adams";
inline constexpr const char* kCrossCheckIntegrator = "cf4";

}  // namespace quadbench
