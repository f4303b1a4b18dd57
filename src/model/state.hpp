// The vehicle state and its flat 18-number packing.
//
// State on R3 × R3 × SO(3) × R3 (SPEC §2): p_W, v_W, R_WB, w_B.  Flat
// integrators (Euler, RK4, CVODE) see the packing y = (p, v, r11..r33 row
// major, Ω); group integrators move R on SO(3) with body-frame increments.
#pragma once

#include "lie/so3.hpp"

#include <Eigen/Core>

namespace quadbench {

constexpr int kStateSize = 18;
using FlatState = Eigen::Matrix<double, kStateSize, 1>;

struct State {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();     // position, world (m)
  Eigen::Vector3d v = Eigen::Vector3d::Zero();     // velocity, world (m/s)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity(); // attitude, body → world
  Eigen::Vector3d w = Eigen::Vector3d::Zero();     // angular velocity, body (rad/s)
};

// The tangent of the closed-loop field in body-trivialised form:
// ṗ, v̇, Ω (so that Ṙ = R·hat(Ω)), Ω̇.
struct Tangent {
  Eigen::Vector3d p_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_dot = Eigen::Vector3d::Zero();
};

inline FlatState pack(const State& x) {
  FlatState y;
  y.segment<3>(0) = x.p;
  y.segment<3>(3) = x.v;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) y(6 + 3 * i + j) = x.R(i, j);
  y.segment<3>(15) = x.w;
  return y;
}

template <typename Derived>
inline State unpack(const Eigen::MatrixBase<Derived>& y) {
  State x;
  x.p = y.template segment<3>(0);
  x.v = y.template segment<3>(3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) x.R(i, j) = y(6 + 3 * i + j);
  x.w = y.template segment<3>(15);
  return x;
}

// Flat derivative ẏ of a tangent at state x: Ṙ = R·hat(Ω), whose row i is
// (row i of R) × Ω — the same products and differences as the matrix
// product with hat(Ω)'s zeros left out (72 instructions instead of 97 per
// call, callgrind; every flat method and peer calls it once per stage).
inline FlatState flat_derivative(const State& x, const Tangent& d) {
  FlatState dy;
  dy.segment<3>(0) = d.p_dot;
  dy.segment<3>(3) = d.v_dot;
  const Eigen::Vector3d& w = d.omega;
  for (int i = 0; i < 3; ++i) {
    dy(6 + 3 * i + 0) = x.R(i, 1) * w.z() - x.R(i, 2) * w.y();
    dy(6 + 3 * i + 1) = x.R(i, 2) * w.x() - x.R(i, 0) * w.z();
    dy(6 + 3 * i + 2) = x.R(i, 0) * w.y() - x.R(i, 1) * w.x();
  }
  dy.segment<3>(15) = d.w_dot;
  return dy;
}

}  // namespace quadbench
