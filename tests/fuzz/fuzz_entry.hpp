// The entry points the fuzz targets and tests/test_fuzz_regressions.cpp share,
// so that a crash file found by libFuzzer is replayed through exactly the
// same call by the normal (gcc) test build.
//
// Both go through quadbench::parse_scenario: the function load_scenario (and
// so the CLI's `quadbench run FILE --set ...`) calls after reading the file.
// It runs the pre-scanner that protects toml++, toml++ itself, the --set
// override parser and the validator.  The only thing the fuzzers leave out is
// load_scenario's file I/O (stat, fopen, fread, the 1 MiB read cap), which
// does not depend on the bytes.
#pragma once

#include "scenario/loader.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench::fuzz {

// The fuzzers' second oracle: a scenario the loader ACCEPTS must satisfy the
// contract model/scenario.hpp and SCHEMA.md promise (every number finite,
// mass and inertia physical, R a rotation, times ordered, tolerances in
// range).  An accepted input that breaks it is a validation gap — e.g. an
// angle that overflows to a NaN rotation — which the fuzz targets turn into
// a crash and the regression test into a failure.  Returns "" when the
// scenario is sound, else what is wrong.
inline std::string scenario_contract_violation(const Scenario& sc) {
  auto fin = [](double v) { return std::isfinite(v); };
  auto fin3 = [](const Vec3& v) { return v.allFinite(); };
  const Vehicle& v = sc.vehicle;
  if (!(fin(v.mass) && v.mass > 0)) return "vehicle.mass not finite and > 0";
  if (!(fin(v.gravity) && v.gravity >= 0)) return "vehicle.gravity not finite and >= 0";
  if (!v.inertia.allFinite()) return "vehicle.inertia not finite";
  if (!((v.inertia - v.inertia.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * v.inertia.cwiseAbs().maxCoeff()))
    return "vehicle.inertia not symmetric";
  {
    Eigen::SelfAdjointEigenSolver<Mat3> es(v.inertia, Eigen::EigenvaluesOnly);
    if (!(es.eigenvalues().minCoeff() > 0)) return "vehicle.inertia not positive definite";
  }
  const Saturation& sat = v.saturation;
  if (sat.thrust_min && !fin(*sat.thrust_min)) return "thrust_min not finite";
  if (sat.thrust_max && !fin(*sat.thrust_max)) return "thrust_max not finite";
  if (sat.thrust_min && sat.thrust_max && !(*sat.thrust_max > *sat.thrust_min)) return "thrust_max <= thrust_min";
  if (sat.torque_max && !(fin3(*sat.torque_max) && sat.torque_max->minCoeff() > 0)) return "torque_max not > 0";
  if (const auto& r = v.rotors) {
    if (sat.any()) return "vehicle.rotors with vehicle.saturation";
    for (double p : {r->arm_length, r->thrust_coefficient, r->torque_coefficient})
      if (!(fin(p) && p > 0)) return "a rotor parameter is not finite and > 0";
    if (!(fin(r->speed_min) && fin(r->speed_max) && r->speed_min >= 0 && r->speed_max > r->speed_min))
      return "rotor speeds not 0 <= speed_min < speed_max";
    int spin = 0;
    for (int s : r->spin) {
      if (s != 1 && s != -1) return "a rotor spin is not +1 or -1";
      spin += s;
    }
    if (spin != 0) return "rotor spins do not sum to 0";
    if (!(fin(r->time_constant) && r->time_constant >= 0)) return "vehicle.rotors.time_constant not finite and >= 0";
  }
  if (const auto& w0 = sc.initial.rotor_speeds) {
    if (!v.rotors || !(v.rotors->time_constant > 0)) return "initial.rotor_speeds accepted without motor lag";
    for (double w : *w0)
      if (!(fin(w) && w >= v.rotors->speed_min && w <= v.rotors->speed_max))
        return "initial.rotor_speeds not within [speed_min, speed_max]";
  }

  if (v.drag && !(fin3(*v.drag) && v.drag->minCoeff() >= 0)) return "vehicle.drag not finite and >= 0";
  if (const auto& env = sc.environment) {
    if (!v.drag) return "[environment] accepted without vehicle.drag";
    if (!fin3(env->wind)) return "environment.wind not finite";
    for (const auto& axis : env->gust) {
      if (axis.size() > 64) return "environment.gust: more than 64 terms on an axis";
      for (const GustTerm& g : axis)
        if (!(fin(g.amplitude) && fin(g.frequency_hz) && g.frequency_hz > 0 && fin(g.phase)))
          return "environment.gust term not finite, or frequency_hz not > 0";
    }
  }

  const ControllerParams& c = sc.controller;
  if (!(fin3(c.kx) && fin3(c.kv) && c.kx.minCoeff() >= 0 && c.kv.minCoeff() >= 0)) return "kx/kv not finite, >= 0";
  for (double g : {c.kR, c.kOmega, c.kq})
    if (!(fin(g) && g >= 0)) return "a controller gain is not finite and >= 0";
  if (!(c.kOmega > 0)) return "kOmega not > 0";
  for (const auto& o : {c.c1, c.c2})
    if (o && !(fin(*o) && *o > 0)) return "c1/c2 not finite and > 0";
  auto window_bad = [&](const std::optional<TimeWindow>& w) {
    return w && !(fin(w->start) && fin(w->end) && w->start >= 0 && w->end > w->start);
  };
  if (window_bad(c.attitude_override)) return "controller.attitude_override window not 0 <= start < end";
  if (window_bad(sc.thrust_cutoff)) return "cutoff window not 0 <= start < end";
  if (c.sign_mode == SignMode::hysteresis && !(c.hysteresis > 0 && c.hysteresis < 1))
    return "controller.hysteresis not in (0, 1)";
  if (c.rate && !(fin(*c.rate) && *c.rate > 0 && *c.rate * sc.simulation.t_final <= 1e6))
    return "controller.rate not > 0 with at most 1e6 samples";
  if (c.rate && sc.simulation.events == EventHandling::naive) return "controller.rate accepted with naive events";
  if (const auto& sn = sc.sensor) {
    if (!(fin(sn->attitude_noise_deg) && sn->attitude_noise_deg >= 0 && sn->attitude_noise_deg <= 180))
      return "sensor.attitude_noise_deg not in [0, 180]";
    if (!(fin(sn->sample_rate) && sn->sample_rate > 0 && sn->sample_rate * sc.simulation.t_final <= 1e5))
      return "sensor.sample_rate not > 0 with at most 1e5 samples";
  }

  auto profile_bad = [&](const ScalarProfile& p) {
    if (!fin(p.offset)) return true;
    for (const ProfileTerm& t : p.terms) {
      for (double x : {t.start, t.end, t.amount, t.rate, t.amplitude, t.omega, t.phase})
        if (!fin(x)) return true;
      if (t.start < 0) return true;
      if ((t.kind == ProfileTerm::Kind::ramp || t.kind == ProfileTerm::Kind::smoothstep) && !(t.end > t.start))
        return true;
    }
    return false;
  };
  for (const auto& p : sc.position_reference.axis)
    if (profile_bad(p)) return "a reference.position profile is not finite/ordered";
  if (profile_bad(sc.position_reference.yaw)) return "reference.position.heading not finite/ordered";
  for (const auto* p : {&sc.attitude_reference.roll, &sc.attitude_reference.pitch, &sc.attitude_reference.yaw})
    if (profile_bad(*p)) return "a reference.attitude profile is not finite/ordered";

  const InitialState& in = sc.initial;
  if (!(fin3(in.position) && fin3(in.velocity) && fin3(in.angular_velocity))) return "initial state not finite";
  if (!in.attitude.allFinite()) return "initial.attitude not finite";
  if (!((in.attitude.transpose() * in.attitude - Mat3::Identity()).cwiseAbs().maxCoeff() <= 1e-9))
    return "initial.attitude not orthonormal";
  if (!(in.attitude.determinant() > 0)) return "initial.attitude not a rotation (det <= 0)";

  const SimulationSettings& s = sc.simulation;
  if (!(fin(s.t_final) && s.t_final > 0)) return "t_final not finite and > 0";
  if (!(fin(s.output_step) && s.output_step > 0 && s.output_step <= s.t_final)) return "output_step not in (0, t_final]";
  if (!(s.rtol >= 1e-15 && s.rtol <= 1)) return "rtol not in [1e-15, 1]";
  if (!(s.atol > 0 && s.atol <= 1)) return "atol not in (0, 1]";
  if (!(fin(s.dt) && s.dt > 0 && s.dt <= s.t_final)) return "dt not in (0, t_final]";
  if (!(s.max_steps > 0)) return "max_steps not > 0";
  if (!(fin(s.max_wall_seconds) && s.max_wall_seconds > 0)) return "max_wall_seconds not finite and > 0";
  if (s.integrator.empty()) return "integrator empty";
  return "";
}

// Aborts (a crash for libFuzzer) when an accepted scenario breaks the contract.
inline void require_contract(const Scenario& sc) {
  const std::string why = scenario_contract_violation(sc);
  if (!why.empty()) {
    std::fprintf(stderr, "accepted scenario breaks the contract: %s\n", why.c_str());
    std::abort();
  }
}

// A scenario file's bytes, parsed as the file "<fuzz>".
inline Scenario scenario_bytes(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  return parse_scenario(text, "<fuzz>");
}

// --set overrides: the input split at NUL bytes, each piece one `--set`
// argument (a command-line argument can hold any byte but NUL, so this
// covers every argv, newlines included), applied to a valid base scenario.
inline std::vector<std::string> split_overrides(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> out;
  std::string cur;
  for (std::size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == '\0') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

inline Scenario set_overrides(std::string_view base_scenario, const std::uint8_t* data, std::size_t size) {
  return parse_scenario(base_scenario, "<base>", split_overrides(data, size));
}

}  // namespace quadbench::fuzz
