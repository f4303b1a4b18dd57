// quadbench_perf: the equal-accuracy comparison (issue 6, item 3) and the
// micro timings of item 4, written to results/perf.json.
//
//   quadbench_perf --perf-out results/perf.json [--md-out results/PERF.md]
//                  [--figures-dir results/figures] [--quick] [--no-scipy]
//
// For helix and hybrid_flip: the reference (docs/model.md §7's ReferenceSpec with
// rtol = atol = 1e-14 and the cf4 cross-check at dt = 1.25e-4; see
// perf_reference()) and its uncertainty; then every quadbench integrator and every peer swept over its setting
// (dt for fixed-step methods, rtol = atol = tol for adaptive ones), each
// setting timed as the median wall time of repeated whole runs
// (std::chrono::steady_clock around Integrator::run / the peer's run; the
// SciPy peer times itself around solve_ivp only); then, for each target max
// position error (1e-4, 1e-6, 1e-8 m), the cheapest setting of each method
// that meets it and its ratio to the fastest quadbench method there; and the
// cell's verdict from a head-to-head of the leaders of each side, run again
// in interleaved rounds (see head_to_head()).
// A sweep stops when a run exceeds --max-run-seconds, when the error is
// below a tenth of the smallest target, or when the error stops improving.
// perf.json is written atomically (quadbench's atomic_write: temp file,
// fsync, rename), non-finite numbers as "nan"/"inf" (io/json.hpp).  The Lie
// operations' micro timings (but the chained R·exp) are Google Benchmark cases
// (google_benchmark_timings; --micro-json keeps its JSON).  With --md-out /
// --figures-dir the driver then runs bench/peers/perf_figure.py on it.
#include "analysis/compare.hpp"
#include "analysis/metrics.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "lie/so3.hpp"
#include "peers/peer.hpp"
#include "peers/scipy_peer.hpp"
#include "support.hpp"

#include <CLI/CLI.hpp>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <time.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

using namespace quadbench;
using namespace quadbench::bench;
using json = nlohmann::ordered_json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const std::vector<double> kTargets = {1e-4, 1e-6, 1e-8};
// Issue 9: a fixed-step method's step costs at most 10 % more than stages ×
// field.
constexpr double kStepOverheadTargetPct = 10.0;
// The head-to-head of each equal-accuracy cell: each side's methods (at
// their cheapest setting meeting the target) whose sweep median is within
// kCandidateWindow of that side's fastest, at most kHeadToHeadCandidates of
// them, timed again in interleaved rounds.
constexpr int kHeadToHeadCandidates = 5;
constexpr double kCandidateWindow = 2.5;
constexpr int kHeadToHeadRounds = 21;
// The perf reference: docs/model.md §7's definition (ReferenceSpec) with two numbers
// tightened.  At 1e-12, CVODE Adams is off by ~7e-8 m on hybrid_flip (it
// disagrees by that much with cf4, rkmk4, rk4 at dt ≤ 2.5e-4, GSL rk8pd and
// odeint Bulirsch–Stoer at 1e-14, which agree with each other and with
// Adams at 1e-14 to ≤ 5e-10 m), which would leave the 1e-8 m target
// unresolvable; and cf4 at ReferenceSpec's 2.5e-4 is uncertain by ~2e-9 m there, so
// the cross-check halves the step.  Both the tightened and ReferenceSpec's
// reference are recorded.
ReferenceSpec perf_reference() {
  ReferenceSpec r;
  r.tol = 1e-14;
  r.cross_check_dt = 1.25e-4;
  return r;
}

struct Options {
  std::string perf_out;
  std::string md_out;
  std::string figures_dir;
  std::string micro_json;
  bool quick = false;
  bool scipy = true;
  double max_run_seconds = 2.0;
  std::vector<std::string> scenarios = run_scenarios();
};

// Exit 2 with CLI11's message for a bad command line (as quadbench does).
Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"quadbench_perf: quadbench against its peers at equal accuracy, and the micro timings"};
  app.add_option("--perf-out,--perf-json", o.perf_out, "perf.json to write")->required();
  app.add_option("--md-out", o.md_out, "PERF.md to write (bench/peers/perf_figure.py)");
  app.add_option("--figures-dir", o.figures_dir, "directory for the work-precision figures");
  app.add_option("--micro-json", o.micro_json,
                 "Google Benchmark's JSON of the Lie-operation timings (its --benchmark_out) to write");
  app.add_flag("--quick", o.quick, "coarser sweeps, fewer repeats (a smoke run, not a measurement)");
  app.add_flag("!--no-scipy", o.scipy, "skip the SciPy peer");
  app.add_option("--max-run-seconds", o.max_run_seconds, "a sweep stops after a run slower than this")
      ->check(CLI::PositiveNumber);
  app.add_option("--scenarios", o.scenarios, "scenarios to sweep (comma-separated)")->delimiter(',');
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::exit(app.exit(e) == 0 ? 0 : 2);
  }
  return o;
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string now_iso() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// ------------------------------------------------------------- micro --

struct Timing {
  double ns = 0.0;       // median over batches, thread CPU time per call
  double ns_wall = 0.0;  // median over batches, wall time per call
  double ns_min = 0.0;   // fastest batch, wall time
};

// Calls per batch so that one batch of f() takes ≈ 10 ms.
template <class F>
long calibrate(F&& f) {
  long n = 1;
  for (;;) {
    const auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n; ++i) f();
    if (seconds_since(t0) > 0.002 || n > (1L << 30)) break;
    n *= 2;
  }
  return n * 5;
}

// One batch: per-call thread CPU and wall times (ns).
template <class F>
std::pair<double, double> batch(F&& f, long n) {
  const double c0 = thread_cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i) f();
  const double wall = seconds_since(t0);
  const double cpu = thread_cpu_seconds() - c0;
  return {cpu * 1e9 / static_cast<double>(n), wall * 1e9 / static_cast<double>(n)};
}

