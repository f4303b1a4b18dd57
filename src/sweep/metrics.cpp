#include "sweep/metrics.hpp"

#include "io/format.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace quadbench::sweep {

void MetricsSink::write(const Sample& row) {
  const double w = row.x.w.norm();
  const double att = attitude_error(row);
  const double pos = full_ ? position_error(row) : 0.0;
  const double h = signs_.next(row).h;
  if (rows_ == 0) {
    t_first_ = row.t;
  } else {
    sign_switches_ += h != sign_prev_;
    // ∫|Ω|dt, trapezoid rule over the output rows (docs/model.md §14's unwinding measure).
    rotation_ += 0.5 * (row.t - t_prev_) * (w + w_prev_);
  }
  t_prev_ = row.t;
  w_prev_ = w;
  sign_prev_ = h;
  ++rows_;
  max_att_ = std::max(max_att_, att);
  peak_w_ = std::max(peak_w_, w);
  peak_wd_ = std::max(peak_wd_, row.wd.norm());
  min_heading_ = std::min(min_heading_, row.heading_margin);
  if (full_) min_z_ = std::min(min_z_, row.x.p.z());
  const bool exceeded = (success_.position_error && full_ && !(pos <= *success_.position_error)) ||
                        (success_.attitude_error_deg &&
                         !(att <= *success_.attitude_error_deg * std::numbers::pi / 180.0));
  if (exceeded) last_exceeded_ = row.t;
  final_pos_ = full_ ? pos : std::numeric_limits<double>::quiet_NaN();
  final_att_ = att;
  t_last_ = row.t;
}

SampleMetrics MetricsSink::finish(const RunResult& result) const {
  SampleMetrics m;
  m.status = result.completed() ? "completed" : "failed";
  m.field_evals = result.counters.field_evals_total;  // every evaluation of the integration (docs/model.md §12)
  m.rotation_traversed = rotation_;
  m.sign_switches = sign_switches_;
  m.peak_omega = peak_w_;
  m.peak_omega_desired = peak_wd_;
  m.min_heading_margin = min_heading_;
  m.cause = result.cause;
  m.terminal_event = result.terminal_event;
  if (rows_ > 0) {
    m.final_pos_err = final_pos_;
    m.final_att_err = final_att_;
    m.max_att_err = max_att_;
    // Never exceeded: settled from the first row.
    m.settle_time = std::isnan(last_exceeded_) ? t_first_ : last_exceeded_;
    if (full_) m.min_altitude = min_z_;
  }
  if (!result.completed()) {
    m.reason = result.reason;
    return m;
  }
  // Which criterion failed, first one only: the reason column stays short.
  const double deg = 180.0 / std::numbers::pi;
  if (rows_ == 0) {
    m.reason = "no output rows";
  } else if (success_.position_error && full_ && !(m.final_pos_err <= *success_.position_error)) {
    m.reason = "final position error " + format_number(m.final_pos_err) + " m > " +
               format_number(*success_.position_error) + " m";
  } else if (success_.attitude_error_deg && !(m.final_att_err * deg <= *success_.attitude_error_deg)) {
    m.reason = "final attitude error " + format_number(m.final_att_err * deg) + " deg > " +
               format_number(*success_.attitude_error_deg) + " deg";
  } else if (success_.settle_by && !(m.settle_time <= *success_.settle_by)) {
    m.reason = "settled at " + format_number(m.settle_time) + " s > settle_by " + format_number(*success_.settle_by) +
               " s";
  } else if (success_.min_altitude && full_ && !(m.min_altitude >= *success_.min_altitude)) {
    m.reason = "min altitude " + format_number(m.min_altitude) + " m < " + format_number(*success_.min_altitude) + " m";
  } else {
    m.success = true;
  }
  return m;
}

Interval wilson95(std::uint64_t k, std::uint64_t n) {
  if (n == 0) return {0.0, 1.0};
  constexpr double z = 1.959963984540054;  // Φ⁻¹(0.975)
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double denom = 1.0 + z * z / nn;
  const double centre = (p + z * z / (2.0 * nn)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z * z / (4.0 * nn * nn)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace quadbench::sweep
