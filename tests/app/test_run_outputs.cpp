// What `quadbench run` (and compare/lyapunov) do with their outputs and
// when stopped (issue 11): the preflight of the output directory (created,
// writable, locked, stale temp files removed) before any integration, and
// SIGINT/SIGTERM stopping a run at its next step with what was computed
// written and marked interrupted (exit 130/143).
#include "methods/registry.hpp"
#include "analysis/summary.hpp"
#include "io/output_dir.hpp"
#include "sim/trajectory_csv.hpp"
#include "integrators/integrator.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/interrupt.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/file.h>
#include <sys/wait.h>
#include <spawn.h>
#include <thread>
#include <unistd.h>
#include <vector>

// POSIX: the environment, passed on to the spawned quadbench.
extern char** environ;

namespace test_run_outputs {

using namespace quadbench;
namespace fs = std::filesystem;
using quadbench::testing::run_quadbench;
using quadbench::testing::slurp;

namespace {

using quadbench::testing::kScenarios;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadbench_outputs_" + name);
  fs::remove_all(d);
  return d;
}

// Starts the quadbench executable with `args`, stdout and stderr to `log`.
pid_t spawn_quadbench(std::vector<std::string> args, const fs::path& log) {
  const std::string bin = QUADBENCH_BINARY;
  args.insert(args.begin(), bin);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, bin.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Waits (up to a minute: a wait, not a timing assertion) for `ready`.
template <class F>
bool wait_for(F ready) {
  // 60 s; 600 s in the Debug + ASan/UBSan build, where a step costs ~1,000×
  // what it does in Release (helix rk4: 1.9 ms against ~2 µs, measured).
#ifdef QUADBENCH_SANITIZED_BUILD
  constexpr int kPolls = 60000;
#else
  constexpr int kPolls = 6000;
#endif
  for (int i = 0; i < kPolls; ++i) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int exit_status_of(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::size_t data_rows(const std::string& csv) {
  const std::size_t lines = static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n'));
  return lines > 0 ? lines - 1 : 0;
}

// A run that would take minutes: helix at rk4 h = 1e-4 for 1000 s.
std::vector<std::string> long_run(const fs::path& out) {
  // A row per step, so that the 1 MiB buffers of the CSV writer fill within
  // seconds even in the sanitizer build; a few seconds long in Release
  // (10^6 rows) unless killed, as the tests do.
  return {"run",   kScenarios + "helix.toml", "--integrator", "rk4", "--dt", "1e-3",
          "--set", "simulation.t_final=1000.0", "--set", "simulation.output_step=1e-3",
          "--set", "simulation.max_wall_seconds=300.0", "--out", out.string()};
}

}  // namespace

// ------------------------------------------------------------------ preflight

TEST(Preflight, UnwritableOutputRefusedBeforeIntegrating) {
  // The whole run would be a step-budget failure (exit 3) if it were
  // integrated first; the preflight makes it bad input (exit 2).
  const auto o = run_quadbench("run " + kScenarios + "helix.toml --set simulation.max_steps=10 --out /dev/null/x");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("/dev/null/x"), std::string::npos) << o.text;
  EXPECT_EQ(o.text.find("steps"), std::string::npos) << o.text;
}

TEST(Preflight, SecondRunIntoALockedDirectoryRefused) {
  const fs::path out = fresh_dir("locked");
  fs::create_directories(out);
  const int fd = ::open((out / OutputDir::kLockName).c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const auto o = run_quadbench("run " + kScenarios + "attitude_regulation.toml --out " + out.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("another quadbench is writing into " + out.string()), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(out / "trajectory.csv"));
  ::close(fd);  // as a writer that died: the kernel drops the lock
  const auto again = run_quadbench("run " + kScenarios + "attitude_regulation.toml --out " + out.string());
  EXPECT_EQ(again.status, 0) << again.text;
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  EXPECT_FALSE(fs::exists(out / OutputDir::kLockName));  // removed by its holder at the end
}

TEST(Preflight, TwoConcurrentRunsIntoOneDirectoryOneRefused) {
  const fs::path out = fresh_dir("concurrent");
  const fs::path log = fresh_dir("concurrent.log");
  const pid_t first = spawn_quadbench(long_run(out), log);
  ASSERT_GT(first, 0);
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / OutputDir::kLockName); }));
  const auto second = run_quadbench("run " + kScenarios + "attitude_regulation.toml --out " + out.string());
  EXPECT_EQ(second.status, 2) << second.text;
  EXPECT_NE(second.text.find("another quadbench"), std::string::npos) << second.text;
  ::kill(first, SIGTERM);
  EXPECT_EQ(exit_status_of(first), 143) << slurp(log);
}

