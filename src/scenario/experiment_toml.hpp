// The toml++ side of scenario/experiment.hpp, for the loader only (app/
// code sees the parsed structs, never toml++).
#pragma once

#include "model/experiment.hpp"

#include <toml++/toml.h>

#include <string>

namespace quadbench {

// The top-level tables experiment.cpp owns (the loader accepts them and
// hands the document over).
inline constexpr const char* kBenchmarkTable = "benchmark";
inline constexpr const char* kExpectTable = "expect";

// Reads [benchmark] and [expect] of a parsed document (either may be
// absent: the defaults of model/experiment.hpp).  Throws ConfigError.
Experiment parse_experiment(const toml::table& doc, const std::string& file);

}  // namespace quadbench
