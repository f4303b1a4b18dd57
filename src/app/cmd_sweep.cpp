// quadbench sweep FILE [--samples N] [--seed S] [--threads N] [--out DIR]
//                      [--keep-trajectories K] [--quiet]
//
// Monte Carlo and grid studies of a base scenario (docs/model.md §14): every sample is
// the base scenario with the sample's --set strings, run on a thread pool;
// sweep.csv (one row per sample, index order) and sweep.json are the same
// at any thread count.
#include "app/cli.hpp"
#include "io/format.hpp"
#include "sim/interrupt.hpp"
#include "sweep/runner.hpp"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numeric>

namespace quadbench::cli {

namespace {

struct SweepOptions {
  std::string file;
  std::optional<std::uint64_t> samples;
  std::optional<std::uint64_t> seed;
  unsigned threads = sweep::default_threads();
  std::optional<std::string> out;
  std::uint64_t keep_trajectories = 0;
  bool quiet = false;
  bool no_certify = false;
};

int execute_sweep(const SweepOptions& o) {
  sweep::SweepSpec spec;
  try {
    spec = sweep::load_sweep(o.file, o.samples, o.seed);
    if (o.no_certify) spec.certify.enabled = false;
  } catch (const ConfigError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  if (o.threads < 1) throw Exit{kExitBadInput, "--threads must be >= 1"};
  const std::string out_dir =
      o.out ? *o.out : (std::filesystem::path("results") / "sweeps" / spec.name).string();
  std::vector<std::uint64_t> indices(spec.samples);
  std::iota(indices.begin(), indices.end(), std::uint64_t{0});
  sweep::PoolOptions pool;
  pool.threads = o.threads;
  pool.keep_trajectories = o.keep_trajectories;
  pool.out_dir = out_dir;
  pool.progress = !o.quiet;
  pool.progress_label = spec.name + ": ";
  const auto start = std::chrono::steady_clock::now();
  std::vector<sweep::SampleOutcome> outcomes;
  try {
    outcomes = sweep::run_samples(spec, indices, pool);
  } catch (const std::exception& e) {
    throw Exit{kExitRunFailed, e.what()};
  }
  if (interrupt_requested())
    return interrupted_exit("the sweep was stopped before all " + std::to_string(spec.samples) +
                            " samples ran; nothing written (statistics over a partial sweep would mislead)");
  sweep::Throughput t;
  t.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  t.threads = o.threads;
  try {
    sweep::write_sweep(spec, outcomes, t, out_dir);
  } catch (const std::exception& e) {
    throw Exit{kExitRunFailed, e.what()};
  }
  std::uint64_t ok = 0, checked = 0, changed = 0;
  for (const auto& s : outcomes) {
    ok += s.metrics.success ? 1 : 0;
    checked += s.cert.checked ? 1 : 0;
    changed += s.cert.verdict_changed ? 1 : 0;
  }
  std::cout << spec.name << ": " << outcomes.size() << " samples, " << ok << " successful, " << t.wall_seconds
            << " s wall on " << o.threads << " threads ("
            << static_cast<double>(outcomes.size()) / std::max(t.wall_seconds, 1e-12) * 60.0 << " samples/min)\n"
            << "  certification: "
            << (spec.certify.enabled ? std::to_string(checked) + " samples re-run with " + spec.certify.integrator + " (rtol " +
                                           format_number(spec.certify.rtol) + "), " + std::to_string(changed) +
                                           " verdicts changed"
                                     : std::string("off (verdicts unverified)"))
            << "\n"
            << "  outputs: " << (std::filesystem::path(out_dir) / "sweep.csv").string() << ", "
            << (std::filesystem::path(out_dir) / "sweep.json").string() << "\n";
  return kExitOk;
}

}  // namespace

void add_sweep_command(CLI::App& app, int& status) {
  auto options = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand("sweep", "Monte Carlo / grid study of a scenario (docs/model.md §14)");
  cmd->add_option("file", options->file, "Sweep file (scenarios/sweeps/*.toml)")->required();
  cmd->add_option("--samples", options->samples, "Number of samples (default: the file's)");
  cmd->add_option("--seed", options->seed, "Generator seed (default: the file's)");
  cmd->add_option("--threads", options->threads, "Worker threads (default: all cores)");
  cmd->add_option("--out", options->out, "Output directory (default results/sweeps/<name>)");
  cmd->add_option("--keep-trajectories", options->keep_trajectories,
                  "Write trajectories/sample_<i>.csv for the first K samples");
  cmd->add_flag("--quiet", options->quiet, "No progress lines on stderr");
  cmd->add_flag("--no-certify", options->no_certify,
                "Skip [certify]: verdicts are the fast integrator's, unverified (docs/sweeps.md)");
  cmd->callback([options, &status] { status = execute_sweep(*options); });
}

}  // namespace quadbench::cli
