// Scenario files as text, for the tests that edit TOML and check what the
// loader says about it (file, line and key).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>

namespace quadbench::testing {

// A minimal valid scenario file: GTC holding hover at (0, 0, 1) from rest
// there.  Each field is spelled as in a file: a value, or the body of a
// section.  The defaults are the loader tests' base scenario.
struct HoverScenarioText {
  std::string name = "base";
  std::string description = "a minimal valid GTC scenario for the tests";
  std::string inertia = "[0.558e-2, 0.557e-2, 1.05e-2]";
  std::string rotors;  // the body of [vehicle.rotors]; empty: no rotors
  std::string kx = "[4.0, 4.0, 4.0]";
  std::string kv = "[2.0, 2.0, 2.0]";
  std::string initial_extra;  // lines after [initial]'s four
  std::string simulation = "t_final = 5.0\noutput_step = 0.01\nmax_steps = 1000\n";

  std::string text() const {
    std::string s = "[scenario]\nname = \"" + name + "\"\ndescription = \"" + description +
                    "\"\nmodel = \"full\"\n\n[vehicle]\nmass = 0.5\ngravity = 9.81\ninertia = " + inertia + "\n";
    if (!rotors.empty()) s += "\n[vehicle.rotors]\n" + rotors;
    s += "\n[controller]\ntype = \"gtc\"\nkx = " + kx + "\nkv = " + kv +
         "\nkR = 0.6\nkOmega = 0.1\nfeedforward = \"exact\"\n\n"
         "[reference.position]\nx = 0.0\ny = 0.0\nz = 1.0\nheading = 0.0\n\n"
         "[initial]\nposition = [0.0, 0.0, 1.0]\nvelocity = [0.0, 0.0, 0.0]\n"
         "angular_velocity = [0.0, 0.0, 0.0]\nattitude = { euler_deg = [0.0, 0.0, 0.0] }\n" +
         initial_extra + "\n[simulation]\n" + simulation;
    return s;
  }
};

// `text` with its first `from` replaced by `to`; a failure if there is none.
inline std::string with(std::string text, std::string_view from, std::string_view to) {
  const auto p = text.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) text.replace(p, from.size(), to);
  return text;
}

// 1-based line of the first occurrence of `needle` in `text`.
inline int line_of(const std::string& text, std::string_view needle) {
  const auto p = text.find(needle);
  EXPECT_NE(p, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(p), '\n'));
}

}  // namespace quadbench::testing