TEST(Preflight, StaleTempFilesOfDeadWritersRemoved) {
  const fs::path out = fresh_dir("stale");
  fs::create_directories(out);
  // A pid that has exited (and been reaped) and one that is alive (ours).
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const fs::path stale = out / ("trajectory.csv.tmp." + std::to_string(dead));
  const fs::path live = out / ("summary.json.tmp." + std::to_string(::getpid()));
  std::ofstream(stale) << "t,px\n0,";
  std::ofstream(live) << "{";
  const auto o = run_quadbench("run " + kScenarios + "attitude_regulation.toml --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_NE(o.text.find("removed " + stale.string()), std::string::npos) << o.text;
}

TEST(Preflight, BadInputFoundAfterThePreflightWritesNothing) {
  // Adams with projection is refused by the integrator as the run starts.
  const fs::path out = fresh_dir("refused") / "deeper";
  const auto o = run_quadbench("run " + kScenarios + "helix.toml --integrator cvode-adams --project --out " +
                               out.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_FALSE(fs::exists(out.parent_path())) << o.text;
}

// ------------------------------------------------------------------ streaming

// The rows are written as they come: the temp file grows while the run is
// going, and the run holds none of them in memory (RunResult::samples).
TEST(Streaming, RowsReachTheTempFileDuringTheRun) {
  const fs::path out = fresh_dir("streaming");
  const fs::path log = fresh_dir("streaming.log");
  const pid_t pid = spawn_quadbench(long_run(out), log);
  ASSERT_GT(pid, 0);
  const fs::path tmp = out / ("trajectory.csv.tmp." + std::to_string(pid));
  // More than one 1 MiB buffer has reached the file.
  EXPECT_TRUE(wait_for([&] { return fs::exists(tmp) && fs::file_size(tmp) > (2u << 20); })) << slurp(log);
  ::kill(pid, SIGTERM);
  EXPECT_EQ(exit_status_of(pid), 143) << slurp(log);
}

// ------------------------------------------------------------- interruption

// A sink that asks for a stop (as the signal handler does) at t >= 1 s.
class StopAt final : public SampleSink {
 public:
  void write(const Sample& s) override {
    last = s.t;
    ++rows;
    if (s.t >= 1.0) request_interrupt(SIGTERM);
  }
  double last = 0.0;
  std::size_t rows = 0;
};

void expect_driver_stops_at_next_step(const std::vector<std::string>& method) {
  const Scenario sc = load_scenario(kScenarios + "helix.toml", method);
  const ClosedLoop loop(sc);
  RunSettings s = RunSettings::from(sc.simulation);
  StopAt sink;
  s.sink = &sink;
  const RunResult r = find_integrator(sc.simulation.integrator).make()->run(loop, s);
  clear_interrupt();
  EXPECT_EQ(r.status, RunStatus::interrupted);
  EXPECT_FALSE(r.completed());
  EXPECT_NE(r.reason.find("interrupted by SIGTERM at t = "), std::string::npos) << r.reason;
  EXPECT_GE(sink.last, 1.0);
  EXPECT_LT(sink.last, 1.1);  // the step in progress, not the rest of the run
  EXPECT_GE(r.failure_time, sink.last);  // the step's end
  EXPECT_LT(r.failure_time, 1.1);
}

TEST(Interruption, DriverStopsAtTheNextStep_FixedStep) {
  expect_driver_stops_at_next_step({"simulation.integrator=\"rk4\"", "simulation.dt=0.001"});
}
TEST(Interruption, DriverStopsAtTheNextStep_Cvode) {
  expect_driver_stops_at_next_step({"simulation.integrator=\"cvode-bdf\""});
}

void expect_cli_interrupted(int signal, int expected_status) {
  const fs::path out = fresh_dir("sig" + std::to_string(signal));
  const fs::path log = fresh_dir("sig" + std::to_string(signal) + ".log");
  const pid_t pid = spawn_quadbench(long_run(out), log);
  ASSERT_GT(pid, 0);
  const fs::path tmp = out / ("trajectory.csv.tmp." + std::to_string(pid));
  ASSERT_TRUE(wait_for([&] { return fs::exists(tmp) && fs::file_size(tmp) > 0; })) << slurp(log);
  ::kill(pid, signal);
  EXPECT_EQ(exit_status_of(pid), expected_status) << slurp(log);
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  EXPECT_EQ(summary["complete"], false);
  EXPECT_NE(summary["reason"].get<std::string>().find("interrupted by"), std::string::npos);
  EXPECT_LT(summary["final_time"].get<double>(), 1000.0);
  // Stopped at a step end; the last row is the last output time before it.
  EXPECT_GE(summary["stop_time"].get<double>(), summary["final_time"].get<double>());
  EXPECT_LT(summary["stop_time"].get<double>() - summary["final_time"].get<double>(), 0.01 + 1e-9);
  const std::string csv = slurp(out / "trajectory.csv");
  EXPECT_EQ(data_rows(csv), summary["rows"].get<std::size_t>());
  EXPECT_GT(data_rows(csv), 1000u);
  EXPECT_EQ(csv.back(), '\n');  // whole rows only
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_FALSE(fs::exists(out / OutputDir::kLockName));
  EXPECT_NE(slurp(log).find("interrupted by"), std::string::npos) << slurp(log);
}

TEST(Interruption, SigtermMidRunExits143WithPartialTrajectory) { expect_cli_interrupted(SIGTERM, 143); }
TEST(Interruption, SigintMidRunExits130WithPartialTrajectory) { expect_cli_interrupted(SIGINT, 130); }

TEST(Interruption, CompareStopsAndSaysWhatFinished) {
  const fs::path out = fresh_dir("compare");
  const fs::path log = fresh_dir("compare.log");
  const pid_t pid = spawn_quadbench({"compare", kScenarios + "helix.toml", "--integrators", "rk4", "--dt",
                                     "1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4", "--out", out.string()},
                                    log);
  ASSERT_GT(pid, 0);
  // The first compared run has started: reference and cross-check are done.
  ASSERT_TRUE(wait_for([&] { return slurp(log).find("[3/10]") != std::string::npos; })) << slurp(log);
  ::kill(pid, SIGTERM);
  EXPECT_EQ(exit_status_of(pid), 143) << slurp(log);
  const std::string text = slurp(log);
  EXPECT_NE(text.find("interrupted by SIGTERM"), std::string::npos) << text;
  EXPECT_NE(text.find(" of 10 runs finished"), std::string::npos) << text;
  const auto json = nlohmann::json::parse(slurp(out / "compare.json"));
  EXPECT_EQ(json["complete"], false);
  EXPECT_GE(json["interrupted"]["runs_done"].get<int>(), 2);
  EXPECT_LT(json["interrupted"]["runs_done"].get<int>(), 10);
  EXPECT_EQ(json["interrupted"]["runs_planned"].get<int>(), 10);
  const std::string csv = slurp(out / "compare.csv");
  EXPECT_LT(data_rows(csv), 8u);
}

}  // namespace test_run_outputs
