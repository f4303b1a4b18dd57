// quadbench_bench: Google Benchmark timings (issue 6).
//
//   VectorField/<scenario>                 one ClosedLoop::evaluate at a mid-run state
//   Step/<integrator>/<scenario>           one kernel step (FieldContext), h = scenario dt
//   Scenario/<scenario>/<integrator>/<setting>  a whole run; counters rhs_evals,
//                                          steps, err_pos_max (vs CVODE Adams 1e-12,
//                                          computed once per scenario, outside the timing)
//   Lie/<op>                               exp, log, dexpinv, quat_mul
//   Peer/<peer>/<scenario>/<setting>       Boost.Odeint, GSL and SciPy on the same problems
//
// Examples:
//   quadbench_bench --benchmark_filter='^VectorField/'
//   quadbench_bench --benchmark_min_time=0.01 --benchmark_filter='^(Lie|Step)/'
// The SciPy peers run /usr/bin/python3 bench/peers/helix_scipy.py once per
// benchmark run (Iterations(1), manual time = the script's perf_counter time
// around solve_ivp).  The equal-accuracy sweep is quadbench_perf's job.
#include "lie/so3.hpp"
#include "peers/peer.hpp"
#include "peers/scipy_peer.hpp"
#include "support.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>
#include <unistd.h>

using namespace quadbench;
using namespace quadbench::bench;

namespace {

const std::vector<double> kDts = {0.01, 0.001};
const std::vector<double> kTols = {1e-6, 1e-10};

void field_benchmark(benchmark::State& state, const std::string& name) {
  const Problem& p = problem(name);
  const ClosedLoop& loop = *p.loop;
  double t = p.t_mid;
  State x = p.x_mid;
  const Mode mode = p.mode_mid;
  for (auto _ : state) {
    opaque(t);
    benchmark::DoNotOptimize(x);
    Evaluation e = loop.evaluate(t, x, mode);
    benchmark::DoNotOptimize(e);
  }
  state.counters["t"] = p.t_mid;
}

void step_benchmark(benchmark::State& state, const std::string& integrator, const std::string& name) {
  StepProbe probe(problem(name), integrator);
  std::string reason;
  for (auto _ : state) {
    opaque(probe.t);
    benchmark::DoNotOptimize(probe.x);
    if (!probe.take(reason)) {
      state.SkipWithError(reason.c_str());
      break;
    }
    benchmark::DoNotOptimize(probe.next);
    benchmark::DoNotOptimize(probe.end);
  }
  const auto& kernel = probe.kernel;
  const Counters& counters = probe.counters;
  state.counters["stages"] = kernel->stages();
  state.counters["field_evals_per_step"] =
      static_cast<double>(counters.rhs_evals) / static_cast<double>(std::max<long>(1, state.iterations()));
}

void run_benchmark(benchmark::State& state, const Method& method, const std::string& name, double value) {
  const Problem& p = problem(name);
  const ReferenceInfo& ref = reference(name);  // computed once, outside the timed loop
  const RunSettings settings = settings_for(p.scenario, method.fixed_step, value);
  RunResult last;
  for (auto _ : state) {
    last = method.run(*p.loop, settings);
    benchmark::DoNotOptimize(last.samples.data());
  }
  if (!last.completed()) state.SkipWithError(("run failed: " + last.reason).c_str());
  state.counters["field_evals"] = static_cast<double>(last.counters.field_evals_total);
  state.counters["steps"] = static_cast<double>(last.counters.steps);
  state.counters["err_pos_max"] = err_pos_max(last, ref.solution);
}

// The CVODE reference rows as CSV for the SciPy script (written once).
const std::string& reference_csv(const std::string& name) {
  static std::map<std::string, std::string> paths;
  auto& path = paths[name];
  if (path.empty()) {
    path = (std::filesystem::temp_directory_path() /
            ("quadbench_bench_ref_" + name + "_" + std::to_string(::getpid()) + ".csv"))
               .string();
    peers::write_position_csv(path, reference(name).solution.samples);
  }
  return path;
}

void scipy_benchmark(benchmark::State& state, const std::string& method, double tol) {
  std::string why;
  if (!peers::scipy_available(&why)) {
    state.SkipWithError(why.c_str());
    for (auto _ : state) {
    }
    return;
  }
  peers::ScipyOptions o;
  o.methods = {method};
  o.tols = {tol};
  o.repeat = 1;
  o.reference_csv = reference_csv("helix");
  nlohmann::json row;
  for (auto _ : state) {
    const nlohmann::json doc = peers::run_scipy(o);
    row = doc.at("results").at(0);
    state.SetIterationTime(row.at("wall_s").get<double>());
  }
  if (!row.value("completed", false)) state.SkipWithError(("run failed: " + row.value("reason", "")).c_str());
  state.counters["rhs_evals"] = row.value("rhs_evals", 0.0);
  state.counters["err_pos_max"] = row.value("err_pos_max", 0.0);
}

void lie_benchmarks() {
  benchmark::RegisterBenchmark("Lie/exp", [](benchmark::State& state) {
    Vec3 w(0.31, -0.12, 0.77);
    for (auto _ : state) {
      benchmark::DoNotOptimize(w);
      Mat3 R = lie::exp(w);
      benchmark::DoNotOptimize(R);
    }
  });
  benchmark::RegisterBenchmark("Lie/log", [](benchmark::State& state) {
    Mat3 R = lie::exp(Vec3(0.31, -0.12, 0.77));
    for (auto _ : state) {
      benchmark::DoNotOptimize(R);
      Vec3 w = lie::log(R);
      benchmark::DoNotOptimize(w);
    }
  });
  benchmark::RegisterBenchmark("Lie/dexpinv", [](benchmark::State& state) {
    Vec3 u(0.0031, -0.0012, 0.0077), v(0.5, 1.5, -2.0);
    for (auto _ : state) {
      benchmark::DoNotOptimize(u);
      benchmark::DoNotOptimize(v);
      Vec3 r = lie::dexpinv(u, v);
      benchmark::DoNotOptimize(r);
    }
  });
  benchmark::RegisterBenchmark("Lie/quat_mul", [](benchmark::State& state) {
    Eigen::Quaterniond p(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()));
    Eigen::Quaterniond q(Eigen::AngleAxisd(-1.1, Vec3(0, 1, -1).normalized()));
    for (auto _ : state) {
      benchmark::DoNotOptimize(p);
      benchmark::DoNotOptimize(q);
      Eigen::Quaterniond r = p * q;
      benchmark::DoNotOptimize(r);
    }
  });
}

