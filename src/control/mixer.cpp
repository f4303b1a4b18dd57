#include "control/mixer.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadbench {

Mixer::Mixer(const RotorSpec& spec) : spec_(spec) {
  const double l = spec.arm_length;
  if (!(l > 0.0) || !(spec.thrust_coefficient > 0.0) || !(spec.torque_coefficient > 0.0))
    throw std::invalid_argument("rotors: arm_length, thrust_coefficient and torque_coefficient must be > 0");
  if (!(spec.speed_min >= 0.0) || !(spec.speed_max > spec.speed_min))
    throw std::invalid_argument("rotors: need 0 <= speed_min < speed_max");
  const double a = l / std::sqrt(2.0);
  if (spec.configuration == RotorConfiguration::x) {
    positions_ = {Vec3(a, a, 0.0), Vec3(a, -a, 0.0), Vec3(-a, -a, 0.0), Vec3(-a, a, 0.0)};
  } else {
    positions_ = {Vec3(l, 0.0, 0.0), Vec3(0.0, -l, 0.0), Vec3(-l, 0.0, 0.0), Vec3(0.0, l, 0.0)};
  }
  // M = Σ r_i × (0, 0, T_i) + (0, 0, Σ s_i c T_i) = Σ (y_i, −x_i, s_i c) T_i.
  const double c = spec.torque_coefficient / spec.thrust_coefficient;
  for (int i = 0; i < 4; ++i) {
    allocation_(0, i) = 1.0;
    allocation_(1, i) = positions_[static_cast<std::size_t>(i)].y();
    allocation_(2, i) = -positions_[static_cast<std::size_t>(i)].x();
    allocation_(3, i) = c * spec.spin[static_cast<std::size_t>(i)];
  }
  const Eigen::FullPivLU<Mat4> lu(allocation_);
  if (!lu.isInvertible()) throw std::invalid_argument("rotors: the allocation B is singular (check spin)");
  inverse_ = lu.inverse();
  thrust_min_ = spec.thrust_coefficient * spec.speed_min * spec.speed_min;
  thrust_max_ = spec.thrust_coefficient * spec.speed_max * spec.speed_max;
}

bool Mixer::within(const Vec4& thrust) const {
  return thrust.minCoeff() >= thrust_min_ && thrust.maxCoeff() <= thrust_max_;
}

void Mixer::mark_clamps(MixerOutput& out) const {
  for (int i = 0; i < 4; ++i) {
    double& t = out.thrust[i];
    int& k = out.clamp[static_cast<std::size_t>(i)];
    k = t < thrust_min_ ? -1 : (t > thrust_max_ ? 1 : 0);
    t = std::clamp(t, thrust_min_, thrust_max_);
  }
}

MixerOutput Mixer::clip(const Vec4& request) const {
  MixerOutput out;
  out.thrust = request;
  mark_clamps(out);
  if (out.clamp != std::array<int, 4>{0, 0, 0, 0}) out.branch = MixerBranch::clamped;
  return out;
}

MixerOutput Mixer::mix(double f, const Vec3& M) const {
  if (spec_.mixer == MixerKind::clip) return clip(inverse_ * Vec4(f, M.x(), M.y(), M.z()));
  return prioritized(f, M);
}

MixerOutput Mixer::prioritized(double f, const Vec3& M) const {
  MixerOutput out;
  // 1. The request itself.
  out.thrust = inverse_ * Vec4(f, M.x(), M.y(), M.z());
  if (within(out.thrust)) return out;
  // 2. T(λ) = T0 + λ·Y: each rotor bounds λ to an interval; the largest λ in
  //    [0, 1] inside all four, if they meet (a convex set: its upper end).
  const Vec4 T0 = inverse_ * Vec4(f, M.x(), M.y(), 0.0);
  const Vec4 Y = inverse_.col(3) * M.z();
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (Y[i] > 0.0) {
      lo = std::max(lo, (thrust_min_ - T0[i]) / Y[i]);
      hi = std::min(hi, (thrust_max_ - T0[i]) / Y[i]);
    } else if (Y[i] < 0.0) {
      lo = std::max(lo, (thrust_max_ - T0[i]) / Y[i]);
      hi = std::min(hi, (thrust_min_ - T0[i]) / Y[i]);
    } else if (T0[i] < thrust_min_ || T0[i] > thrust_max_) {
      hi = -1.0;  // no λ moves this rotor into bounds
    }
  }
  if (lo <= hi) {
    out.branch = MixerBranch::yaw_reduced;
    out.yaw_scale = hi;
    out.thrust = T0 + hi * Y;
    mark_clamps(out);  // the rotors at a bound (clamping moves them by round-off at most)
    return out;
  }
  // 3. Yaw dropped; roll and pitch kept by moving every rotor by the same δ,
  //    the one of least |δ| that fits (the range fits the bounds).
  out.yaw_scale = 0.0;
  const double low = T0.minCoeff(), high = T0.maxCoeff();
  if (high - low <= thrust_max_ - thrust_min_) {
    out.branch = MixerBranch::collective_shifted;
    out.shift = std::clamp(0.0, thrust_min_ - low, thrust_max_ - high);
    out.thrust = T0.array() + out.shift;
    mark_clamps(out);
    return out;
  }
  // 4. The range exceeds the bounds: centre it on theirs, then clamp.
  out.branch = MixerBranch::clamped;
  out.shift = 0.5 * (thrust_max_ + thrust_min_) - 0.5 * (high + low);
  out.thrust = T0.array() + out.shift;
  mark_clamps(out);
  return out;
}

Vec4 Mixer::speed_command(const Vec4& thrust) const {
  return (thrust.array() / spec_.thrust_coefficient).sqrt();
}

}  // namespace quadbench
