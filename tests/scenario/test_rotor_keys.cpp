// [vehicle.rotors] and vehicle_file (docs/model.md §15, scenarios/SCHEMA.md):
// the keys load into RotorSpec with their defaults, every bad value is
// refused at its file, line and key, and a vehicle file's keys fill a
// scenario's [vehicle] without overriding the scenario's own.
#include "scenario/loader.hpp"

#include "../scenario_text.hpp"
#include "../test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace quadbench::test_rotor_keys {
namespace {

namespace fs = std::filesystem;
using testing::line_of;
using testing::with;

// The loader tests' base scenario with the Hummingbird's inertia and
// rotors (tests/scenario_text.hpp).
const std::string kBase = [] {
  testing::HoverScenarioText t;
  t.name = "rotors";
  t.description = "a minimal GTC scenario with rotors";
  t.inertia = "[3.65e-3, 3.68e-3, 7.03e-3]";
  t.rotors = "arm_length = 0.17\nthrust_coefficient = 5.57e-6\ntorque_coefficient = 1.36e-7\nspeed_max = 1500.0\n";
  t.simulation = "t_final = 1.0\noutput_step = 0.01\n";
  return t.text();
}();

ConfigError error_of(const std::string& text, const std::string& name = "r.toml") {
  try {
    parse_scenario(text, name);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError";
  return ConfigError(name, 0, 0, "", "no error");
}

void expect_refused(const std::string& text, const std::string& key, const std::string& problem, int line) {
  const ConfigError e = error_of(text);
  EXPECT_EQ(e.file(), "r.toml");
  EXPECT_EQ(e.key(), key) << e.what();
  EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), line) << e.what();
}

TEST(RotorKeys, LoadWithTheirDefaults) {
  const Scenario s = parse_scenario(kBase, "r.toml");
  ASSERT_TRUE(s.vehicle.rotors);
  const RotorSpec& r = *s.vehicle.rotors;
  EXPECT_EQ(r.configuration, RotorConfiguration::x);
  EXPECT_EQ(r.spin, (std::array<int, 4>{1, -1, 1, -1}));
  EXPECT_EQ(r.mixer, MixerKind::clip);
  EXPECT_EQ(r.speed_min, 0.0);
  EXPECT_EQ(r.speed_max, 1500.0);
  EXPECT_EQ(r.arm_length, 0.17);
  EXPECT_EQ(r.time_constant, 0.0);
  const Scenario p = parse_scenario(with(kBase, "speed_max = 1500.0",
                                          "speed_max = 1500.0\nspeed_min = 10.0\nconfiguration = \"plus\"\n"
                                          "mixer = \"prioritized\"\nspin = [-1, 1, -1, 1]"),
                                     "r.toml");
  EXPECT_EQ(p.vehicle.rotors->configuration, RotorConfiguration::plus);
  EXPECT_EQ(p.vehicle.rotors->mixer, MixerKind::prioritized);
  EXPECT_EQ(p.vehicle.rotors->spin, (std::array<int, 4>{-1, 1, -1, 1}));
  EXPECT_EQ(p.vehicle.rotors->speed_min, 10.0);
  // Without the table: no rotors (the plant of docs/model.md §2).
  std::string plain = kBase;
  plain.erase(plain.find("[vehicle.rotors]"), plain.find("[controller]") - plain.find("[vehicle.rotors]"));
  EXPECT_FALSE(parse_scenario(plain, "r.toml").vehicle.rotors);
}

TEST(RotorKeys, RefusesMissingMistypedOutOfRangeAndUnknownChoices) {
  const std::string missing = with(kBase, "arm_length = 0.17\n", "");
  expect_refused(missing, "vehicle.rotors.arm_length", "missing required key", line_of(missing, "[vehicle.rotors]"));
  const std::string typed = with(kBase, "arm_length = 0.17", "arm_length = \"long\"");
  expect_refused(typed, "vehicle.rotors.arm_length", "expected a number", line_of(typed, "arm_length"));
  const std::string negative = with(kBase, "thrust_coefficient = 5.57e-6", "thrust_coefficient = -1.0");
  expect_refused(negative, "vehicle.rotors.thrust_coefficient", "must be > 0", line_of(negative, "thrust_coefficient"));
  const std::string below = with(kBase, "speed_max = 1500.0", "speed_min = 2000.0\nspeed_max = 1500.0");
  expect_refused(below, "vehicle.rotors.speed_max", "speed_min", line_of(below, "speed_max"));
  const std::string mixer = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nmixer = \"clamp\"");
  expect_refused(mixer, "vehicle.rotors.mixer", "must be one of", line_of(mixer, "mixer"));
  const std::string layout = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nconfiguration = \"h\"");
  expect_refused(layout, "vehicle.rotors.configuration", "must be one of", line_of(layout, "configuration"));
  const std::string unknown = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\ntime_lag = 0.005");
  expect_refused(unknown, "vehicle.rotors.time_lag", "unknown key", line_of(unknown, "time_lag"));
}

