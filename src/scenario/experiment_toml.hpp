// The toml++ side of scenario/experiment.hpp, for the loader only (app/
// code sees the parsed structs, never toml++).
#pragma once

#include "model/experiment.hpp"

#include <toml++/toml.h>

#include <set>
#include <string>

namespace quadbench {

// The top-level tables experiment.cpp owns (the loader accepts them and
// hands the document over).
inline constexpr const char* kBenchmarkTable = "benchmark";
inline constexpr const char* kExpectTable = "expect";
inline constexpr const char* kReportTable = "report";

// Reads [benchmark], [expect] and [report] of a parsed document (each may be
// absent: the defaults of model/experiment.hpp).  `touched`: the dotted
// paths --set overrides wrote, whose errors are marked "(from --set)".
// Throws ConfigError.
Experiment parse_experiment(const toml::table& doc, const std::string& file, const std::set<std::string>& touched);

}  // namespace quadbench
