// quadbench_profile_field: the hot loops in single non-inlined functions, for
// profilers (perf is usually unavailable in the containers; callgrind is
// enough, and its instruction counts do not depend on the machine's load).
//
// N field evaluations at a scenario's mid-run state:
//   valgrind --tool=callgrind --toggle-collect='hot_loop*'
//       build/release/bench/quadbench_profile_field helix 20000
// The same as a method's inner stages make them (the tangent only):
//   valgrind --tool=callgrind --toggle-collect='stage_loop*'
//       build/release/bench/quadbench_profile_field --stage helix 20000
// N whole timed runs of one method (quadbench's or a peer's), as the perf
// driver times them (bench::settings_for):
//   valgrind --tool=callgrind --toggle-collect='run_loop*'
//       build/release/bench/quadbench_profile_field --run hybrid_flip rkmk45 1e-6 5
// N steps of one fixed-step kernel at the scenario's mid-run state, as the
// Step/ benchmarks take them (bench::StepProbe):
//   valgrind --tool=callgrind --toggle-collect='step_loop*'
//       build/release/bench/quadbench_profile_field --step hybrid_flip rk4 20000
// The algebra a group method adds per stage and rk4-proj per step:
//   valgrind --tool=callgrind --toggle-collect='exp_loop*' … --exp 10000
//   valgrind --tool=callgrind --toggle-collect='projection_loop*' … --projection 10000
// then
//   callgrind_annotate --inclusive=yes callgrind.out.<pid>
// (instructions per step against stages × instructions per field
// evaluation: the step overhead, free of the machine's load).
#include "support.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>

using namespace quadbench;

__attribute__((noinline)) double hot_loop(const bench::Problem& p, long n) {
  double acc = 0.0;
  State x = p.x_mid;
  double t = p.t_mid;
  for (long i = 0; i < n; ++i) {
    bench::opaque(t);
    benchmark::DoNotOptimize(x);
    const Evaluation e = p.loop->evaluate(t, x, p.mode_mid);
    acc += e.tangent.w_dot.x();
  }
  return acc;
}

// The same evaluations as a method's inner stages make them
// (FieldContext::operator(): the tangent only, without the output columns).
__attribute__((noinline)) double stage_loop(const bench::Problem& p, long n) {
  double acc = 0.0;
  State x = p.x_mid;
  double t = p.t_mid;
  Counters counters;
  const FieldContext field(*p.loop, p.mode_mid, /*naive=*/false, counters);
  for (long i = 0; i < n; ++i) {
    bench::opaque(t);
    benchmark::DoNotOptimize(x);
    acc += field(t, x).w_dot.x();
  }
  return acc;
}

__attribute__((noinline)) long run_loop(const bench::Method& m, const bench::Problem& p, const RunSettings& s,
                                        long n) {
  long evals = 0;
  for (long i = 0; i < n; ++i) {
    const RunResult r = m.run(*p.loop, s);
    evals += r.counters.field_evals_total;
  }
  return evals;
}

__attribute__((noinline)) long step_loop(bench::StepProbe& probe, long n) {
  std::string reason;
  long ok = 0;
  for (long i = 0; i < n; ++i) {
    bench::opaque(probe.t);
    benchmark::DoNotOptimize(probe.x);
    ok += probe.take(reason) ? 1 : 0;
    benchmark::DoNotOptimize(probe.next);
    benchmark::DoNotOptimize(probe.end);
  }
  return ok;
}

// N right products R·exp(hat(u)) at a stage-sized increment (|u| = 0.01
// rad): what a group method's stage pays on top of the field for moving R.
__attribute__((noinline)) double exp_loop(long n) {
  Mat3 R = Mat3::Identity();
  Vec3 u(0.006, -0.007, 0.0041);
  for (long i = 0; i < n; ++i) {
    benchmark::DoNotOptimize(u);
    R = R * lie::exp(u);
    benchmark::DoNotOptimize(R);
  }
  return R(0, 0);
}

