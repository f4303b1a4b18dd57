#include "sim/trajectory_csv.hpp"

#include "sim/trajectory_columns.hpp"

#include "io/csv.hpp"
#include "lie/so3.hpp"

namespace quadbench {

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

// A number or an integer and its comma (io/csv.hpp: no allocation).
void put_number(std::string& out, double v) {
  append_number(out, v);
  out += ',';
}

void put_int(std::string& out, int v) {
  append_int(out, v);
  out += ',';
}

}  // namespace

const std::array<TrajectoryColumn, kTrajectoryColumnCount>& trajectory_columns() {
  static const std::array<TrajectoryColumn, kTrajectoryColumnCount> columns = {{
      {"t"},   {"px"},  {"py"},  {"pz"},  {"vx"},  {"vy"},  {"vz"},  {"qw"},  {"qx"},  {"qy"},
      {"qz"},  {"r11"}, {"r12"}, {"r13"}, {"r21"}, {"r22"}, {"r23"}, {"r31"}, {"r32"}, {"r33"},
      {"wx"},  {"wy"},  {"wz"},  {"f"},   {"Mx"},  {"My"},  {"Mz"},  {"mode", true}, {"thrust_cut", true},
      {"sat_f", true}, {"sat_mx", true}, {"sat_my", true}, {"sat_mz", true}, {"thrust_fallback", true},
      {"xd"},  {"yd"},  {"zd"},  {"vxd"}, {"vyd"}, {"vzd"}, {"qdw"}, {"qdx"}, {"qdy"}, {"qdz"},
      {"qew"}, {"qex"}, {"qey"}, {"qez"}, {"h"},
  }};
  return columns;
}

void trajectory_values(const Sample& s, const ContinuousSigns::Row& r, double* out) {
  // q from R, qd and qe in the hemisphere continuous with the previous
  // row, so the plotted components do not jump between q and −q.
  double* o = out;
  *o++ = s.t;
  for (int i = 0; i < 3; ++i) *o++ = s.x.p[i];
  for (int i = 0; i < 3; ++i) *o++ = s.x.v[i];
  *o++ = r.q.w();
  *o++ = r.q.x();
  *o++ = r.q.y();
  *o++ = r.q.z();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) *o++ = s.x.R(i, j);
  for (int i = 0; i < 3; ++i) *o++ = s.x.w[i];
  *o++ = s.thrust;
  for (int i = 0; i < 3; ++i) *o++ = s.torque[i];
  *o++ = s.mode.segment;
  *o++ = s.thrust_cut ? 1 : 0;
  *o++ = s.mode.thrust_saturation;
  for (int i = 0; i < 3; ++i) *o++ = s.mode.torque_saturation[static_cast<std::size_t>(i)];
  *o++ = s.mode.thrust_fallback ? 1 : 0;
  for (int i = 0; i < 3; ++i) *o++ = s.xd[i];
  for (int i = 0; i < 3; ++i) *o++ = s.vd[i];
  for (const Eigen::Quaterniond* qq : {&r.qd, &r.qe}) {
    *o++ = qq->w();
    *o++ = qq->x();
    *o++ = qq->y();
    *o++ = qq->z();
  }
  *o++ = r.h;
}

const std::array<std::string_view, kRotorColumnCount>& rotor_columns() {
  static constexpr std::array<std::string_view, kRotorColumnCount> names{
      "rotor1", "rotor2", "rotor3", "rotor4", "rotor_cmd1", "rotor_cmd2", "rotor_cmd3", "rotor_cmd4"};
  return names;
}

void rotor_values(const Sample& s, double* out) {
  for (int i = 0; i < 4; ++i) out[i] = s.rotor_thrust[i];
  for (int i = 0; i < 4; ++i) out[4 + i] = s.rotor_command[i];
}

const std::array<std::string_view, kMotorColumnCount>& motor_columns() {
  static constexpr std::array<std::string_view, kMotorColumnCount> names{"omega1", "omega2", "omega3", "omega4"};
  return names;
}

void motor_values(const Sample& s, double* out) {
  for (int i = 0; i < 4; ++i) out[i] = s.x.rotor_speed[i];
}

const char* TrajectoryFormatter::header(bool with_rotor_columns, bool with_motor_columns) {
  static const std::string text = [] {
    std::string h;
    for (const TrajectoryColumn& c : trajectory_columns()) {
      h += c.name;
      h += ',';
    }
    h.back() = '\n';
    return h;
  }();
  static const std::string with_rotors = [] {
    std::string h = text;
    h.pop_back();
    for (std::string_view name : rotor_columns()) (h += ',') += name;
    return h + '\n';
  }();
  static const std::string with_motors = [] {
    std::string h = with_rotors;
    h.pop_back();
    for (std::string_view name : motor_columns()) (h += ',') += name;
    return h + '\n';
  }();
  if (with_rotor_columns && with_motor_columns) return with_motors.c_str();
  return with_rotor_columns ? with_rotors.c_str() : text.c_str();
}

void TrajectoryFormatter::append(std::string& out, const Sample& s) {
  double values[kTrajectoryColumnCount];
  trajectory_values(s, signs_.next(s), values);
  const auto& columns = trajectory_columns();
  for (std::size_t i = 0; i < kTrajectoryColumnCount; ++i) {
    if (columns[i].integer)
      put_int(out, static_cast<int>(values[i]));
    else
      put_number(out, values[i]);
  }
  if (rotors_) {
    for (int i = 0; i < 4; ++i) put_number(out, s.rotor_thrust[i]);
    for (int i = 0; i < 4; ++i) put_number(out, s.rotor_command[i]);
    if (motors_)
      for (int i = 0; i < 4; ++i) put_number(out, s.x.rotor_speed[i]);
  }
  out.back() = '\n';
}

std::string trajectory_csv(const std::vector<Sample>& samples) {
  std::string out;
  out.reserve(samples.size() * 660 + 256);
  const bool rotors = !samples.empty() && samples.front().rotors;
  const bool motors = rotors && samples.front().motors;
  out += TrajectoryFormatter::header(rotors, motors);
  TrajectoryFormatter format(rotors, motors);
  for (const Sample& s : samples) format.append(out, s);
  return out;
}

namespace {

// A row is at most 49 + 8 + 4 numbers of ≤ 24 characters: flush before the
// buffer could need to grow.
constexpr std::size_t kBufferBytes = 1 << 20;
constexpr std::size_t kRowRoom = (kTrajectoryColumnCount + kRotorColumnCount + kMotorColumnCount) * 26;

}  // namespace

TrajectoryFile::TrajectoryFile(std::filesystem::path path, bool rotor_columns, bool motor_columns)
    : file_(std::move(path)), format_(rotor_columns, motor_columns) {
  buffer_.reserve(kBufferBytes + kRowRoom);
  buffer_ += TrajectoryFormatter::header(rotor_columns, motor_columns);
}

TrajectoryFile::~TrajectoryFile() = default;

void TrajectoryFile::flush() {
  file_.append(buffer_.data(), buffer_.size());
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
  file_.commit();
}

}  // namespace quadbench
