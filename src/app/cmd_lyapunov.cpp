// quadbench lyapunov SCENARIO [--integrator NAME] [--rtol R] [--atol A] [--dt H]
//                             [--set key=value ...] [--out DIR]
//
// Simulates the scenario and evaluates the Lyapunov functions of its
// controller on every output row (docs/model.md §8): DIR/trajectory.csv,
// DIR/lyapunov.csv (t, V, V̇ columns on the same grid) and DIR/lyapunov.json
// (rates, V̇ > 0 intervals, the finite-difference cross-check, c1/c2).
// Default DIR: results/lyapunov/<scenario>/.  Exit 2 on bad input (nothing
// written), 3 when the run failed (what was computed is written, marked
// incomplete).
#include "analysis/lyapunov.hpp"
#include "app/cli.hpp"
#include "integrators/integrator.hpp"
#include "io/atomic_file.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "io/output_dir.hpp"
#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"
#include "sim/trajectory_csv.hpp"

#include <iostream>
#include <memory>

namespace fs = std::filesystem;

namespace quadbench::cli {

namespace {

struct LyapunovOptions {
  std::string scenario;
  SimulationOptions sim;
  std::optional<std::string> out;
};

std::string rate_text(const std::optional<double>& r) {
  return r ? format_number(*r) + " 1/s" : std::string("n/a");
}

int execute_lyapunov(const LyapunovOptions& o) {
  const Scenario scenario = load_or_exit(o.scenario, o.sim.overrides());
  integrator_or_exit(scenario);
  check_rows_in_memory(scenario, "lyapunov");
  const std::unique_ptr<OutputDir> dir =
      prepare_output_or_exit(o.out ? fs::path(*o.out) : fs::path("results") / "lyapunov" / scenario.name);
  const ClosedLoop loop(scenario);
  const RunResult result = simulate_or_exit(scenario, loop);
  const RunSettings& settings = result.settings;
  const LyapunovAnalysis analysis = analyse_lyapunov(loop, result);

  // Everything is formatted before anything is written.
  const std::string trajectory = trajectory_csv(result.samples);
  const std::string values = lyapunov_csv(analysis);
  const std::string report = json_text(lyapunov_json(scenario, result, analysis));
  const fs::path& out_dir = dir->path();
  try {
    atomic_write((out_dir / "trajectory.csv").string(), trajectory);
    atomic_write((out_dir / "lyapunov.csv").string(), values);
    atomic_write((out_dir / "lyapunov.json").string(), report);
  } catch (const std::exception& e) {
    throw Exit{kExitRunFailed, e.what()};
  }
  dir->keep();

  std::cout << scenario.name << " / " << result.integrator << ": "
            << (result.completed() ? "completed" : result.status == RunStatus::interrupted ? "INTERRUPTED" : "FAILED")
            << " at t = "
            << (result.samples.empty() ? settings.t0 : result.samples.back().t) << " s, "
            << result.samples.size() << " rows\n";
  if (!result.completed()) std::cout << "  reason: " << result.reason << "\n";
  if (analysis.cross_terms) {
    const CrossTerms& ct = *analysis.cross_terms;
    std::cout << "  c1 = " << format_number(ct.c1) << (ct.c1_from_scenario ? " (scenario)" : " (default)")
              << ", c2 = " << format_number(ct.c2) << (ct.c2_from_scenario ? " (scenario)" : " (default)")
              << "  [Lee et al. 2010 bounds " << format_number(ct.c1_bound) << ", "
              << format_number(ct.c2_bound) << "]\n";
  }
  for (const FunctionAnalysis& f : analysis.functions) {
    std::cout << "  " << lyapunov_name(f.function) << ": rate " << rate_text(f.overall_rate) << ", "
              << f.positive_intervals.size() << " interval(s) with V-dot > 0";
    if (f.fd_max_relative_mismatch)
      std::cout << ", max |V-dot - FD|/scale = " << format_number(*f.fd_max_relative_mismatch);
    std::cout << "\n";
  }
  for (const std::string& w : analysis.warnings) std::cerr << "quadbench: warning: " << w << "\n";
  std::cout << "  outputs: " << (out_dir / "trajectory.csv").string() << ", "
            << (out_dir / "lyapunov.csv").string() << ", " << (out_dir / "lyapunov.json").string()
            << "\n";
  if (result.status == RunStatus::interrupted)
    return interrupted_exit("the analysis of the rows up to t = " + format_number(result.failure_time) +
                            " s is in the outputs (lyapunov.json: complete false)");
  return result.completed() ? kExitOk : kExitRunFailed;
}

}  // namespace

void add_lyapunov_command(CLI::App& app, int& status) {
  auto options = std::make_shared<LyapunovOptions>();
  CLI::App* cmd = app.add_subcommand(
      "lyapunov", "Simulate a scenario and evaluate its controller's Lyapunov functions (docs/model.md section 8)");
  cmd->add_option("scenario", options->scenario, "Scenario file (or name under scenarios/)")->required();
  options->sim.add_to(*cmd);
  cmd->add_option("--out", options->out, "Output directory (default results/lyapunov/<scenario>)");
  cmd->callback([options, &status] { status = execute_lyapunov(*options); });
}

}  // namespace quadbench::cli