// Motor lag (docs/model.md §15): vehicle.rotors.time_constant and
// initial.rotor_speeds load, and each bad value is refused at its line.
TEST(RotorKeys, MotorLagKeysLoadAndAreRefusedWhenWrong) {
  const std::string lag = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\ntime_constant = 0.005");
  EXPECT_EQ(parse_scenario(lag, "r.toml").vehicle.rotors->time_constant, 0.005);
  EXPECT_FALSE(parse_scenario(lag, "r.toml").initial.rotor_speeds);  // hover: ClosedLoop::initial_state
  const std::string speeds =
      with(lag, "angular_velocity = [0.0, 0.0, 0.0]", "angular_velocity = [0.0, 0.0, 0.0]\nrotor_speeds = [0, 400.5, 1500, 10]");
  EXPECT_EQ(parse_scenario(speeds, "r.toml").initial.rotor_speeds, (std::array<double, 4>{0.0, 400.5, 1500.0, 10.0}));

  const std::string negative = with(lag, "time_constant = 0.005", "time_constant = -0.005");
  expect_refused(negative, "vehicle.rotors.time_constant", "must be >= 0", line_of(negative, "time_constant"));
  const std::string typed = with(lag, "time_constant = 0.005", "time_constant = \"fast\"");
  expect_refused(typed, "vehicle.rotors.time_constant", "expected a number", line_of(typed, "time_constant"));
  // The speeds: not states at tau = 0 (the default, and written out), nor without rotors.
  const std::string at_zero = with(speeds, "time_constant = 0.005", "time_constant = 0.0");
  expect_refused(at_zero, "initial.rotor_speeds", "time_constant > 0", line_of(at_zero, "rotor_speeds"));
  const std::string by_default = with(speeds, "time_constant = 0.005\n", "");
  expect_refused(by_default, "initial.rotor_speeds", "time_constant > 0", line_of(by_default, "rotor_speeds"));
  std::string plain = with(kBase, "angular_velocity = [0.0, 0.0, 0.0]",
                           "angular_velocity = [0.0, 0.0, 0.0]\nrotor_speeds = [400, 400, 400, 400]");
  plain.erase(plain.find("[vehicle.rotors]"), plain.find("[controller]") - plain.find("[vehicle.rotors]"));
  expect_refused(plain, "initial.rotor_speeds", "no [vehicle.rotors]", line_of(plain, "rotor_speeds"));
  const std::string three = with(speeds, "[0, 400.5, 1500, 10]", "[0, 400.5, 1500]");
  expect_refused(three, "initial.rotor_speeds", "4 numbers", line_of(three, "rotor_speeds"));
  const std::string word = with(speeds, "[0, 400.5, 1500, 10]", "[0, \"fast\", 1500, 10]");
  expect_refused(word, "initial.rotor_speeds[1]", "expected a number", line_of(word, "rotor_speeds"));
  const std::string above = with(speeds, "[0, 400.5, 1500, 10]", "[0, 400.5, 1500.5, 10]");
  expect_refused(above, "initial.rotor_speeds[2]", "[speed_min, speed_max] = [0, 1500]", line_of(above, "rotor_speeds"));
  const std::string below = with(with(speeds, "speed_max = 1500.0", "speed_min = 20.0\nspeed_max = 1500.0"),
                                 "[0, 400.5, 1500, 10]", "[20, 400.5, 1500, 10]");
  expect_refused(below, "initial.rotor_speeds[3]", "[speed_min, speed_max] = [20, 1500]", line_of(below, "rotor_speeds"));
  const std::string scalar = with(speeds, "[0, 400.5, 1500, 10]", "400");
  expect_refused(scalar, "initial.rotor_speeds", "4 numbers", line_of(scalar, "rotor_speeds"));
}

TEST(RotorKeys, RefusesABadSpin) {
  const std::string two = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nspin = [1, 2, 1, -1]");
  expect_refused(two, "vehicle.rotors.spin[1]", "must be 1 or -1", line_of(two, "spin"));
  const std::string short_spin = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nspin = [1, -1]");
  expect_refused(short_spin, "vehicle.rotors.spin", "4 integers", line_of(short_spin, "spin"));
  const std::string floats = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nspin = [1.0, -1, 1, -1]");
  expect_refused(floats, "vehicle.rotors.spin[0]", "integer", line_of(floats, "spin"));
  const std::string same = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nspin = [1, 1, 1, -1]");
  expect_refused(same, "vehicle.rotors.spin", "two rotors of each spin", line_of(same, "spin"));
  // Two of each, but the spin pattern of a pitch row: B singular.
  const std::string singular = with(kBase, "speed_max = 1500.0", "speed_max = 1500.0\nspin = [1, 1, -1, -1]");
  expect_refused(singular, "vehicle.rotors", "singular", line_of(singular, "[vehicle.rotors]"));
}

