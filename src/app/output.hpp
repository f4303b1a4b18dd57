// Result files: trajectory.csv and summary.json, written atomically
// (temp file in the same directory, fsync, rename: RELIABILITY 23), with
// full precision in the C locale (17 significant digits: RELIABILITY 25).
#pragma once

#include "model/scenario.hpp"
#include "sim/run.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace quadbench {

// Writes `content` to `path` so that `path` is either absent/old or complete.
// Creates parent directories.  Throws std::runtime_error naming the path.
void atomic_write(const std::string& path, const std::string& content);

// Shortest round-trip decimal (≤ 17 significant digits), locale-independent.
std::string format_double(double value);

// The trajectory columns (SPEC/issue: t, p, v, q, R, Ω, f, M, mode, ...).
std::string trajectory_csv(const std::vector<Sample>& samples);

// The sign of the quaternion columns: each of q, qd and qe is written in the
// hemisphere continuous with the previous row (q ≡ −q as attitudes), and the
// `h` column with qe, so that −kq·h·(qex, qey, qez) is the law's
// proportional term as written.  For the lifting rules (none, hysteresis)
// qe is continuous already; for the memoryless rule this turns its switch
// at qe.w = 0 into a change of h.  sign_switches counts the changes of that
// h between consecutive rows (the switches the rows resolve).
class ContinuousSigns {
 public:
  struct Row {
    Eigen::Quaterniond q, qd, qe;
    double h = 1.0;
  };
  Row next(const Sample& s);

 private:
  bool first_ = true;
  Eigen::Quaterniond q_, qd_, qe_;
};
long sign_switches(const std::vector<Sample>& samples);

// summary.json content.
nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result);

// quadbench's `git describe`, SUNDIALS, Eigen and compiler versions.
nlohmann::ordered_json versions_json();

}  // namespace quadbench