struct Samples {
  std::vector<double> cpu, wall;
  Timing timing() const { return {median(cpu), median(wall), *std::min_element(wall.begin(), wall.end())}; }
};

// ns per call of f(): batches of ~10 ms, median over batches.
template <class F>
Timing time_per_call(F&& f, int batches) {
  const long n = calibrate(f);
  Samples s;
  for (int b = 0; b < batches; ++b) {
    const auto [cpu, wall] = batch(f, n);
    s.cpu.push_back(cpu);
    s.wall.push_back(wall);
  }
  return s.timing();
}

// f and g in alternating batches, so that both see the same machine load
// (a step's overhead is a ratio of the two); `ratios` gets g/f per pair of
// batches (thread CPU time), whose median is what the overhead reports: the
// machine's speed changes within seconds, so a ratio of two medians taken
// over the whole run is not one measurement.
template <class F, class G>
std::pair<Timing, Timing> time_interleaved(F&& f, G&& g, int batches, std::vector<double>& ratios) {
  const long nf = calibrate(f), ng = calibrate(g);
  Samples sf, sg;
  ratios.clear();
  for (int b = 0; b < batches; ++b) {
    auto [cf, wf] = batch(f, nf);
    sf.cpu.push_back(cf);
    sf.wall.push_back(wf);
    auto [cg, wg] = batch(g, ng);
    sg.cpu.push_back(cg);
    sg.wall.push_back(wg);
    ratios.push_back(cg / cf);
  }
  return {sf.timing(), sg.timing()};
}

// The q-quantile (linear between order statistics) of v.
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return kInf;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double frac = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] + frac * (v[i + 1] - v[i]) : v[i];
}

json spread_json(const std::vector<double>& v) {
  return {{"min", quantile(v, 0.0)},
          {"p25", quantile(v, 0.25)},
          {"median", quantile(v, 0.5)},
          {"p75", quantile(v, 0.75)},
          {"max", quantile(v, 1.0)},
          {"n", v.size()}};
}

json timing_json(const Timing& t) { return {{"ns", t.ns}, {"ns_wall", t.ns_wall}, {"ns_wall_min", t.ns_min}}; }

// Collects every repetition Google Benchmark reports (its aggregates are
// left out: the statistics are taken here, as Samples::timing takes them).
class RepetitionCollector : public benchmark::BenchmarkReporter {
 public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration) continue;
      if (r.error_occurred && error.empty()) error = r.benchmark_name() + ": " + r.error_message;
      Samples& s = samples[r.benchmark_name()];
      s.cpu.push_back(r.GetAdjustedCPUTime());
      s.wall.push_back(r.GetAdjustedRealTime());
    }
  }
  std::map<std::string, Samples> samples;  // by benchmark name, ns per call
  std::string error;                       // the first repetition that failed
};

