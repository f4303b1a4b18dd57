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
  int hi_rotor = -1, hi_side = 0;  // the rotor whose bound sets hi
  for (int i = 0; i < 4; ++i) {
    if (Y[i] > 0.0) {
      lo = std::max(lo, (thrust_min_ - T0[i]) / Y[i]);
      const double upper = (thrust_max_ - T0[i]) / Y[i];
      if (upper < hi) hi = upper, hi_rotor = i, hi_side = 1;
    } else if (Y[i] < 0.0) {
      lo = std::max(lo, (thrust_max_ - T0[i]) / Y[i]);
      const double upper = (thrust_min_ - T0[i]) / Y[i];
      if (upper < hi) hi = upper, hi_rotor = i, hi_side = -1;
    } else if (T0[i] < thrust_min_ || T0[i] > thrust_max_) {
      hi = -1.0;  // no λ moves this rotor into bounds
    }
  }
  if (lo <= hi) {
    out.branch = MixerBranch::yaw_reduced;
    out.yaw_scale = hi;
    out.bound_rotor = hi_rotor;
    out.bound_side = hi_side;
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
    int rotor = -1;
    if (out.shift > 0.0) T0.minCoeff(&rotor), out.bound_side = -1;
    if (out.shift < 0.0) T0.maxCoeff(&rotor), out.bound_side = 1;
    out.bound_rotor = rotor;
    out.thrust = T0.array() + out.shift;
    mark_clamps(out);
    return out;
  }
  // 4. The range exceeds the bounds: centre it on theirs, then clamp.
  out.branch = MixerBranch::clamped;
  out.shift = 0.5 * (thrust_max_ + thrust_min_) - 0.5 * (high + low);
  T0.minCoeff(&out.low_rotor);
  T0.maxCoeff(&out.high_rotor);
  out.thrust = T0.array() + out.shift;
  mark_clamps(out);
  return out;
}

Vec4 Mixer::speed_command(const Vec4& thrust) const {
  return (thrust.array().max(0.0) / spec_.thrust_coefficient).sqrt();
}

double hover_rotor_speed(const Vehicle& vehicle) {
  const RotorSpec& r = *vehicle.rotors;
  const double hover = std::sqrt(vehicle.mass * vehicle.gravity / (4.0 * r.thrust_coefficient));
  return std::clamp(hover, r.speed_min, r.speed_max);
}

MixerPiece Mixer::piece_of(const Vec4& request) const {
  const MixerOutput out = mix(request[0], request.tail<3>());
  MixerPiece p;
  p.branch = out.branch;
  if (spec_.mixer == MixerKind::clip || out.branch == MixerBranch::clamped) p.clamp = out.clamp;
  if (out.branch == MixerBranch::yaw_reduced || out.branch == MixerBranch::collective_shifted) {
    p.bound_rotor = out.bound_rotor;
    p.bound_side = out.bound_side;
  }
  if (spec_.mixer == MixerKind::prioritized && out.branch == MixerBranch::clamped) {
    p.low_rotor = out.low_rotor;
    p.high_rotor = out.high_rotor;
  }
  return p;
}

namespace {

Vec4 without_yaw(const Vec4& request) { return Vec4(request[0], request[1], request[2], 0.0); }

}  // namespace

Vec4 Mixer::thrust_in(const MixerPiece& p, const Vec4& request) const {
  auto held = [&](Vec4& T) {
    for (int i = 0; i < 4; ++i) {
      const int c = p.clamp[static_cast<std::size_t>(i)];
      if (c != 0) T[i] = c < 0 ? thrust_min_ : thrust_max_;
    }
  };
  if (spec_.mixer == MixerKind::clip || p.branch == MixerBranch::unsaturated) {
    Vec4 T = inverse_ * request;
    held(T);
    return T;
  }
  const Vec4 T0 = inverse_ * without_yaw(request);
  const int j = p.bound_rotor;
  const double bound = p.bound_side < 0 ? thrust_min_ : thrust_max_;
  switch (p.branch) {
    case MixerBranch::yaw_reduced: {
      // T = T⁰ + y·μ, μ = λ·Mz the yaw moment rotor j's bound leaves.
      const Vec4 y = inverse_.col(3);
      Vec4 T = T0 + y * ((bound - T0[j]) / y[j]);
      T[j] = bound;
      return T;
    }
    case MixerBranch::collective_shifted: {
      if (j < 0) return T0;
      Vec4 T = T0.array() + (bound - T0[j]);
      T[j] = bound;
      return T;
    }
    default: {  // clamped: centred on the bounds' midpoint by T⁰'s extremes
      Vec4 T = T0.array() + (0.5 * (thrust_max_ + thrust_min_) - 0.5 * (T0[p.high_rotor] + T0[p.low_rotor]));
      held(T);
      return T;
    }
  }
}

