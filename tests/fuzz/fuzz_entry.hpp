// The entry points the fuzz targets and tests/test_fuzz_regressions.cpp share,
// so that a crash file found by libFuzzer is replayed through exactly the
// same call by the normal (gcc) test build.
//
// Both go through quadbench::parse_scenario: the function load_scenario (and
// so the CLI's `quadbench run FILE --set ...`) calls after reading the file.
// It runs the pre-scanner that protects toml++, toml++ itself, the --set
// override parser and the validator.  The only thing the fuzzers leave out is
// load_scenario's file I/O (stat, fopen, fread, the 1 MiB read cap), which
// does not depend on the bytes.
#pragma once

#include "scenario/loader.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench::fuzz {

// A scenario file's bytes, parsed as the file "<fuzz>".
inline void scenario_bytes(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)parse_scenario(text, "<fuzz>");
}

// --set overrides: one override per line of the input (as if each line were
// one `--set LINE` argument), applied to a valid base scenario.  A line may
// contain any byte but '\n'; an input without a newline is one override.
inline std::vector<std::string> split_overrides(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> out;
  std::string cur;
  for (std::size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == '\n') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

inline void set_overrides(std::string_view base_scenario, const std::uint8_t* data, std::size_t size) {
  (void)parse_scenario(base_scenario, "<base>", split_overrides(data, size));
}

}  // namespace quadbench::fuzz