// Runs `cases` (name, body) as Google Benchmark cases: `repetitions`
// repetitions of at least 10 ms each (its min_time, in place of
// time_per_call's batches), the repetitions of all cases in random
// interleaved order, its JSON output to `json_out` when given.  Each case's
// Timing is over its repetitions: cpu_time (the benchmark thread's CPU
// time) median, real_time median and minimum — time_per_call's statistics.
std::map<std::string, Timing> google_benchmark_timings(
    const std::vector<std::pair<std::string, std::function<void(benchmark::State&)>>>& cases, int repetitions,
    const std::string& json_out) {
  std::vector<std::string> args = {"quadbench_perf", "--benchmark_min_time=0.01",
                                   "--benchmark_repetitions=" + std::to_string(repetitions),
                                   "--benchmark_enable_random_interleaving=true"};
  if (!json_out.empty()) {
    args.push_back("--benchmark_out=" + json_out);
    args.push_back("--benchmark_out_format=json");
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  int argc = static_cast<int>(argv.size());
  benchmark::Initialize(&argc, argv.data());
  for (const auto& [name, body] : cases) benchmark::RegisterBenchmark(name.c_str(), body)->Unit(benchmark::kNanosecond);
  RepetitionCollector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  benchmark::ClearRegisteredBenchmarks();
  if (!collector.error.empty()) throw std::runtime_error(collector.error);
  std::map<std::string, Timing> out;
  for (const auto& [name, body] : cases) {
    const auto it = collector.samples.find(name);
    if (it == collector.samples.end() || it->second.wall.empty())
      throw std::runtime_error("Google Benchmark reported no repetition of " + name);
    out[name] = it->second.timing();
  }
  return out;
}

json micro_timings(const Options& o) {
  const int batches = o.quick ? 5 : 21;
  json micro;
  micro["method"] =
      "ns per call: median over " + std::to_string(batches) +
      " batches of ~10 ms of thread CPU time (CLOCK_THREAD_CPUTIME_ID, so that other jobs on the shared machine "
      "do not inflate it; ns_wall / ns_wall_min: wall-clock median / fastest batch); field and steps at the "
      "output row nearest T/2 of an rk4 run, in its mode, h = the scenario's dt; a step's overhead_pct is the "
      "median over adjacent pairs of alternating field and step batches of step / (stages x field) - 1, "
      "overhead_pct_spread its quartiles; overhead_made_pct: the same pairs against the evaluations the step "
      "makes, ((stages - w) rho + w) whole evaluations, w of them whole as the field counted them (0: every "
      "stage, the end one included, is a stage evaluation; the driver completes the end one's output columns "
      "only where it writes a row there), rho "
      "(stage_over_whole) the median tangent-only / whole ratio of interleaved batches at the same state; "
      "the Lie operations but R*exp (chained): Google Benchmark cases, " + std::to_string(batches) +
      " repetitions of at least 10 ms each in random interleaved order (--benchmark_enable_random_interleaving), "
      "the same statistics over its repetitions (cpu_time: the benchmark thread's CPU time; real_time)";
  json field = json::array(), steps = json::array(), lie_ops = json::array();
  for (const std::string& name : field_scenarios()) {
    const Problem& p = problem(name);
    double t = p.t_mid;
    State x = p.x_mid;
    const Mode mode = p.mode_mid;
    const Timing tm = time_per_call(
        [&] {
          opaque(t);
          benchmark::DoNotOptimize(x);
          Evaluation e = p.loop->evaluate(t, x, mode);
          benchmark::DoNotOptimize(e);
        },
        batches);
    json j = {{"scenario", name}, {"t", p.t_mid}};
    j.update(timing_json(tm));
    field.push_back(j);
    std::cerr << "  field " << name << ": " << tm.ns << " ns (wall median " << tm.ns_wall << ", min " << tm.ns_min
              << ")\n";
  }
  // One R·exp(û) of a stage-sized increment, chained (each product feeds
  // the next, as a group method's stages feed its field evaluations): what
  // one of a method's own exponentials costs, so a step's overhead can also
  // be given without them (without_exponentials_pct).  Timed in batches
  // like the steps it is set against: as a Google Benchmark case the same
  // loop compiles to different code and measures another number
  // (bench/README.md).
  Mat3 R_chain = Mat3::Identity();
  Vec3 u_stage(0.006, -0.007, 0.0041);
  const Timing right_exp = time_per_call(
      [&] {
        benchmark::DoNotOptimize(u_stage);
        R_chain = R_chain * lie::exp(u_stage);
        benchmark::DoNotOptimize(R_chain);
      },
      batches);
  // The other Lie operations, as Google Benchmark cases
  // (google_benchmark_timings).
  const std::vector<std::pair<std::string, std::function<void(benchmark::State&)>>> lie_cases = {
      {"exp",
       [](benchmark::State& state) {
         Vec3 w(0.31, -0.12, 0.77);
         for (auto _ : state) {
           benchmark::DoNotOptimize(w);
           Mat3 r = lie::exp(w);
           benchmark::DoNotOptimize(r);
         }
       }},
      {"log",
       [](benchmark::State& state) {
         Mat3 R = lie::exp(Vec3(0.31, -0.12, 0.77));
         for (auto _ : state) {
           benchmark::DoNotOptimize(R);
           Vec3 r = lie::log(R);
           benchmark::DoNotOptimize(r);
         }
       }},
      {"dexpinv",
       [](benchmark::State& state) {
         Vec3 u(0.0031, -0.0012, 0.0077), v(0.5, 1.5, -2.0);
         for (auto _ : state) {
           benchmark::DoNotOptimize(u);
           benchmark::DoNotOptimize(v);
           Vec3 r = lie::dexpinv(u, v);
           benchmark::DoNotOptimize(r);
         }
       }},
      {"quat_mul",
       [](benchmark::State& state) {
         Eigen::Quaterniond a(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()));
         Eigen::Quaterniond b(Eigen::AngleAxisd(-1.1, Vec3(0, 1, -1).normalized()));
         for (auto _ : state) {
           benchmark::DoNotOptimize(a);
           benchmark::DoNotOptimize(b);
           Eigen::Quaterniond r = a * b;
           benchmark::DoNotOptimize(r);
         }
       }},
  };
  const std::map<std::string, Timing> lie_timings = google_benchmark_timings(lie_cases, batches, o.micro_json);
  for (const std::string& name : run_scenarios()) {
    const Problem& p = problem(name);
    // A stage evaluation at the same state (FieldContext::operator(): the
    // tangent without the output columns) against the whole one, in
    // interleaved batches: ρ = stage / whole, for the steps' second ratio.
    Counters stage_counters;
    const FieldContext stage_field(*p.loop, p.mode_mid, /*naive=*/false, stage_counters);
    double t_stage = p.t_mid;
    State x_stage = p.x_mid;
    std::vector<double> stage_ratios;
    [[maybe_unused]] const auto [whole_tm, stage_tm] = time_interleaved(
        [&] {
          opaque(t_stage);
          benchmark::DoNotOptimize(x_stage);
          Evaluation e = p.loop->evaluate(t_stage, x_stage, p.mode_mid);
          benchmark::DoNotOptimize(e);
        },
        [&] {
          opaque(t_stage);
          benchmark::DoNotOptimize(x_stage);
          Tangent d = stage_field(t_stage, x_stage);
          benchmark::DoNotOptimize(d);
        },
        batches, stage_ratios);
    const double rho = quantile(stage_ratios, 0.5);
    for (const std::string& integrator : fixed_step_names()) {
      StepProbe probe(p, integrator);
      const Mode mode = probe.mode;
      std::string reason;
      long steps_timed = 0;
      std::vector<double> ratios;
      const auto [f_tm, s_tm] = time_interleaved(
          [&] {
            opaque(probe.t);
            benchmark::DoNotOptimize(probe.x);
            Evaluation e = p.loop->evaluate(probe.t, probe.x, mode);
            benchmark::DoNotOptimize(e);
          },
          [&] {
            opaque(probe.t);
            benchmark::DoNotOptimize(probe.x);
            if (!probe.take(reason)) throw std::runtime_error(integrator + " step failed: " + reason);
            ++steps_timed;
            benchmark::DoNotOptimize(probe.next);
            benchmark::DoNotOptimize(probe.end);
          },
          batches, ratios);
      // The probe's state must be where it was built (opaque() above: a
      // value hidden from the optimiser must come back unchanged).
      if (probe.t != p.t_mid || probe.x.R != p.x_mid.R || probe.x.w != p.x_mid.w)
        throw std::logic_error("step probe of " + integrator + "/" + name + ": its state moved during the timing");
      const Counters& counters = probe.counters;
      // Evaluations per step as counted (an implicit kernel's vary with
      // its iteration; the field timings above evaluate outside ctx).
      const double stages = static_cast<double>(counters.rhs_evals) / static_cast<double>(std::max(1L, steps_timed));
      const double exponentials =
          static_cast<double>(counters.exponentials) / static_cast<double>(std::max(1L, steps_timed));
      const double fe = stages * f_tm.ns;
      // Overhead per pair of adjacent batches: step / (stages × field) − 1.
      std::vector<double> overhead;
      for (double r : ratios) overhead.push_back(100.0 * (r / stages - 1.0));
      const double pct = quantile(overhead, 0.5);
      json j = {{"integrator", integrator}, {"scenario", name}, {"stages", stages},
                {"exponentials", exponentials}};
      j.update(timing_json(s_tm));
      j["field_ns"] = f_tm.ns;
      j["stages_x_field_ns"] = fe;
      j["overhead_pct"] = pct;
      j["overhead_pct_spread"] = spread_json(overhead);
      j["overhead_pct_of_medians"] = 100.0 * (s_tm.ns / fe - 1.0);
      j["without_exponentials_pct"] = pct - 100.0 * exponentials * right_exp.ns / fe;
      // Against the evaluations the step makes: tangent-only stages (and
      // whole ones, w a step, as counted: none since the end evaluation is a
      // stage evaluation too), per batch pair step / (((s − w)ρ + w) × whole)
      // − 1 (the plumbing's and the method's own share).
      const double whole =
          static_cast<double>(probe.whole_evaluations()) / static_cast<double>(std::max(1L, steps_timed));
      const double made_per_whole = (stages - whole) * rho + whole;
      std::vector<double> overhead_made;
      for (double r : ratios) overhead_made.push_back(100.0 * (r / made_per_whole - 1.0));
      j["stage_ns"] = stage_tm.ns;
      j["stage_over_whole"] = rho;
      j["evaluations_made_ns"] = made_per_whole * f_tm.ns;
      j["overhead_made_pct"] = quantile(overhead_made, 0.5);
      j["overhead_made_pct_spread"] = spread_json(overhead_made);
      steps.push_back(j);
      std::cerr << "  step " << integrator << "/" << name << ": " << s_tm.ns << " ns (" << pct << " % over " << stages
                << " x " << f_tm.ns << " ns; per batch pair " << quantile(overhead, 0.25) << " … "
                << quantile(overhead, 0.75) << " %)\n";
    }
  }
  auto add = [&](const std::string& op, const Timing& tm) {
    json j = {{"op", op}};
    j.update(timing_json(tm));
    lie_ops.push_back(j);
  };
  add("R*exp (chained)", right_exp);
  for (const auto& [op, body] : lie_cases) add(op, lie_timings.at(op));
  micro["field"] = field;
  micro["step"] = steps;
  micro["lie"] = lie_ops;
  return micro;
}

