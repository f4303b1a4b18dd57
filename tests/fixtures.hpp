// Scenarios built in code for unit tests (independent of the TOML loader).
#pragma once

#include "model/scenario.hpp"

#include <Eigen/Geometry>

#include <cstring>

namespace quadbench::testing {

inline constexpr double kPi = 3.141592653589793;

// The same bits, not merely equal values (−0 against +0, NaN payloads):
// what the tests of "the same result, whichever path computed it" compare.
// For fixed-size Eigen objects and plain structs of doubles.
template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

inline Vehicle nominal_vehicle() {
  Vehicle v;
  v.mass = 0.5;
  v.gravity = 9.81;
  v.inertia = Eigen::Vector3d(0.558e-2, 0.557e-2, 1.05e-2).asDiagonal();
  return v;
}

inline ProfileTerm term(ProfileTerm::Kind kind) {
  ProfileTerm t;
  t.kind = kind;
  return t;
}

// docs/model.md §6 S1: GTC on the helix xd = (0.4t, 0.4 sin πt, 0.6 cos πt).
inline Scenario helix_scenario() {
  Scenario s;
  s.name = "helix";
  s.model = Model::full;
  s.vehicle = nominal_vehicle();
  s.controller.type = "gtc";
  s.controller.kx = Vec3::Constant(4.0);
  s.controller.kv = Vec3::Constant(2.0);
  s.controller.kR = 0.6;
  s.controller.kOmega = 0.1;
  s.controller.feedforward = Feedforward::exact;
  ProfileTerm x = term(ProfileTerm::Kind::rate);
  x.rate = 0.4;
  ProfileTerm y = term(ProfileTerm::Kind::sine);
  y.amplitude = 0.4;
  y.omega = kPi;
  ProfileTerm z = term(ProfileTerm::Kind::cosine);
  z.amplitude = 0.6;
  z.omega = kPi;
  s.position_reference.axis[0].terms = {x};
  s.position_reference.axis[1].terms = {y};
  s.position_reference.axis[2].terms = {z};
  s.simulation.t_final = 10.0;
  s.simulation.output_step = 0.01;
  s.simulation.rtol = 1e-10;
  s.simulation.atol = 1e-10;
  return s;
}

// docs/model.md §6 S3b: QOATC regulation to the identity from a 170° error.
inline Scenario attitude_regulation_scenario() {
  Scenario s;
  s.name = "attitude_regulation";
  s.model = Model::attitude;
  s.vehicle = nominal_vehicle();
  s.controller.type = "qoatc";
  s.controller.kq = 0.025;
  s.controller.kOmega = 0.007;
  s.controller.sign_mode = SignMode::memoryless;
  s.controller.gyro_compensation = false;
  s.initial.attitude =
      Eigen::AngleAxisd(170.0 * kPi / 180.0, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  s.initial.angular_velocity = Vec3(0.5, -0.3, 0.2);
  s.simulation.t_final = 30.0;
  s.simulation.rtol = 1e-12;
  s.simulation.atol = 1e-12;
  return s;
}

}  // namespace quadbench::testing
