// Tests of the scenario loader (src/scenario/loader.cpp): the canonical files
// load and round-trip, and every bad input of tests/RELIABILITY.md cases 1–10 and
// 22 is refused with a message naming the key, the problem and (where there
// is one) the line.
#include "scenario/loader.hpp"

#include "scenario_text.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace test_scenario_loader {

namespace qb = quadbench;
namespace fs = std::filesystem;
using qb::testing::line_of;
using qb::testing::with;

namespace {

constexpr double kPi = 3.141592653589793;

// The base scenario most tests edit (tests/scenario_text.hpp).
const std::string kBase = qb::testing::HoverScenarioText{}.text();

const char* kAttitudeBase = R"([scenario]
name = "att"
description = "a minimal valid QOATC scenario for the tests"
model = "attitude"

[vehicle]
mass = 0.5
gravity = 9.81
inertia = [0.558e-2, 0.557e-2, 1.05e-2]

[controller]
type = "qoatc"
kq = 0.025
kOmega = 0.007
sign_mode = "memoryless"
gyro_compensation = false

[reference.attitude]
roll = 0.0
pitch = 0.0
yaw = 0.0

[initial]
angular_velocity = [0.0, 0.0, 0.0]
attitude = { axis = [1.0, 0.0, 0.0], angle_deg = 0.0 }

[simulation]
t_final = 5.0
output_step = 0.01
)";

// The ConfigError thrown by parsing `text`; records a failure if none is thrown.
qb::ConfigError error_of(const std::string& text, const std::vector<std::string>& overrides = {},
                         const std::string& name = "test.toml") {
  try {
    qb::parse_scenario(text, name, overrides);
  } catch (const qb::ConfigError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-ConfigError: " << e.what();
    return qb::ConfigError(name, 0, 0, "", "wrong exception type");
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text.substr(0, 400);
  return qb::ConfigError(name, 0, 0, "", "no error");
}

qb::ConfigError load_error(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    qb::load_scenario(path, overrides);
  } catch (const qb::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for " << path;
  return qb::ConfigError(path, 0, 0, "", "no error");
}

#define EXPECT_HAS(haystack, needle)                                                            \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos)                              \
      << "expected to find [" << (needle) << "] in [" << (haystack) << "]"

// Asserts key, a problem substring and (when line > 0) the line of an error.
void expect_error(const qb::ConfigError& e, const std::string& key, const std::string& problem, int line = 0) {
  EXPECT_HAS(e.what(), key);
  EXPECT_HAS(e.key(), key);
  EXPECT_HAS(e.problem(), problem);
  if (line > 0) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_HAS(e.what(), ":" + std::to_string(line) + ":");
  }
}