// ------------------------------------------------------------ sweeps --

struct Row {
  int method = -1;  // index into the swept methods; -1: not re-runnable here (SciPy)
  std::string name, library;
  bool quadbench = false, fixed_step = false;
  std::string setting;
  double value = 0.0;
  std::vector<double> walls, cpus;
  double wall_s = kInf;
  double cpu_s = kInf;  // median thread CPU time (less sensitive to other jobs)
  long rhs_evals = 0, steps = 0;
  long dense_output_evals = 0;  // quadbench fixed-step: partial steps to output times (in rhs_evals)
  long event_evals = 0;         // state-event function evaluations (each one field evaluation)
  double err = kInf;
  bool completed = false;
  std::string reason;
};

json row_json(const Row& r, double uncertainty) {
  json j;
  j["name"] = r.name;
  j["library"] = r.library;
  j["quadbench"] = r.quadbench;
  j["fixed_step"] = r.fixed_step;
  j["setting"] = r.setting;
  j[r.fixed_step ? "dt" : "tol"] = r.value;
  j["wall_s"] = r.wall_s;
  j["wall_all"] = r.walls;
  j["cpu_s"] = r.cpu_s;
  j["rhs_evals"] = r.rhs_evals;
  j["steps"] = r.steps;
  j["dense_output_evals"] = r.dense_output_evals;
  j["event_evals"] = r.event_evals;
  j["err_pos_max"] = r.err;
  j["resolved"] = std::isfinite(r.err) && r.err > uncertainty;
  j["completed"] = r.completed;
  if (!r.reason.empty()) j["reason"] = r.reason;
  return j;
}

// The settings are short decimals (read from their decimal text, so the
// labels, which print the shortest round-trip form, stay short): steps
// 0.04, 0.02 and 0.01/n for n = 2^a·5^b (exact decimals), tolerances 1 and
// 3 × 10^-k.
std::vector<double> dt_sweep(bool quick) {
  std::vector<double> dts = {0.04, 0.02};
  const int ns[] = {1,   2,   4,   5,    8,    10,   16,   20,   25,   32,   40,   50,   64,   80,   100, 125, 160, 200,
                    250, 320, 400, 500,  640,  800,  1000, 1250, 1600, 2000, 2500, 3200, 4000, 5000, 6400, 8000, 10000};
  for (int n : ns) {
    // 0.01/n = 2^(m−a)·5^(m−b)·10^−(m+2) with n = 2^a·5^b, m = max(a, b).
    int a = 0, b = 0;
    for (int r = n; r % 2 == 0; r /= 2) ++a;
    for (int r = n; r % 5 == 0; r /= 5) ++b;
    const int m = std::max(a, b);
    long mantissa = 1;
    for (int i = 0; i < m - a; ++i) mantissa *= 2;
    for (int i = 0; i < m - b; ++i) mantissa *= 5;
    dts.push_back(std::stod(std::to_string(mantissa) + "e-" + std::to_string(m + 2)));
  }
  if (quick) {
    std::vector<double> q;
    for (std::size_t i = 0; i < dts.size(); i += 3) q.push_back(dts[i]);
    return q;
  }
  return dts;
}

