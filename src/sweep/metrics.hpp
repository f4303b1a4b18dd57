// Per-sample metrics of a sweep, computed streaming from the output rows
// (SPEC §14: no stored trajectory), and the statistics of sweep.json:
// Wilson 95 % intervals and quantiles.
#pragma once

#include "analysis/metrics.hpp"  // position_error, attitude_error of a row
#include "sim/run.hpp"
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
};

// The metric columns of sweep.csv, in order, after `index`, the varied
// columns and `set` (spelled here only).
inline constexpr std::array<std::string_view, 10> kMetricColumns{
    "status",       "success",      "final_pos_err",      "final_att_err", "max_att_err", "settle_time",
    "min_altitude", "rotation_traversed", "field_evals", "reason"};

// The streaming metrics of one run: every row updates a few numbers.  No
// allocation per row (SPEC §14: the sweep's hot path is the run itself).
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
