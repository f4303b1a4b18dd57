#include "analysis/metrics.hpp"

#include "lie/so3.hpp"

#include <cmath>
#include <unordered_map>

namespace quadbench {

double position_error(const Sample& row) { return (row.x.p - row.xd).norm(); }

double attitude_error(const Sample& row) {
  return 2.0 * std::atan2(row.qe.vec().norm(), std::abs(row.qe.w()));
}

double quaternion_norm_defect(const Mat3& R) {
  // Eigen's Quaternion(Matrix3) applies Shepperd's branch formula without
  // normalising, so its norm measures how far R is from a rotation.
  const Eigen::Quaterniond q(R);
  return std::abs(q.norm() - 1.0);
}

ErrorMetrics compare_to_reference(const std::vector<Sample>& run, const std::vector<Sample>& ref) {
  ErrorMetrics m;
  std::unordered_map<double, std::size_t> ref_index;
  ref_index.reserve(ref.size() * 2);
  for (std::size_t i = 0; i < ref.size(); ++i) ref_index.emplace(ref[i].t, i);
  for (const Sample& s : run) {
    m.orth_max = std::max(m.orth_max, lie::orthonormality_error(s.x.R));
    m.qnorm_max = std::max(m.qnorm_max, quaternion_norm_defect(s.x.R));
    const auto it = ref_index.find(s.t);
    if (it == ref_index.end()) continue;
    const Sample& r = ref[it->second];
    const double ep = (s.x.p - r.x.p).norm();
    const double ev = (s.x.v - r.x.v).norm();
    const double ew = (s.x.w - r.x.w).norm();
    // A drifted R is compared through its nearest rotation (geodesic angle).
    const double ea = lie::geodesic_angle(r.x.R, lie::project_to_so3(s.x.R));
    if (!std::isfinite(ep) || !std::isfinite(ev) || !std::isfinite(ew) || !std::isfinite(ea)) {
      m.finite = false;
      continue;
    }
    m.pos_max = std::max(m.pos_max, ep);
    m.vel_max = std::max(m.vel_max, ev);
    m.rate_max = std::max(m.rate_max, ew);
    m.att_max = std::max(m.att_max, ea);
    m.pos_final = ep;
    m.last_common_time = s.t;
    ++m.common_rows;
  }
  return m;
}

double least_squares_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

OrderFit fit_observed_order(const std::vector<double>& h, const std::vector<double>& error,
                            double reference_uncertainty, double floor_factor, double ceiling) {
  OrderFit fit;
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double e = error[i];
    if (!(e > floor_factor * reference_uncertainty) || !(e < ceiling) || !std::isfinite(e)) continue;
    lx.push_back(std::log(h[i]));
    ly.push_back(std::log(e));
    fit.h_min = fit.points == 0 ? h[i] : std::min(fit.h_min, h[i]);
    fit.h_max = std::max(fit.h_max, h[i]);
    ++fit.points;
  }
  if (fit.points >= 2) {
    fit.order = least_squares_slope(lx, ly);
    fit.valid = true;
  }
  return fit;
}

}  // namespace quadbench