std::vector<double> tol_sweep(bool quick) {
  std::vector<double> tols;
  for (int k = 3; k <= 13; ++k) {
    tols.push_back(std::stod("1e-" + std::to_string(k)));
    if (!quick) tols.push_back(std::stod("3e-" + std::to_string(k + 1)));
  }
  return tols;
}

// Repeats of a sweep setting after its probe run.  The sweep maps the
// work-precision curve; the cells' verdicts come from the head-to-head, so
// runs slower than 0.3 s (never a cell's contender: the fastest method of
// every cell runs in milliseconds) are timed once.
int repeats_for(double probe_seconds, bool quick) {
  if (quick) return 1;
  if (probe_seconds < 0.05) return 7;
  if (probe_seconds < 0.3) return 3;
  return 1;
}

// Sweeps one method on one scenario (see the header comment for the stops).
std::vector<Row> sweep(const Method& m, int index, const Problem& p, const ReferenceInfo& ref, const Options& o) {
  std::vector<Row> rows;
  const std::vector<double> values = m.fixed_step ? dt_sweep(o.quick) : tol_sweep(o.quick);
  const double stop_err = 0.1 * kTargets.back();
  double best = kInf;
  int since_improvement = 0, failures = 0;
  for (double v : values) {
    const RunSettings s = settings_for(p.scenario, m.fixed_step, v);
    Row r;
    r.method = index;
    r.name = m.name;
    r.library = m.library;
    r.quadbench = m.quadbench;
    r.fixed_step = m.fixed_step;
    r.setting = setting_label(m.fixed_step, v);
    r.value = v;
    auto t0 = std::chrono::steady_clock::now();
    double c0 = thread_cpu_seconds();
    RunResult run = m.run(*p.loop, s);
    const double probe = seconds_since(t0);
    const double probe_cpu = thread_cpu_seconds() - c0;
    const int repeats = run.completed() ? repeats_for(probe, o.quick) : 1;
    if (repeats == 1) {
      r.walls.push_back(probe);
      r.cpus.push_back(probe_cpu);
    } else {
      for (int k = 0; k < repeats; ++k) {
        t0 = std::chrono::steady_clock::now();
        c0 = thread_cpu_seconds();
        run = m.run(*p.loop, s);
        r.walls.push_back(seconds_since(t0));
        r.cpus.push_back(thread_cpu_seconds() - c0);
      }
    }
    r.wall_s = median(r.walls);
    r.cpu_s = median(r.cpus);
    r.completed = run.completed();
    r.reason = run.reason;
    // Every field evaluation the integration made (stages, events,
    // interpolation, Jacobians), quadbench's and the peers' alike: they go
    // through the same driver and the same counters.
    r.rhs_evals = run.counters.field_evals_total;
    r.steps = run.counters.steps;
    r.dense_output_evals = run.counters.dense_output_evals;
    r.event_evals = run.counters.event_evals;
    r.err = err_pos_max(run, ref.solution);
    std::cerr << "  " << p.scenario.name << " " << m.name << " " << r.setting << ": err " << r.err << " m, "
              << r.wall_s * 1e3 << " ms" << (r.completed ? "" : " FAILED: " + r.reason) << "\n";
    rows.push_back(r);
    if (!r.completed) {
      // Fixed-step methods blow up at coarse steps and recover at finer ones.
      if (!m.fixed_step && ++failures >= 3) break;
      if (probe > o.max_run_seconds) break;
      continue;
    }
    failures = 0;
    if (r.err < 0.5 * best) {
      best = r.err;
      since_improvement = 0;
    } else if (++since_improvement >= 4) {
      break;  // plateau (round-off, drift off SO(3), or the reference)
    }
    if (r.err <= stop_err || probe > o.max_run_seconds) break;
  }
  return rows;
}

std::vector<Row> scipy_rows(const ReferenceInfo& ref, const Options& o, json& info) {
  std::vector<Row> rows;
  std::string why;
  if (!o.scipy) {
    info = {{"available", false}, {"reason", "--no-scipy"}};
    return rows;
  }
  if (!peers::scipy_available(&why)) {
    info = {{"available", false}, {"reason", why}};
    return rows;
  }
  const std::string csv =
      (std::filesystem::temp_directory_path() / ("quadbench_perf_ref_" + std::to_string(::getpid()) + ".csv"))
          .string();
  peers::write_position_csv(csv, ref.solution.samples);
  peers::ScipyOptions so;
  so.scenario_path = scenario_path("helix");
  so.methods = {"RK45", "DOP853", "LSODA"};
  so.tols = tol_sweep(o.quick);
  so.repeat = o.quick ? 1 : 3;
  so.reference_csv = csv;
  so.max_wall = o.max_run_seconds;
  so.stop_below = 0.1 * kTargets.back();
  std::cerr << "  helix scipy: RK45, DOP853, LSODA (python)\n";
  const auto doc = peers::run_scipy(so);
  std::filesystem::remove(csv);
  info = {{"available", true},
          {"library", doc.value("library", "")},
          {"scipy_version", doc.value("scipy_version", "")},
          {"numpy_version", doc.value("numpy_version", "")},
          {"python", doc.value("python", "")},
          {"timing", doc.value("timing", "")},
          {"reference", "this scenario's reference rows (CVODE Adams 1e-14), passed with --reference-csv"}};
  for (const auto& j : doc.at("results")) {
    Row r;
    r.name = j.at("name");
    r.library = "scipy";
    r.fixed_step = false;
    r.setting = j.at("setting");
    r.value = j.at("rtol");
    r.walls = j.at("wall_all").get<std::vector<double>>();
    r.wall_s = j.at("wall_s");
    r.cpu_s = j.contains("cpu_s") ? j.at("cpu_s").get<double>() : kInf;
    r.rhs_evals = j.at("rhs_evals");
    r.steps = j.at("steps");
    r.completed = j.at("completed");
    r.reason = r.completed ? "" : j.value("reason", "");
    r.err = j.at("err_pos_max").is_number() ? j.at("err_pos_max").get<double>() : kInf;
    if (!r.completed) r.err = kInf;
    std::cerr << "  helix " << r.name << " " << r.setting << ": err " << r.err << " m, " << r.wall_s * 1e3
              << " ms\n";
    rows.push_back(r);
  }
  return rows;
}

