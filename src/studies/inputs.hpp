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

}  // namespace quadbench::studies
