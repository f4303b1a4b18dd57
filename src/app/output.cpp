#include "app/output.hpp"

#include "cvode/cvode_integrator.hpp"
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

std::string trajectory_csv(const std::vector<Sample>& samples) {
  std::string out;
  out.reserve(samples.size() * 660 + 256);
  out +=
      "t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,r11,r12,r13,r21,r22,r23,r31,r32,r33,wx,wy,wz,f,Mx,My,Mz,"
      "mode,thrust_cut,sat_f,sat_mx,sat_my,sat_mz,thrust_fallback,xd,yd,zd,qdw,qdx,qdy,qdz,qew,qex,"
      "qey,qez,h\n";
  ContinuousSigns signs;
  auto put = [&out](double v) {
    out += format_double(v);
    out += ',';
  };
  for (const Sample& s : samples) {
    // q from R, qd and qe in the hemisphere continuous with the previous
    // row, so the plotted components do not jump between q and −q.
    const ContinuousSigns::Row r = signs.next(s);
    const Eigen::Quaterniond& q = r.q;
    put(s.t);
    for (int i = 0; i < 3; ++i) put(s.x.p[i]);
    for (int i = 0; i < 3; ++i) put(s.x.v[i]);
    put(q.w());
    put(q.x());
    put(q.y());
    put(q.z());
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) put(s.x.R(i, j));
    for (int i = 0; i < 3; ++i) put(s.x.w[i]);
    put(s.thrust);
    for (int i = 0; i < 3; ++i) put(s.torque[i]);
    out += std::to_string(s.mode.segment) + ',' + (s.thrust_cut ? "1" : "0") + ',' +
           std::to_string(s.mode.thrust_saturation) + ',' +
           std::to_string(s.mode.torque_saturation[0]) + ',' +
           std::to_string(s.mode.torque_saturation[1]) + ',' +
           std::to_string(s.mode.torque_saturation[2]) + ',' + (s.mode.thrust_fallback ? "1" : "0") +
           ',';
    for (int i = 0; i < 3; ++i) put(s.xd[i]);
    for (const Eigen::Quaterniond* qq : {&r.qd, &r.qe}) {
      put(qq->w());
      put(qq->x());
      put(qq->y());
      put(qq->z());
    }
    put(r.h);
    out.back() = '\n';
  }
  return out;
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
  nlohmann::ordered_json j;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.source_path;
  j["integrator"] = result.integrator;
  const RunSettings& s = result.settings;
  j["settings"] = {{"t0", s.t0},           {"t_final", s.t_final}, {"output_step", s.output_step},
                   {"rtol", s.rtol},       {"atol", s.atol},       {"dt", s.dt},
                   {"events", event_handling_name(s.events)},      {"project", s.project},
                   {"max_steps", s.max_steps}, {"max_wall_seconds", s.max_wall_seconds}};
  j["status"] = result.completed() ? "completed" : "failed";
  j["complete"] = result.completed();
  if (!result.completed()) {
    j["reason"] = result.reason;
    j["failure_time"] = number(result.failure_time);
    j["trajectory_note"] = "incomplete: rows up to the failure only";
  }
  if (!result.samples.empty()) {
    j["final_time"] = number(result.samples.back().t);
    j["final_state"] = state_json(result.samples.back().x);
    // The final errors exactly as a sweep computes them (SPEC §14), so a
    // sweep.csv row re-run alone can be compared to the last digit.
    const Sample& last = result.samples.back();
    j["final_errors"] = {
        {"position", number(scenario.model == Model::full ? sweep::position_error(last)
                                                          : std::numeric_limits<double>::quiet_NaN())},
        {"attitude", number(sweep::attitude_error(last))}};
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
  j["rows"] = result.samples.size();
  j["versions"] = versions_json();
  return j;
}

}  // namespace quadbench