double Mixer::yaw_infeasibility(const Vec4& request) const {
  const Vec4 T0 = inverse_ * without_yaw(request);
  const Vec4 y = inverse_.col(3);
  const double mz = request[3];
  // The yaw moments μ each rotor allows, intersected, and the segment
  // between 0 and Mz that λ ∈ [0, 1] spans.
  double low = std::min(0.0, mz), high = std::max(0.0, mz);
  for (int i = 0; i < 4; ++i) {
    if (y[i] == 0.0) {
      if (T0[i] < thrust_min_ || T0[i] > thrust_max_) return 1.0;
      continue;
    }
    double a = (thrust_min_ - T0[i]) / y[i], b = (thrust_max_ - T0[i]) / y[i];
    if (y[i] < 0.0) std::swap(a, b);
    low = std::max(low, a);
    high = std::min(high, b);
  }
  return (low - high) * y.cwiseAbs().mean() / (thrust_max_ - thrust_min_);
}

void Mixer::margins(const MixerPiece& p, const Vec4& request, double* g) const {
  const double scale = 1.0 / (thrust_max_ - thrust_min_);
  const int n = margin_count();
  for (int k = 0; k < n; ++k) g[k] = 1.0;
  // A rotor free inside its bounds (two margins) or held at one (one: the
  // formula's thrust still beyond it).
  auto rotor = [&](int slot, double T, int held) {
    if (held == 0) {
      g[slot] = (T - thrust_min_) * scale + kMixerMarginSlack;
      g[slot + 1] = (thrust_max_ - T) * scale + kMixerMarginSlack;
    } else {
      g[slot] = (held < 0 ? thrust_min_ - T : T - thrust_max_) * scale + kMixerMarginSlack;
    }
  };
  if (spec_.mixer == MixerKind::clip || p.branch == MixerBranch::unsaturated) {
    const Vec4 T = inverse_ * request;
    for (int i = 0; i < 4; ++i) rotor(2 * i, T[i], p.clamp[static_cast<std::size_t>(i)]);
    return;
  }
  const Vec4 T0 = inverse_ * without_yaw(request);
  const int j = p.bound_rotor;
  const double side = p.bound_side;
  const double bound = p.bound_side < 0 ? thrust_min_ : thrust_max_;
  if (p.branch == MixerBranch::yaw_reduced || p.branch == MixerBranch::collective_shifted) {
    // The other rotors inside their bounds at the piece's thrusts.
    const Vec4 T = thrust_in(p, request);
    for (int i = 0; i < 4; ++i)
      if (i != j) rotor(2 * i, T[i], 0);
    if (j < 0) {  // δ = 0: T⁰ in bounds (then step 2 holds at λ = 0; round-off only)
      g[8] = yaw_infeasibility(request) + kMixerMarginSlack;
      return;
    }
    if (p.branch == MixerBranch::yaw_reduced) {
      // λ < 1: the request takes rotor j past its bound; λ ≥ 0: T⁰ does not.
      const double requested = (inverse_ * request)[j];
      g[2 * j] = side * (requested - bound) * scale + kMixerMarginSlack;
      g[2 * j + 1] = side * (bound - T0[j]) * scale + kMixerMarginSlack;
    } else {
      // T⁰ itself past rotor j's bound (so δ ≠ 0), and step 2 infeasible.
      g[2 * j] = side * (T0[j] - bound) * scale + kMixerMarginSlack;
      g[2 * j + 1] = yaw_infeasibility(request) + kMixerMarginSlack;
    }
    return;
  }
  // clamped: T⁰'s extremes stay its extremes (6), its range exceeds the
  // bounds' (1), step 2 stays infeasible (1), the other two rotors keep
  // their clamp state after the centring (4).
  const int lo = p.low_rotor, hi = p.high_rotor;
  int slot = 0;
  for (int i = 0; i < 4; ++i) {
    if (i != lo) g[slot++] = (T0[i] - T0[lo]) * scale + kMixerMarginSlack;
    if (i != hi) g[slot++] = (T0[hi] - T0[i]) * scale + kMixerMarginSlack;
  }
  g[6] = ((T0[hi] - T0[lo]) - (thrust_max_ - thrust_min_)) * scale + kMixerMarginSlack;
  g[7] = yaw_infeasibility(request) + kMixerMarginSlack;
  const double shift = 0.5 * (thrust_max_ + thrust_min_) - 0.5 * (T0[hi] + T0[lo]);
  slot = 8;
  for (int i = 0; i < 4; ++i) {
    if (i == lo || i == hi) continue;
    rotor(slot, T0[i] + shift, p.clamp[static_cast<std::size_t>(i)]);
    slot += 2;
  }
}

