// io/json.hpp: one rule for non-finite numbers in every JSON file (docs/outputs.md
// "Non-finite numbers"): "nan", "inf", "-inf" as strings, null only for "does not
// apply"; and the ordered struct macro writes members in the listed order.
#include "analysis/summary.hpp"
#include "io/json.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <optional>
#include <vector>

namespace quadbench::test_json {
namespace {

struct JsonProbe {
  double b = 0.0;
  std::optional<double> a;
  std::vector<double> c;
};
QUADBENCH_JSON_FIELDS(JsonProbe, b, a, c)

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Json, NonFiniteNumbersAreStringsAtAnyDepth) {
  nlohmann::ordered_json j;
  j["nan"] = kNan;
  j["neg_nan"] = -kNan;
  j["list"] = {1.5, kInf, -kInf};
  j["nested"]["deep"] = {{"x", kNan}};
  j["absent"] = nullptr;
  EXPECT_EQ(json_text(j),
            "{\n  \"nan\": \"nan\",\n  \"neg_nan\": \"nan\",\n  \"list\": [\n    1.5,\n    \"inf\",\n    \"-inf\"\n  ],\n"
            "  \"nested\": {\n    \"deep\": {\n      \"x\": \"nan\"\n    }\n  },\n  \"absent\": null\n}\n");
}

TEST(Json, StructMacroKeepsTheListedOrderAndAppliesTheRule) {
  const JsonProbe p{kNan, std::nullopt, {2.0, -kInf}};
  const nlohmann::ordered_json j = p;
  EXPECT_EQ(json_text(j), "{\n  \"b\": \"nan\",\n  \"a\": null,\n  \"c\": [\n    2.0,\n    \"-inf\"\n  ]\n}\n");
  const JsonProbe q{1.0, 0.25, {}};
  EXPECT_EQ(nlohmann::ordered_json(q).dump(), R"({"b":1.0,"a":0.25,"c":[]})");
}

TEST(Json, SummaryBlocksFollowTheFilesKeyOrder) {
  RunSettings s;
  s.events = EventHandling::naive;
  const nlohmann::ordered_json j = s;
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"t0", "t_final", "output_step", "rtol", "atol", "dt", "events",
                                            "project", "max_steps", "max_wall_seconds"}));
  EXPECT_EQ(j["events"], "naive");
  Counters c;
  c.heading_hold = 7;
  const nlohmann::ordered_json cj = c;
  EXPECT_EQ(cj.begin().key(), "steps");
  EXPECT_EQ(cj.size(), 18u);
  EXPECT_EQ(cj["heading_hold"], 7);
}

TEST(Json, VersionsCarryTheGivenSundials) {
  const nlohmann::ordered_json v = versions_json("9.9.9");
  EXPECT_EQ(v["sundials"], "9.9.9");
  EXPECT_TRUE(v.contains("quadbench"));
  EXPECT_TRUE(v.contains("eigen"));
}

}  // namespace
}  // namespace quadbench::test_json
