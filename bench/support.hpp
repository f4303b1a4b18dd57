// What the benchmark executable and the perf driver share: scenarios, the
// mid-run states the micro-benchmarks evaluate at, the reference solutions,
// the list of methods (quadbench's integrators and the C++ peers behind one
// interface), and the machine description.
#pragma once

#include "integrators/fixed_step.hpp"
#include "integrators/integrator.hpp"
#include "model/scenario.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace quadbench::bench {

std::string scenario_path(const std::string& name);  // <source>/scenarios/<name>.toml
Scenario load(const std::string& name);

// A scenario, its closed loop, and a state in the middle of its run (the
// rk4 trajectory at the scenario's dt, the output row nearest T/2, with its
// mode): where the micro-benchmarks evaluate the field and take steps.
struct Problem {
  Scenario scenario;
  std::unique_ptr<ClosedLoop> loop;
  double t_mid = 0.0;
  State x_mid;
  Mode mode_mid;
};
const Problem& problem(const std::string& name);  // cached, built on first use

// SPEC §7's reference: CVODE Adams at rtol = atol = `tol` with located
// events (the benchmarks: 1e-12, as SPEC §7 says; the perf driver: 1e-14,
// because at 1e-12 the reference is off by ~7e-8 m on hybrid_flip, above the
// 1e-8 m target), cross-checked against cf4 at dt = 1.25e-4 (their
// disagreement is the reference's uncertainty).  Cached per (scenario, tol).
struct Reference {
  double tol = 0.0;
  RunResult solution;
  RunResult cross_check;
  double uncertainty_pos = -1.0;  // < 0: not computed
  double wall_s = 0.0;
};
inline constexpr double kReferenceTol = 1e-12;
inline constexpr double kCrossCheckDt = 1.25e-4;
const Reference& reference(const std::string& name, double tol = kReferenceTol, bool with_cross_check = false);

// One method behind one interface: a quadbench integrator or a C++ peer.
struct Method {
  std::string name;
  std::string library;  // "quadbench", "boost.odeint", "gsl"
  bool quadbench = false;
  bool fixed_step = false;
  std::function<RunResult(const ClosedLoop&, const RunSettings&)> run;
};
std::vector<Method> quadbench_methods();  // the integrator registry, in order
std::vector<Method> peer_methods();       // the C++ peers, in order

// Run settings of a scenario with the step (fixed-step) or rtol = atol
// (adaptive) replaced; located events; generous budgets.
RunSettings settings_for(const Scenario& scenario, bool fixed_step, double value);
// "dt=0.005", "tol=1e-08" (printf %g).
std::string setting_label(bool fixed_step, double value);

// max |p − p_ref| on the common output grid (compare_to_reference);
// +inf when the run failed or a compared value was not finite.
double err_pos_max(const RunResult& run, const RunResult& ref);

// CPU model (/proc/cpuinfo), cores, compiler, flags, build type, library
// versions.
nlohmann::ordered_json machine_json();

// Fixed-step kernels of the registry (fixed_step entries), by name.
std::vector<std::string> fixed_step_names();

}  // namespace quadbench::bench
