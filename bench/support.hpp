// What the benchmark executable and the perf driver share: scenarios, the
// mid-run states the micro-benchmarks evaluate at, the reference solutions,
// the list of methods (quadbench's integrators and the C++ peers behind one
// interface), and the machine description.
#pragma once

#include "analysis/compare.hpp"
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

// docs/model.md §7's reference (analysis/compare.hpp's ReferenceSpec, the one
// definition) computed once per (scenario, spec) from settings_for's
// budgets, with its cross-check and uncertainty.
const ReferenceInfo& reference(const std::string& name, const ReferenceSpec& spec = {});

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

// max |p − p_ref| on the common output grid (compare_to_reference);
// +inf when the run failed or a compared value was not finite.
double err_pos_max(const RunResult& run, const RunResult& ref);

// CPU model (/proc/cpuinfo), cores, compiler, flags, build type, library
// versions.
nlohmann::ordered_json machine_json();

// Hides a scalar's value from the optimiser, as benchmark::DoNotOptimize
// does, but through memory only.  Google Benchmark 1.7's GCC path gives a
// scalar lvalue the asm alternatives "+m,r", and GCC 12 handed back another
// value through them: the perf driver's step probe's t, 5.0 when built,
// read 4.7e-310 (a pointer's bits) after its first field-timing batch, so
// its steps and field timings ran at a garbage time (lgvi took 6.9 sweeps
// a step on helix where it takes 5 at t = 5).  Multi-alternative in-out
// operands are a known GCC trap (google/benchmark#903, GCC PR 92597); "+m"
// alone keeps the value.  Eigen objects (larger than a pointer) already
// take the "+m" path and may use DoNotOptimize.
template <class T>
inline void opaque(T& value) {
  asm volatile("" : "+m"(value) : : "memory");
}

// One fixed-step kernel's whole step at a problem's mid-run state, as the
// driver takes it (docs/model.md §12): stages 2..s from the kernel, then the
// end-of-step evaluation that is the next first stage.  What the Step/
// benchmarks and the perf driver's step timings call; `counters` counts the
// evaluations the steps made (reset after the first-stage evaluation and one
// untimed step, which warms what the timed ones touch).
struct StepProbe {
  StepProbe(const Problem& p, const std::string& integrator);
  bool take(std::string& reason) {
    return kernel->full_step(field, t, t + h, x, e0, next, end, reason);
  }
  // Of the evaluations the steps taken since construction made, how many
  // were whole (with the output columns), as the FieldContext counted them:
  // none — every stage, the end one included (FieldContext::evaluate_into),
  // is a stage evaluation, and the driver completes the end one only where
  // it writes a row with derived columns — but counted, so that a kernel
  // that asked for the output columns would show in the perf driver's
  // "over the evaluations made".
  long whole_evaluations() const { return field.whole_evaluations() - whole_before_steps; }
  std::unique_ptr<StepKernel> kernel;
  Counters counters;
  Mode mode;
  FieldContext field;
  double t, h;
  State x;
  Evaluation e0, end;
  State next;
  long whole_before_steps = 0;
};

// Fixed-step kernels of the registry (fixed_step entries), by name.
std::vector<std::string> fixed_step_names();

// The scenarios of the micro timings, for quadbench_bench and quadbench_perf
// alike (bench/before_after.py reads them off the benchmark list): a field
// evaluation is timed on each of field_scenarios(); steps, whole runs and
// the equal-accuracy sweep use run_scenarios().
const std::vector<std::string>& field_scenarios();
const std::vector<std::string>& run_scenarios();

}  // namespace quadbench::bench
