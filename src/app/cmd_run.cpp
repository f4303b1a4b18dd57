// quadbench run SCENARIO [--integrator NAME] [--rtol R] [--atol A] [--dt H]
//                        [--events located|naive] [--set key=value ...] [--out DIR]
#include "analysis/summary.hpp"
#include "app/cli.hpp"
#include "integrators/integrator.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "io/output_dir.hpp"
#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"
#include "sim/trajectory_csv.hpp"

#include <iostream>
#include <memory>
#include <optional>

namespace fs = std::filesystem;

namespace quadbench::cli {

namespace {

struct RunOptions {
  std::string scenario;
  SimulationOptions sim;
  std::optional<std::string> out;
};

int execute_run(const RunOptions& o) {
  const Scenario scenario = load_or_exit(o.scenario, o.sim.overrides());
  const std::string& integrator = integrator_or_exit(scenario).name;
  const ClosedLoop loop(scenario);

  // Preflight (issue 11): the directory is created, proved writable and
  // locked before integrating, and the rows stream into its temp file, so
  // neither a bad --out nor a long run is found out at the end.
  const fs::path out_dir =
      o.out ? fs::path(*o.out) : fs::path("results") / "runs" / scenario.name / integrator;
  const std::unique_ptr<OutputDir> dir = prepare_output_or_exit(out_dir);
  std::optional<TrajectoryFile> trajectory;
  try {
    trajectory.emplace(*dir / "trajectory.csv", loop.mixer() != nullptr, loop.has_motors());
  } catch (const std::exception& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  const RunResult result = simulate_or_exit(scenario, loop, &*trajectory);
  const RunSettings& settings = result.settings;
  try {
    trajectory->commit();
    write_json((*dir / "summary.json").string(),
                 summary_json(scenario, result, trajectory->last(), trajectory->rows()));
  } catch (const std::exception& e) {
    throw Exit{kExitRunFailed, e.what()};
  }
  dir->keep();
  const Counters& c = result.counters;
  const char* status = result.completed() ? "completed"
                       : result.status == RunStatus::interrupted ? "INTERRUPTED"
                                                                 : "FAILED";
  std::cout << scenario.name << " / " << result.integrator << ": " << status << " at t = "
            << (trajectory->last() ? trajectory->last()->t : settings.t0) << " s, " << c.steps
            << " steps, " << c.field_evals_total << " field evaluations (+" << c.output_evals
            << " for output columns), " << result.events.size() << " events, " << trajectory->rows()
            << " rows, " << result.wall_seconds << " s wall\n";
  if (!result.completed()) std::cout << "  reason: " << result.reason << "\n";
  std::cout << "  outputs: " << (*dir / "trajectory.csv").string() << ", "
            << (*dir / "summary.json").string() << "\n";
  if (result.status == RunStatus::interrupted)
    return interrupted_exit("the rows up to t = " + format_number(result.failure_time) +
                            " s are in the outputs (summary.json: status interrupted)");
  return result.completed() ? kExitOk : kExitRunFailed;
}

}  // namespace

void add_run_command(CLI::App& app, int& status) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Simulate one scenario with one integrator");
  cmd->add_option("scenario", options->scenario, "Scenario file (or name under scenarios/)")->required();
  options->sim.add_to(*cmd);
  cmd->add_option("--out", options->out,
                  "Output directory (default results/runs/<scenario>/<integrator>)");
  cmd->callback([options, &status] { status = execute_run(*options); });
}

}  // namespace quadbench::cli
