// Pieces shared by the quadbench subcommands (one file per subcommand:
// src/app/cmd_<name>.cpp, each exposing add_<name>_command).
#pragma once

#include "analysis/main_job.hpp"
#include "model/experiment.hpp"
#include "model/scenario.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

// Declared here, defined where a command uses them: each cmd_<name>.cpp
// includes what it reads.
namespace quadbench {
class ClosedLoop;
class OutputDir;
class SampleSink;
struct IntegratorInfo;
struct RunResult;
}  // namespace quadbench

namespace quadbench::studies {
class ScenarioSource;
}  // namespace quadbench::studies

namespace quadbench::cli {

// The checkout this executable was built from (its scenarios/ and scripts/),
// compiled into app/checkout_root.cpp alone, so every other file of the
// command line compiles to the same bytes in any worktree.
extern const char* const kCheckoutRoot;

// Exit status: 0 success, 2 bad input (nothing written), 3 a failed run
// (partial results kept and marked incomplete), 128 + signal when SIGINT
// (130) or SIGTERM (143) stopped it (what was computed is written, marked
// interrupted: sim/interrupt.hpp).
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitRunFailed = 3;

// Thrown by a command to end with a message and an exit status.
struct Exit {
  int status;
  std::string message;
};

// A scenario argument is a path, or a bare name looked up in ./scenarios and
// then in the source tree's scenarios/.
std::string resolve_scenario(const std::string& arg);
std::filesystem::path scenarios_dir();
// Every scenario file, sorted by name.
std::vector<std::filesystem::path> scenario_files();
// The same lookup for the main job's studies (studies/inputs.hpp).
studies::ScenarioSource study_scenarios();

// Options common to commands that run a scenario, turned into --set style
// overrides so that they are validated exactly like the file.
struct SimulationOptions {
  std::optional<std::string> integrator;
  std::optional<double> rtol, atol, dt;
  std::optional<std::string> events;
  bool project = false;
  std::vector<std::string> sets;
  void add_to(CLI::App& cmd);
  std::vector<std::string> overrides() const;
};

// Every scenario file with its [benchmark] and [expect] tables
// (scenario/experiment.hpp), sorted by name, integrator names checked
// against the registry; a ConfigError becomes Exit{2, message}.
std::vector<NamedExperiment> experiments_or_exit();
// One scenario's experiment (a name or a path), checked the same way.
Experiment experiment_or_exit(const std::string& scenario_arg);

// Loads a scenario with overrides; a ConfigError becomes Exit{2, message}.
Scenario load_or_exit(const std::string& scenario_arg, const std::vector<std::string>& overrides);

// The scenario's integrator; an unknown name becomes Exit{2} listing the
// valid ones.
const IntegratorInfo& integrator_or_exit(const Scenario& scenario);

// Runs the scenario's own integrator and settings on `loop`, rows to `sink`
// (null: kept in the result).  An unknown integrator, or settings the
// integrator refuses, become Exit{2}.
RunResult simulate_or_exit(const Scenario& scenario, const ClosedLoop& loop, SampleSink* sink = nullptr);

// Commands that keep whole runs in memory (compare: reference, cross-check
// and one run; lyapunov: the run and its values) refuse grids above this
// many rows before integrating (~0.3 kB a row); `quadbench run` streams.
inline constexpr double kMaxRowsInMemory = 1e6;
void check_rows_in_memory(const Scenario& scenario, const std::string& command);

// Prepares `dir` (OutputDir: created, writable, locked, stale temp files
// removed); its failures become Exit{2} naming the path.
std::unique_ptr<OutputDir> prepare_output_or_exit(const std::filesystem::path& dir);

// What a command returns after SIGINT/SIGTERM stopped it (prints `what`
// finished on stderr): 130 or 143.
int interrupted_exit(const std::string& what_finished);

// Subcommand registration.  `status` receives the command's exit status.
void add_run_command(CLI::App& app, int& status);
void add_lyapunov_command(CLI::App& app, int& status);
void add_list_command(CLI::App& app, int& status);
// `quadbench list --json`: scenarios and the integrator registry's facts.
std::string list_json_text();
void add_compare_command(CLI::App& app, int& status);
void add_reproduce_command(CLI::App& app, int& status);
void add_sweep_command(CLI::App& app, int& status);
void add_schema_command(CLI::App& app, int& status);

}  // namespace quadbench::cli