// The cheapest setting of `name` meeting `target`, or null: the one with the
// fewest field evaluations (within one method the cost follows them, and
// unlike a wall time the count does not depend on the machine's load; the
// loosest tolerance or largest step that meets the target, unless a tighter
// one happens to cost less), ties broken by the sweep's median wall time.
const Row* cheapest(const std::vector<Row>& rows, const std::string& name, double target) {
  const Row* best = nullptr;
  for (const Row& r : rows)
    if (r.name == name && r.completed && r.err <= target &&
        (!best || r.rhs_evals < best->rhs_evals || (r.rhs_evals == best->rhs_evals && r.wall_s < best->wall_s)))
      best = &r;
  return best;
}

// One cell's head-to-head: the leading (method, setting) pairs of each side
// by the sweep's medians (each method's cheapest setting meeting the target;
// see kCandidateWindow), run again in kHeadToHeadRounds interleaved
// rounds (each round runs every candidate once, the order rotated by one
// each round), so that the ratio the cell reports compares runs taken
// seconds apart under the same machine load rather than medians taken
// minutes apart (the sweep's).  Rows that cannot be re-run here (SciPy, which
// times itself in Python) keep their sweep medians.
struct HeadToHead {
  std::vector<const Row*> candidates;
  std::vector<std::vector<double>> walls;  // [candidate][round]
};

HeadToHead head_to_head(const std::vector<const Row*>& candidates, const std::vector<Method>& methods,
                        const Problem& p, const Options& o) {
  HeadToHead h;
  h.candidates = candidates;
  h.walls.assign(candidates.size(), {});
  const int rounds = o.quick ? 3 : kHeadToHeadRounds;
  std::vector<RunSettings> settings;
  for (const Row* c : candidates) settings.push_back(settings_for(p.scenario, c->fixed_step, c->value));
  for (int k = 0; k < rounds; ++k) {
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const std::size_t c = (i + static_cast<std::size_t>(k)) % candidates.size();
      const auto t0 = std::chrono::steady_clock::now();
      const RunResult run = methods[static_cast<std::size_t>(candidates[c]->method)].run(*p.loop, settings[c]);
      h.walls[c].push_back(seconds_since(t0));
      benchmark::DoNotOptimize(run.counters.steps);  // const: an input operand, nothing written back
    }
  }
  return h;
}

// quadbench's rk4 against odeint's runge_kutta4 through the same driver at
// the same step (identical steps and field evaluations): what the kernel and
// its stepper cost against odeint's, head-to-head (kHeadToHeadRounds
// interleaved rounds) — the sweep's medians of the two were taken minutes
// apart and said 1.19–1.58× where callgrind counts fewer instructions for
// quadbench (24.6M vs 27.9M for two helix runs at dt = 0.01).
json same_steps(const std::vector<Row>& rows, const std::vector<Method>& methods, const Problem& p,
                const Options& o) {
  for (const char* setting : {"dt=0.01", "dt=0.005", "dt=0.0025"}) {
    const Row *a = nullptr, *b = nullptr;
    for (const Row& r : rows) {
      if (r.setting != setting || !r.completed) continue;
      if (r.name == "rk4") a = &r;
      if (r.name == "odeint-rk4") b = &r;
    }
    if (!a || !b) continue;
    const HeadToHead h = head_to_head({a, b}, methods, p, o);
    std::vector<double> ratio;
    for (std::size_t k = 0; k < h.walls[0].size(); ++k) ratio.push_back(h.walls[0][k] / h.walls[1][k]);
    return {{"quadbench", a->name},
            {"peer", b->name},
            {"setting", setting},
            {"rounds", h.walls[0].size()},
            {"quadbench_wall_median_s", median(h.walls[0])},
            {"peer_wall_median_s", median(h.walls[1])},
            {"quadbench_rhs_evals", a->rhs_evals},
            {"peer_rhs_evals", b->rhs_evals},
            {"quadbench_over_peer_per_round", spread_json(ratio)}};
  }
  return nullptr;
}

