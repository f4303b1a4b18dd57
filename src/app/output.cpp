#include "app/output.hpp"

#include "sundials/cvode_integrator.hpp"
#include "lie/so3.hpp"
#include "sweep/metrics.hpp"

#include <Eigen/Core>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <csignal>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace quadbench {

void atomic_write(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  if (ec) throw std::runtime_error("cannot create directory for " + path + ": " + ec.message());
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(err));
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot flush " + tmp + ": " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(err));
  }
}

std::string format_double(double value) {
  char buf[64];
  // The shortest decimal that reads back to the same double (at most 17
  // significant digits): full precision, locale-independent.
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

ContinuousSigns::Row ContinuousSigns::next(const Sample& s) {
  Row r{lie::quat_from_matrix(s.x.R), s.qd, s.qe, s.sign};
  auto keep_side = [this](Eigen::Quaterniond& q, const Eigen::Quaterniond& previous) {
    const bool flip = !first_ && q.coeffs().dot(previous.coeffs()) < 0.0;
    if (flip) q.coeffs() = -q.coeffs();
    return flip;
  };
  if (first_ && r.q.w() < 0.0) r.q.coeffs() = -r.q.coeffs();  // the first row: w >= 0
  keep_side(r.q, q_);
  keep_side(r.qd, qd_);
  if (keep_side(r.qe, qe_)) r.h = -r.h;  // h·qe is the law's: flip both
  q_ = r.q;
  qd_ = r.qd;
  qe_ = r.qe;
  first_ = false;
  return r;
}

long sign_switches(const std::vector<Sample>& samples) {
  ContinuousSigns signs;
  long switches = 0;
  double previous = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double h = signs.next(samples[i]).h;
    if (i > 0 && h != previous) ++switches;
    previous = h;
  }
  return switches;
}

namespace {

// Appends the shortest round-trip form of `v` and a comma (no allocation).
void put_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
  out += ',';
}

void put_int(std::string& out, int v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
  out += ',';
}

}  // namespace

const char* TrajectoryFormatter::header() {
  return "t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,r11,r12,r13,r21,r22,r23,r31,r32,r33,wx,wy,wz,f,Mx,My,Mz,"
         "mode,thrust_cut,sat_f,sat_mx,sat_my,sat_mz,thrust_fallback,xd,yd,zd,qdw,qdx,qdy,qdz,qew,qex,"
         "qey,qez,h\n";
}

void TrajectoryFormatter::append(std::string& out, const Sample& s) {
  // q from R, qd and qe in the hemisphere continuous with the previous
  // row, so the plotted components do not jump between q and −q.
  const ContinuousSigns::Row r = signs_.next(s);
  const Eigen::Quaterniond& q = r.q;
  put_number(out, s.t);
  for (int i = 0; i < 3; ++i) put_number(out, s.x.p[i]);
  for (int i = 0; i < 3; ++i) put_number(out, s.x.v[i]);
  put_number(out, q.w());
  put_number(out, q.x());
  put_number(out, q.y());
  put_number(out, q.z());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) put_number(out, s.x.R(i, j));
  for (int i = 0; i < 3; ++i) put_number(out, s.x.w[i]);
  put_number(out, s.thrust);
  for (int i = 0; i < 3; ++i) put_number(out, s.torque[i]);
  put_int(out, s.mode.segment);
  put_int(out, s.thrust_cut ? 1 : 0);
  put_int(out, s.mode.thrust_saturation);
  for (int i = 0; i < 3; ++i) put_int(out, s.mode.torque_saturation[static_cast<std::size_t>(i)]);
  put_int(out, s.mode.thrust_fallback ? 1 : 0);
  for (int i = 0; i < 3; ++i) put_number(out, s.xd[i]);
  for (const Eigen::Quaterniond* qq : {&r.qd, &r.qe}) {
    put_number(out, qq->w());
    put_number(out, qq->x());
    put_number(out, qq->y());
    put_number(out, qq->z());
  }
  put_number(out, r.h);
  out.back() = '\n';
}

std::string trajectory_csv(const std::vector<Sample>& samples) {
  std::string out;
  out.reserve(samples.size() * 660 + 256);
  out += TrajectoryFormatter::header();
  TrajectoryFormatter format;
  for (const Sample& s : samples) format.append(out, s);
  return out;
}

