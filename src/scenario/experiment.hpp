// The [benchmark] and [expect] tables of a scenario file (model/experiment.hpp;
// keys in scenarios/SCHEMA.md "Experiment").  Validated like the rest of the
// file: unknown keys, wrong types and bad values are a ConfigError naming
// file, line:column and the dotted key.
#pragma once

#include "model/experiment.hpp"
#include "scenario/loader.hpp"

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench {

// A scenario file with its experiment (load_scenario's checks, then these
// tables; the loader reads them through scenario/experiment_toml.hpp).
// Throws ConfigError.
ScenarioExperiment load_scenario_experiment(const std::string& path);
ScenarioExperiment parse_scenario_experiment(std::string_view text, const std::string& source_name);

// Every integrator the experiment names, checked against `known` (the
// registry's names, which scenario/ does not see): a ConfigError at the
// name's line for the first unknown one.
void check_integrator_names(const Experiment& e, const std::string& file, const std::vector<std::string>& known);

}  // namespace quadbench
