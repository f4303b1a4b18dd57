#include "analysis/catalogue.hpp"
#include "app/cli.hpp"
#include "methods/registry.hpp"

#include "io/format.hpp"
#include "io/output_dir.hpp"
#include "scenario/experiment.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/interrupt.hpp"
#include "sim/run.hpp"
#include "studies/inputs.hpp"

#include <algorithm>
#include <iostream>

namespace fs = std::filesystem;

namespace quadbench::cli {

// The source tree's scenarios/, where a bare name is looked up after ./scenarios.
const fs::path kSourceScenarios = fs::path(kCheckoutRoot) / "scenarios";

std::string resolve_scenario(const std::string& arg) { return quadbench::resolve_scenario(arg, kSourceScenarios); }

fs::path scenarios_dir() { return quadbench::scenarios_dir(kSourceScenarios); }

std::vector<fs::path> scenario_files() { return quadbench::scenario_files(scenarios_dir()); }

studies::ScenarioSource study_scenarios() { return studies::ScenarioSource(kSourceScenarios); }

namespace {
std::string toml_string(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}
}  // namespace

void SimulationOptions::add_to(CLI::App& cmd) {
  cmd.add_option("--integrator", integrator, "Integrator name (see `quadbench list`)");
  cmd.add_option("--rtol", rtol, "Relative tolerance (adaptive methods)");
  cmd.add_option("--atol", atol, "Absolute tolerance (adaptive methods)");
  cmd.add_option("--dt", dt, "Step size (fixed-step methods)");
  cmd.add_option("--events", events, "Event handling: located (default) or naive");
  cmd.add_flag("--project", project, "CVODE BDF: project R onto SO(3) after each step");
  cmd.add_option("--set", sets, "Override a scenario key: dotted.key=value (TOML value)");
}

std::vector<std::string> SimulationOptions::overrides() const {
  std::vector<std::string> o;
  if (integrator) o.push_back("simulation.integrator=" + toml_string(*integrator));
  if (rtol) o.push_back("simulation.rtol=" + format_number(*rtol));
  if (atol) o.push_back("simulation.atol=" + format_number(*atol));
  if (dt) o.push_back("simulation.dt=" + format_number(*dt));
  if (events) o.push_back("simulation.events=" + toml_string(*events));
  if (project) o.push_back("simulation.project=true");
  o.insert(o.end(), sets.begin(), sets.end());
  return o;
}

// The studies' readers (studies/inputs.cpp), with their refusal turned
// into the CLI's exit 2.
Experiment experiment_or_exit(const std::string& scenario_arg) {
  try {
    return study_scenarios().experiment(scenario_arg);
  } catch (const studies::StudyInputError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
}

std::vector<NamedExperiment> experiments_or_exit() {
  std::vector<NamedExperiment> out;
  for (const fs::path& f : scenario_files()) out.push_back({f.stem().string(), experiment_or_exit(f.string())});
  return out;
}

Scenario load_or_exit(const std::string& scenario_arg, const std::vector<std::string>& overrides) {
  try {
    return study_scenarios().load(scenario_arg, overrides);
  } catch (const studies::StudyInputError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
}

const IntegratorInfo& integrator_or_exit(const Scenario& scenario) {
  try {
    return find_integrator(scenario.simulation.integrator);
  } catch (const std::invalid_argument& e) {
    throw Exit{kExitBadInput, e.what()};
  }
}

RunResult simulate_or_exit(const Scenario& scenario, const ClosedLoop& loop, SampleSink* sink) {
  const IntegratorInfo& info = integrator_or_exit(scenario);
  RunSettings settings = RunSettings::from(scenario.simulation);
  settings.sink = sink;
  try {
    return info.make()->run(loop, settings);
  } catch (const std::invalid_argument& e) {
    throw Exit{kExitBadInput, scenario.source_path + ": " + e.what()};
  }
}

void check_rows_in_memory(const Scenario& scenario, const std::string& command) {
  const SimulationSettings& s = scenario.simulation;
  const double rows = output_row_count(0.0, s.t_final, s.output_step);
  if (rows > kMaxRowsInMemory)
    throw Exit{kExitBadInput, scenario.source_path + ": simulation.t_final / simulation.output_step gives " +
                                  format_number(rows) + " output rows; `quadbench " + command +
                                  "` keeps its runs in memory and takes at most " +
                                  format_number(kMaxRowsInMemory) +
                                  " (raise output_step; `quadbench run` streams any number of rows)"};
}

std::unique_ptr<OutputDir> prepare_output_or_exit(const fs::path& dir) {
  try {
    auto out = std::make_unique<OutputDir>(dir);
    for (const fs::path& p : out->removed_stale())
      std::cerr << "quadbench: removed " << p.string() << " (left by a run that was killed)\n";
    return out;
  } catch (const OutputDir::Error& e) {
    throw Exit{kExitBadInput, e.message};
  }
}

int interrupted_exit(const std::string& what_finished) {
  const int sig = interrupt_signal();
  std::cerr << "quadbench: interrupted by " << signal_name(sig) << "; " << what_finished << "\n";
  return interrupted_exit_status(sig);
}

}  // namespace quadbench::cli