json equal_accuracy(const std::vector<Row>& rows, double uncertainty, const std::vector<Method>& methods,
                    const Problem& p, const Options& o) {
  std::vector<std::string> names;
  for (const Row& r : rows)
    if (std::find(names.begin(), names.end(), r.name) == names.end()) names.push_back(r.name);
  json out = json::array();
  for (double target : kTargets) {
    json t;
    t["target_m"] = target;
    t["resolvable"] = target > 10.0 * uncertainty;
    // Each method's cheapest setting meeting the target, by the sweep.
    std::vector<const Row*> best_q, best_peer;
    for (const std::string& n : names) {
      const Row* c = cheapest(rows, n, target);
      if (c) (c->quadbench ? best_q : best_peer).push_back(c);
    }
    auto by_wall = [](const Row* a, const Row* b) { return a->wall_s < b->wall_s; };
    std::sort(best_q.begin(), best_q.end(), by_wall);
    std::sort(best_peer.begin(), best_peer.end(), by_wall);
    const Row* sweep_q = best_q.empty() ? nullptr : best_q.front();
    const Row* sweep_peer = best_peer.empty() ? nullptr : best_peer.front();
    // The head-to-head among the re-runnable leaders of both sides.
    std::vector<const Row*> candidates;
    for (const auto* side : {&best_q, &best_peer}) {
      int taken = 0;
      for (const Row* r : *side)
        if (r->method >= 0 && taken < kHeadToHeadCandidates && r->wall_s <= kCandidateWindow * side->front()->wall_s) {
          candidates.push_back(r);
          ++taken;
        }
    }
    std::map<const Row*, double> final_wall;  // the head-to-head medians
    // A row's wall time: its head-to-head median, or (rows outside the
    // head-to-head: SciPy) its sweep median.
    auto wall_of = [&](const Row* r) { return final_wall.count(r) ? final_wall[r] : r->wall_s; };
    const Row* fastest_q = sweep_q;
    const Row* fastest_peer = sweep_peer;
    json h2h = nullptr;
    if (sweep_q && sweep_peer) {
      const HeadToHead h = head_to_head(candidates, methods, p, o);
      json cands = json::array();
      for (std::size_t i = 0; i < h.candidates.size(); ++i) {
        final_wall[h.candidates[i]] = median(h.walls[i]);
        cands.push_back({{"name", h.candidates[i]->name},
                         {"setting", h.candidates[i]->setting},
                         {"quadbench", h.candidates[i]->quadbench},
                         {"wall_median_s", final_wall[h.candidates[i]]},
                         {"wall_all", h.walls[i]}});
      }
      auto fastest = [&](const std::vector<const Row*>& side) {
        const Row* f = nullptr;
        for (const Row* r : side)
          if ((final_wall.count(r) || r->method < 0) && (!f || wall_of(r) < wall_of(f))) f = r;
        return f;
      };
      fastest_q = fastest(best_q);
      fastest_peer = fastest(best_peer);
      std::vector<double> per_round;
      const auto index_of = [&](const Row* r) {
        return static_cast<std::size_t>(std::find(h.candidates.begin(), h.candidates.end(), r) - h.candidates.begin());
      };
      if (final_wall.count(fastest_q) && final_wall.count(fastest_peer)) {
        const auto& wq = h.walls[index_of(fastest_q)];
        const auto& wp = h.walls[index_of(fastest_peer)];
        for (std::size_t k = 0; k < wq.size(); ++k) per_round.push_back(wp[k] / wq[k]);
      }
      h2h = {{"rounds", o.quick ? 3 : kHeadToHeadRounds},
             {"candidates", cands},
             {"peer_over_quadbench_per_round", per_round.empty() ? json(nullptr) : spread_json(per_round)},
             {"peer_over_quadbench_sweep", sweep_peer->wall_s / sweep_q->wall_s}};
      t["peer_over_quadbench"] = wall_of(fastest_peer) / wall_of(fastest_q);
      t["quadbench_beats_every_peer"] = wall_of(fastest_q) < wall_of(fastest_peer);
    } else {
      t["peer_over_quadbench"] = nullptr;
      t["quadbench_beats_every_peer"] = fastest_q != nullptr;
    }
    json entries = json::array();
    for (const std::string& n : names) {
      const Row* c = cheapest(rows, n, target);
      const Row* any = nullptr;
      for (const Row& r : rows)
        if (r.name == n) any = &r;
      json e;
      e["name"] = n;
      e["library"] = any->library;
      e["quadbench"] = any->quadbench;
      e["reached"] = c != nullptr;
      if (c) {
        e["setting"] = c->setting;
        e["wall_s"] = c->wall_s;
        e["rhs_evals"] = c->rhs_evals;
        e["err_pos_max"] = c->err;
        e["ratio_to_fastest_quadbench"] = sweep_q ? json(c->wall_s / sweep_q->wall_s) : json(nullptr);
      } else {
        double best_err = kInf;
        for (const Row& r : rows)
          if (r.name == n && r.completed) best_err = std::min(best_err, r.err);
        e["best_err_in_sweep"] = best_err;
      }
      entries.push_back(e);
    }
    auto summary = [&](const Row* r) {
      return r ? json{{"name", r->name}, {"setting", r->setting}, {"wall_s", wall_of(r)}, {"rhs_evals", r->rhs_evals}}
               : json(nullptr);
    };
    t["fastest_quadbench"] = summary(fastest_q);
    t["fastest_peer"] = summary(fastest_peer);
    t["head_to_head"] = h2h;
    t["methods"] = entries;
    out.push_back(t);
  }
  return out;
}

