// trajectory.csv: its columns (one place), the continuous quaternion
// signs, the in-memory and the streamed writer (atomic: io/atomic_file.hpp;
// numbers: io/csv.hpp).
#pragma once

#include "io/atomic_file.hpp"
#include "sim/run.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace quadbench {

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

// trajectory.csv, one place for its columns (docs/outputs.md: t, p, v, q, R, Ω,
// f, M, mode, ..., h): the header, then one row per Sample, the quaternion
// signs kept continuous from row to row (ContinuousSigns).  No allocation
// once `out` has room for a row (the streaming writer's hot path).
// With rotor columns (a [vehicle.rotors] run, docs/model.md §15) eight more
// follow the others: rotor1..rotor4 (applied T_i) and rotor_cmd1..rotor_cmd4
// (T_d = B⁻¹[f; M]), N; with motor columns as well (motor lag, τ > 0) the
// rotor speeds omega1..omega4 (rad/s) after those.
class TrajectoryFormatter {
 public:
  explicit TrajectoryFormatter(bool rotor_columns = false, bool motor_columns = false)
      : rotors_(rotor_columns), motors_(rotor_columns && motor_columns) {}
  // With its newline; motor columns only with rotor columns.
  static const char* header(bool with_rotor_columns = false, bool with_motor_columns = false);
  void append(std::string& out, const Sample& s);

 private:
  ContinuousSigns signs_;
  bool rotors_ = false;
  bool motors_ = false;
};

// The whole trajectory.csv of `samples` in memory (compare, lyapunov, tests).
std::string trajectory_csv(const std::vector<Sample>& samples);

// Streams trajectory.csv (issue 11): rows go to `path`.tmp.<pid> as the
// driver produces them (through a 1 MiB buffer), so memory is bounded
// whatever the number of rows; commit() flushes, fsyncs and renames it to
// `path` (tests/RELIABILITY.md case 23).  Destroyed uncommitted, the temp file is removed.
// It keeps the last row for summary.json.  An I/O error (disk full) stops
// further writes and is thrown by commit(), naming the file.
class TrajectoryFile final : public SampleSink {
 public:
  // throws std::runtime_error naming the file
  explicit TrajectoryFile(std::filesystem::path path, bool rotor_columns = false, bool motor_columns = false);
  ~TrajectoryFile() override;
  TrajectoryFile(const TrajectoryFile&) = delete;
  TrajectoryFile& operator=(const TrajectoryFile&) = delete;

  void write(const Sample& row) override;
  void commit();
  std::size_t rows() const { return rows_; }
  const Sample* last() const { return rows_ > 0 ? &last_ : nullptr; }
  const std::filesystem::path& path() const { return file_.path(); }

 private:
  void flush();
  AtomicFile file_;
  std::string buffer_;
  TrajectoryFormatter format_;
  std::size_t rows_ = 0;
  Sample last_;
};

}  // namespace quadbench
