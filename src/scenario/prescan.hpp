// The byte-level pre-scan that runs before toml++ 3.3.0 sees any TOML text
// (scenario files, --set values, sweep files).
//
// toml++ 3.3.0 has inputs that crash it, trip its internal assertions
// (builds without NDEBUG) or reach undefined behaviour (builds with NDEBUG,
// where its assertions are turned into optimiser assumptions).  Each guard in
// prescan.cpp names the input that motivated it; all were reproduced under
// -fsanitize=address,undefined (tests/RELIABILITY.md case 8, "Traps").  The refusals
// are listed for users in scenarios/SCHEMA.md, "Input limits and refused
// bytes".
#pragma once

#include "scenario/loader.hpp"

#include <cstddef>
#include <string>
#include <string_view>

namespace quadbench {

// Largest configuration file read or pre-scanned (1 MiB).
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;

// prescan_toml (declared in scenario/loader.hpp) runs the guards; throws
// ConfigError with line:column, returns the offset after a byte-order mark.

// A short, printable rendering of user text for messages: quoted, control
// characters as \xNN, cut after max_len characters with "...".
std::string show_text(std::string_view s, std::size_t max_len = 60);

}  // namespace quadbench
