// quadbench run SCENARIO [--integrator NAME] [--rtol R] [--atol A] [--dt H]
//                        [--events located|naive] [--set key=value ...] [--out DIR]
#include "app/cli.hpp"
#include "app/output.hpp"
#include "integrators/integrator.hpp"
#include "sim/closed_loop.hpp"

#include <iostream>
#include <memory>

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
  const ClosedLoop loop(scenario);
  const RunResult result = simulate_or_exit(scenario, loop);
  const RunSettings& settings = result.settings;

  const fs::path out_dir =
      o.out ? fs::path(*o.out) : fs::path("results") / "runs" / scenario.name / result.integrator;
  try {
    atomic_write((out_dir / "trajectory.csv").string(), trajectory_csv(result.samples));
    atomic_write((out_dir / "summary.json").string(), summary_json(scenario, result).dump(2) + "\n");
  } catch (const std::exception& e) {
    throw Exit{kExitRunFailed, e.what()};
  }
  const Counters& c = result.counters;
  std::cout << scenario.name << " / " << result.integrator << ": "
            << (result.completed() ? "completed" : "FAILED") << " at t = "
            << (result.samples.empty() ? settings.t0 : result.samples.back().t) << " s, "
            << c.steps << " steps, " << c.field_evals_total << " field evaluations (+"
            << c.output_evals << " for output columns), "
            << result.events.size() << " events, " << result.wall_seconds << " s wall\n";
  if (!result.completed()) std::cout << "  reason: " << result.reason << "\n";
  std::cout << "  outputs: " << (out_dir / "trajectory.csv").string() << ", "
            << (out_dir / "summary.json").string() << "\n";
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
