// The quadbench executable end to end: exit codes, messages, outputs written
// atomically and only on success (tests/RELIABILITY.md case 1–13, 23, 25).
#include "control/registry.hpp"
#include "methods/registry.hpp"
#include "test_support.hpp"

#include "integrators/integrator.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace test_cli {

namespace fs = std::filesystem;

namespace {

using Output = quadbench::testing::CommandOutput;
using quadbench::testing::slurp;
Output run(const std::string& args) { return quadbench::testing::run_quadbench(args); }

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadbench_cli_" + name);
  fs::remove_all(d);
  return d;
}

using quadbench::testing::kScenarios;

}  // namespace

TEST(Cli, RunWritesTrajectoryAndSummary) {
  const fs::path out = fresh_dir("run");
  const Output o = run("run " + kScenarios + "hybrid_flip.toml --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_NE(o.text.find("completed"), std::string::npos);
  EXPECT_NE(o.text.find((out / "trajectory.csv").string()), std::string::npos) << o.text;
  const std::string csv = slurp(out / "trajectory.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n') + 1),
            "t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,r11,r12,r13,r21,r22,r23,r31,r32,r33,wx,wy,wz,f,Mx,My,Mz,mode,"
            "thrust_cut,sat_f,sat_mx,sat_my,sat_mz,thrust_fallback,xd,yd,zd,vxd,vyd,vzd,qdw,qdx,qdy,qdz,qew,qex,"
            "qey,qez,h\n");
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "completed");
  EXPECT_EQ(summary["scenario"], "hybrid_flip");
  EXPECT_EQ(summary["integrator"], "cvode-bdf");
  EXPECT_EQ(summary["events"].size(), 3u);
  EXPECT_GT(summary["counters"]["steps"].get<long>(), 0);
  EXPECT_TRUE(summary["versions"].contains("sundials"));
  EXPECT_EQ(summary["versions"]["sundials"], "6.4.1");
  // No temp files left behind.
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(Cli, BareScenarioNameAndDefaultOutputDirectory) {
  const fs::path cwd = fresh_dir("default_out");
  fs::create_directories(cwd);
  const std::string cmd = "cd " + cwd.string() + " && " + std::string(QUADBENCH_BINARY) +
                          " run attitude_circular 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::exists(cwd / "results/runs/attitude_circular/cvode-bdf/trajectory.csv"));
}

TEST(Cli, BadConfigurationExits2AndWritesNothing) {
  const fs::path out = fresh_dir("bad");
  const Output o = run("run " + kScenarios + "helix.toml --set vehicle.mass=-1 --out " + out.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("vehicle.mass"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, UnknownIntegratorListsValidNames) {
  const fs::path out = fresh_dir("unknown_integrator");
  const Output o = run("run " + kScenarios + "helix.toml --integrator rk5 --out " + out.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("unknown integrator 'rk5'"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("cvode-bdf"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, InvalidToleranceRefusedBeforeCvode) {
  // tests/RELIABILITY.md case 12.
  const Output o = run("run " + kScenarios + "helix.toml --rtol -1 --out /nonexistent/never");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("simulation.rtol"), std::string::npos) << o.text;
}

TEST(Cli, MissingScenarioFile) {
  const Output o = run("run /no/such/scenario.toml");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("/no/such/scenario.toml"), std::string::npos) << o.text;
}

TEST(Cli, FailedRunExits3AndKeepsPartialTrajectoryMarkedIncomplete) {
  const fs::path out = fresh_dir("failed");
  const Output o = run("run " + kScenarios + "helix.toml --rtol 1e-6 --atol 1e-6 --set simulation.max_steps=50 --out " +
                       out.string());
  EXPECT_EQ(o.status, 3) << o.text;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_EQ(summary["complete"], false);
  const std::string reason = summary["reason"].get<std::string>();
  EXPECT_TRUE(reason.find("CV_TOO_MUCH_WORK") != std::string::npos ||
              reason.find("step budget exhausted") != std::string::npos)
      << reason;
  EXPECT_NE(summary["trajectory_note"].get<std::string>().find("incomplete"), std::string::npos);
  EXPECT_GT(slurp(out / "trajectory.csv").size(), 100u);
}

TEST(Cli, ListShowsScenariosAndIntegrators) {
  const Output o = run("list");
  ASSERT_EQ(o.status, 0) << o.text;
  for (const char* name : {"helix", "helix_recovery", "gtc_flip", "attitude_step", "attitude_flip",
                           "attitude_circular", "attitude_regulation", "hybrid_flip",
                           "hybrid_flip_geometric", "hybrid_flip_geometric_tuned", "helix_fast_start"})
    EXPECT_NE(o.text.find(name), std::string::npos) << name;
  for (const quadbench::IntegratorInfo& info : quadbench::integrator_registry())
    EXPECT_NE(o.text.find("  " + info.name + "  "), std::string::npos) << info.name;
  // The control laws, from their registry.
  ASSERT_NE(o.text.find("Controllers (controller.type):"), std::string::npos) << o.text;
  for (const quadbench::ControlLawInfo& law : quadbench::controller_registry())
    EXPECT_NE(o.text.find("  " + law.name + "  [" + (law.model == quadbench::Model::full ? "full" : "attitude")),
              std::string::npos)
        << law.name;
  EXPECT_EQ(o.text.find("invalid"), std::string::npos) << o.text;
}

TEST(Cli, ListJsonExportsTheRegistryAndTheScenarios) {
  // What scripts/qbplot.py reads instead of spelling names.
  const Output o = run("list --json");
  ASSERT_EQ(o.status, 0) << o.text;
  const auto j = nlohmann::json::parse(o.text);
  const auto& registry = quadbench::integrator_registry();
  ASSERT_EQ(j["integrators"].size(), registry.size());
  for (std::size_t i = 0; i < registry.size(); ++i) {
    const auto& e = j["integrators"][i];
    EXPECT_EQ(e["name"], registry[i].name);
    EXPECT_EQ(e["family"], registry[i].family);
    EXPECT_EQ(e["order"], registry[i].order);
    EXPECT_EQ(e["adaptive"], !registry[i].fixed_step);
    EXPECT_EQ(e["exponentials"], registry[i].exponentials);
    if (registry[i].stages == quadbench::kVariableCount) {
      EXPECT_TRUE(e["stages"].is_null()) << registry[i].name;
    } else {
      EXPECT_EQ(e["stages"], registry[i].stages);
    }
    EXPECT_FALSE(e["description"].get<std::string>().empty());
  }
  bool helix = false;
  for (const auto& s : j["scenarios"]) {
    helix = helix || s["name"] == "helix";
    EXPECT_TRUE(s["valid"].get<bool>()) << s["name"];
  }
  EXPECT_TRUE(helix);
}

TEST(Cli, RerunGivesByteIdenticalCsv) {
  const fs::path a = fresh_dir("det_a"), b = fresh_dir("det_b");
  ASSERT_EQ(run("run " + kScenarios + "attitude_step.toml --out " + a.string()).status, 0);
  ASSERT_EQ(run("run " + kScenarios + "attitude_step.toml --out " + b.string()).status, 0);
  EXPECT_EQ(slurp(a / "trajectory.csv"), slurp(b / "trajectory.csv"));
}

}  // namespace test_cli
