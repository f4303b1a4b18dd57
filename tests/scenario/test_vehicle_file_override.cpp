// `--set vehicle_file=…` (scenarios/SCHEMA.md, docs/model.md §15): the
// override chooses the vehicle file that is included — it is applied before
// the include, so the included keys are the chosen file's — and a sweep's
// template, which included its file when it was built, refuses it by key
// instead of ignoring it.
#include "scenario/loader.hpp"
#include "scenario/scenario_template.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace quadbench::test_vehicle_file_override {
namespace {

namespace fs = std::filesystem;

std::string scenario_path(const std::string& name) {
  return (fs::path(QUADBENCH_SOURCE_DIR) / "scenarios" / (name + ".toml")).string();
}

TEST(VehicleFileOverride, ChoosesTheFileThatIsIncluded) {
  const Scenario own = load_scenario(scenario_path("crazyflie_flip"), {});
  ASSERT_TRUE(own.vehicle.rotors.has_value());
  EXPECT_DOUBLE_EQ(own.vehicle.mass, 0.03);  // vehicles/crazyflie.toml
  const Scenario other = load_scenario(scenario_path("crazyflie_flip"), {"vehicle_file=\"vehicles/hummingbird.toml\""});
  ASSERT_TRUE(other.vehicle.rotors.has_value());
  EXPECT_DOUBLE_EQ(other.vehicle.mass, 0.5);  // vehicles/hummingbird.toml
  EXPECT_DOUBLE_EQ(other.vehicle.rotors->arm_length, 0.17);
  // The other overrides still apply over the included keys.
  const Scenario heavier = load_scenario(scenario_path("crazyflie_flip"),
                                         {"vehicle.mass=0.6", "vehicle_file=\"vehicles/hummingbird.toml\""});
  EXPECT_DOUBLE_EQ(heavier.vehicle.mass, 0.6);
}

TEST(VehicleFileOverride, AMissingFileIsRefusedByKey) {
  try {
    (void)load_scenario(scenario_path("crazyflie_flip"), {"vehicle_file=\"vehicles/none.toml\""});
    FAIL() << "a vehicle file that does not exist must be refused";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "vehicle_file");
    EXPECT_NE(e.problem().find("none.toml"), std::string::npos) << e.what();
  }
}

TEST(VehicleFileOverride, ASweepTemplateRefusesIt) {
  const ScenarioTemplate t(read_config_file(scenario_path("crazyflie_flip")), scenario_path("crazyflie_flip"));
  EXPECT_DOUBLE_EQ(t.with({}).vehicle.mass, 0.03);
  try {
    (void)t.with({"vehicle_file=\"vehicles/hummingbird.toml\""});
    FAIL() << "the template must not ignore a vehicle_file override";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "vehicle_file");
  }
}

}  // namespace
}  // namespace quadbench::test_vehicle_file_override
