// Per-sample metrics of a sweep, computed streaming from the output rows
// (docs/model.md §14: no stored trajectory), and the statistics of sweep.json:
// Wilson 95 % intervals and quantiles.
#pragma once

#include "analysis/metrics.hpp"  // position_error, attitude_error of a row
#include "sim/run.hpp"
#include "sim/trajectory_csv.hpp"  // ContinuousSigns: sign switches as trajectory.csv's h column shows them
#include "sweep/sweep_file.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench::sweep {

// What sweep.csv says about one sample, after its varied columns.
struct SampleMetrics {
  std::string status;  // "completed", "failed" (the solver stopped), "invalid" (the scenario refused the sample)
  bool success = false;
  double final_pos_err = std::numeric_limits<double>::quiet_NaN();  // m (NaN: attitude-only model)
  double final_att_err = std::numeric_limits<double>::quiet_NaN();  // rad
  double max_att_err = std::numeric_limits<double>::quiet_NaN();    // rad
  double settle_time = std::numeric_limits<double>::quiet_NaN();    // s, last time a threshold was exceeded
  double min_altitude = std::numeric_limits<double>::quiet_NaN();   // m
  double rotation_traversed = 0.0;                                  // rad, ∫|Ω|dt
  long field_evals = 0;
  std::string reason;  // why not successful ("" when it is)
  // What the trajectory demanded of a step (the work-verdict mechanism,
  // docs/sweeps.md): max |Ω| and |Ωd| over the rows (rad/s) and the smallest
  // |b3d × b1c| (1 where the law has no heading singularity).
  // Changes of trajectory.csv's h column between rows (sim/trajectory_csv.hpp:
  // the sign the attitude law applied, with qe written sign-continuously).
  long sign_switches = 0;
  double peak_omega = 0.0;
  double peak_omega_desired = 0.0;
  double min_heading_margin = 1.0;
  // How the run ended when it failed (RunResult::cause, terminal_event).
  FailureCause cause = FailureCause::none;
  std::string terminal_event;
};

// Certification of one sample (docs/model.md §14.1).  `success` of
// SampleOutcome::metrics is the certified verdict: the verifier's when the
// sample was checked, the fast integrator's otherwise.
struct Certificate {
  bool fast_success = false;
  bool checked = false;
  bool audited = false;     // checked because the audit drew it (not a failure, not borderline)
  bool borderline = false;  // checked because a metric or a singular margin was near its threshold
  bool verdict_changed = false;
  std::string failure_kind;   // "", controller, numerical, singular, budget, invalid, unchecked
  long fast_field_evals = 0;  // the fast run's field evaluations
  long verifier_field_evals = 0;
  double fast_seconds = 0.0, verifier_seconds = 0.0;  // wall, per sample (sweep.json's share only)
};

// The metric columns of sweep.csv, in order, after `index`, the varied
// columns and `set` (spelled here only).  The metrics are those of the run
// that gave the verdict; field_evals are the fast run's.
inline constexpr std::array<std::string_view, 19> kMetricColumns{
    "status",          "success",      "final_pos_err",        "final_att_err", "max_att_err",
    "settle_time",     "min_altitude", "rotation_traversed",   "field_evals",   "reason",
    "fast_success",    "checked",      "verdict_changed",      "failure_kind",  "verifier_field_evals",
    "peak_omega",      "peak_omega_d", "min_heading_margin", "sign_switches"};

// The streaming metrics of one run: every row updates a few numbers.  No
// allocation per row (docs/model.md §14: the sweep's hot path is the run itself).
class MetricsSink final : public SampleSink {
 public:
  MetricsSink(const SuccessCriteria& success, bool full_model) : success_(success), full_(full_model) {}
  void write(const Sample& row) override;
  // The derived columns carry xd and qe, which the errors need.
  bool wants_derived_columns() const override { return true; }
  // Completes the metrics from the run's status and counters.
  SampleMetrics finish(const RunResult& result) const;

 private:
  const SuccessCriteria& success_;
  bool full_;
  long rows_ = 0;
  double t_prev_ = 0.0, w_prev_ = 0.0;  // trapezoid rule for ∫|Ω|dt
  double rotation_ = 0.0;
  double max_att_ = 0.0;
  double peak_w_ = 0.0, peak_wd_ = 0.0, min_heading_ = 1.0;
  ContinuousSigns signs_;
  double sign_prev_ = 1.0;
  long sign_switches_ = 0;
  double min_z_ = std::numeric_limits<double>::infinity();
  double last_exceeded_ = std::numeric_limits<double>::quiet_NaN();
  double t_first_ = 0.0;
  double final_pos_ = std::numeric_limits<double>::quiet_NaN();
  double final_att_ = std::numeric_limits<double>::quiet_NaN();
  double t_last_ = 0.0;
};

// Wilson score interval for k successes in n trials at 95 % (z = 1.959964).
struct Interval {
  double low = 0.0, high = 1.0;
};
Interval wilson95(std::uint64_t k, std::uint64_t n);

// Quantile q ∈ [0, 1] of `sorted` (ascending, finite) by linear
// interpolation between order statistics (Hyndman & Fan type 7).
double quantile(const std::vector<double>& sorted, double q);

}  // namespace quadbench::sweep
