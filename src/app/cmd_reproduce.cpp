// quadbench reproduce [--out results] [--quick]
//
// The main job: every scenario's default run, the integrator comparisons,
// the Lyapunov analysis (what runs with each scenario: its [benchmark]
// table, analysis/main_job.hpp), the shipped sweeps (scenarios/sweeps/*.toml, docs/model.md
// §14) with a thread-scaling measurement, then the figures and
// results/REPORT.md (made by scripts/figures.py and scripts/report.py from
// the CSV/JSON files only).
#include "analysis/compare.hpp"
#include "analysis/lyapunov.hpp"
#include "analysis/summary.hpp"
#include "app/cli.hpp"
#include "integrators/integrator.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "io/output_dir.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/interrupt.hpp"
#include "sim/run.hpp"
#include "studies/heading_study.hpp"
#include "studies/hysteresis_study.hpp"
#include "studies/mixer_study.hpp"
#include "studies/rate_study.hpp"
#include "studies/stiffness_study.hpp"
#include "studies/inputs.hpp"
#include "studies/work_verdict_study.hpp"
#include "sweep/runner.hpp"

#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <memory>
#include <numeric>
#include <sstream>

namespace fs = std::filesystem;

namespace quadbench::cli {

namespace {

struct ReproduceOptions {
  std::string out = "results";
  bool quick = false;
  int repeat = 3;
  // One part of the job only (kParts), then the figures and the report — to
  // regenerate its sections without the whole job.  Empty: every part.
  std::string only;
};

// The parts of the main job, in the order they run.
//   scenarios:  every scenario's default run, the comparisons, the Lyapunov analysis (steps 1–3);
//   sweeps:     the shipped sweeps, their scaling and the work-verdict study (4, 4a);
//   heading:    the heading-singularity study (4b);
//   hysteresis: the hysteresis study (4c);
//   vehicle:    the rotor-level studies — mixer, stiffness, controller rate (4d–4f).
const std::vector<std::string> kParts = {"scenarios", "sweeps", "heading", "hysteresis", "vehicle"};

// An interpreter that has matplotlib (Debian's python3-matplotlib).  On some
// machines the first python3 on PATH is not Debian's, so try /usr/bin first.
std::optional<std::string> find_python() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("QUADBENCH_PYTHON")) candidates.push_back(env);
  candidates.push_back("/usr/bin/python3");
  candidates.push_back("python3");
  for (const auto& c : candidates) {
    const std::string probe = c + " -c 'import matplotlib, numpy' >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return c;
  }
  return std::nullopt;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  return q + "'";
}

// The study whose throughput issue 12 targets (docs/model.md §14 (a)): its first
// kScalingSamples samples are run once on one thread and once on all, and
// the two wall times go to <out>/sweeps/scaling.json.
constexpr const char* kScalingStudy = studies::kRegionOfAttractionSweep;
constexpr std::uint64_t kScalingSamples = 4000;

std::vector<fs::path> sweep_files() {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(scenarios_dir() / "sweeps", ec))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

// --quick runs every study on few samples: one per grid cell, or 100 for a
// purely random study.
std::optional<std::uint64_t> sweep_samples(const fs::path& file, bool quick) {
  if (!quick) return std::nullopt;
  const sweep::SweepSpec spec = sweep::load_sweep(file.string(), std::nullopt, std::nullopt);
  return spec.grid_cells() > 1 ? spec.grid_cells() : std::uint64_t{100};
}

struct TimedSweep {
  std::vector<sweep::SampleOutcome> outcomes;
  sweep::Throughput throughput;
};

TimedSweep run_sweep_timed(const sweep::SweepSpec& spec, std::uint64_t count, unsigned threads, bool progress) {
  std::vector<std::uint64_t> indices(count);
  std::iota(indices.begin(), indices.end(), std::uint64_t{0});
  sweep::PoolOptions pool;
  pool.threads = threads;
  pool.progress = progress;  // done/total, rate, estimate on stderr
  pool.progress_label = "  sweep " + spec.name + ": ";
  TimedSweep r;
  const auto start = std::chrono::steady_clock::now();
  r.outcomes = sweep::run_samples(spec, indices, pool);
  r.throughput.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.throughput.threads = threads;
  return r;
}

