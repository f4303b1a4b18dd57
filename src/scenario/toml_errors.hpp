// The parts of a bad-input message, under the one TOML reader
// (scenario/toml_reader.hpp) that scenario files, their experiment tables
// and sweep files are read with.  Written once, so that the same mistake
// reads the same in every table (scenarios/SCHEMA.md:
// "<file>:<line>:<column>: <dotted.key>: <problem>", a did-you-mean for an
// unknown key).
#pragma once

#include "model/experiment.hpp"
#include "scenario/loader.hpp"

#include <toml++/toml.h>

#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench::toml_errors {

// Where `src` stands in `file`: {} (no line) for no region, a region
// without a line, or one read from another source (a --set value, which
// loader.cpp parses from "<--set>").
SourcePosition position_in(const toml::source_region* src, const std::string& file);

// True for a region read from a source other than `file` (a --set value).
bool from_other_source(const toml::source_region* src, const std::string& file);

// The source name loader.cpp parses --set values from.
inline constexpr std::string_view kOverrideSource = "<--set>";
// True for a region read from another file (a scenario's vehicle_file):
// its messages name that file and its line.
bool from_included_file(const toml::source_region* src, const std::string& file);

// True when a --set override wrote `key` or a table above it: `touched`
// holds the dotted paths the overrides wrote (loader.cpp's apply_override),
// and "a.b" covers "a.b", "a.b.c" and "a.b[2]".  Both readers mark such a
// key "(from --set)": toml++ does not keep a copied value's source.
bool set_by_override(const std::set<std::string>& touched, const std::string& key);

// Throws ConfigError "file:line:col: key: problem" at `src`; a value that
// came from --set has no line in the file and is named "key (from --set)".
[[noreturn]] void fail_at(const std::string& file, const toml::source_region* src, const std::string& key,
                          const std::string& problem, bool from_set);

// The problem for a key of a table that is not in `allowed`:
// "unknown key (did you mean "kR"?)" when one is close, else the list.
std::string unknown_key(std::string_view name, const std::vector<std::string>& allowed);

// The closest of `candidates` to `word` (case-insensitive edit distance,
// or a shared prefix of three or more), if close enough to suggest.
std::optional<std::string> closest(std::string_view word, const std::vector<std::string>& candidates);

// "a, b, c".
std::string join_list(const std::vector<std::string>& items);

// A node's type in words ("a string", "a date-time").
std::string type_name(const toml::node& n);

// The value of a string or boolean for a "got ..." message (" \"x\"",
// " (true)"), "" for other types.
std::string describe(const toml::node& n);

// An integer or a float, finite.  On success `problem` is empty and
// `value` is the number as written (-0.0 kept, so that a "must be > 0" can
// refuse it); otherwise `problem` is the message for the key.
struct Number {
  double value = 0.0;
  std::string problem;
};
Number read_number(const toml::node& n);

}  // namespace quadbench::toml_errors
