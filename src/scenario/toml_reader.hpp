// The one reader of TOML configuration files: typed accessors over toml++
// nodes for scenario files (scenario/loader.cpp), their experiment tables
// (scenario/experiment.cpp) and sweep files (sweep/sweep_file.cpp).
//
// Every refusal is a ConfigError "<file>:<line>:<column>: <dotted.key>:
// <problem>" (scenario/loader.hpp) in one dialect (scenarios/SCHEMA.md,
// "Types used below"): "expected a number, got a string \"x\"", "must be
// true or false, got an integer", "must be one of \"a\", \"b\", got \"c\"
// (did you mean \"a\"?)", "missing required key", "unknown key (did you mean
// \"kR\"?)", and the range messages of schema::Range ("must be > 0, got -1",
// "must satisfy 0 <= audit <= 1, got 2").  A value that came from a --set
// override has no line in the file and is named "key (from --set)".
#pragma once

#include "model/experiment.hpp"
#include "model/scenario.hpp"
#include "scenario/loader.hpp"
#include "scenario/schema.hpp"

#include <toml++/toml.h>

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench::toml_reader {

// A table and its dotted path ("" for the document root).
struct Table {
  const toml::table* t;
  std::string path;
};

// "path.key", with control characters in `key` escaped and long keys cut.
std::string join(const std::string& path, std::string_view key);

// Parses TOML text after the byte-level guards (prescan_toml); a syntax
// error becomes a ConfigError at its line:column.  `file` is toml++'s source
// name, `shown_file` the file named in messages.
toml::table parse(std::string_view text, const std::string& file, const std::string& shown_file);
// prescan_toml, then parse (a byte-order mark skipped).
toml::table parse_document(std::string_view text, const std::string& source_name);

class Reader {
 public:
  // `touched`: the dotted paths --set overrides wrote (none for a sweep
  // file); must outlive the reader.
  explicit Reader(const std::string& file, const std::set<std::string>& touched = no_overrides());

  const std::string& file() const { return file_; }

  // ---------------------------------------------------------- failing --
  // True when a --set override wrote `key` or a table above it.
  bool from_set(const std::string& key) const;
  [[noreturn]] void fail_src(const toml::source_region* src, const std::string& key, const std::string& problem) const;
  [[noreturn]] void fail(const toml::node* n, const std::string& key, const std::string& problem) const;
  // Where a node stands in the file ({} for a --set value).
  SourcePosition position(const toml::node* n) const;
  // Location for "missing key" errors: the table (unknown for the root).
  const toml::source_region* where(const Table& t) const;

  // ---------------------------------------------------------- keys --
  // Explains why a key that exists elsewhere is not accepted here ("" : unknown).
  using Refusal = std::function<std::string(std::string_view)>;
  // Refuses every key of `t` not in `allowed`, with a "did you mean".
  void check_keys(const Table& t, const std::vector<std::string>& allowed, const Refusal& refusal = nullptr) const;

  const toml::node* opt(const Table& t, std::string_view key) const { return t.t->get(key); }
  // "missing required key" + `why` at the table.
  const toml::node* req(const Table& t, std::string_view key, const std::string& why = "") const;
  // Sub-table `key` of `parent`: "missing required table [a.b]" + `why`
  // when required and absent, "expected a table, got ..." when not a table.
  std::optional<Table> table(const Table& parent, std::string_view key, bool required, const std::string& why = "") const;
  // Node `n` as the table `key` (an element of an array of tables).
  Table table(const toml::node& n, const std::string& key) const;

  // ---------------------------------------------------------- values --
  // A finite number, -0.0 stored as +0.0.
  double number(const toml::node& n, const std::string& key) const;
  // Same, -0.0 kept (so that "must be > 0" can refuse it).
  double raw_number(const toml::node& n, const std::string& key) const;
  long integer(const toml::node& n, const std::string& key) const;
  bool boolean(const toml::node& n, const std::string& key) const;
  std::string string(const toml::node& n, const std::string& key) const;
  // One of `options`, with a "did you mean" for a near miss.
  std::string choice(const toml::node& n, const std::string& key, const std::vector<std::string>& options) const;
  // An array of any length; "expected <what>, got ..." otherwise.
  const toml::array& array(const toml::node& n, const std::string& key, const std::string& what) const;
  // An array of exactly `size` elements.
  const toml::array& array_of(const toml::node& n, const std::string& key, std::size_t size,
                              const std::string& what) const;
  Vec3 vec3(const toml::node& n, const std::string& key) const;
  template <std::size_t N>
  std::array<double, N> numbers(const toml::node& n, const std::string& key) const {
    const toml::array& a = array_of(n, key, N, "an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = number(a[i], key + "[" + std::to_string(i) + "]");
    return out;
  }

  // ---------------------------------------------------------- schema --
  // The value of a sibling key a range refers to (Bound::ref), if it has one.
  using RefLookup = std::function<std::optional<double>(std::string_view)>;
  // Node `n` checked against schema entry `k` (type, range, choices);
  // `shown` is the dotted key for messages.  Generic types only
  // (schema::is_generic).
  schema::Value value(const toml::node& n, const schema::Key& k, const std::string& shown,
                      const RefLookup& ref = nullptr) const;
  // A finite number within `r`; -0.0 is kept for the checks and stored as +0.0.
  double checked_number(const toml::node& n, const schema::Range& r, const std::string& shown,
                        const RefLookup& ref = nullptr) const;
  // The schema key `dotted` of table `t`, when present: value() at
  // `t.path + "." + leaf`.
  std::optional<schema::Value> optional_value(const Table& t, std::string_view dotted,
                                              const RefLookup& ref = nullptr) const;

 private:
  static const std::set<std::string>& no_overrides();
  void check_range(const toml::node& n, const schema::Range& r, const std::string& shown, double v,
                   const RefLookup& ref, const std::string& got, bool integer) const;

  const std::string& file_;
  const std::set<std::string>& touched_;
};

}  // namespace quadbench::toml_reader