json target_checks(const json& micro, const json& scenarios) {
  json checks;
  double helix_ns = 0.0;
  for (const auto& f : micro.at("field"))
    if (f.at("scenario") == "helix") helix_ns = f.at("ns");
  checks["field_helix_ns"] = {{"value", helix_ns}, {"target", 300.0}, {"met", helix_ns <= 300.0}};
  json violations = json::array();
  double worst = -kInf;
  for (const auto& s : micro.at("step")) {
    const double pct = s.at("overhead_pct");
    worst = std::max(worst, pct);
    if (pct > kStepOverheadTargetPct)
      violations.push_back({{"integrator", s.at("integrator")}, {"scenario", s.at("scenario")}, {"overhead_pct", pct}});
  }
  checks["step_overhead_pct"] = {
      {"max", worst}, {"target", kStepOverheadTargetPct}, {"met", violations.empty()}, {"violations", violations}};
  checks["no_heap_allocation"] = {{"checked_by", "quadbench_alloc_tests (ctest)"}};
  json beats = json::array();
  for (const auto& sc : scenarios) {
    for (const auto& t : sc.at("equal_accuracy")) {
      beats.push_back({{"scenario", sc.at("name")},
                       {"target_m", t.at("target_m")},
                       {"met", t.at("quadbench_beats_every_peer")},
                       {"peer_over_quadbench", t.at("peer_over_quadbench")}});
    }
  }
  checks["fastest_quadbench_beats_every_peer"] = beats;
  return checks;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    const auto start = std::chrono::steady_clock::now();
    json doc;
    doc["schema"] = "quadbench-perf/1";
    doc["generated"] = now_iso();
    json machine = machine_json();
    machine["load_average_start"] = load_average();
    doc["machine"] = machine;
    doc["targets_m"] = kTargets;
    doc["timing"] =
        "wall time (std::chrono::steady_clock) of whole runs, Integrator::run or the peer's run, output rows "
        "included; the sweep: the median of repeats (7 below 50 ms, 3 below 0.3 s, else 1); each "
        "equal-accuracy cell: each side's methods within 2.5x of its fastest by the sweep (at most 5, each at its "
        "setting with the fewest field evaluations meeting the target) timed again in 21 interleaved rounds (order rotated each round), medians over rounds, and the per-round "
        "ratio's quartiles (head_to_head); the SciPy peer: time.perf_counter around solve_ivp only, median of 3";
    doc["sweep"] = {{"fixed_step_dt", dt_sweep(o.quick)},
                    {"adaptive_tol", tol_sweep(o.quick)},
                    {"max_run_seconds", o.max_run_seconds},
                    {"stop_below_m", 0.1 * kTargets.back()},
                    {"quick", o.quick}};
    std::cerr << "micro timings\n";
    const json micro = micro_timings(o);
    doc["micro"] = micro;

    json scenarios = json::array();
    for (const std::string& name : o.scenarios) {
      std::cerr << "scenario " << name << ": reference\n";
      const Problem& p = problem(name);
      const ReferenceSpec perf_spec = perf_reference();
      const ReferenceSpec spec_spec;  // docs/model.md §7's, as compare uses it
      const ReferenceInfo& ref = reference(name, perf_spec);
      const ReferenceInfo& spec_ref = reference(name, spec_spec);
      const double spec_ref_deviation =
          compare_to_reference(spec_ref.solution.samples, ref.solution.samples).pos_max;
      std::vector<Method> methods = quadbench_methods();
      for (Method& m : peer_methods()) methods.push_back(std::move(m));
      std::vector<Row> rows;
      for (std::size_t i = 0; i < methods.size(); ++i) {
        auto r = sweep(methods[i], static_cast<int>(i), p, ref, o);
        rows.insert(rows.end(), r.begin(), r.end());
      }
      json scipy_info = {{"available", false}, {"reason", "the SciPy peer implements the helix only"}};
      if (name == "helix") {
        auto r = scipy_rows(ref, o, scipy_info);
        rows.insert(rows.end(), r.begin(), r.end());
      }
      json sc;
      sc["name"] = name;
      sc["scenario_file"] = scenario_path(name);
      sc["reference"] = {{"integrator", perf_spec.integrator},
                         {"tol", perf_spec.tol},
                         {"wall_s", ref.solution.wall_seconds},
                         {"cross_check", perf_spec.cross_check_integrator + " " +
                                             setting_label(true, perf_spec.cross_check_dt)},
                         {"uncertainty_pos_m", ref.uncertainty_pos},
                         {"spec_reference_tol", spec_spec.tol},
                         {"spec_reference_deviation_pos_m", spec_ref_deviation},
                         {"note",
                          "errors are measured against CVODE Adams at 1e-14; docs/model.md section 7's 1e-12 reference deviates from it by "
                          "spec_reference_deviation_pos_m"}};
      sc["scipy"] = scipy_info;
      json runs = json::array();
      for (const Row& r : rows) runs.push_back(row_json(r, ref.uncertainty_pos));
      sc["runs"] = runs;
      std::cerr << "scenario " << name << ": head-to-head of each cell's leaders\n";
      sc["equal_accuracy"] = equal_accuracy(rows, ref.uncertainty_pos, methods, p, o);
      sc["same_steps"] = same_steps(rows, methods, p, o);
      scenarios.push_back(sc);
    }
    doc["scenarios"] = scenarios;
    doc["checks"] = target_checks(micro, scenarios);
    doc["machine"]["load_average_end"] = load_average();
    doc["elapsed_s"] = seconds_since(start);
    atomic_write(o.perf_out, json_text(doc, 1));  // non-finite numbers as io/json.hpp says
    std::cerr << "wrote " << o.perf_out << " (" << seconds_since(start) << " s)\n";

    if (!o.md_out.empty() || !o.figures_dir.empty()) {
      std::string cmd = "'" + peers::python_executable() + "' '" + std::string(QUADBENCH_SOURCE_DIR) +
                        "/bench/peers/perf_figure.py' --perf '" + o.perf_out + "'";
      if (!o.md_out.empty()) cmd += " --md-out '" + o.md_out + "'";
      // The before/after section: the same-machine measurement of
      // bench/before_after.sh kept in results/before/ (when present).
      cmd += " --before '" + std::string(QUADBENCH_SOURCE_DIR) + "/results/before/before_after.json'";
      if (!o.figures_dir.empty()) cmd += " --figures-dir '" + o.figures_dir + "'";
      const int rc = std::system(cmd.c_str());
      if (rc != 0) {
        std::cerr << "quadbench_perf: perf_figure.py failed (status " << rc << ")\n";
        return 1;
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "quadbench_perf: " << e.what() << "\n";
    return 1;
  }
}
