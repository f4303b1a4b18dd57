// Numbers in messages (issue 11): the shortest decimal that reads back to
// the same double, e.g. "1e-300", "0.001", "2.5", "1e+22", "nan", "-inf".
//
// std::to_string(double) is printf's "%f": it writes 1e-300 as "0.000000"
// and 1e22 as "10000000000000000000000.000000", so a message like
// "dt = 0.000000 is below the time resolution" hides the very value it is
// about.  std::to_chars without a precision gives the shortest round-trip
// form (%g-like, but never loses digits) and does not depend on the locale.
#pragma once

#include <charconv>
#include <string>

namespace quadbench {

inline std::string format_number(double v) {
  // 32 bytes hold the longest shortest form ("-2.2250738585072014e-308" is 24).
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace quadbench
