// Result files: trajectory.csv and summary.json, written atomically
// (temp file in the same directory, fsync, rename: RELIABILITY 23), with
// full precision in the C locale (17 significant digits: RELIABILITY 25).
#pragma once

#include "model/scenario.hpp"
#include "sim/run.hpp"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace quadbench {

// Writes `content` to `path` so that `path` is either absent/old or complete.
// Creates parent directories.  Throws std::runtime_error naming the path.
void atomic_write(const std::string& path, const std::string& content);

// Shortest round-trip decimal (≤ 17 significant digits), locale-independent.
std::string format_double(double value);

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

// trajectory.csv, one place for its columns (SPEC/issue: t, p, v, q, R, Ω,
// f, M, mode, ..., h): the header, then one row per Sample, the quaternion
// signs kept continuous from row to row (ContinuousSigns).  No allocation
// once `out` has room for a row (the streaming writer's hot path).
class TrajectoryFormatter {
 public:
  static const char* header();  // with its newline
  void append(std::string& out, const Sample& s);

 private:
  ContinuousSigns signs_;
};

// The whole trajectory.csv of `samples` in memory (compare, lyapunov, tests).
std::string trajectory_csv(const std::vector<Sample>& samples);



// Streams trajectory.csv (issue 11): rows go to `path`.tmp.<pid> as the
// driver produces them (through a 1 MiB buffer), so memory is bounded
// whatever the number of rows; commit() flushes, fsyncs and renames it to
// `path` (RELIABILITY 23).  Destroyed uncommitted, the temp file is removed.
// It keeps the last row for summary.json.  An I/O error (disk full) stops
// further writes and is thrown by commit(), naming the file.
class TrajectoryFile final : public SampleSink {
 public:
  explicit TrajectoryFile(std::filesystem::path path);  // throws std::runtime_error naming the file
  ~TrajectoryFile() override;
  TrajectoryFile(const TrajectoryFile&) = delete;
  TrajectoryFile& operator=(const TrajectoryFile&) = delete;

  void write(const Sample& row) override;
  void commit();
  std::size_t rows() const { return rows_; }
  const Sample* last() const { return rows_ > 0 ? &last_ : nullptr; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void flush();
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  std::string buffer_;
  TrajectoryFormatter format_;
  std::size_t rows_ = 0;
  Sample last_;
  int error_ = 0;  // errno of the first failed write
};

// The output directory of a command, prepared before any integration
// (issue 11): created (with its parents), proved writable, locked against a
// second quadbench writing into it (flock on DIR/.quadbench.lock: the kernel
// drops the lock when its holder dies, so a killed run leaves no stale
// lock), and cleared of temp files (`*.tmp.<pid>`) whose writer is dead.
// Throws OutputDir::Error naming the path.  Destroyed before keep(), it
// removes the lock file and the directories it created if they are empty
// (bad input found after the preflight writes nothing).
class OutputDir {
 public:
  struct Error {
    std::string message;
  };
  explicit OutputDir(std::filesystem::path dir);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path operator/(const std::string& name) const { return dir_ / name; }
  // Results were written: the directories stay.
  void keep() { keep_ = true; }
  // Stale temp files removed by the preflight (for the message).
  const std::vector<std::filesystem::path>& removed_stale() const { return stale_; }

  static constexpr const char* kLockName = ".quadbench.lock";

 private:
  std::filesystem::path dir_, lock_;
  std::vector<std::filesystem::path> created_;  // outermost first
  std::vector<std::filesystem::path> stale_;
  int fd_ = -1;
  bool keep_ = false;
};

// summary.json content.  `last` and `rows`: the trajectory's last row and
// row count when the rows were streamed (result.samples is then empty).
nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result);
nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result, const Sample* last,
                                    std::size_t rows);

// quadbench's `git describe`, SUNDIALS, Eigen and compiler versions.
nlohmann::ordered_json versions_json();

}  // namespace quadbench
