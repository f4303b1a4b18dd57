// io/format.hpp: numbers in messages are the shortest round-trip decimal
// (issue 11), never std::to_string's fixed "%f" ("0.000000" for 1e-300).
#include "io/format.hpp"
#include "scenario/loader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

namespace test_format {

using quadbench::format_number;

TEST(Format, ShortestRoundTripForms) {
  EXPECT_EQ(format_number(1e-300), "1e-300");
  EXPECT_EQ(format_number(0.001), "0.001");
  EXPECT_EQ(format_number(2.5), "2.5");
  EXPECT_EQ(format_number(15.0), "15");
  EXPECT_EQ(format_number(1e22), "1e+22");
  EXPECT_EQ(format_number(-0.0), "-0");
  EXPECT_EQ(format_number(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::denorm_min()), "-5e-324");
  // Round trip for the longest forms.
  for (double v : {std::numeric_limits<double>::max(), -2.2250738585072014e-308, 1.0 / 3.0})
    EXPECT_EQ(std::stod(format_number(v)), v);
}

// The loader's messages use it: a tiny step is shown as written.
TEST(Format, LoaderMessagesShowTheValue) {
  std::ifstream in(std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/hybrid_flip.toml");
  const std::string base((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    quadbench::parse_scenario(base, "hybrid_flip.toml", {"simulation.dt=-1e-300"});
    FAIL() << "dt = -1e-300 accepted";
  } catch (const quadbench::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("-1e-300"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("0.000000"), std::string::npos) << e.what();
  }
  try {
    quadbench::parse_scenario(base, "hybrid_flip.toml", {"initial.attitude={axis=[1,0,0],angle_deg=1e308}"});
    FAIL() << "angle_deg = 1e308 accepted (its rotation is NaN)";
  } catch (const quadbench::ConfigError& e) {
    EXPECT_EQ(e.key(), "initial.attitude.angle_deg (from --set)") << e.what();
    EXPECT_NE(std::string(e.what()).find("1e+308"), std::string::npos) << e.what();
  }
}

}  // namespace test_format
