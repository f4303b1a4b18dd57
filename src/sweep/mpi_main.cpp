// quadbench_mpi FILE [--samples N] [--seed S] [--threads N] [--out DIR]
//                    [--keep-trajectories K] [--quiet]
//
// `quadbench sweep` over MPI ranks (docs/model.md §14): rank r runs samples
// r, r + K, r + 2K, … (cyclic, so every rank gets a mix of grid cells and of
// cheap and expensive samples) on its own thread pool; rank 0 gathers the
// outcomes, puts them in index order and writes sweep.csv and sweep.json
// with the same writer as the threaded command — the same bytes as one
// process (the throughput block of sweep.json aside).
//
//   mpirun -np 4 quadbench_mpi scenarios/sweeps/region_of_attraction_gtc.toml
//
// Exit status as quadbench: 0 success, 2 bad input, 3 a failure writing.
#include "sweep/runner.hpp"

#include <CLI/CLI.hpp>
#include <mpi.h>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <vector>

namespace {

using namespace quadbench;

int run(int argc, char** argv, int rank, int size) {
  CLI::App app{"quadbench_mpi: a quadbench sweep over MPI ranks (docs/model.md §14)"};
  std::string file;
  std::optional<std::uint64_t> samples, seed;
  unsigned threads = 1;
  std::optional<std::string> out;
  std::uint64_t keep = 0;
  bool quiet = false;
  app.add_option("file", file, "Sweep file")->required();
  app.add_option("--samples", samples, "Number of samples (default: the file's)");
  app.add_option("--seed", seed, "Generator seed (default: the file's)");
  app.add_option("--threads", threads, "Worker threads per rank (default 1: one rank per core)");
  app.add_option("--out", out, "Output directory (default results/sweeps/<name>)");
  app.add_option("--keep-trajectories", keep, "Write trajectories/sample_<i>.csv for the first K samples");
  app.add_flag("--quiet", quiet, "No progress lines on stderr");
  bool no_certify = false;
  app.add_flag("--no-certify", no_certify, "Skip [certify]: verdicts are the fast integrator's (docs/sweeps.md)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Every rank parses the same arguments and fails alike; rank 0 speaks.
    if (rank == 0) return app.exit(e) == 0 ? 0 : 2;
    return e.get_exit_code() == 0 ? 0 : 2;
  }
  sweep::SweepSpec spec;
  try {
    spec = sweep::load_sweep(file, samples, seed);
    if (no_certify) spec.certify.enabled = false;
  } catch (const ConfigError& e) {
    if (rank == 0) std::cerr << "quadbench_mpi: " << e.what() << "\n";
    return 2;
  }
  if (threads < 1) {
    if (rank == 0) std::cerr << "quadbench_mpi: --threads must be >= 1\n";
    return 2;
  }
  const std::string out_dir = out ? *out : (std::filesystem::path("results") / "sweeps" / spec.name).string();

  std::vector<std::uint64_t> mine;
  for (std::uint64_t i = static_cast<std::uint64_t>(rank); i < spec.samples; i += static_cast<std::uint64_t>(size))
    mine.push_back(i);
  sweep::PoolOptions pool;
  pool.threads = threads;
  pool.keep_trajectories = keep;
  pool.out_dir = out_dir;
  pool.progress = !quiet && rank == 0;
  pool.progress_label = spec.name + " (rank 0 of " + std::to_string(size) + "): ";

  MPI_Barrier(MPI_COMM_WORLD);
  const double start = MPI_Wtime();
  std::vector<sweep::SampleOutcome> outcomes = sweep::run_samples(spec, mine, pool);

  // Gather: every rank's outcomes as bytes, concatenated on rank 0.
  std::string buffer;
  for (const auto& o : outcomes) sweep::serialize(o, buffer);
  if (buffer.size() > static_cast<std::size_t>(INT_MAX)) {
    std::cerr << "quadbench_mpi: rank " << rank << ": outcome buffer over 2 GiB; use more ranks\n";
    MPI_Abort(MPI_COMM_WORLD, 3);
  }
  const int count = static_cast<int>(buffer.size());
  std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank == 0) {
    long long total = 0;
    for (int r = 0; r < size; ++r) {
      displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
      total += counts[static_cast<std::size_t>(r)];
    }
    if (total > INT_MAX) {
      std::cerr << "quadbench_mpi: gathered outcomes over 2 GiB\n";
      MPI_Abort(MPI_COMM_WORLD, 3);
    }
    all.resize(static_cast<std::size_t>(total));
  }
  MPI_Gatherv(buffer.data(), count, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, 0,
              MPI_COMM_WORLD);
  const double wall = MPI_Wtime() - start;
  if (rank != 0) return 0;

  // Index order, whatever rank ran what.
  std::vector<sweep::SampleOutcome> ordered(spec.samples);
  std::vector<bool> seen(spec.samples, false);
  std::size_t pos = 0;
  while (pos < all.size()) {
    sweep::SampleOutcome o = sweep::deserialize(all, pos);
    if (o.draw.index >= spec.samples || seen[o.draw.index]) {
      std::cerr << "quadbench_mpi: internal error: sample " << o.draw.index << " gathered twice or out of range\n";
      return 1;
    }
    seen[o.draw.index] = true;
    ordered[o.draw.index] = std::move(o);
  }
  for (std::uint64_t i = 0; i < spec.samples; ++i) {
    if (!seen[i]) {
      std::cerr << "quadbench_mpi: internal error: sample " << i << " missing\n";
      return 1;
    }
  }
  sweep::Throughput t;
  t.wall_seconds = wall;
  t.threads = threads;
  t.ranks = size;
  try {
    sweep::write_sweep(spec, ordered, t, out_dir);
  } catch (const std::exception& e) {
    std::cerr << "quadbench_mpi: " << e.what() << "\n";
    return 3;
  }
  std::uint64_t ok = 0;
  for (const auto& s : ordered) ok += s.metrics.success ? 1 : 0;
  std::cout << spec.name << ": " << ordered.size() << " samples, " << ok << " successful, " << wall << " s wall on "
            << size << " ranks x " << threads << " threads\n"
            << "  outputs: " << (std::filesystem::path(out_dir) / "sweep.csv").string() << ", "
            << (std::filesystem::path(out_dir) / "sweep.json").string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int status = 1;
  try {
    status = run(argc, argv, rank, size);
  } catch (const std::exception& e) {
    std::cerr << "quadbench_mpi: rank " << rank << ": internal error: " << e.what() << "\n";
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return status;
}