void register_all() {
  for (const auto& s : field_scenarios())
    benchmark::RegisterBenchmark(("VectorField/" + s).c_str(), field_benchmark, s);
  for (const auto& integrator : fixed_step_names())
    for (const auto& s : run_scenarios())
      benchmark::RegisterBenchmark(("Step/" + integrator + "/" + s).c_str(), step_benchmark, integrator, s);
  for (const auto& s : run_scenarios()) {
    for (const Method& m : quadbench_methods()) {
      for (double v : m.fixed_step ? kDts : kTols) {
        benchmark::RegisterBenchmark(("Scenario/" + s + "/" + m.name + "/" + setting_label(m.fixed_step, v)).c_str(),
                                     run_benchmark, m, s, v)
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
  lie_benchmarks();
  for (const auto& s : run_scenarios()) {
    for (const Method& m : peer_methods()) {
      for (double v : m.fixed_step ? kDts : kTols) {
        benchmark::RegisterBenchmark(("Peer/" + m.name + "/" + s + "/" + setting_label(m.fixed_step, v)).c_str(),
                                     run_benchmark, m, s, v)
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
  for (const char* method : {"RK45", "DOP853", "LSODA"}) {
    for (double tol : {1e-6, 1e-8}) {
      benchmark::RegisterBenchmark(
          ("Peer/scipy-" + std::string(method) + "/helix/" + setting_label(false, tol)).c_str(), scipy_benchmark,
          std::string(method), tol)
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime()
          ->Iterations(1);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto& s : run_scenarios()) {
    std::error_code ec;
    std::filesystem::remove(std::filesystem::temp_directory_path() /
                                ("quadbench_bench_ref_" + s + "_" + std::to_string(::getpid()) + ".csv"),
                            ec);
  }
  return 0;
}
