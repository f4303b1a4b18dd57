// What the main job's studies (src/studies/) share: where they find their
// scenarios and sweep files, and how they say that an input is bad.
//
// The studies sit between the command line (src/app/, which runs them from
// `quadbench reproduce`) and the library they drive (analysis/, sweep/,
// sim/): they compute and write results but know nothing of the command
// line's options or exit codes.  A bad input — a scenario or sweep file that
// does not load, an unknown integrator, settings an integrator refuses — is
// a StudyInputError carrying the whole message; the command line prints it
// and exits 2, as it does for its own bad input.
#pragma once

#include "model/experiment.hpp"
#include "model/scenario.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadbench::studies {

// A study's input is bad; what() is the one-line message (a ConfigError's
// "<file>:<line>:<column>: <key>: <problem>", or the integrator's refusal).
class StudyInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where the studies look scenarios up (analysis/catalogue.hpp): a bare name
// is NAME.toml in ./scenarios, then in `fallback` (the source tree's
// scenarios/), exactly as the command line resolves its arguments.
class ScenarioSource {
 public:
  explicit ScenarioSource(std::filesystem::path fallback) : fallback_(std::move(fallback)) {}

  // ./scenarios when it is a directory, else the fallback.
  std::filesystem::path directory() const;
  // A scenario file with --set style overrides.  Throws StudyInputError.
  Scenario load(const std::string& name, const std::vector<std::string>& overrides) const;
  // A scenario file's [benchmark] and [expect] tables, integrator names
  // checked against the registry.  Throws StudyInputError.
  Experiment experiment(const std::string& name) const;

 private:
  std::string resolve(const std::string& name) const;
  std::filesystem::path fallback_;
};

// The scenario's own integrator and settings on `loop`, rows kept in the
// result.  An unknown integrator or settings it refuses: StudyInputError.
RunResult simulate(const Scenario& scenario, const ClosedLoop& loop);

// The scenario `name` with `overrides`, simulated: the scenario, its loop
// and the run, for studies that read the field off the rows afterwards.
// Throws StudyInputError.
struct StudyRun {
  Scenario scenario;
  RunResult result;
};
StudyRun simulate(const ScenarioSource& scenarios, const std::string& name,
                  const std::vector<std::string>& overrides);

// Writes a run as `quadbench run` does: <dir>/trajectory.csv and summary.json.
void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunResult& r);

// "dt=0.001" for a fixed-step integrator, "rtol=1e-08" for an adaptive one:
// the scenario's own setting, as the studies' tables name it.
std::string setting_of(const Scenario& scenario);

// max |p_a − p_b| over the rows both runs have at the same t (the output
// grid; event rows line up only where both located the same instant).
// +inf when they share no row.
double max_position_difference(const RunResult& a, const RunResult& b);

// The --set override of a scenario key with a number value ("key=value",
// the value's shortest round-trip decimal).
std::string number_override(const std::string& key, double value);
// The --set override of a string value ("key=\"value\"").
std::string string_override(const std::string& key, const std::string& value);

}  // namespace quadbench::studies