MixerPiece Mixer::piece_across(const MixerPiece& p, const Vec4& request, int slot) const {
  if (spec_.mixer == MixerKind::clip) {
    // Each rotor alone: the one whose margin fell changes its clamp state,
    // the others keep theirs (a reclassification could flip a rotor tied
    // with it by symmetry on round-off, and back at its next event).
    MixerPiece next = p;
    int& c = next.clamp[static_cast<std::size_t>(slot / 2)];
    c = c != 0 ? 0 : (slot % 2 == 0 ? -1 : 1);
    next.branch = next.clamp == std::array<int, 4>{0, 0, 0, 0} ? MixerBranch::unsaturated : MixerBranch::clamped;
    return next;
  }
  double g0[kMixerMargins], g1[kMixerMargins];
  margins(p, request, g0);
  // The margins are affine in r within the piece (the infeasibility gap
  // piecewise so): a small difference gives the gradient to round-off.
  Vec4 gradient;
  for (int k = 0; k < 4; ++k) {
    const double h = 1e-6 * (thrust_max_ - thrust_min_) / inverse_.col(k).cwiseAbs().maxCoeff();
    Vec4 r = request;
    r[k] += h;
    margins(p, r, g1);
    gradient[k] = (g1[slot] - g0[slot]) / h;
  }
  const double n2 = gradient.squaredNorm();
  if (!(n2 > 0.0)) return piece_of(request);
  // The piece past the margin, from the smallest step across it whose piece
  // also holds at r itself (every margin ≥ 0 there: a piece read a little
  // away can differ from r's in a choice tied at r, e.g. two rotors equal
  // by symmetry, and would be left again at once).
  MixerPiece first;
  bool have_first = false;
  for (double target : {-1e-9, -1e-11, -1e-13}) {
    if (g0[slot] <= target) return piece_of(request);
    const MixerPiece next = piece_of(request + ((target - g0[slot]) / n2) * gradient);
    if (!have_first) first = next, have_first = true;
    if (next == p) continue;
    margins(next, request, g1);
    bool holds = true;
    for (int i = 0; i < margin_count(); ++i) holds = holds && g1[i] >= 0.0;
    if (holds) return next;
  }
  return first;
}

int Mixer::margins_crossed(const MixerPiece& p, const Vec4& request) const {
  double g[kMixerMargins];
  margins(p, request, g);
  int crossed = 0;
  for (int i = 0; i < margin_count(); ++i) crossed += g[i] < 0.0;
  return crossed;
}

std::array<int, 4> Mixer::at_bound(const MixerPiece& p) const {
  std::array<int, 4> b = p.clamp;
  if ((p.branch == MixerBranch::yaw_reduced || p.branch == MixerBranch::collective_shifted) && p.bound_rotor >= 0)
    b[static_cast<std::size_t>(p.bound_rotor)] = p.bound_side;
  return b;
}

}  // namespace quadbench