TEST(RotorKeys, RefusesSaturationLimitsAndTheAttitudeModelWithRotors) {
  const std::string both = with(kBase, "[vehicle.rotors]", "[vehicle.saturation]\nthrust_min = 0.0\n\n[vehicle.rotors]");
  expect_refused(both, "vehicle.rotors", "[vehicle.saturation]", line_of(both, "[vehicle.rotors]"));
  const std::string attitude = with(kBase, "model = \"full\"", "model = \"attitude\"");
  const ConfigError e = error_of(attitude);
  EXPECT_NE(std::string(e.what()).find("model"), std::string::npos) << e.what();
}

// vehicle_file: a file of one [vehicle] table, relative to the scenario.
class VehicleFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::scratch_dir("vehicle_file", ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "vehicles");
  }
  void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  fs::path dir_;
};

const std::string kVehicle = R"(# a vehicle
[vehicle]
mass = 0.03
gravity = 9.81
inertia = [1.43e-5, 1.43e-5, 2.89e-5]

[vehicle.rotors]
arm_length = 0.043
thrust_coefficient = 2.3e-8
torque_coefficient = 7.8e-10
speed_max = 2500.0
mixer = "clip"
)";

std::string scenario_without_vehicle() {
  std::string s = kBase;
  const auto a = s.find("[vehicle]");
  const auto b = s.find("[controller]");
  s.erase(a, b - a);
  return "vehicle_file = \"vehicles/v.toml\"\n\n" + s;
}

TEST_F(VehicleFile, FillsTheScenariosVehicleAndTheScenarioWins) {
  write(dir_ / "vehicles" / "v.toml", kVehicle);
  const std::string own =
      with(scenario_without_vehicle(), "[controller]", "[vehicle]\nmass = 0.04\n\n[vehicle.rotors]\nmixer = \"prioritized\"\n\n[controller]");
  write(dir_ / "s.toml", own);
  const Scenario s = load_scenario((dir_ / "s.toml").string());
  EXPECT_EQ(s.vehicle.mass, 0.04);  // the scenario's own
  EXPECT_EQ(s.vehicle.inertia(0, 0), 1.43e-5);
  ASSERT_TRUE(s.vehicle.rotors);
  EXPECT_EQ(s.vehicle.rotors->mixer, MixerKind::prioritized);  // the scenario's, key by key
  EXPECT_EQ(s.vehicle.rotors->arm_length, 0.043);
  // The shipped Crazyflie scenario includes its vehicle the same way.
  const Scenario cf = load_scenario(quadbench::testing::kScenarios + "crazyflie_flip.toml");
  EXPECT_EQ(cf.vehicle.mass, 0.03);
  ASSERT_TRUE(cf.vehicle.rotors);
  EXPECT_EQ(cf.vehicle.rotors->speed_max, 2500.0);
}

TEST_F(VehicleFile, ErrorsNameTheFileTheValueIsIn) {
  const std::string bad = with(kVehicle, "arm_length = 0.043", "arm_length = -0.043");
  write(dir_ / "vehicles" / "v.toml", bad);
  write(dir_ / "s.toml", scenario_without_vehicle());
  try {
    load_scenario((dir_ / "s.toml").string());
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(fs::path(e.file()), (dir_ / "vehicles" / "v.toml").lexically_normal()) << e.what();
    EXPECT_EQ(e.line(), line_of(bad, "arm_length")) << e.what();
    EXPECT_EQ(e.key(), "vehicle.rotors.arm_length");
  }
  // A key that is not [vehicle] in the vehicle file: refused there.
  write(dir_ / "vehicles" / "v.toml", kVehicle + "\n[controller]\ntype = \"gtc\"\n");
  try {
    load_scenario((dir_ / "s.toml").string());
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.file().find("v.toml"), std::string::npos) << e.what();
    EXPECT_EQ(e.key(), "controller") << e.what();
  }
  // A file that is not there: refused at the scenario's vehicle_file line.
  fs::remove(dir_ / "vehicles" / "v.toml");
  try {
    load_scenario((dir_ / "s.toml").string());
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), (dir_ / "s.toml").string()) << e.what();
    EXPECT_EQ(e.key(), "vehicle_file");
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(e.problem().find("no such file"), std::string::npos) << e.what();
  }
  // Not a string.
  write(dir_ / "s.toml", with(scenario_without_vehicle(), "\"vehicles/v.toml\"", "3"));
  try {
    load_scenario((dir_ / "s.toml").string());
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "vehicle_file") << e.what();
    EXPECT_EQ(e.line(), 1);
  }
}

}  // namespace
}  // namespace quadbench::test_rotor_keys