// N projections onto SO(3) of what an rk4 step leaves (|MᵀM − I| ~ 1e-10).
__attribute__((noinline)) double projection_loop(long n) {
  Mat3 M = lie::exp(Vec3(0.4, -0.9, 1.3));
  M(0, 1) += 1e-10;
  M(2, 2) -= 2e-10;
  double acc = 0.0;
  for (long i = 0; i < n; ++i) {
    benchmark::DoNotOptimize(M);
    const Mat3 P = lie::project_to_so3(M);
    acc += P(0, 0);
  }
  return acc;
}

int step_mode(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: quadbench_profile_field --step <scenario> <fixed-step integrator> [steps]\n";
    return 2;
  }
  const bench::Problem& p = bench::problem(argv[2]);
  bench::StepProbe probe(p, argv[3]);
  const long n = argc > 4 ? std::atol(argv[4]) : 100000;
  const auto t0 = std::chrono::steady_clock::now();
  const long ok = step_loop(probe, n);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double evals = double(probe.counters.rhs_evals) / double(n);
  const double whole = double(probe.whole_evaluations()) / double(n);
  std::cout << argv[2] << " " << argv[3] << ": " << ok << " steps, " << sec / double(n) * 1e9 << " ns each, "
            << evals << " field evaluations each, " << whole << " of them whole, "
            << double(probe.counters.exponentials) / double(n) << " exponentials each\n";
  return ok == n ? 0 : 1;
}

int run_mode(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: quadbench_profile_field --run <scenario> <method> <dt or tol> [runs]\n";
    return 2;
  }
  const std::string scenario = argv[2], name = argv[3];
  const double value = std::atof(argv[4]);
  const long n = argc > 5 ? std::atol(argv[5]) : 10;
  std::vector<bench::Method> methods = bench::quadbench_methods();
  for (auto& m : bench::peer_methods()) methods.push_back(m);
  for (const bench::Method& m : methods) {
    if (m.name != name) continue;
    const bench::Problem& p = bench::problem(scenario);
    const RunSettings s = bench::settings_for(p.scenario, m.fixed_step, value);
    const auto t0 = std::chrono::steady_clock::now();
    const long evals = run_loop(m, p, s, n);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << scenario << " " << name << " " << value << ": " << n << " runs, " << sec / double(n) * 1e3
              << " ms each, " << evals / n << " field evaluations each, " << sec / double(evals) * 1e9
              << " ns per evaluation\n";
    return 0;
  }
  std::cerr << "quadbench_profile_field: no method named '" << name << "'\n";
  return 2;
}

int main(int argc, char** argv) {
  if (argc > 1 && (std::string(argv[1]) == "--exp" || std::string(argv[1]) == "--projection")) {
    // valgrind --tool=callgrind --toggle-collect='exp_loop*' (or 'projection_loop*') … --exp N
    const long n = argc > 2 ? std::atol(argv[2]) : 100000;
    const double r = std::string(argv[1]) == "--exp" ? exp_loop(n) : projection_loop(n);
    std::cout << argv[1] << ": " << n << " calls (checksum " << r << ")\n";
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--run") return run_mode(argc, argv);
  if (argc > 1 && std::string(argv[1]) == "--step") return step_mode(argc, argv);
  const bool stage = argc > 1 && std::string(argv[1]) == "--stage";
  const int first = stage ? 2 : 1;
  const std::string name = argc > first ? argv[first] : "helix";
  const long n = argc > first + 1 ? std::atol(argv[first + 1]) : 1000000;
  const bench::Problem& p = bench::problem(name);
  const auto t0 = std::chrono::steady_clock::now();
  const double acc = stage ? stage_loop(p, n) : hot_loop(p, n);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << name << ": " << n << " evaluations, " << s / static_cast<double>(n) * 1e9 << " ns each (checksum "
            << acc << ")\n";
  return 0;
}