class ProgressMeter {
 public:
  explicit ProgressMeter(int total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  void step(const std::string& what) {
    ++done_;
    const double elapsed = seconds();
    const double left = done_ > 0 ? elapsed / done_ * std::max(0, total_ - done_) : 0.0;
    std::cout << "[" << done_ << "/" << total_ << ", " << std::fixed << std::setprecision(1)
              << elapsed << " s elapsed, ~" << left << " s left] " << what << "\n"
              << std::defaultfloat << std::flush;
  }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  int total_;
  int done_ = 0;
  std::chrono::steady_clock::time_point start_;
};

int execute_reproduce(const ReproduceOptions& o) {
  const fs::path out(o.out);
  auto part = [&](const char* name) { return o.only.empty() || o.only == name; };
  const studies::ScenarioSource study_inputs = study_scenarios();
  // What runs with each scenario is said by its file's [benchmark] table
  // (scenarios/SCHEMA.md "Experiment"); a bad one stops the job here (exit 2).
  const MainJobPlan plan =
      part("scenarios") ? main_job_plan(experiments_or_exit(), o.quick, o.repeat) : MainJobPlan{};
  const std::vector<ComparePlan>& compares = plan.compares;
  const std::vector<LyapunovPlan>& lyapunovs = plan.lyapunovs;
  std::vector<fs::path> scenario_paths;
  for (const std::string& name : plan.runs) scenario_paths.push_back(scenarios_dir() / (name + ".toml"));
  const std::vector<fs::path> sweeps = part("sweeps") ? sweep_files() : std::vector<fs::path>{};
  int total = static_cast<int>(scenario_paths.size() + lyapunovs.size() + sweeps.size());
  for (const auto& p : compares) total += comparison_run_count(p.spec);
  if (part("sweeps")) total += 1 + studies::work_verdict_study_step_count(study_inputs, o.quick);
  if (part("heading")) total += studies::heading_study_run_count(study_inputs, o.quick);
  if (part("hysteresis")) total += studies::hysteresis_study_runs(study_inputs, o.quick);
  if (part("vehicle"))
    total += studies::mixer_study_run_count() + studies::stiffness_study_run_count(o.quick) +
             studies::rate_study_run_count(o.quick, o.repeat);
  ProgressMeter meter(total);
  int failures = 0;
  // One main job at a time into `out` (a second is refused, exit 2).
  const std::unique_ptr<OutputDir> out_lock = prepare_output_or_exit(out);
  out_lock->keep();
  // SIGINT/SIGTERM: the item in progress stops at its next step and is
  // written, marked interrupted; nothing after it starts.
  int finished = 0;
  auto interrupted = [&]() {
    if (!interrupt_requested()) return false;
    std::cout << "interrupted: " << finished << " of " << total << " items finished (written under "
              << out.string() << "); the figures and the report were not made\n";
    return true;
  };

  // 1. Every scenario's default run (the paper's figures come from these).
  for (const auto& path : scenario_paths) {
    const Scenario scenario = load_or_exit(path.string(), {});
    const ClosedLoop loop(scenario);
    const RunResult r = simulate_or_exit(scenario, loop);
    const fs::path dir = out / "runs" / scenario.name;
    atomic_write((dir / "trajectory.csv").string(), trajectory_csv(r.samples));
    write_json((dir / "summary.json").string(), summary_json(scenario, r));
    if (!r.completed()) ++failures;
    meter.step("run " + scenario.name + " (" + scenario.simulation.integrator + "): " +
               (r.completed() ? "completed" : "FAILED: " + r.reason));
    if (r.status != RunStatus::interrupted) ++finished;
    if (interrupted()) return interrupted_exit("see the line above");
  }

  // 2. Integrator comparisons.
  for (const auto& plan : compares) {
    const Scenario scenario = load_or_exit(plan.scenario, {});
    const CompareResult result = run_comparison(scenario, plan.spec, [&](const std::string& what) {
      meter.step("compare " + plan.scenario + ": " + what);
    });
    const fs::path dir = out / "compare" / plan.scenario;
    atomic_write((dir / "compare.csv").string(), compare_csv(result));
    atomic_write((dir / "timeseries.csv").string(), timeseries_csv(result));
    write_json((dir / "compare.json").string(), compare_json(result, plan.spec));
    if (!result.reference.available) {
      ++failures;
      std::cout << "  no reference for " << plan.scenario << ": " << result.reference.reason << "\n";
    }
    finished += result.runs_done;
    if (interrupted()) return interrupted_exit("see the line above");
  }

  // 3. Lyapunov analysis.
  for (const auto& plan : lyapunovs) {
    const Scenario scenario = load_or_exit(plan.scenario, plan.overrides);
    const ClosedLoop loop(scenario);
    const RunResult r = simulate_or_exit(scenario, loop);
    const LyapunovAnalysis analysis = analyse_lyapunov(loop, r);
    const fs::path dir = out / "lyapunov" / plan.directory;
    atomic_write((dir / "trajectory.csv").string(), trajectory_csv(r.samples));
    atomic_write((dir / "lyapunov.csv").string(), lyapunov_csv(analysis));
    write_json((dir / "lyapunov.json").string(), lyapunov_json(scenario, r, analysis));
    if (!r.completed()) ++failures;
    meter.step("lyapunov " + plan.directory + ": " + (r.completed() ? "completed" : "FAILED: " + r.reason));
    if (r.status != RunStatus::interrupted) ++finished;
    if (interrupted()) return interrupted_exit("see the line above");
  }

  // 4. The shipped sweeps, on every core, then the thread scaling of study (a).
  const unsigned threads = sweep::default_threads();
  for (const auto& file : sweeps) {
    sweep::SweepSpec spec;
    try {
      spec = sweep::load_sweep(file.string(), sweep_samples(file, o.quick), std::nullopt);
    } catch (const ConfigError& e) {
      throw Exit{kExitBadInput, e.what()};
    }
    const TimedSweep r = run_sweep_timed(spec, spec.samples, threads, true);
    // An interrupted sweep is not written (its statistics would be over the
    // samples that happened to run).
    if (interrupted()) return interrupted_exit("the sweep " + spec.name + " was stopped and not written");
    sweep::write_sweep(spec, r.outcomes, r.throughput, (out / "sweeps" / spec.name).string());
    write_json((out / "sweeps" / spec.name / "singular.json").string(), studies::singular_hold_json(spec, r.outcomes, threads));
    std::uint64_t ok = 0;
    for (const auto& s : r.outcomes) ok += s.metrics.success ? 1 : 0;
    std::ostringstream line;
    line << "sweep " << spec.name << ": " << r.outcomes.size() << " samples, " << ok << " successful, "
         << std::setprecision(3) << r.throughput.wall_seconds << " s on " << threads << " threads";
    meter.step(line.str());
    ++finished;
  }
  if (part("sweeps")) {
    // Same samples, same bytes, one thread versus all: the ratio is measured
    // in one process, minutes apart at most, so machine noise mostly cancels.
    const fs::path file = scenarios_dir() / "sweeps" / (std::string(kScalingStudy) + ".toml");
    const sweep::SweepSpec spec = sweep::load_sweep(file.string(), std::nullopt, std::nullopt);
    const std::uint64_t count = std::min<std::uint64_t>(spec.samples, o.quick ? 200 : kScalingSamples);
    const TimedSweep one = run_sweep_timed(spec, count, 1, false);
    const TimedSweep all = run_sweep_timed(spec, count, threads, false);
    if (interrupted()) return interrupted_exit("the scaling measurement was stopped and not written");
    nlohmann::ordered_json j;
    j["sweep"] = spec.name;
    j["samples"] = count;
    j["simulated_seconds_per_sample"] = spec.base.simulation.t_final;
    j["integrator"] = spec.base.simulation.integrator;
    auto entry = [&](const TimedSweep& t) {
      nlohmann::ordered_json e;
      e["threads"] = t.throughput.threads;
      e["wall_seconds"] = t.throughput.wall_seconds;
      e["samples_per_minute"] = 60.0 * static_cast<double>(count) / std::max(t.throughput.wall_seconds, 1e-12);
      return e;
    };
    j["runs"] = {entry(one), entry(all)};
    j["speedup"] = one.throughput.wall_seconds / std::max(all.throughput.wall_seconds, 1e-12);
    bool same = one.outcomes.size() == all.outcomes.size();
    for (std::size_t i = 0; same && i < one.outcomes.size(); ++i)
      same = sweep::sweep_csv(spec, {one.outcomes[i]}) == sweep::sweep_csv(spec, {all.outcomes[i]});
    j["identical_outcomes"] = same;
    write_json((out / "sweeps" / "scaling.json").string(), j);
    std::ostringstream line;
    line << "sweep scaling " << spec.name << " (" << count << " samples): 1 thread " << std::setprecision(3)
         << one.throughput.wall_seconds << " s, " << threads << " threads " << all.throughput.wall_seconds
         << " s, speedup " << j["speedup"].get<double>() << (same ? "" : " (OUTCOMES DIFFER)");
    if (!same) ++failures;
    meter.step(line.str());
  }

  // 4a. The work-verdict study: every shipped sweep's samples with each
  // fast setting against the verifier (studies/work_verdict_study.cpp).
  if (part("sweeps")) {
    const int defects = studies::run_work_verdict_study(study_inputs, out, o.quick, threads,
                                                        [&](const std::string& what) { meter.step(what); });
    if (interrupted()) return interrupted_exit("the work-verdict study was stopped and not written");
    failures += defects;
  }

  // 4b. GTC's heading singularity on helix_fast_start, both policies, every
  // integrator (issue 14; studies/heading_study.cpp).
  if (part("heading"))
    failures += studies::run_heading_study(study_inputs, out, o.quick, [&](const std::string& what) { meter.step(what); });

  // 4c. The hysteresis study (docs/model.md §10): rules, noise, jump times, the
  // geometric flip at 1e-12 (studies/hysteresis_study.cpp).
  if (part("hysteresis"))
    failures += studies::run_hysteresis_study(study_inputs, out, o.quick, [&](const std::string& what) { meter.step(what); });

  // 4d–4f. The rotor-level vehicle (docs/model.md §15–§16): the Crazyflie
  // flip under each mixer, the motor lag's stiffness against the
  // integrators, and the controller's rate (studies/mixer_study.cpp,
  // stiffness_study.cpp, rate_study.cpp).
  if (part("vehicle")) {
    const auto step = [&](const std::string& what) { meter.step(what); };
    failures += studies::run_mixer_study(study_inputs, out, step);
    if (interrupted()) return interrupted_exit("see the line above");
    failures += studies::run_stiffness_study(study_inputs, out, o.quick, o.repeat, step);
    if (interrupted()) return interrupted_exit("see the line above");
    failures += studies::run_rate_study(study_inputs, out, o.quick, o.repeat, step);
    if (interrupted()) return interrupted_exit("see the line above");
  }

  // 5. Figures and the report, from the files just written (list.json: the
  // integrator registry, which the scripts read instead of spelling names).
  fs::create_directories(out);
  atomic_write((out / "list.json").string(), list_json_text());
  const auto python = find_python();
  if (!python) {
    throw Exit{kExitBadInput,
               "results are in " + out.string() +
                   ", but no Python interpreter with matplotlib and numpy was found (tried "
                   "$QUADBENCH_PYTHON, /usr/bin/python3, python3): install Debian's "
                   "python3-matplotlib (scripts/setup.sh does) to make the figures and the report"};
  }
  const fs::path scripts = fs::path(kCheckoutRoot) / "scripts";
  const std::string quick = o.quick ? " --quick" : "";
  const std::string regenerate = o.quick ? "bash scripts/reproduce.sh --quick" : "bash scripts/reproduce.sh";
  const std::string figures = *python + " " + shell_quote((scripts / "figures.py").string()) +
                              " --results " + shell_quote(out.string()) + quick;
  const std::string report = *python + " " + shell_quote((scripts / "report.py").string()) +
                             " --results " + shell_quote(out.string()) + quick + " --command " +
                             shell_quote(regenerate);
  std::cout << "figures: " << figures << "\n" << std::flush;
  if (std::system(figures.c_str()) != 0) {
    if (interrupted()) return interrupted_exit("see the line above");
    throw Exit{kExitRunFailed, "scripts/figures.py failed"};
  }
  if (interrupted()) return interrupted_exit("see the line above");
  std::cout << "report: " << report << "\n" << std::flush;
  if (std::system(report.c_str()) != 0) {
    if (interrupted()) return interrupted_exit("see the line above");
    throw Exit{kExitRunFailed, "scripts/report.py failed"};
  }
  std::cout << "done in " << std::fixed << std::setprecision(1) << meter.seconds() << " s: "
            << (out / "REPORT.md").string() << (failures ? " (" + std::to_string(failures) + " runs failed; see the report)" : "")
            << "\n";
  return kExitOk;
}

}  // namespace

void add_reproduce_command(CLI::App& app, int& status) {
  auto o = std::make_shared<ReproduceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce", "The main job: every scenario, the comparisons, Lyapunov analysis, figures, report");
  cmd->add_option("--out", o->out, "Results directory (default results)");
  cmd->add_flag("--quick", o->quick, "A smoke run (a subset, one repeat): under a minute");
  cmd->add_option("--repeat", o->repeat, "Timed repeats per setting in the full run (median)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--only", o->only,
                  "Run one part only, then the figures and the report: scenarios (runs, comparisons, Lyapunov), "
                  "sweeps (with their scaling and the work-verdict study), heading, hysteresis, or vehicle "
                  "(the mixer, stiffness and controller-rate studies)")
      ->check(CLI::IsMember(kParts));
  // A study's bad input (studies/inputs.hpp) ends the job as the command
  // line's own does: exit 2 with its message.
  cmd->callback([o, &status] {
    try {
      status = execute_reproduce(*o);
    } catch (const studies::StudyInputError& e) {
      throw Exit{kExitBadInput, e.what()};
    }
  });
}

}  // namespace quadbench::cli