// A per-process scratch directory, removed at exit.
fs::path scratch_dir() {
  struct Dir {
    fs::path path = fs::path(::testing::TempDir()) / ("quadbench_loader_" + std::to_string(::getpid()));
    ~Dir() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static Dir dir;
  fs::create_directories(dir.path);
  return dir.path;
}

fs::path write_file(const std::string& name, const std::string& bytes) {
  const fs::path p = scratch_dir() / name;
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

std::string scenario_path(const std::string& name) {
  return std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/" + name + ".toml";
}

}  // namespace

// ===================================================== canonical files ==

TEST(ScenarioLoader, AllCanonicalFilesLoad) {
  const std::set<std::string> expected{"helix",          "helix_recovery",      "gtc_flip",
                                       "attitude_step",  "attitude_flip",       "attitude_circular",
                                       "attitude_regulation", "hybrid_flip",    "hybrid_flip_geometric",
                                       "hybrid_flip_geometric_tuned", "helix_fast_start"};
  std::set<std::string> found;
  for (const auto& entry : fs::directory_iterator(fs::path(QUADBENCH_SOURCE_DIR) / "scenarios")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    qb::Scenario s;
    ASSERT_NO_THROW(s = qb::load_scenario(entry.path().string())) << entry.path();
    EXPECT_EQ(s.name, entry.path().stem().string()) << "scenario.name should match the file name";
    EXPECT_FALSE(s.description.empty());
    EXPECT_EQ(s.source_path, entry.path().string());
    found.insert(s.name);
    if (s.vehicle.rotors) continue;  // a rotor-level vehicle of its own (scenarios/vehicles/)
    EXPECT_DOUBLE_EQ(s.vehicle.mass, 0.5);
    EXPECT_DOUBLE_EQ(s.vehicle.gravity, 9.81);
    // The paper's vehicle, but in the files that fly the AscTec Hummingbird
    // (rotorpy's inertia, docs/model.md §17).
    const Eigen::Vector3d inertia = s.name.starts_with("hummingbird_") ? Eigen::Vector3d(3.65e-3, 3.68e-3, 7.03e-3)
                                                                        : Eigen::Vector3d(0.558e-2, 0.557e-2, 1.05e-2);
    EXPECT_TRUE(s.vehicle.inertia.isApprox(inertia.asDiagonal().toDenseMatrix()));
  }
  for (const auto& name : expected) EXPECT_TRUE(found.count(name)) << "missing scenarios/" << name << ".toml";
}

TEST(ScenarioLoader, HelixRoundTrip) {
  const qb::Scenario s = qb::load_scenario(scenario_path("helix"));
  EXPECT_EQ(s.model, qb::Model::full);
  EXPECT_EQ(s.controller.type, "gtc");
  EXPECT_EQ(s.controller.kx, qb::Vec3(4, 4, 4));
  EXPECT_EQ(s.controller.kv, qb::Vec3(2, 2, 2));
  EXPECT_DOUBLE_EQ(s.controller.kR, 0.6);
  EXPECT_DOUBLE_EQ(s.controller.kOmega, 0.1);
  EXPECT_EQ(s.controller.feedforward, qb::Feedforward::exact);
  EXPECT_FALSE(s.controller.attitude_override);
  EXPECT_FALSE(s.vehicle.saturation.any());
  EXPECT_FALSE(s.thrust_cutoff);
  const auto& x = s.position_reference.axis[0];
  ASSERT_EQ(x.terms.size(), 1u);
  EXPECT_EQ(x.terms[0].kind, qb::ProfileTerm::Kind::rate);
  EXPECT_DOUBLE_EQ(x.terms[0].rate, 0.4);
  const auto& y = s.position_reference.axis[1];
  ASSERT_EQ(y.terms.size(), 1u);
  EXPECT_EQ(y.terms[0].kind, qb::ProfileTerm::Kind::sine);
  EXPECT_DOUBLE_EQ(y.terms[0].amplitude, 0.4);
  EXPECT_DOUBLE_EQ(y.terms[0].omega, kPi);
  EXPECT_DOUBLE_EQ(y.terms[0].phase, 0.0);
  const auto& z = s.position_reference.axis[2];
  ASSERT_EQ(z.terms.size(), 1u);
  EXPECT_EQ(z.terms[0].kind, qb::ProfileTerm::Kind::cosine);
  EXPECT_DOUBLE_EQ(z.terms[0].amplitude, 0.6);
  EXPECT_TRUE(s.position_reference.yaw.terms.empty());
  EXPECT_DOUBLE_EQ(s.position_reference.yaw.offset, 0.0);
  EXPECT_TRUE(s.initial.attitude.isApprox(qb::Mat3::Identity(), 1e-15));
  EXPECT_EQ(s.initial.position, qb::Vec3::Zero());
  EXPECT_DOUBLE_EQ(s.simulation.t_final, 10.0);
  EXPECT_DOUBLE_EQ(s.simulation.output_step, 0.01);
  EXPECT_EQ(s.simulation.integrator, "cvode-bdf");
  EXPECT_DOUBLE_EQ(s.simulation.rtol, 1e-12);  // helix.toml says why 1e-12
  EXPECT_DOUBLE_EQ(s.simulation.atol, 1e-12);
  EXPECT_EQ(s.simulation.events, qb::EventHandling::located);
  EXPECT_EQ(s.simulation.max_steps, 10000000);

  const qb::Scenario r = qb::load_scenario(scenario_path("helix_recovery"));
  const qb::Mat3 rx178 = Eigen::AngleAxisd(178.0 * kPi / 180.0, qb::Vec3::UnitX()).toRotationMatrix();
  EXPECT_LT((r.initial.attitude - rx178).norm(), 1e-15);
}

TEST(ScenarioLoader, AttitudeRegulationInitialAttitude) {
  const qb::Scenario s = qb::load_scenario(scenario_path("attitude_regulation"));
  EXPECT_EQ(s.model, qb::Model::attitude);
  EXPECT_EQ(s.controller.type, "qoatc");
  EXPECT_DOUBLE_EQ(s.controller.kq, 0.025);
  EXPECT_DOUBLE_EQ(s.controller.kOmega, 0.007);
  EXPECT_EQ(s.controller.sign_mode, qb::SignMode::memoryless);
  EXPECT_FALSE(s.controller.gyro_compensation);
  EXPECT_FALSE(s.vehicle.saturation.any());
  const qb::Mat3 r0 =
      Eigen::AngleAxisd(170.0 * kPi / 180.0, qb::Vec3(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_LT((s.initial.attitude - r0).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(s.initial.angular_velocity, qb::Vec3(0.5, -0.3, 0.2));
  EXPECT_DOUBLE_EQ(s.simulation.t_final, 30.0);
  EXPECT_DOUBLE_EQ(s.simulation.rtol, 1e-12);
}

TEST(ScenarioLoader, HybridFlipCutoffAndReferences) {
  const qb::Scenario s = qb::load_scenario(scenario_path("hybrid_flip"));
  EXPECT_EQ(s.controller.type, "hybrid_paper");
  EXPECT_EQ(s.controller.kx, qb::Vec3(7, 5, 100));
  EXPECT_EQ(s.controller.kv, qb::Vec3(5, 5, 9));
  ASSERT_TRUE(s.thrust_cutoff);
  EXPECT_DOUBLE_EQ(s.thrust_cutoff->start, 4.0);
  EXPECT_DOUBLE_EQ(s.thrust_cutoff->end, 8.0);
  const auto& z = s.position_reference.axis[2];
  ASSERT_EQ(z.terms.size(), 1u);
  EXPECT_EQ(z.terms[0].kind, qb::ProfileTerm::Kind::step);
  EXPECT_DOUBLE_EQ(z.terms[0].start, 1.0);
  EXPECT_DOUBLE_EQ(z.terms[0].amount, 1.0);
  const auto& roll = s.attitude_reference.roll;
  ASSERT_EQ(roll.terms.size(), 1u);
  EXPECT_EQ(roll.terms[0].kind, qb::ProfileTerm::Kind::ramp);
  EXPECT_DOUBLE_EQ(roll.terms[0].start, 4.0);
  EXPECT_DOUBLE_EQ(roll.terms[0].end, 8.0);
  EXPECT_DOUBLE_EQ(roll.terms[0].amount, 2 * kPi);
  EXPECT_DOUBLE_EQ(s.simulation.t_final, 15.0);

  const qb::Scenario g = qb::load_scenario(scenario_path("hybrid_flip_geometric"));
  EXPECT_EQ(g.controller.type, "hybrid_geometric");
  EXPECT_TRUE(g.controller.gyro_compensation);
  EXPECT_TRUE(g.controller.law_value("omega_feedforward").boolean);
  ASSERT_TRUE(g.controller.attitude_override);
  EXPECT_DOUBLE_EQ(g.controller.attitude_override->start, 4.0);
  EXPECT_DOUBLE_EQ(g.controller.attitude_override->end, 8.0);
  ASSERT_TRUE(g.thrust_cutoff);

  const qb::Scenario t = qb::load_scenario(scenario_path("hybrid_flip_geometric_tuned"));
  EXPECT_EQ(t.controller.kx, qb::Vec3(4, 4, 4));
  EXPECT_EQ(t.controller.kv, qb::Vec3(3, 3, 3));
  EXPECT_DOUBLE_EQ(t.controller.kq, 2.0);
  EXPECT_DOUBLE_EQ(t.controller.kOmega, 0.15);
  EXPECT_DOUBLE_EQ(t.simulation.t_final, 20.0);
}

TEST(ScenarioLoader, GtcFlipAndAttitudeScenarios) {
  const qb::Scenario f = qb::load_scenario(scenario_path("gtc_flip"));
  ASSERT_TRUE(f.vehicle.saturation.thrust_min);
  EXPECT_EQ(*f.vehicle.saturation.thrust_min, 0.0);
  EXPECT_FALSE(f.vehicle.saturation.thrust_max);
  ASSERT_TRUE(f.controller.attitude_override);
  EXPECT_DOUBLE_EQ(f.controller.attitude_override->start, 2.0);
  EXPECT_DOUBLE_EQ(f.controller.attitude_override->end, 3.0);
  EXPECT_DOUBLE_EQ(f.position_reference.axis[2].offset, 1.0);
  EXPECT_EQ(f.initial.position, qb::Vec3(0, 0, 1));

  const qb::Scenario a = qb::load_scenario(scenario_path("attitude_step"));
  ASSERT_TRUE(a.vehicle.saturation.torque_max);
  EXPECT_EQ(*a.vehicle.saturation.torque_max, qb::Vec3(1.5e-3, 1.5e-3, 1.5e-3));
  ASSERT_EQ(a.attitude_reference.pitch.terms.size(), 1u);
  EXPECT_DOUBLE_EQ(a.attitude_reference.pitch.terms[0].start, 4.0);
  EXPECT_DOUBLE_EQ(a.attitude_reference.pitch.terms[0].amount, -20.0 * kPi / 180.0);

  const qb::Scenario fl = qb::load_scenario(scenario_path("attitude_flip"));
  ASSERT_EQ(fl.attitude_reference.roll.terms.size(), 1u);
  EXPECT_EQ(fl.attitude_reference.roll.terms[0].kind, qb::ProfileTerm::Kind::smoothstep);

  const qb::Scenario c = qb::load_scenario(scenario_path("attitude_circular"));
  ASSERT_EQ(c.attitude_reference.yaw.terms.size(), 1u);
  EXPECT_DOUBLE_EQ(c.attitude_reference.yaw.terms[0].rate, 0.5);
}

TEST(ScenarioLoader, BaseFixturesAndDefaults) {
  const qb::Scenario s = qb::parse_scenario(kBase, "base.toml");
  EXPECT_EQ(s.source_path, "base.toml");
  EXPECT_EQ(s.simulation.integrator, "cvode-bdf");
  EXPECT_DOUBLE_EQ(s.simulation.rtol, 1e-8);
  EXPECT_DOUBLE_EQ(s.simulation.atol, 1e-8);
  EXPECT_DOUBLE_EQ(s.simulation.dt, 1e-3);
  EXPECT_EQ(s.simulation.events, qb::EventHandling::located);
  EXPECT_FALSE(s.simulation.project);
  EXPECT_EQ(s.simulation.max_steps, 1000);
  EXPECT_DOUBLE_EQ(s.simulation.max_wall_seconds, 600.0);
  const qb::Scenario a = qb::parse_scenario(kAttitudeBase, "att.toml");
  EXPECT_EQ(a.model, qb::Model::attitude);
  EXPECT_EQ(a.simulation.max_steps, 10000000);
  // Integers are accepted where floats are expected.
  EXPECT_DOUBLE_EQ(qb::parse_scenario(with(kBase, "mass = 0.5", "mass = 1"), "t").vehicle.mass, 1.0);
}

TEST(ScenarioLoader, AttitudeForms) {
  auto att = [](const std::string& form) {
    return qb::parse_scenario(with(kBase, "attitude = { euler_deg = [0.0, 0.0, 0.0] }", "attitude = " + form), "t")
        .initial.attitude;
  };
  const qb::Mat3 rz90 = Eigen::AngleAxisd(kPi / 2, qb::Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT((att("{ axis = [0, 0, 2], angle_deg = 90 }") - rz90).norm(), 1e-15);
  EXPECT_LT((att("{ axis = [0, 0, 1e200], angle_deg = 90 }") - rz90).norm(), 1e-15);
  EXPECT_LT((att("{ quaternion = [0.7071067811865476, 0, 0, 0.7071067811865476] }") - rz90).norm(), 1e-15);
  EXPECT_LT((att("{ matrix = [[0, -1, 0], [1, 0, 0], [0, 0, 1]] }") - rz90).norm(), 1e-15);
  // euler_deg = [roll, pitch, yaw]: R = Rz(yaw) Ry(pitch) Rx(roll).
  const qb::Mat3 zyx = (Eigen::AngleAxisd(30 * kPi / 180, qb::Vec3::UnitZ()) *
                        Eigen::AngleAxisd(20 * kPi / 180, qb::Vec3::UnitY()) *
                        Eigen::AngleAxisd(10 * kPi / 180, qb::Vec3::UnitX()))
                           .toRotationMatrix();
  EXPECT_LT((att("{ euler_deg = [10, 20, 30] }") - zyx).norm(), 1e-15);

  const std::string line = "attitude = { euler_deg = [0.0, 0.0, 0.0] }";
  expect_error(error_of(with(kBase, line, "attitude = { euler_deg = [0, 0, 0], quaternion = [1, 0, 0, 0] }")),
               "initial.attitude", "exactly one of", line_of(kBase, line));
  expect_error(error_of(with(kBase, line, "attitude = {}")), "initial.attitude", "got none");
  expect_error(error_of(with(kBase, line, "attitude = { axis = [1, 0, 0] }")), "initial.attitude.angle_deg",
               "missing required key");
  expect_error(error_of(with(kBase, line, "attitude = { axis = [0, 0, 0], angle_deg = 5 }")),
               "initial.attitude.axis", "nonzero");
  expect_error(error_of(with(kBase, line, "attitude = [1, 0, 0, 0]")), "initial.attitude", "expected a table");
}

// ===================================================== tests/RELIABILITY.md case 1 ==

TEST(ScenarioLoader, Case01MissingRequiredKey) {
  const std::string text = with(kBase, "mass = 0.5\n", "");
  // Located at the parent table's header.
  expect_error(error_of(text), "vehicle.mass", "missing required key", line_of(text, "[vehicle]"));
  expect_error(error_of(with(kBase, "kR = 0.6\n", "")), "controller.kR", "missing required key",
               line_of(kBase, "[controller]"));
  expect_error(error_of(with(kBase, "t_final = 5.0\n", "")), "simulation.t_final", "missing required key");
  const std::string no_vehicle = with(with(with(with(kBase, "[vehicle]\n", ""), "mass = 0.5\n", ""),
                                           "gravity = 9.81\n", ""),
                                      "inertia = [0.558e-2, 0.557e-2, 1.05e-2]\n", "");
  expect_error(error_of(no_vehicle), "vehicle", "missing required table [vehicle]");
  expect_error(error_of(with(kBase, "heading = 0.0\n", "")), "reference.position.heading", "missing required key");
  expect_error(error_of(with(kAttitudeBase, "pitch = 0.0\n", "")), "reference.attitude.pitch",
               "missing required key");
  expect_error(error_of(with(kBase, "position = [0.0, 0.0, 1.0]\n", "")), "initial.position",
               "missing required key");
}

// ===================================================== tests/RELIABILITY.md case 2 ==

TEST(ScenarioLoader, Case02WrongTypeNoDefault) {
  const int line = line_of(kBase, "max_steps = 1000");
  expect_error(error_of(with(kBase, "max_steps = 1000", "max_steps = 10.5")), "simulation.max_steps",
               "must be an integer, got the float 10.5", line);
  expect_error(error_of(with(kBase, "max_steps = 1000", "max_steps = \"100\"")), "simulation.max_steps",
               "must be an integer, got a string \"100\"", line);
  expect_error(error_of(with(kBase, "max_steps = 1000", "max_steps = -1")), "simulation.max_steps",
               "must be > 0, got -1", line);
  expect_error(error_of(with(kBase, "max_steps = 1000", "max_steps = 1e7")), "simulation.max_steps",
               "must be an integer");
  expect_error(error_of(with(kBase, "mass = 0.5", "mass = \"0.5\"")), "vehicle.mass",
               "expected a number, got a string", line_of(kBase, "mass = 0.5"));
  expect_error(error_of(with(kBase, "mass = 0.5", "mass = true")), "vehicle.mass", "expected a number, got a boolean");
  expect_error(error_of(with(kBase, "kx = [4.0, 4.0, 4.0]", "kx = [4.0, \"4\", 4.0]")), "controller.kx[1]",
               "expected a number");
  expect_error(error_of(with(kBase, "kx = [4.0, 4.0, 4.0]", "kx = [4.0, 4.0]")), "controller.kx",
               "expected an array of 3 numbers, got an array of 2 elements");
  expect_error(error_of(with(kBase, "feedforward = \"exact\"", "feedforward = true")), "controller.feedforward",
               "must be one of");
  expect_error(error_of(with(kAttitudeBase, "sign_mode = \"memoryless\"", "sign_fix = 1")), "controller.sign_fix",
               "must be true or false, got an integer");
  expect_error(error_of(with(kBase, "model = \"full\"", "model = \"ful\"")), "scenario.model",
               "did you mean \"full\"");
  expect_error(error_of(with(kBase, "x = 0.0", "x = \"zero\"")), "reference.position.x",
               "expected a number or a table");
}

// ===================================================== tests/RELIABILITY.md case 3 ==

TEST(ScenarioLoader, Case03NonFiniteAndNonPhysical) {
  const int mline = line_of(kBase, "mass = 0.5");
  expect_error(error_of(with(kBase, "mass = 0.5", "mass = nan")), "vehicle.mass", "finite", mline);
  expect_error(error_of(with(kBase, "mass = 0.5", "mass = -inf")), "vehicle.mass", "finite", mline);
  expect_error(error_of(with(kBase, "mass = 0.5", "mass = 0.0")), "vehicle.mass", "must be > 0, got 0", mline);
  expect_error(error_of(with(kBase, "mass = 0.5", "mass = -0.5")), "vehicle.mass", "must be > 0", mline);
  expect_error(error_of(with(kBase, "x = 0.0", "x = inf")), "reference.position.x", "finite");
  expect_error(error_of(with(kBase, "kx = [4.0, 4.0, 4.0]", "kx = [4.0, nan, 4.0]")), "controller.kx[1]", "finite");
  expect_error(error_of(with(kBase, "max_steps = 1000", "dt = -0.0")), "simulation.dt", "must be > 0, got -0");
  expect_error(error_of(with(kBase, "max_steps = 1000", "dt = 0.0")), "simulation.dt", "must be > 0");
  expect_error(error_of(with(kBase, "max_steps = 1000", "dt = 6.0")), "simulation.dt", "must be <= t_final");
  expect_error(error_of(with(kBase, "t_final = 5.0", "t_final = -0.0")), "simulation.t_final", "must be > 0");
  expect_error(error_of(with(kBase, "output_step = 0.01", "output_step = 6.0")), "simulation.output_step",
               "must be <= t_final");
  expect_error(error_of(with(kBase, "gravity = 9.81", "gravity = -9.81")), "vehicle.gravity", "must be >= 0");
  // Inertia: not symmetric, not positive definite, non-positive diagonal.
  const std::string jline = "inertia = [0.558e-2, 0.557e-2, 1.05e-2]";
  expect_error(error_of(with(kBase, jline, "inertia = [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]")), "vehicle.inertia",
               "must be symmetric", line_of(kBase, jline));
  expect_error(error_of(with(kBase, jline, "inertia = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]")), "vehicle.inertia",
               "positive definite");
  expect_error(error_of(with(kBase, jline, "inertia = [1, -1, 1]")), "vehicle.inertia[1]", "must be > 0");
  EXPECT_NO_THROW(qb::parse_scenario(with(kBase, jline, "inertia = [[2, 0.1, 0], [0.1, 2, 0], [0, 0, 3]]"), "t"));
  // Negative or zero gains.
  expect_error(error_of(with(kBase, "kR = 0.6", "kR = -0.6")), "controller.kR", "must be > 0, got -0.6",
               line_of(kBase, "kR = 0.6"));
  expect_error(error_of(with(kBase, "kv = [2.0, 2.0, 2.0]", "kv = [2.0, 0, 2.0]")), "controller.kv[1]",
               "must be > 0");
  // Tolerances.
  expect_error(error_of(with(kBase, "max_steps = 1000", "rtol = 0.0")), "simulation.rtol", "1e-15 <= rtol <= 1");
  expect_error(error_of(with(kBase, "max_steps = 1000", "rtol = -1e-8")), "simulation.rtol", "1e-15 <= rtol");
  expect_error(error_of(with(kBase, "max_steps = 1000", "rtol = 1e-16")), "simulation.rtol", "1e-15 <= rtol");
  expect_error(error_of(with(kBase, "max_steps = 1000", "atol = 0")), "simulation.atol", "0 < atol <= 1");
  expect_error(error_of(with(kBase, "max_steps = 1000", "max_wall_seconds = 0")), "simulation.max_wall_seconds",
               "must be > 0");
  // Windows and saturation.
  expect_error(error_of(with(kBase, "feedforward = \"exact\"",
                             "feedforward = \"exact\"\nattitude_override = { start = 3, end = 2 }")),
               "controller.attitude_override.end", "must be > start");
  expect_error(error_of(kBase + std::string("[cutoff]\nstart = -1\nend = 2\n")), "cutoff.start", "must be >= 0");
  expect_error(error_of(kBase + std::string("[cutoff]\nstart = 1\n")), "cutoff.end", "missing required key");
  expect_error(error_of(with(kBase, "[controller]", "[vehicle.saturation]\nthrust_min = 2\nthrust_max = 1\n\n[controller]")),
               "vehicle.saturation.thrust_max", "must be > thrust_min");
  expect_error(error_of(with(kBase, "[controller]", "[vehicle.saturation]\ntorque_max = [1, 0, 1]\n\n[controller]")),
               "vehicle.saturation.torque_max[1]", "must be > 0");
}

TEST(ScenarioLoader, ProfileTermsValidated) {
  auto z = [](const std::string& prof) { return with(kBase, "z = 1.0", "z = " + prof); };
  const qb::Scenario s = qb::parse_scenario(
      z("{ offset = 1, terms = [ { kind = \"sine\", amplitude = 1, omega = 2, phase = 0.5 }, "
        "{ kind = \"smoothstep\", start = 1, end = 2, amount = 3 } ] }"),
      "t");
  const auto& p = s.position_reference.axis[2];
  EXPECT_DOUBLE_EQ(p.offset, 1.0);
  ASSERT_EQ(p.terms.size(), 2u);
  EXPECT_DOUBLE_EQ(p.terms[0].phase, 0.5);
  EXPECT_DOUBLE_EQ(p.terms[1].end, 2.0);
  expect_error(error_of(z("{ terms = [ { kind = \"ramp\", start = 2, end = 1, amount = 1 } ] }")),
               "reference.position.z.terms[0].end", "must be > start");
  expect_error(error_of(z("{ terms = [ { kind = \"step\", start = -1, amount = 1 } ] }")),
               "reference.position.z.terms[0].start", "must be >= 0");
  expect_error(error_of(z("{ terms = [ { kind = \"step\", start = 1, amount = 1, end = 3 } ] }")),
               "reference.position.z.terms[0].end", "not a key of a \"step\" term");
  expect_error(error_of(z("{ terms = [ { kind = \"step\", start = 1 } ] }")),
               "reference.position.z.terms[0].amount", "missing required key");
  expect_error(error_of(z("{ terms = [ { kind = \"jump\", start = 1 } ] }")), "reference.position.z.terms[0].kind",
               "must be one of");
  expect_error(error_of(z("{ terms = [ { start = 1 } ] }")), "reference.position.z.terms[0].kind", "missing");
  expect_error(error_of(z("{ ofset = 1 }")), "reference.position.z.ofset", "did you mean \"offset\"");
}

TEST(ScenarioLoader, ModelAndControllerCrossChecks) {
  expect_error(error_of(with(kBase, "model = \"full\"", "model = \"attitude\"")), "controller.type",
               "needs scenario.model = \"full\"");
  expect_error(error_of(with(kAttitudeBase, "model = \"attitude\"", "model = \"full\"")), "controller.type",
               "needs scenario.model = \"attitude\"");
  // A GTC without attitude_override has no use for reference.attitude...
  expect_error(error_of(kBase + std::string("[reference.attitude]\nroll = 0\npitch = 0\nyaw = 0\n")),
               "reference.attitude", "without controller.attitude_override");
  // ...and with one it needs it.
  expect_error(error_of(with(kBase, "feedforward = \"exact\"",
                             "feedforward = \"exact\"\nattitude_override = { start = 1, end = 2 }")),
               "reference.attitude", "needed because controller.attitude_override is set");
  // The attitude model refuses position data.
  expect_error(error_of(with(kAttitudeBase, "angular_velocity", "position = [0, 0, 0]\nangular_velocity")),
               "initial.position", "not used when scenario.model = \"attitude\"");
  expect_error(error_of(kAttitudeBase + std::string("[reference.position]\nx = 0\ny = 0\nz = 0\n")),
               "reference.position", "not used when scenario.model = \"attitude\"");
  // hybrid_paper has no heading.
  const std::string hp =
      with(with(kBase, "type = \"gtc\"", "type = \"hybrid_paper\""), "kR = 0.6\nkOmega = 0.1\nfeedforward = \"exact\"",
           "kq = 0.025\nkOmega = 0.007\nsign_mode = \"memoryless\"");
  const std::string hp_ok = with(hp, "heading = 0.0\n", "") + "[reference.attitude]\nroll = 0\npitch = 0\nyaw = 0\n";
  EXPECT_NO_THROW(qb::parse_scenario(hp_ok, "t"));
  expect_error(error_of(hp + "[reference.attitude]\nroll = 0\npitch = 0\nyaw = 0\n"), "reference.position.heading",
               "not applicable to controller type \"hybrid_paper\"", line_of(hp, "heading = 0.0"));
}

// ===================================================== tests/RELIABILITY.md case 4 ==

TEST(ScenarioLoader, Case04OverflowingLiteralsGiveParseErrorWithPosition) {
  const std::string big = with(kBase, "mass = 0.5", "mass = 1e400");
  qb::ConfigError e = error_of(big);
  EXPECT_EQ(e.line(), line_of(big, "mass = 1e400"));
  EXPECT_GT(e.column(), 0);
  EXPECT_HAS(e.what(), "test.toml:" + std::to_string(e.line()) + ":" + std::to_string(e.column()) + ":");
  EXPECT_HAS(e.problem(), "1e400");
  const std::string digits = with(kBase, "max_steps = 1000", "max_steps = 12345678901234567890");
  e = error_of(digits);
  EXPECT_EQ(e.line(), line_of(digits, "max_steps = 1234"));
  EXPECT_HAS(e.problem(), "12345678901234567890");
  EXPECT_HAS(e.problem(), "64 bits");
}

// ===================================================== tests/RELIABILITY.md case 5 ==

TEST(ScenarioLoader, Case05DuplicateKey) {
  const std::string text = with(kBase, "mass = 0.5\n", "mass = 0.5\nmass = 0.6\n");
  const qb::ConfigError e = error_of(text);
  EXPECT_EQ(e.line(), line_of(text, "mass = 0.6"));
  EXPECT_HAS(e.problem(), "mass");
  EXPECT_HAS(e.problem(), "redefine");
  const qb::ConfigError t = error_of(kBase + std::string("[vehicle]\nmass = 1\n"));
  EXPECT_HAS(t.problem(), "vehicle");
}

// ===================================================== tests/RELIABILITY.md case 6 ==

TEST(ScenarioLoader, Case06DeepNestingIsACleanError) {
  const std::string ten_thousand = "a = " + std::string(10000, '[') + std::string(10000, ']') + "\n";
  qb::ConfigError e = error_of(ten_thousand);
  EXPECT_EQ(e.line(), 1);
  EXPECT_HAS(e.problem(), "nested deeper than 512");
  // Below the prescan cap, toml++'s own limit of 256 answers — also cleanly.
  const std::string three_hundred = "a = " + std::string(300, '[') + std::string(300, ']') + "\n";
  e = error_of(three_hundred);
  EXPECT_EQ(e.line(), 1);
  EXPECT_HAS(e.problem(), "exceeded maximum nested value depth of 256");
  // Inline tables too.
  std::string tables = "a = ";
  for (int i = 0; i < 10000; ++i) tables += "{b=";
  e = error_of(tables + "1" + std::string(10000, '}') + "\n");
  EXPECT_HAS(e.problem(), "nested");
  // 10,000 brackets at the start of a line are a (bad) table header.
  e = error_of(std::string(10000, '[') + "\n");
  EXPECT_EQ(e.line(), 1);
  EXPECT_HAS(e.problem(), "invalid table header");
}

// ===================================================== tests/RELIABILITY.md case 7 ==

TEST(ScenarioLoader, Case07HugeDottedKeyRefusedByCap) {
  std::string key = "a";
  for (int i = 1; i < 50000; ++i) key += ".a";
  const std::string text = "[scenario]\n" + key + " = 1\n";
  qb::ConfigError e = error_of(text);
  EXPECT_EQ(e.line(), 2);
  EXPECT_HAS(e.problem(), "more than 256 '.' on one line");
  // Also as a header, and through a file.
  e = load_error(write_file("dotted.toml", "[" + key + "]\n").string());
  EXPECT_EQ(e.line(), 1);
  EXPECT_HAS(e.problem(), "256");
  // Dotted parts piled up across lines inside nested arrays of inline tables
  // (each line under the per-line cap) are caught by the depth cap.
  std::string parts = "k";
  for (int i = 1; i < 250; ++i) parts += ".k";
  std::string deep = "a = [\n";
  for (int i = 0; i < 120; ++i) deep += "{" + parts + " = [\n";
  deep += "1\n";
  for (int i = 0; i < 120; ++i) deep += "]}\n";
  deep += "]\n";
  e = error_of(deep);
  EXPECT_HAS(e.problem(), "nested deeper than 512");
  EXPECT_GT(e.line(), 1);
  // And the size cap.
  const std::string huge = "# " + std::string((1u << 20), 'x') + "\n";
  e = error_of(huge);
  EXPECT_HAS(e.problem(), "larger than 1 MiB");
  e = load_error(write_file("huge.toml", huge).string());
  EXPECT_HAS(e.problem(), "larger than 1 MiB");
}

// ===================================================== tests/RELIABILITY.md case 8 ==

TEST(ScenarioLoader, Case08TomlppTrapsRefusedBeforeParsing) {
  // [@x] trips an assertion in toml++ 3.3 (parse_key) without NDEBUG.
  qb::ConfigError e = error_of("[scenario]\nname = \"x\"\n[@x]\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.column(), 2);
  EXPECT_HAS(e.problem(), "invalid table header");
  EXPECT_HAS(e.problem(), "'@'");
  EXPECT_HAS(error_of("[[ =]]\n").problem(), "invalid table header");
  EXPECT_HAS(error_of("[\n").problem(), "invalid table header");
  // EF BB BE at the start: UB in toml++ 3.3 under UBSan.
  e = error_of("\xEF\xBB\xBE[scenario]\n");
  EXPECT_EQ(e.line(), 1);
  EXPECT_HAS(e.problem(), "malformed byte-order mark");
  EXPECT_HAS(error_of("\xEF\xBB").problem(), "malformed byte-order mark");
  // The same code point (and others in U+00A1..U+0499, U+FB26..U+FEFE)
  // anywhere outside a string reaches the same UB.
  e = error_of("[scenario]\nname = \"x\" \xEF\xBB\xBE\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_HAS(e.problem(), "non-ASCII character outside a string or comment");
  EXPECT_HAS(error_of("\xCF\x80 = 3.14\n").problem(), "non-ASCII");
  EXPECT_HAS(error_of("[a]\xCF\x80\n").problem(), "non-ASCII");
  EXPECT_HAS(error_of("a = \"\"\"\\\n  \xC3\xA9\"\"\"\n").problem(), "after a backslash");
  // '}' where an array element is expected: assertion in parse_value.
  e = error_of("[scenario]\na = [1, }]\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_HAS(e.problem(), "mismatched '}'");
  EXPECT_HAS(error_of("a = { b = [ } \n").problem(), "mismatched '}'");
  // Date-times are not scenario values; two of their shapes assert in toml++.
  EXPECT_HAS(error_of("a = 1979-05-27T:\n").problem(), "dates and times");
  EXPECT_HAS(error_of("a = 1979-05-27 5\n").problem(), "malformed value");
  EXPECT_HAS(error_of("a = 07:32:00\n").problem(), "dates and times");
  // Non-ASCII inside strings and comments is fine.
  const std::string ok = with(kBase, "description = \"a minimal", "# ψ, Ω, π\ndescription = \"ψ Ω π — a minimal");
  EXPECT_NO_THROW(qb::parse_scenario(ok, "t"));
}

// ===================================================== tests/RELIABILITY.md case 9 ==

TEST(ScenarioLoader, Case09UnreadableOrNonTextFiles) {
  EXPECT_HAS(error_of("").problem(), "file is empty");
  EXPECT_HAS(load_error(write_file("empty.toml", "").string()).what(), "empty.toml: file is empty");
  const std::string missing = (scratch_dir() / "no_such_file.toml").string();
  qb::ConfigError e = load_error(missing);
  EXPECT_EQ(e.file(), missing);
  EXPECT_HAS(e.what(), "no_such_file.toml: cannot open: no such file");
  e = load_error(scratch_dir().string());
  EXPECT_HAS(e.problem(), "is a directory");
  const fs::path fifo = scratch_dir() / "fifo.toml";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_HAS(load_error(fifo.string()).problem(), "not a regular file");  // and does not block
  EXPECT_HAS(load_error("").problem(), "empty path");
  // Invalid UTF-8 (in a comment, in a string, a truncated sequence).
  e = error_of("[scenario]\n# bad \xFF byte\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_HAS(e.problem(), "invalid UTF-8");
  EXPECT_HAS(error_of("a = \"\xC3\x28\"\n").problem(), "invalid UTF-8");
  EXPECT_HAS(error_of("a = \"\xED\xA0\x80\"\n").problem(), "invalid UTF-8");  // a surrogate
  EXPECT_HAS(error_of("# \xE2\x82").problem(), "invalid UTF-8");
  // A NUL byte.
  e = load_error(write_file("nul.toml", std::string("[scenario]\nname = \"a\0b\"\n", 22)).string());
  EXPECT_EQ(e.line(), 2);
  EXPECT_HAS(e.problem(), "NUL byte");
}

TEST(ScenarioLoader, BomAndCrlfParse) {
  const qb::Scenario bom = qb::load_scenario(write_file("bom.toml", "\xEF\xBB\xBF" + std::string(kBase)).string());
  EXPECT_EQ(bom.name, "base");
  std::string crlf;
  for (char c : std::string(kBase)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  const qb::Scenario c = qb::load_scenario(write_file("crlf.toml", crlf).string());
  EXPECT_EQ(c.name, "base");
  EXPECT_DOUBLE_EQ(c.vehicle.mass, 0.5);
  const qb::Scenario both = qb::parse_scenario("\xEF\xBB\xBF" + crlf, "both.toml");
  EXPECT_EQ(both.controller.kx, qb::Vec3(4, 4, 4));
  // Line numbers stay right after a BOM and with CRLF.
  const qb::ConfigError e = error_of("\xEF\xBB\xBF" + with(crlf, "mass = 0.5", "mass = -1"));
  EXPECT_EQ(e.line(), line_of(kBase, "mass = 0.5"));
}

// ===================================================== tests/RELIABILITY.md case 10 ==

TEST(ScenarioLoader, Case10UnknownKeysRefused) {
  const std::string text = with(kBase, "kR = 0.6", "k_R = 0.6");
  qb::ConfigError e = error_of(text);
  expect_error(e, "controller.k_R", "unknown key", line_of(text, "k_R"));
  EXPECT_HAS(e.problem(), "did you mean \"kR\"");
  EXPECT_HAS(e.what(), "test.toml:" + std::to_string(line_of(text, "k_R")) + ":1: controller.k_R: unknown key");
  expect_error(error_of(with(kBase, "[simulation]", "[simulaton]")), "simulaton", "did you mean \"simulation\"");
  expect_error(error_of(with(kBase, "max_steps = 1000", "max_steps = 1000\nfoo = 1")), "simulation.foo",
               "unknown key (allowed here:");
  expect_error(error_of(with(kBase, "gravity = 9.81", "gravity = 9.81\nGravity = 9.81")), "vehicle.Gravity",
               "unknown key");
  expect_error(error_of(with(kBase, "gravity = 9.81", "gravity = 9.81\n\"a\\nb\" = 1")), "vehicle.a\\x0Ab",
               "unknown key");
  expect_error(error_of(with(kBase, "attitude = { euler_deg", "attitude = { euler = [0, 0, 0], euler_deg")),
               "initial.attitude.euler", "did you mean \"euler_deg\"");
  // Keys of another controller type are "not applicable", naming the type.
  e = error_of(with(kBase, "kR = 0.6", "kR = 0.6\nkq = 0.025"));
  expect_error(e, "controller.kq", "not applicable to controller type \"gtc\"", line_of(kBase, "kR = 0.6") + 1);
  expect_error(error_of(with(kAttitudeBase, "sign_mode = \"memoryless\"", "sign_mode = \"memoryless\"\nomega_feedforward = true")),
               "controller.omega_feedforward", "not applicable to controller type \"qoatc\"");
}

// ===================================================== tests/RELIABILITY.md case 22 ==

TEST(ScenarioLoader, Case22NonUnitQuaternionAndReflectionRefused) {
  const std::string line = "attitude = { euler_deg = [0.0, 0.0, 0.0] }";
  const int l = line_of(kBase, line);
  qb::ConfigError e = error_of(with(kBase, line, "attitude = { quaternion = [1.0, 0.0, 0.0, 0.1] }"));
  expect_error(e, "initial.attitude.quaternion", "must be a unit quaternion", l);
  EXPECT_HAS(e.problem(), "not renormalised silently");
  expect_error(error_of(with(kBase, line, "attitude = { quaternion = [0.0, 0.0, 0.0, 0.0] }")),
               "initial.attitude.quaternion", "unit quaternion");
  expect_error(error_of(with(kBase, line, "attitude = { quaternion = [1.0, 0.0, 0.0] }")),
               "initial.attitude.quaternion", "4 numbers");
  // Within 1e-9 of unit: accepted.
  EXPECT_NO_THROW(qb::parse_scenario(with(kBase, line, "attitude = { quaternion = [1.0000000001, 0, 0, 0] }"), "t"));
  e = error_of(with(kBase, line, "attitude = { matrix = [[1, 0, 0], [0, 1, 0], [0, 0, -1]] }"));
  expect_error(e, "initial.attitude.matrix", "is a reflection (det = -1)", l);
  expect_error(error_of(with(kBase, line, "attitude = { matrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1.001]] }")),
               "initial.attitude.matrix", "must be orthonormal");
  expect_error(error_of(with(kBase, line, "attitude = { matrix = [[1, 0, 0], [0, 1, 0]] }")),
               "initial.attitude.matrix", "3x3");
}

// ============================================================ overrides ==

TEST(ScenarioLoader, OverridesChangeValues) {
  const std::string path = scenario_path("helix");
  const qb::Scenario s = qb::load_scenario(
      path, {"vehicle.mass=0.6", "simulation.integrator=\"rk4\"", "controller.kx=[5,5,5]", "simulation.dt = 0.002",
             "simulation.max_steps=42", "cutoff={start=1,end=2}"});
  EXPECT_DOUBLE_EQ(s.vehicle.mass, 0.6);
  EXPECT_EQ(s.simulation.integrator, "rk4");
  EXPECT_EQ(s.controller.kx, qb::Vec3(5, 5, 5));
  EXPECT_DOUBLE_EQ(s.simulation.dt, 0.002);
  EXPECT_EQ(s.simulation.max_steps, 42);
  ASSERT_TRUE(s.thrust_cutoff);
  EXPECT_DOUBLE_EQ(s.thrust_cutoff->end, 2.0);
  // Later overrides win; missing intermediate tables are created.
  const qb::Scenario t = qb::parse_scenario(kBase, "b.toml",
                                            {"vehicle.mass=0.7", "vehicle.mass=0.8", "vehicle.saturation.thrust_min=0"});
  EXPECT_DOUBLE_EQ(t.vehicle.mass, 0.8);
  ASSERT_TRUE(t.vehicle.saturation.thrust_min);
  EXPECT_EQ(*t.vehicle.saturation.thrust_min, 0.0);
}

TEST(ScenarioLoader, OverrideUnknownKeyRefused) {
  const std::string path = scenario_path("helix");
  qb::ConfigError e = load_error(path, {"controller.k_R=1"});
  EXPECT_EQ(e.file(), path);
  EXPECT_HAS(e.key(), "controller.k_R (from --set)");
  EXPECT_HAS(e.problem(), "unknown key");
  EXPECT_HAS(e.problem(), "did you mean \"kR\"");
  EXPECT_HAS(e.what(), path + ": controller.k_R (from --set): unknown key");
  e = error_of(kBase, {"simulation.foo.bar=1"});
  EXPECT_HAS(e.key(), "simulation.foo (from --set)");
  EXPECT_HAS(e.problem(), "unknown key");
  // A table created by --set and left incomplete.
  e = error_of(kBase, {"cutoff.start=1"});
  EXPECT_HAS(e.key(), "cutoff.end (from --set)");
  EXPECT_HAS(e.problem(), "missing required key");
}

TEST(ScenarioLoader, OverrideBadValueRefusedNamingKey) {
  const std::string path = scenario_path("helix");
  qb::ConfigError e = load_error(path, {"vehicle.mass=-1"});
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.line(), 0);
  EXPECT_HAS(e.what(), path + ": vehicle.mass (from --set): must be > 0, got -1");
  e = load_error(path, {"simulation.max_steps=10.5"});
  EXPECT_HAS(e.key(), "simulation.max_steps (from --set)");
  EXPECT_HAS(e.problem(), "must be an integer");
  e = load_error(path, {"vehicle.mass=abc"});
  EXPECT_HAS(e.key(), "vehicle.mass (from --set)");
  EXPECT_HAS(e.problem(), "cannot parse value \"abc\"");
  EXPECT_HAS(e.problem(), "a string needs quotes");
  e = load_error(path, {"vehicle.mass=1e400"});
  EXPECT_HAS(e.key(), "vehicle.mass (from --set)");
  EXPECT_HAS(e.problem(), "1e400");
  e = load_error(path, {"vehicle.mass=nan"});
  EXPECT_HAS(e.problem(), "finite");
  e = load_error(path, {"vehicle.mass=1\nvehicle.gravity=0"});
  EXPECT_HAS(e.problem(), "not a single TOML value");
  e = load_error(path, {"vehicle.mass.x=1"});
  EXPECT_HAS(e.problem(), "vehicle.mass: it is a float, not a table");
  // Malformed overrides name --set.
  e = load_error(path, {"vehicle.mass"});
  EXPECT_EQ(e.key(), "--set");
  EXPECT_HAS(e.problem(), "expected \"dotted.key=value\"");
  e = load_error(path, {"vehicle..mass=1"});
  EXPECT_EQ(e.key(), "--set");
  EXPECT_HAS(e.problem(), "invalid key");
  e = load_error(path, {"=1"});
  EXPECT_EQ(e.key(), "--set");
  e = load_error(path, {"vehicle.mass="});
  EXPECT_HAS(e.problem(), "empty value");
  e = load_error(path, {"a=[@x]"});
  EXPECT_HAS(e.key(), "a (from --set)");
}

TEST(ScenarioLoader, MessageFormat) {
  const qb::ConfigError full("f.toml", 3, 7, "a.b", "bad");
  EXPECT_STREQ(full.what(), "f.toml:3:7: a.b: bad");
  EXPECT_STREQ(qb::ConfigError("f.toml", 0, 0, "a.b", "bad").what(), "f.toml: a.b: bad");
  EXPECT_STREQ(qb::ConfigError("f.toml", 3, 7, "", "bad").what(), "f.toml:3:7: bad");
  EXPECT_STREQ(qb::ConfigError("", 0, 0, "", "bad").what(), "bad");
  EXPECT_EQ(full.file(), "f.toml");
  EXPECT_EQ(full.column(), 7);
}

// ===================================================== docs/model.md §10 sign rule ==

TEST(ScenarioLoader, SignModeAndItsOldSpelling) {
  const std::string memo = "sign_mode = \"memoryless\"";
  auto mode_of = [](const std::string& text, const std::vector<std::string>& set = {}) {
    return qb::parse_scenario(text, "t", set).controller.sign_mode;
  };
  EXPECT_EQ(mode_of(kAttitudeBase), qb::SignMode::memoryless);
  EXPECT_EQ(mode_of(with(kAttitudeBase, memo, "sign_mode = \"none\"")), qb::SignMode::none);
  const qb::Scenario h = qb::parse_scenario(with(kAttitudeBase, memo, "sign_mode = \"hysteresis\"\nhysteresis = 0.4"), "t");
  EXPECT_EQ(h.controller.sign_mode, qb::SignMode::hysteresis);
  EXPECT_DOUBLE_EQ(h.controller.hysteresis, 0.4);
  // The old key: true = memoryless, false = none.
  EXPECT_EQ(mode_of(with(kAttitudeBase, memo, "sign_fix = true")), qb::SignMode::memoryless);
  EXPECT_EQ(mode_of(with(kAttitudeBase, memo, "sign_fix = false")), qb::SignMode::none);
  // A --set of either spelling replaces the other one in the file.
  EXPECT_EQ(mode_of(kAttitudeBase, {"controller.sign_fix=false"}), qb::SignMode::none);
  EXPECT_EQ(mode_of(with(kAttitudeBase, memo, "sign_fix = false"), {"controller.sign_mode=\"memoryless\""}),
            qb::SignMode::memoryless);
  // δ may stay in the file when --set picks another rule (one file, three rules).
  EXPECT_EQ(mode_of(with(kAttitudeBase, memo, "sign_mode = \"hysteresis\"\nhysteresis = 0.4"),
                    {"controller.sign_mode=\"memoryless\""}),
            qb::SignMode::memoryless);
  // Refusals, naming the key and line.
  expect_error(error_of(with(kAttitudeBase, memo, memo + "\nsign_fix = true")), "controller.sign_fix",
               "give sign_mode or its old spelling sign_fix, not both", line_of(kAttitudeBase, memo) + 1);
  expect_error(error_of(kAttitudeBase, {"controller.sign_fix=true", "controller.sign_mode=\"none\""}),
               "controller.sign_fix", "not both");
  expect_error(error_of(with(kAttitudeBase, memo, "")), "controller.sign_mode", "missing required key");
  expect_error(error_of(with(kAttitudeBase, memo, "sign_mode = \"hysterisis\"")), "controller.sign_mode",
               "did you mean \"hysteresis\"");
  expect_error(error_of(with(kAttitudeBase, memo, "sign_mode = \"hysteresis\"")), "controller.hysteresis",
               "missing required key");
  for (const char* bad : {"0.0", "1.0", "-0.2", "1.5"})
    expect_error(error_of(with(kAttitudeBase, memo, std::string("sign_mode = \"hysteresis\"\nhysteresis = ") + bad)),
                 "controller.hysteresis", "must satisfy 0 < delta < 1");
  // GTC has no sign rule.
  expect_error(error_of(with(kBase, "kR = 0.6", "kR = 0.6\nsign_mode = \"none\"")), "controller.sign_mode",
               "not applicable to controller type \"gtc\"");
}

TEST(ScenarioLoader, SensorTable) {
  const qb::Scenario s =
      qb::parse_scenario(kAttitudeBase, "t", {"sensor={attitude_noise_deg=5.0,sample_rate=100.0,seed=3}"});
  ASSERT_TRUE(s.sensor.has_value());
  EXPECT_DOUBLE_EQ(s.sensor->attitude_noise_deg, 5.0);
  EXPECT_DOUBLE_EQ(s.sensor->sample_rate, 100.0);
  EXPECT_EQ(s.sensor->seed, 3u);
  EXPECT_FALSE(qb::parse_scenario(kAttitudeBase, "t").sensor.has_value());
  expect_error(error_of(kAttitudeBase, {"sensor={attitude_noise_deg=5.0,sample_rate=100.0}"}), "sensor.seed",
               "missing required key");
  expect_error(error_of(kAttitudeBase, {"sensor={attitude_noise_deg=-1.0,sample_rate=100.0,seed=1}"}),
               "sensor.attitude_noise_deg", "must be >= 0");
  expect_error(error_of(kAttitudeBase, {"sensor={attitude_noise_deg=1.0,sample_rate=0.0,seed=1}"}),
               "sensor.sample_rate", "must be > 0");
  expect_error(error_of(kAttitudeBase, {"sensor={attitude_noise_deg=1.0,sample_rate=1e9,seed=1}"}),
               "sensor.sample_rate", "more than 1e5 samples");
  expect_error(error_of(kAttitudeBase, {"sensor={attitude_noise_deg=1.0,sample_rate=10.0,seed=-1}"}), "sensor.seed",
               "must be >= 0");
  expect_error(error_of(kAttitudeBase, {"sensor={attitude_noise_deg=1.0,sample_rate=10.0,seed=1,bias=2}"}),
               "sensor.bias", "unknown key");
}

TEST(ScenarioLoader, QuaternionFormKeepsItsSign) {
  const qb::Scenario a = qb::parse_scenario(kAttitudeBase, "t", {"initial.attitude={quaternion=[0,1,0,0]}"});
  const qb::Scenario b = qb::parse_scenario(kAttitudeBase, "t", {"initial.attitude={quaternion=[0,-1,0,0]}"});
  ASSERT_TRUE(a.initial.attitude_quaternion && b.initial.attitude_quaternion);
  EXPECT_EQ(a.initial.attitude, b.initial.attitude);
  EXPECT_EQ((*a.initial.attitude_quaternion)[1], 1.0);
  EXPECT_EQ((*b.initial.attitude_quaternion)[1], -1.0);
  // The axis/angle form carries q = (cos θ/2, sin θ/2 n) too: 270° about x
  // is the rotation of −90° with the quaternion's sign opposite (docs/model.md §10's
  // lift starts at η < 0).
  const qb::Scenario c = qb::parse_scenario(kAttitudeBase, "t", {"initial.attitude={axis=[1,0,0],angle_deg=270}"});
  const qb::Scenario d = qb::parse_scenario(kAttitudeBase, "t", {"initial.attitude={axis=[1,0,0],angle_deg=-90}"});
  ASSERT_TRUE(c.initial.attitude_quaternion && d.initial.attitude_quaternion);
  EXPECT_LT(((c.initial.attitude - d.initial.attitude).cwiseAbs().maxCoeff()), 1e-15);
  EXPECT_NEAR((*c.initial.attitude_quaternion)[0], std::cos(0.75 * M_PI), 1e-15);
  EXPECT_NEAR((*d.initial.attitude_quaternion)[0], std::cos(0.25 * M_PI), 1e-15);
  EXPECT_LT((*c.initial.attitude_quaternion)[0], 0.0);
  // The matrix form has no sign of its own.
  EXPECT_FALSE(qb::parse_scenario(kAttitudeBase, "t", {"initial.attitude={matrix=[[1,0,0],[0,1,0],[0,0,1]]}"})
                   .initial.attitude_quaternion.has_value());
}

// ------------------------------------------------ drag and wind (docs/model.md §17)

TEST(ScenarioLoader, DragAndEnvironmentAreRead) {
  const std::string text = std::string(kBase) +
                           "\n[environment]\nwind = [1.0, -2.0, 0.5]\n"
                           "gust = { amplitude = [[0.5, 0.2], [], [0.1]], frequency_hz = [[0.5, 2.0], [], [1.0]], "
                           "phase = [[0.0, 1.5], [], [-0.3]] }\n";
  const qb::Scenario s = qb::parse_scenario(with(text, "inertia = [0.558e-2, 0.557e-2, 1.05e-2]",
                                                 "inertia = [0.558e-2, 0.557e-2, 1.05e-2]\ndrag = [0.2, 0.25, 0.4]"),
                                            "t");
  ASSERT_TRUE(s.vehicle.drag.has_value());
  EXPECT_EQ(*s.vehicle.drag, Eigen::Vector3d(0.2, 0.25, 0.4));
  ASSERT_TRUE(s.environment.has_value());
  EXPECT_EQ(s.environment->wind, Eigen::Vector3d(1.0, -2.0, 0.5));
  ASSERT_EQ(s.environment->gust[0].size(), 2u);
  EXPECT_TRUE(s.environment->gust[1].empty());
  ASSERT_EQ(s.environment->gust[2].size(), 1u);
  EXPECT_EQ(s.environment->gust[0][1].amplitude, 0.2);
  EXPECT_EQ(s.environment->gust[0][1].frequency_hz, 2.0);
  EXPECT_EQ(s.environment->gust[0][1].phase, 1.5);
  EXPECT_EQ(s.environment->gust[2][0].phase, -0.3);
  // Without the keys: no drag, still air.
  const qb::Scenario plain = qb::parse_scenario(kBase, "t");
  EXPECT_FALSE(plain.vehicle.drag.has_value());
  EXPECT_FALSE(plain.environment.has_value());
  // phase is optional (every φ = 0); wind is optional (0); drag alone is fine.
  const qb::Scenario p = qb::parse_scenario(
      kBase, "t", {"vehicle.drag=[0.1, 0.1, 0.2]", "environment.gust={amplitude=[[1.0],[],[]], frequency_hz=[[3.0],[],[]]}"});
  ASSERT_TRUE(p.environment.has_value());
  EXPECT_EQ(p.environment->wind, Eigen::Vector3d::Zero());
  ASSERT_EQ(p.environment->gust[0].size(), 1u);
  EXPECT_EQ(p.environment->gust[0][0].phase, 0.0);
  EXPECT_TRUE(qb::parse_scenario(kBase, "t", {"vehicle.drag=[0, 0, 0]"}).vehicle.drag.has_value());
}

// Every refusal of vehicle.drag and [environment], each naming its key (and
// its line, where the file has one).
TEST(ScenarioLoader, DragAndEnvironmentRefusals) {
  const std::string drag = "vehicle.drag=[0.2, 0.2, 0.4]";
  expect_error(error_of(kBase, {"vehicle.drag=[-0.1, 0.2, 0.4]"}), "vehicle.drag", "must be >= 0");
  expect_error(error_of(kBase, {"vehicle.drag=[0.1, 0.2]"}), "vehicle.drag", "3");
  expect_error(error_of(kBase, {"vehicle.drag=[0.1, nan, 0.2]"}), "vehicle.drag", "finite");
  expect_error(error_of(kBase, {"vehicle.drag=0.2"}), "vehicle.drag", "");
  expect_error(error_of(kAttitudeBase, {"vehicle.drag=[0.1, 0.1, 0.1]"}), "vehicle.drag",
               "not used when scenario.model = \"attitude\"");
  // [environment] without drag, in an attitude scenario, unknown keys.
  const std::string env = std::string(kBase) + "\n[environment]\nwind = [1.0, 0.0, 0.0]\n";
  expect_error(error_of(env), "environment", "through vehicle.drag only", line_of(env, "[environment]"));
  expect_error(error_of(kAttitudeBase, {"vehicle.drag=[0.1, 0.1, 0.1]", "environment.wind=[1, 0, 0]"}),
               "vehicle.drag", "not used when scenario.model = \"attitude\"");
  expect_error(error_of(kAttitudeBase, {"environment.wind=[1, 0, 0]"}), "environment",
               "not used when scenario.model = \"attitude\"");
  expect_error(error_of(kBase, {drag, "environment.breeze=[1, 0, 0]"}), "environment.breeze", "unknown key");
  expect_error(error_of(kBase, {drag, "environment.wind=[1, inf, 0]"}), "environment.wind", "finite");
  expect_error(error_of(kBase, {drag, "environment.wind=[1, 0]"}), "environment.wind", "3");
  expect_error(error_of(kBase, {drag, "environment.wind=\"west\""}), "environment.wind", "");
  // The gust: shape, lengths, values.
  auto gust = [&](const std::string& g) { return error_of(kBase, {drag, "environment.gust=" + g}); };
  expect_error(gust("1.0"), "environment.gust", "expected a table");
  expect_error(gust("{frequency_hz=[[1.0],[],[]]}"), "environment.gust.amplitude", "missing required key");
  expect_error(gust("{amplitude=[[1.0],[],[]]}"), "environment.gust.frequency_hz", "missing required key");
  expect_error(gust("{amplitude=[[1.0],[],[]], frequency_hz=[[1.0],[],[]], period=[1]}"), "environment.gust.period",
               "unknown key");
  expect_error(gust("{amplitude=[[1.0],[]], frequency_hz=[[1.0],[],[]]}"), "environment.gust.amplitude",
               "3 arrays");
  expect_error(gust("{amplitude=[1.0, 0.0, 0.0], frequency_hz=[[1.0],[],[]]}"), "environment.gust.amplitude[0]",
               "expected an array of numbers");
  expect_error(gust("{amplitude=[[\"a\"],[],[]], frequency_hz=[[1.0],[],[]]}"), "environment.gust.amplitude[0][0]",
               "");
  expect_error(gust("{amplitude=[[nan],[],[]], frequency_hz=[[1.0],[],[]]}"), "environment.gust.amplitude[0][0]",
               "finite");
  expect_error(gust("{amplitude=[[1.0],[],[]], frequency_hz=[[1.0, 2.0],[],[]]}"),
               "environment.gust.frequency_hz[0]", "has 2 terms, but environment.gust.amplitude[0] has 1");
  expect_error(gust("{amplitude=[[1.0],[],[]], frequency_hz=[[1.0],[],[]], phase=[[0.0],[1.0],[]]}"),
               "environment.gust.phase[1]", "has 1 terms, but environment.gust.amplitude[1] has 0");
  expect_error(gust("{amplitude=[[1.0],[],[]], frequency_hz=[[0.0],[],[]]}"), "environment.gust.frequency_hz[0][0]",
               "must be > 0");
  expect_error(gust("{amplitude=[[1.0],[],[]], frequency_hz=[[-1.0],[],[]]}"), "environment.gust.frequency_hz[0][0]",
               "must be > 0");
  expect_error(gust("{amplitude=[[1.0],[],[]], frequency_hz=[[1.0],[],[]], phase=[[inf],[],[]]}"),
               "environment.gust.phase[0][0]", "finite");
  std::string many = "[";
  for (int j = 0; j < 65; ++j) many += (j ? ", " : "") + std::string("1.0");
  many += "]";
  expect_error(gust("{amplitude=[" + many + ",[],[]], frequency_hz=[" + many + ",[],[]]}"),
               "environment.gust.amplitude[0]", "more than 64");
  // In a file: the line of the offending key.
  const std::string file = with(std::string(kBase) + "\n[environment]\nwind = [1.0, 0.0, 0.0]\n"
                                "gust = { amplitude = [[1.0], [], []], frequency_hz = [[-2.0], [], []] }\n",
                                "inertia = [0.558e-2, 0.557e-2, 1.05e-2]",
                                "inertia = [0.558e-2, 0.557e-2, 1.05e-2]\ndrag = [0.2, 0.2, 0.4]");
  expect_error(error_of(file), "environment.gust.frequency_hz[0][0]", "must be > 0", line_of(file, "gust = "));
  const std::string bad_drag = with(kBase, "inertia = [0.558e-2, 0.557e-2, 1.05e-2]",
                                    "inertia = [0.558e-2, 0.557e-2, 1.05e-2]\ndrag = [0.2, -1.0, 0.4]");
  expect_error(error_of(bad_drag), "vehicle.drag", "must be >= 0", line_of(bad_drag, "drag = "));
}

// ------------------------------------------ sampled control (docs/model.md §16)

TEST(ScenarioLoader, ControlRate) {
  EXPECT_FALSE(qb::parse_scenario(kBase, "t").controller.rate.has_value());
  const qb::Scenario s = qb::parse_scenario(with(kBase, "kR = 0.6", "kR = 0.6\nrate = 250.0"), "t");
  ASSERT_TRUE(s.controller.rate.has_value());
  EXPECT_EQ(*s.controller.rate, 250.0);
  // Every law has it (attitude-only QOATC too).
  EXPECT_EQ(*qb::parse_scenario(kAttitudeBase, "t", {"controller.rate=100"}).controller.rate, 100.0);
  expect_error(error_of(kBase, {"controller.rate=0"}), "controller.rate", "must be > 0");
  expect_error(error_of(kBase, {"controller.rate=-10"}), "controller.rate", "must be > 0");
  expect_error(error_of(kBase, {"controller.rate=nan"}), "controller.rate", "finite");
  expect_error(error_of(kBase, {"controller.rate=inf"}), "controller.rate", "finite");
  expect_error(error_of(kBase, {"controller.rate=\"fast\""}), "controller.rate", "");
  // t_final = 5 s: 1e6 samples at most.
  expect_error(error_of(kBase, {"controller.rate=200001"}), "controller.rate", "more than 1e6 samples");
  EXPECT_NO_THROW(qb::parse_scenario(kBase, "t", {"controller.rate=200000"}));
  expect_error(error_of(kBase, {"controller.rate=1000", "simulation.t_final=1e4"}), "controller.rate",
               "more than 1e6 samples");
  // The held output lives in the mode: naive switching refused.
  expect_error(error_of(kBase, {"controller.rate=100", "simulation.events=\"naive\""}), "simulation.events",
               "cannot run with controller.rate");
  const std::string file = with(with(kBase, "kR = 0.6", "kR = 0.6\nrate = 1e9"), "max_steps = 1000",
                                "max_steps = 1000");
  expect_error(error_of(file), "controller.rate", "more than 1e6 samples", line_of(file, "rate = 1e9"));
  const std::string naive = with(with(kBase, "kR = 0.6", "kR = 0.6\nrate = 100.0"), "max_steps = 1000",
                                 "max_steps = 1000\nevents = \"naive\"");
  expect_error(error_of(naive), "simulation.events", "cannot run with controller.rate",
               line_of(naive, "events = \"naive\""));
  // With [vehicle.rotors] the held output is the rotor commands (docs/model.md §16): accepted.
  const qb::Scenario rotors =
      qb::load_scenario(std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/crazyflie_flip.toml", {"controller.rate=200"});
  ASSERT_TRUE(rotors.vehicle.rotors.has_value());
  EXPECT_EQ(*rotors.controller.rate, 200.0);
}

}  // namespace test_scenario_loader
