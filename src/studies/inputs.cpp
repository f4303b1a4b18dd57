#include "studies/inputs.hpp"

#include "analysis/catalogue.hpp"
#include "integrators/integrator.hpp"
#include "methods/registry.hpp"
#include "scenario/experiment.hpp"
#include "scenario/loader.hpp"
#include "analysis/summary.hpp"
#include "io/atomic_file.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "sim/trajectory_csv.hpp"

#include <cmath>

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

StudyRun simulate(const ScenarioSource& scenarios, const std::string& name,
                  const std::vector<std::string>& overrides) {
  StudyRun run{.scenario = scenarios.load(name, overrides), .result = {}};
  const ClosedLoop loop(run.scenario);
  run.result = simulate(run.scenario, loop);
  return run;
}

void write_run(const fs::path& dir, const Scenario& scenario, const RunResult& r) {
  atomic_write((dir / "trajectory.csv").string(), trajectory_csv(r.samples));
  write_json((dir / "summary.json").string(), summary_json(scenario, r));
}

std::string setting_of(const Scenario& scenario) {
  const bool fixed = find_integrator(scenario.simulation.integrator).fixed_step;
  return fixed ? "dt=" + format_number(scenario.simulation.dt) : "rtol=" + format_number(scenario.simulation.rtol);
}

double max_position_difference(const RunResult& a, const RunResult& b) {
  double worst = -INFINITY;
  std::size_t j = 0;
  for (const Sample& row : a.samples) {
    while (j < b.samples.size() && b.samples[j].t < row.t) ++j;
    if (j < b.samples.size() && b.samples[j].t == row.t)
      worst = std::max(worst, (row.x.p - b.samples[j].x.p).norm());
  }
  return worst == -INFINITY ? INFINITY : worst;
}

std::string number_override(const std::string& key, double value) { return key + "=" + format_number(value); }

std::string string_override(const std::string& key, const std::string& value) {
  return key + "=\"" + value + "\"";
}

}  // namespace quadbench::studies
