// trajectory.csv's columns as data: their names and order (one place for
// both the CSV writer, sim/trajectory_csv.cpp, and the Python module's
// numpy columns, python/src/module.cpp) and one row's values.
#pragma once

#include "sim/trajectory_csv.hpp"

#include <array>
#include <cstddef>
#include <string_view>

namespace quadbench {

struct TrajectoryColumn {
  std::string_view name;
  bool integer = false;  // written as an integer (mode and its flags)
};

inline constexpr std::size_t kTrajectoryColumnCount = 49;

// In file order (docs/outputs.md, "trajectory.csv").
const std::array<TrajectoryColumn, kTrajectoryColumnCount>& trajectory_columns();

// The columns a rotor-level run adds after those (docs/outputs.md): applied
// thrusts rotor1..rotor4, then commanded rotor_cmd1..rotor_cmd4 (N).
inline constexpr std::size_t kRotorColumnCount = 8;
const std::array<std::string_view, kRotorColumnCount>& rotor_columns();
// Their values for a row of a rotor-level run (Sample::rotors), in that order.
void rotor_values(const Sample& s, double* out);
// The columns a run with motor lag (vehicle.rotors.time_constant > 0) adds
// after the rotor columns: the rotor speeds omega1..omega4 (rad/s), the
// states x.rotor_speed (docs/model.md §15).
inline constexpr std::size_t kMotorColumnCount = 4;
const std::array<std::string_view, kMotorColumnCount>& motor_columns();
void motor_values(const Sample& s, double* out);

// The values of one row in column order (integer columns as exact doubles),
// with `r` the row's continuous signs (ContinuousSigns::next of `s`).
void trajectory_values(const Sample& s, const ContinuousSigns::Row& r, double* out);

}  // namespace quadbench
