// CSV pieces shared by every CSV writer (trajectory.csv, sweep.csv,
// lyapunov.csv, ...): numbers as the shortest decimal that reads back to
// the same double, in the C locale (tests/RELIABILITY.md case 25; non-finite values are
// the tokens "nan", "inf", "-inf" std::to_chars gives, the same spelling
// as in every JSON file: io/json.hpp), and RFC 4180 quoting of text.
//
// The appenders write into a caller's buffer and allocate nothing once it
// has room (the streaming trajectory writer's hot path).
#pragma once

#include <charconv>
#include <string>
#include <string_view>

namespace quadbench {

// Appends the shortest round-trip form of `v` (at most 24 characters).
inline void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

inline void append_int(std::string& out, long v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// RFC 4180: a field with a comma, quote or line break is quoted, quotes doubled.
inline void append_csv_field(std::string& out, std::string_view s) {
  if (s.find_first_of(",\"\n\r") == std::string_view::npos) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

}  // namespace quadbench
