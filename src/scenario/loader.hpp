// Scenario files: TOML → validated Scenario (schema in scenarios/SCHEMA.md).
//
// Strict by design (docs/model.md §6, tests/RELIABILITY.md cases 1–10, 19–22): every unknown
// key, missing required key, wrong type, non-finite or non-physical value is
// refused with one message naming the file, line:column and dotted key.
#pragma once

#include "model/scenario.hpp"

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench {

// A configuration error.  what() is the full one-line message, formatted
//   "<file>:<line>:<column>: <dotted.key>: <problem>"
// (line/column omitted when unknown, key omitted when none applies).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, int column, std::string key, std::string problem);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_;
  std::string problem_;
};

// Loads and validates a scenario file.  `overrides` are "dotted.key=value"
// strings (the CLI's --set), the value written in TOML syntax
// (e.g. "vehicle.mass=0.6", "simulation.integrator=\"rk4\"",
// "controller.kx=[4,4,4]"); they are applied to the parsed document before
// validation, so they are checked exactly like the file.  Throws ConfigError.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});

struct Experiment;

// Same, from text already in memory; `source_name` is used in messages.
// The file's [benchmark] and [expect] tables are validated too
// (scenario/experiment.cpp) and, when `experiment` is given, stored there.
Scenario parse_scenario(std::string_view text, const std::string& source_name,
                        const std::vector<std::string>& overrides = {}, Experiment* experiment = nullptr);

// The bytes of a configuration file, with the limits load_scenario applies
// (regular file, at most 1 MiB).  load_scenario(p, o) is exactly
// parse_scenario(read_config_file(p), p, o): a sweep reads its base scenario
// once and re-parses the text per sample (docs/model.md §14).  Throws ConfigError.
std::string read_config_file(const std::string& path);

// The byte-level guards run before toml++ sees a file (scenarios/SCHEMA.md,
// "Input limits and refused bytes"), for other TOML inputs such as sweep
// files.  Returns the offset after a byte-order mark.  Throws ConfigError.
std::size_t prescan_toml(std::string_view text, const std::string& source_name);

}  // namespace quadbench
