// Running a sweep (docs/model.md §14): one sample = one run of the base scenario with
// the sample's --set strings; a thread pool runs any subset of the samples
// (all of them, or one MPI rank's share) and returns the outcomes in the
// order asked for; the writers turn the outcomes, in index order, into
// sweep.csv and sweep.json.  Nothing here depends on how many threads or
// ranks ran the samples, so the files are the same bytes at any parallelism
// (sweep.json's throughput block aside).
#pragma once

#include "sweep/metrics.hpp"
#include "sweep/samples.hpp"
#include "sweep/sweep_file.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace quadbench::sweep {

struct SampleOutcome {
  SampleDraw draw;
  SampleMetrics metrics;  // of the run that gave the verdict (field_evals: the fast run's)
  Certificate cert;
};

// Why the verifier re-runs a sample (docs/model.md §14.1), decided from the
// fast run alone, so the choice is the same at any thread or rank count.
enum class RecheckReason { none, failure, borderline, all, audit };
// `heading_threshold`: the sample's controller.heading_margin when its law
// has the heading_singular event, NaN otherwise.
RecheckReason recheck_reason(const SweepSpec& spec, const SampleMetrics& fast, std::uint64_t index,
                             double heading_threshold);
// True when the audit draws sample `index`: uniform(seed, index, kAuditDraw) < audit.
bool audit_draws(const SweepSpec& spec, std::uint64_t index);

// Runs sample `index` with the sweep's integrator and, when certification
// asks for it, again with the verifier; the verdict is the verifier's then.
// Never throws for a bad sample: a value the scenario refuses is status
// "invalid", a solver failure "failed", anything else the run throws
// "error", each with its reason.  `trajectory` non-null: the fast run keeps
// its rows and their trajectory.csv text is returned there.
SampleOutcome run_sample(const SweepSpec& spec, std::uint64_t index, std::string* trajectory = nullptr);

struct PoolOptions {
  unsigned threads = 1;
  std::uint64_t keep_trajectories = 0;  // the first K sample indices keep trajectory.csv
  std::string out_dir;                  // trajectories/ goes here
  bool progress = true;                 // done/total, rate, estimate on stderr
  std::string progress_label;
};

// Runs the samples `indices` on a pool of std::threads (an atomic counter
// hands out the next index; each result lands in its own slot, so the
// returned vector follows `indices` whatever the interleaving).
std::vector<SampleOutcome> run_samples(const SweepSpec& spec, const std::vector<std::uint64_t>& indices,
                                       const PoolOptions& options);

struct Throughput {
  double wall_seconds = 0.0;
  unsigned threads = 1;
  int ranks = 1;
};

// sweep.csv: index, the varied columns, set, then kMetricColumns.
std::string sweep_csv(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes);
// sweep.json: the sweep, fixed_set, success rates with Wilson intervals
// (overall, per grid cell, per bin), quantiles, throughput, versions.
nlohmann::ordered_json sweep_json(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes,
                                  const Throughput& throughput);
// Both files, atomically (temp file + rename), under `out_dir`.
void write_sweep(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes, const Throughput& throughput,
                 const std::string& out_dir);

// Byte serialisation of outcomes, for gathering them across MPI ranks.
void serialize(const SampleOutcome& o, std::string& out);
// Reads one outcome at `pos` and advances it; throws std::runtime_error on
// truncated input.
SampleOutcome deserialize(const std::string& in, std::size_t& pos);

// The default thread count: every core std::thread reports (at least 1).
unsigned default_threads();

}  // namespace quadbench::sweep
