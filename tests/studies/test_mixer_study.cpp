// The mixer study (src/studies/mixer_study.hpp): the Crazyflie flip under
// each mixer, certified by a second integrator.  What it must show is the
// physics of docs/model.md §15: the prioritized mixer keeps the torque the
// clip mixer gives up, and so loses less height; and each verdict is the
// same under the check integrator.
#include "studies/mixer_study.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace test_mixer_study {

namespace fs = std::filesystem;
using namespace quadbench;

TEST(MixerStudy, PrioritizedKeepsTheTorqueAndLosesLessHeightCertified) {
  const fs::path out = fs::temp_directory_path() / ("quadbench_mixer_study_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const studies::ScenarioSource scenarios(fs::path(QUADBENCH_SOURCE_DIR) / "scenarios");
  int runs = 0;
  EXPECT_EQ(studies::run_mixer_study(scenarios, out, [&](const std::string&) { ++runs; }), 0);
  EXPECT_EQ(runs, studies::mixer_study_run_count());
  std::ifstream in(out / "mixer" / "mixer.json");
  ASSERT_TRUE(in) << "mixer.json written";
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["mixers"].size(), 2u);
  nlohmann::json clip, prioritized;
  for (const auto& m : j["mixers"]) (m["mixer"] == "clip" ? clip : prioritized) = m;
  for (const auto* m : {&clip, &prioritized}) {
    EXPECT_TRUE((*m)["certified"].get<bool>()) << (*m)["mixer"];
    EXPECT_TRUE((*m)["run"]["recovered"].get<bool>()) << (*m)["mixer"];
    EXPECT_LT((*m)["difference_m"].get<double>(), 1e-6);
    EXPECT_GT((*m)["run"]["rotor_saturation_events"].get<int>(), 0) << "the flip saturates the rotors";
    EXPECT_TRUE(fs::exists(out / "mixer" / (*m)["mixer"].get<std::string>() / "trajectory.csv"));
  }
  // Roll and pitch torque first: what prioritized does not deliver is thrust
  // (and yaw, which this flip does not ask for); clip gives up torque.
  EXPECT_LT(prioritized["run"]["undelivered_torque_Nms"].get<double>(), 1e-12);
  EXPECT_GT(clip["run"]["undelivered_torque_Nms"].get<double>(), 1e-4);
  EXPECT_LT(prioritized["run"]["height_lost_m"].get<double>(), clip["run"]["height_lost_m"].get<double>());
  EXPECT_LT(prioritized["run"]["max_attitude_error_rad"].get<double>(),
            clip["run"]["max_attitude_error_rad"].get<double>());
  fs::remove_all(out);
}

}  // namespace test_mixer_study
