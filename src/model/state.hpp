// The vehicle state and its flat packing: 18 numbers, or 22 with motors.
//
// State on R3 × R3 × SO(3) × R3 (docs/model.md §2): p_W, v_W, R_WB, w_B, and
// with motor lag (vehicle.rotors.time_constant τ > 0, docs/model.md §15) the
// four rotor speeds ω1..ω4, Euclidean states.  Flat integrators (Euler, RK4,
// CVODE) see the packing y = (p, v, r11..r33 row major, Ω[, ω1..ω4]); group
// integrators move R on SO(3) with body-frame increments and add the rest.
#pragma once

#include "lie/so3.hpp"

#include <Eigen/Core>

namespace quadbench {

using Vec4 = Eigen::Vector4d;

constexpr int kStateSize = 18;
// With motor states (τ > 0): the 18 numbers, then ω1..ω4 in entries 18..21.
constexpr int kMotorStateSize = kStateSize + 4;
template <int N>
using FlatVector = Eigen::Matrix<double, N, 1>;
using FlatState = FlatVector<kStateSize>;
using MotorFlatState = FlatVector<kMotorStateSize>;

struct State {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();     // position, world (m)
  Eigen::Vector3d v = Eigen::Vector3d::Zero();     // velocity, world (m/s)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity(); // attitude, body → world
  Eigen::Vector3d w = Eigen::Vector3d::Zero();     // angular velocity, body (rad/s)
  // Rotor speeds ω1..ω4 (rad/s): states only when the vehicle has motor lag
  // (ClosedLoop::has_motors); otherwise zero, and every method carries the
  // zeros unchanged (its rate is zero), so they move no other number.
  Vec4 rotor_speed = Vec4::Zero();
};

// The tangent of the closed-loop field in body-trivialised form:
// ṗ, v̇, Ω (so that Ṙ = R·hat(Ω)), Ω̇, and ω̇ (zero without motor lag).
struct Tangent {
  Eigen::Vector3d p_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_dot = Eigen::Vector3d::Zero();
  Vec4 rotor_speed_dot = Vec4::Zero();
};

// pack<18>: (p, v, R row major, Ω); pack<22>: the same, then ω1..ω4.
template <int N = kStateSize>
inline FlatVector<N> pack(const State& x) {
  static_assert(N == kStateSize || N == kMotorStateSize);
  FlatVector<N> y;
  y.template segment<3>(0) = x.p;
  y.template segment<3>(3) = x.v;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) y(6 + 3 * i + j) = x.R(i, j);
  y.template segment<3>(15) = x.w;
  if constexpr (N == kMotorStateSize) y.template segment<4>(kStateSize) = x.rotor_speed;
  return y;
}

// The inverse of pack<N>, N the vector's size at compile time (18: the
// rotor speeds stay zero).
template <typename Derived>
inline State unpack(const Eigen::MatrixBase<Derived>& y) {
  constexpr int N = Derived::RowsAtCompileTime;
  static_assert(N == kStateSize || N == kMotorStateSize);
  State x;
  x.p = y.template segment<3>(0);
  x.v = y.template segment<3>(3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) x.R(i, j) = y(6 + 3 * i + j);
  x.w = y.template segment<3>(15);
  if constexpr (N == kMotorStateSize) x.rotor_speed = y.template segment<4>(kStateSize);
  return x;
}

// Ṙ = R·hat(Ω) (docs/model.md §1): row i is (row i of R) × Ω — the same
// products and differences as the matrix product with hat(Ω)'s zeros left
// out, because every flat method and peer calls it once per stage
// (bench/FIELD_SPEEDUP.md, 'model/state.hpp').
inline Eigen::Matrix3d rotation_rate(const Eigen::Matrix3d& R, const Eigen::Vector3d& w) {
  Eigen::Matrix3d dR;
  for (int i = 0; i < 3; ++i) {
    dR(i, 0) = R(i, 1) * w.z() - R(i, 2) * w.y();
    dR(i, 1) = R(i, 2) * w.x() - R(i, 0) * w.z();
    dR(i, 2) = R(i, 0) * w.y() - R(i, 1) * w.x();
  }
  return dR;
}

// Flat derivative ẏ of a tangent at state x (the packing of pack<N>()).
template <int N = kStateSize>
inline FlatVector<N> flat_derivative(const State& x, const Tangent& d) {
  static_assert(N == kStateSize || N == kMotorStateSize);
  FlatVector<N> dy;
  dy.template segment<3>(0) = d.p_dot;
  dy.template segment<3>(3) = d.v_dot;
  const Eigen::Matrix3d dR = rotation_rate(x.R, d.omega);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) dy(6 + 3 * i + j) = dR(i, j);
  dy.template segment<3>(15) = d.w_dot;
  if constexpr (N == kMotorStateSize) dy.template segment<4>(kStateSize) = d.rotor_speed_dot;
  return dy;
}

// True when all 22 numbers are finite (the rotor speeds are zero without
// motors).  x·0 is ±0 for a finite x and NaN for ±∞ or NaN, so the sum is 0
// exactly when every entry is finite: one branch-free pass where Eigen's
// allFinite() on the blocks branches per entry, because this is checked
// after every step.  The three vectors are combined entry-wise before the
// one horizontal sum, not summed per block (bench/FIELD_SPEEDUP.md,
// 'model/state.hpp').
inline bool all_finite(const State& x) {
  const double z = (x.p.array() * 0.0 + x.v.array() * 0.0 + x.w.array() * 0.0).sum() + (x.R.array() * 0.0).sum() +
                   (x.rotor_speed.array() * 0.0).sum();
  return z == 0.0;
}

}  // namespace quadbench
