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

// The values of one row in column order (integer columns as exact doubles),
// with `r` the row's continuous signs (ContinuousSigns::next of `s`).
void trajectory_values(const Sample& s, const ContinuousSigns::Row& r, double* out);

}  // namespace quadbench
