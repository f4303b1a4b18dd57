// quadbench compare SCENARIO [--integrators LIST] [--dt LIST] [--tol LIST]
//                            [--events located|naive|both] [--repeat N] [--out DIR]
#include "analysis/compare.hpp"
#include "app/cli.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "io/output_dir.hpp"

#include <iomanip>
#include <iostream>
#include <memory>

namespace fs = std::filesystem;

namespace quadbench::cli {

namespace {

struct CompareOptions {
  std::string scenario;
  std::vector<std::string> integrators;
  std::vector<double> dts = CompareSpec{}.dts;
  std::vector<double> tols = CompareSpec{}.tols;
  std::string events = "located";
  int repeat = 1;
  std::vector<std::string> sets;
  std::optional<std::string> out;
};

int execute_compare(const CompareOptions& o) {
  const Scenario scenario = load_or_exit(o.scenario, o.sets);
  CompareSpec spec;
  spec.integrators = o.integrators;
  spec.dts = o.dts;
  spec.tols = o.tols;
  spec.repeat = o.repeat;
  if (o.events == "located") {
    spec.events = {EventHandling::located};
  } else if (o.events == "naive") {
    spec.events = {EventHandling::naive};
  } else if (o.events == "both") {
    spec.events = {EventHandling::located, EventHandling::naive};
  } else {
    throw Exit{kExitBadInput, "--events: expected located, naive or both (got '" + o.events + "')"};
  }
  if (const std::string problem = compare_settings_problem(spec, scenario.simulation.t_final); !problem.empty())
    throw Exit{kExitBadInput, "--" + problem};
  int total = 0;
  try {
    total = comparison_run_count(spec);
  } catch (const std::invalid_argument& e) {
    throw Exit{kExitBadInput, std::string("--integrators: ") + e.what()};
  }
  check_rows_in_memory(scenario, "compare");
  const std::unique_ptr<OutputDir> dir =
      prepare_output_or_exit(o.out ? fs::path(*o.out) : fs::path("results") / "compare" / scenario.name);
  int done = 0;
  const CompareResult result = run_comparison(scenario, spec, [&](const std::string& what) {
    std::cout << "[" << ++done << "/" << total << "] " << scenario.name << ": " << what << "\n" << std::flush;
  });
  try {
    atomic_write((*dir / "compare.csv").string(), compare_csv(result));
    atomic_write((*dir / "timeseries.csv").string(), timeseries_csv(result));
    write_json((*dir / "compare.json").string(), compare_json(result, spec));
  } catch (const std::exception& e) {
    throw Exit{kExitRunFailed, e.what()};
  }
  dir->keep();
  if (result.interrupted)
    return interrupted_exit(std::to_string(result.runs_done) + " of " + std::to_string(result.runs_planned) +
                            " runs finished; they are in " + (*dir / "compare.csv").string() +
                            " (compare.json: complete false)");
  if (result.reference.available) {
    std::cout << "reference uncertainty (max disagreement with the cross-check): position "
              << result.reference.uncertainty_pos << " m, attitude " << result.reference.uncertainty_att
              << " rad; errors ranked by " << result.primary_metric << "\n";
  } else {
    std::cout << "no reference: " << result.reference.reason << "\n";
  }
  std::cout << "outputs: " << (*dir / "compare.csv").string() << ", " << (*dir / "compare.json").string()
            << ", " << (*dir / "timeseries.csv").string() << "\n";
  return result.reference.available ? kExitOk : kExitRunFailed;
}

}  // namespace

void add_compare_command(CLI::App& app, int& status) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand("compare", "Accuracy and cost of integrators against a reference");
  cmd->add_option("scenario", o->scenario, "Scenario file (or name under scenarios/)")->required();
  cmd->add_option("--integrators", o->integrators, "Comma-separated integrator names (default: all)")
      ->delimiter(',');
  cmd->add_option("--dt", o->dts, "Comma-separated steps for fixed-step methods")->delimiter(',');
  cmd->add_option("--tol", o->tols, "Comma-separated tolerances (rtol = atol) for CVODE")->delimiter(',');
  cmd->add_option("--events", o->events, "located, naive or both");
  cmd->add_option("--repeat", o->repeat, "Runs per setting; wall time is their median")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (TOML value)");
  cmd->add_option("--out", o->out, "Output directory (default results/compare/<scenario>)");
  cmd->callback([o, &status] { status = execute_compare(*o); });
}

}  // namespace quadbench::cli