namespace {

// A row is at most 46 numbers of ≤ 24 characters: flush before the buffer
// could need to grow.
constexpr std::size_t kBufferBytes = 1 << 20;
constexpr std::size_t kRowRoom = 46 * 26;

// Writes all of [data, data + size) to fd; 0 or the errno of the failure.
int write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace

TrajectoryFile::TrajectoryFile(std::filesystem::path path) : path_(std::move(path)) {
  tmp_ = path_;
  tmp_ += ".tmp." + std::to_string(::getpid());
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot write " + tmp_.string() + ": " + std::strerror(errno));
  buffer_.reserve(kBufferBytes + kRowRoom);
  buffer_ += TrajectoryFormatter::header();
}

TrajectoryFile::~TrajectoryFile() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void TrajectoryFile::flush() {
  if (error_ == 0) error_ = write_all(fd_, buffer_.data(), buffer_.size());
  buffer_.clear();
}

void TrajectoryFile::write(const Sample& row) {
  format_.append(buffer_, row);
  last_ = row;
  ++rows_;
  if (buffer_.size() >= kBufferBytes) flush();
}

void TrajectoryFile::commit() {
  flush();
  int err = error_;
  if (err == 0 && ::fsync(fd_) != 0) err = errno;
  if (::close(fd_) != 0 && err == 0) err = errno;
  fd_ = -1;
  if (err == 0 && ::rename(tmp_.c_str(), path_.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(tmp_.c_str());
    throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(err));
  }
}

// ---------------------------------------------------------------- OutputDir

namespace {

// "name.tmp.<pid>": the pid, or 0 when `name` is not a temp file.
long temp_file_pid(const std::string& name) {
  const std::size_t at = name.rfind(".tmp.");
  if (at == std::string::npos || at + 5 >= name.size()) return 0;
  long pid = 0;
  const char* first = name.data() + at + 5;
  const char* last = name.data() + name.size();
  const auto r = std::from_chars(first, last, pid);
  if (r.ec != std::errc() || r.ptr != last || pid <= 0) return 0;
  return pid;
}

}  // namespace

OutputDir::OutputDir(std::filesystem::path dir) : dir_(std::move(dir)) {
  namespace fs = std::filesystem;
  if (dir_.empty()) dir_ = ".";
  // Which ancestors are missing (removed again if nothing is kept).
  std::error_code ec;
  for (fs::path p = dir_; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created_.insert(created_.begin(), p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir_, ec);
  if (ec) throw Error{"cannot create the output directory " + dir_.string() + ": " + ec.message()};
  if (!fs::is_directory(dir_, ec))
    throw Error{"the output directory " + dir_.string() + " is not a directory"};
  lock_ = dir_ / kLockName;
  // Open, lock, then check that the path still names the locked file: a
  // holder that was finishing may have unlinked it in between (then retry).
  for (int attempt = 0; attempt < 8; ++attempt) {
    fd_ = ::open(lock_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int err = errno;
      created_.clear();
      throw Error{"cannot write into the output directory " + dir_.string() + ": " + std::strerror(err)};
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd_);
      fd_ = -1;
      created_.clear();
      if (err == EWOULDBLOCK)
        throw Error{"another quadbench is writing into " + dir_.string() + " (it holds " + lock_.string() +
                    "); wait for it or choose another --out"};
      throw Error{"cannot lock " + lock_.string() + ": " + std::strerror(err)};
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
  }
  if (fd_ < 0) throw Error{"cannot lock " + lock_.string() + ": it keeps being replaced"};
  // With the lock held no other quadbench writes here: a temp file whose
  // writer pid no longer exists was left by a killed run.
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const long pid = temp_file_pid(entry.path().filename().string());
    if (pid == 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      if (fs::remove(entry.path(), rm)) stale_.push_back(entry.path());
    }
  }
}

OutputDir::~OutputDir() {
  if (fd_ < 0) return;
  // Unlink while still holding the lock (see the constructor's re-check).
  ::unlink(lock_.c_str());
  ::close(fd_);
  if (keep_) return;
  std::error_code ec;
  for (auto it = created_.rbegin(); it != created_.rend(); ++it)
    if (!std::filesystem::remove(*it, ec)) break;  // not empty (or gone): stop
}

namespace {

// nlohmann-json writes NaN as null (RELIABILITY): numbers go through this,
// so a non-finite value becomes an explicit string.
nlohmann::ordered_json number(double v) {
  if (std::isfinite(v)) return v;
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}

nlohmann::ordered_json vec(const Vec3& v) { return {number(v[0]), number(v[1]), number(v[2])}; }

nlohmann::ordered_json state_json(const State& x) {
  nlohmann::ordered_json j;
  j["position"] = vec(x.p);
  j["velocity"] = vec(x.v);
  j["attitude"] = {vec(x.R.row(0).transpose()), vec(x.R.row(1).transpose()),
                   vec(x.R.row(2).transpose())};
  j["angular_velocity"] = vec(x.w);
  j["orthonormality_error"] = number(lie::orthonormality_error(x.R));
  return j;
}

const char* event_handling_name(EventHandling e) {
  return e == EventHandling::located ? "located" : "naive";
}

}  // namespace

nlohmann::ordered_json versions_json() {
  nlohmann::ordered_json v;
  v["quadbench"] = QUADBENCH_GIT_DESCRIBE;
  v["sundials"] = sundials_version();
  v["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
               std::to_string(EIGEN_MINOR_VERSION);
#if defined(__clang__)
  v["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  v["compiler"] = std::string("g++ ") + __VERSION__;
#else
  v["compiler"] = "unknown";
#endif
#ifdef NDEBUG
  v["build"] = "release";
#else
  v["build"] = "debug";
#endif
  return v;
}

nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result) {
  return summary_json(scenario, result, result.samples.empty() ? nullptr : &result.samples.back(),
                      result.samples.size());
}

nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result, const Sample* last,
                                    std::size_t rows) {
  nlohmann::ordered_json j;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.source_path;
  j["integrator"] = result.integrator;
  const RunSettings& s = result.settings;
  j["settings"] = {{"t0", s.t0},           {"t_final", s.t_final}, {"output_step", s.output_step},
                   {"rtol", s.rtol},       {"atol", s.atol},       {"dt", s.dt},
                   {"events", event_handling_name(s.events)},      {"project", s.project},
                   {"max_steps", s.max_steps}, {"max_wall_seconds", s.max_wall_seconds}};
  j["status"] = status_name(result.status);
  j["complete"] = result.completed();
  if (result.status == RunStatus::failed) {
    j["reason"] = result.reason;
    j["failure_time"] = number(result.failure_time);
    j["trajectory_note"] = "incomplete: rows up to the failure only";
  } else if (result.status == RunStatus::interrupted) {
    j["reason"] = result.reason;
    j["stop_time"] = number(result.failure_time);
    j["trajectory_note"] = "incomplete: rows up to the interruption only";
  }
  if (last != nullptr) {
    j["final_time"] = number(last->t);
    j["final_state"] = state_json(last->x);
    // The final errors exactly as a sweep computes them (SPEC §14), so a
    // sweep.csv row re-run alone can be compared to the last digit.
    j["final_errors"] = {
        {"position", number(scenario.model == Model::full ? sweep::position_error(*last)
                                                          : std::numeric_limits<double>::quiet_NaN())},
        {"attitude", number(sweep::attitude_error(*last))}};
  }
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const EventRecord& e : result.events) {
    nlohmann::ordered_json ev;
    ev["name"] = e.name;
    ev["time"] = number(e.t);
    ev["kind"] = e.kind == EventRecord::Kind::time ? "time" : "state";
    if (e.kind == EventRecord::Kind::state) ev["direction"] = e.direction;
    events.push_back(ev);
  }
  j["events"] = events;
  const Counters& c = result.counters;
  j["counters"] = {{"steps", c.steps},
                   {"field_evals_total", c.field_evals_total},
                   {"rhs_evals", c.rhs_evals},
                   {"event_field_evals", c.event_field_evals},
                   {"dense_output_evals", c.dense_output_evals},
                   {"output_evals", c.output_evals},
                   {"rejected_steps", c.rejected_steps},
                   {"exponentials", c.exponentials},
                   {"event_iterations", c.event_iterations},
                   {"event_evals", c.event_evals},
                   {"newton_iterations", c.newton_iterations},
                   {"error_test_failures", c.error_test_failures},
                   {"nonlinear_conv_failures", c.nonlinear_conv_failures},
                   {"jacobian_evals", c.jacobian_evals},
                   {"rhs_evals_jacobian", c.rhs_evals_jacobian},
                   {"projections", c.projections},
                   {"thrust_singular", c.thrust_singular},
                   {"heading_hold", c.heading_hold}};
  j["wall_seconds"] = number(result.wall_seconds);
  j["rows"] = rows;
  j["versions"] = versions_json();
  return j;
}

}  // namespace quadbench
