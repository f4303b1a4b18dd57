#include "studies/inputs.hpp"

#include "analysis/catalogue.hpp"
#include "integrators/integrator.hpp"
#include "methods/registry.hpp"
#include "scenario/experiment.hpp"
#include "scenario/loader.hpp"

namespace fs = std::filesystem;

namespace quadbench::studies {

std::string ScenarioSource::resolve(const std::string& name) const { return resolve_scenario(name, fallback_); }

fs::path ScenarioSource::directory() const { return scenarios_dir(fallback_); }

Scenario ScenarioSource::load(const std::string& name, const std::vector<std::string>& overrides) const {
  try {
    return load_scenario(resolve(name), overrides);
  } catch (const ConfigError& e) {
    throw StudyInputError(e.what());
  }
}

Experiment ScenarioSource::experiment(const std::string& name) const {
  const std::string path = resolve(name);
  std::vector<std::string> known;
  for (const IntegratorInfo& info : integrator_registry()) known.push_back(info.name);
  try {
    ScenarioExperiment se = load_scenario_experiment(path);
    check_integrator_names(se.experiment, path, known);
    return std::move(se.experiment);
  } catch (const ConfigError& e) {
    throw StudyInputError(e.what());
  }
}

RunResult simulate(const Scenario& scenario, const ClosedLoop& loop) {
  const IntegratorInfo* info = nullptr;
  try {
    info = &find_integrator(scenario.simulation.integrator);
  } catch (const std::invalid_argument& e) {
    throw StudyInputError(e.what());
  }
  try {
    return info->make()->run(loop, RunSettings::from(scenario.simulation));
  } catch (const std::invalid_argument& e) {
    throw StudyInputError(scenario.source_path + ": " + e.what());
  }
}

}  // namespace quadbench::studies
