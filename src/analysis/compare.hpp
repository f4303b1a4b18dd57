// The accuracy harness (issue: "compare"): one scenario, a reference
// solution with its uncertainty, then every (integrator, step or tolerance,
// event handling) run against it, with the work it cost.
#pragma once

#include "analysis/metrics.hpp"
#include "model/experiment.hpp"
#include "model/scenario.hpp"
#include "sim/run.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace quadbench {

// The reference solution (docs/model.md §7): CVODE Adams at rtol = atol = 1e-12 with
// located events, cross-checked against cf4 at a very small step; their
// disagreement is the reference's uncertainty.  The one definition: compare,
// the benchmarks and the perf driver all build theirs from it (the perf
// driver tightens two numbers, bench/perf_main.cpp says why).
struct ReferenceSpec {
  std::string integrator = kReferenceIntegrator;
  double tol = 1e-12;
  std::string cross_check_integrator = kCrossCheckIntegrator;
  double cross_check_dt = 2.5e-4;
};

struct CompareSpec {
  std::vector<std::string> integrators;  // empty: every registered integrator
  // Fixed-step methods' steps and adaptive methods' tolerances (rtol = atol
  // = tol); the defaults are `quadbench compare`'s and qb.compare's.
  std::vector<double> dts{0.02, 0.01, 0.005, 0.0025};
  std::vector<double> tols = kToleranceLadder;
  std::vector<EventHandling> events{EventHandling::located};
  int repeat = 1;                        // wall time is the median of `repeat` runs
  ReferenceSpec reference;
  // Rows kept per run in the time series (drift and error over time).
  int timeseries_points = 200;
};

struct CompareRow {
  std::string scenario;
  std::string integrator;
  bool fixed_step = false;
  double dt = 0.0;
  double rtol = 0.0, atol = 0.0;
  EventHandling events = EventHandling::located;
  ErrorMetrics errors;
  double wall_seconds = 0.0;  // median of repeats
  Counters counters;
  bool completed = true;
  bool interrupted = false;  // SIGINT/SIGTERM stopped this run (sim/interrupt.hpp)
  std::string reason;
  bool resolved = true;  // the primary error is above the reference's uncertainty
  double primary_error() const;  // set by run_comparison via primary_is_attitude
  bool primary_is_attitude = false;
};

struct TimeseriesRow {
  std::string integrator;
  std::string setting;  // "dt=0.005" or "tol=1e-08"
  EventHandling events;
  double t, err_pos, err_att, orth, qnorm;
};

struct ReferenceInfo {
  bool available = false;
  std::string reason;            // when not available
  RunResult solution;            // the reference run
  RunResult cross_check;         // the second method
  double uncertainty_pos = 0.0;  // max |p_ref − p_check| on the grid
  double uncertainty_att = 0.0;
  double uncertainty_vel = 0.0;
  int runs_finished = 0;         // of the two runs, those not interrupted
};

struct CompareResult {
  std::string scenario;
  // The error the harness ranks and fits orders on: err_pos_max for the full
  // vehicle, err_att_max for attitude-only scenarios (p is held constant).
  std::string primary_metric = "err_pos_max";
  ReferenceInfo reference;
  std::vector<CompareRow> rows;
  std::vector<TimeseriesRow> timeseries;
  // SIGINT/SIGTERM stopped the comparison: `rows` holds the runs finished
  // (the last one marked interrupted), `runs_done` of `runs_planned`.
  bool interrupted = false;
  int runs_done = 0;
  int runs_planned = 0;
};

using Progress = std::function<void(const std::string& what)>;

// The reference and its cross-check from `base` (its budgets and output
// grid; events located, the step or tolerance from `spec`).  Stops after the
// run in progress when SIGINT/SIGTERM arrives (`reason` says which).
ReferenceInfo compute_reference(const ClosedLoop& loop, const RunSettings& base, const ReferenceSpec& spec,
                                const Progress& progress = {});

// "dt=0.005", "tol=1e-08": the shortest round-trip decimal of the setting.
std::string setting_label(bool fixed_step, double value);

// The median (the mean of the two middle values for an even count); +inf
// for none.  Wall times are reported as medians of repeats.
double median(std::vector<double> values);

// What is wrong with the steps and tolerances of `spec` for a scenario
// ending at t_final ("dt: every step must be > 0 and <= t_final (got 0)"),
// empty when nothing is: each step in (0, t_final], each tolerance in
// [1e-15, 1].
std::string compare_settings_problem(const CompareSpec& spec, double t_final);

// Number of runs run_comparison will make (for progress estimates).
int comparison_run_count(const CompareSpec& spec);

// Stops after the run in progress when SIGINT/SIGTERM arrives (that run
// stops at its next step), with CompareResult::interrupted set.
CompareResult run_comparison(const Scenario& scenario, const CompareSpec& spec,
                             const Progress& progress = {});

// compare.csv (one row per run), compare.json (reference, uncertainty,
// fitted orders), timeseries.csv.
std::string compare_csv(const CompareResult& result);
nlohmann::ordered_json compare_json(const CompareResult& result, const CompareSpec& spec);
std::string timeseries_csv(const CompareResult& result);

}  // namespace quadbench
