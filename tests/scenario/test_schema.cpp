// Tests of the scenario schema table (src/scenario/schema.cpp): the
// checked-in scenarios/SCHEMA.md is exactly what `quadbench schema
// --markdown` generates from it, every key is documented, and every shipped
// scenario loads under it.
#include "scenario/loader.hpp"
#include "control/registry.hpp"
#include "scenario/schema.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace test_schema {

namespace qb = quadbench;
namespace sk = quadbench::schema;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

bool numeric(sk::Type t) { return t == sk::Type::number || t == sk::Type::integer || t == sk::Type::vec3; }

}  // namespace

TEST(Schema, SchemaMdIsGeneratedFromTheTable) {
  const fs::path path = fs::path(QUADBENCH_SOURCE_DIR) / "scenarios" / "SCHEMA.md";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string generated = sk::markdown();
  if (file == generated) return;
  const std::vector<std::string> a = lines_of(file), b = lines_of(generated);
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  ADD_FAILURE() << path.string() << " differs from the schema table, first at line " << i + 1 << ":\n  file:      "
                << (i < a.size() ? a[i] : "<end of file>") << "\n  generated: "
                << (i < b.size() ? b[i] : "<end of file>")
                << "\nRegenerate it: quadbench schema --markdown > scenarios/SCHEMA.md";
}

TEST(Schema, EveryKeyIsDocumentedOnce) {
  std::set<std::string> names;
  for (const sk::Key& k : sk::keys()) {
    SCOPED_TRACE(std::string(k.name));
    EXPECT_TRUE(names.insert(std::string(k.name)).second) << "spelled twice";
    EXPECT_FALSE(k.doc.empty());
    if (numeric(k.type) || k.type == sk::Type::profile) {
      EXPECT_FALSE(k.unit.empty()) << "a number needs its unit";
    }
    if (k.type == sk::Type::choice) {
      EXPECT_FALSE(k.choices.empty());
    }
    if (k.need == sk::Need::conditional) {
      EXPECT_FALSE(k.when.empty()) << "say when it is required";
    }
    // A key the loader reads generically must say where it goes.
    // (A law's own key goes to ControllerParams::law_values.)
    if (sk::is_generic(k.type) && k.need != sk::Need::conditional && !k.store && !k.term && !k.law_owned) {
      const std::string_view p = k.parent();
      // The experiment tables are read into model/experiment.hpp by
      // scenario/experiment.cpp, not through an accessor.
      const std::string_view top = p.substr(0, p.find('.'));
      EXPECT_TRUE(p == "window" || p == "profile" || p == "initial.attitude" || top == "benchmark" ||
                  top == "expect" || top == "report")
          << "no accessor";
    }
    // Every parent is a table of the schema (or one of the shapes).
    const std::string_view p = k.parent();
    if (!p.empty() && p != "profile" && p != "term" && p != "window") {
      const sk::Key& parent = sk::key(p);
      EXPECT_TRUE(parent.type == sk::Type::table || parent.type == sk::Type::tables ||
                  parent.type == sk::Type::attitude)
          << p;
    }
  }
  EXPECT_THROW(sk::key("vehicle.nonesuch"), std::logic_error);
}

TEST(Schema, AllowedListsComeFromTheTable) {
  EXPECT_EQ(sk::children(""), (std::vector<std::string>{"scenario", "vehicle_file", "vehicle", "controller", "reference",
                                                         "initial", "cutoff", "simulation", "sensor", "environment",
                                                         "benchmark",
                                                         "expect", "report"}));
  // Which keys a controller type has: the "not applicable" refusal lists them.
  const std::vector<std::string> gtc = sk::children("controller", &qb::controller_info("gtc"));
  EXPECT_NE(std::find(gtc.begin(), gtc.end(), "kR"), gtc.end());
  EXPECT_EQ(std::find(gtc.begin(), gtc.end(), "kq"), gtc.end());
  const qb::ConfigError e = [&] {
    try {
      qb::load_scenario(std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/helix.toml", {"controller.kq=1"});
    } catch (const qb::ConfigError& err) {
      return err;
    }
    return qb::ConfigError("", 0, 0, "", "no error");
  }();
  std::string own;
  for (const std::string& k : gtc)
    if (k != "type") own += (own.empty() ? "" : ", ") + k;
  EXPECT_EQ(e.problem(), "not applicable to controller type \"gtc\" (its keys: " + own + ")");
  // A term's keys follow its kind.
  EXPECT_EQ(sk::children("term", nullptr, sk::kind_bit(qb::ProfileTerm::Kind::step)),
            (std::vector<std::string>{"kind", "start", "amount"}));
}

TEST(Schema, DefaultsInSchemaMdAreTheScenarioDefaults) {
  // SCHEMA.md's default column reads the default-constructed Scenario
  // through each key's accessor, so the two cannot disagree; check a few.
  sk::Value v;
  ASSERT_TRUE(sk::key("simulation.rtol").store.get(qb::Scenario{}, v));
  EXPECT_EQ(v.number, qb::SimulationSettings{}.rtol);
  ASSERT_TRUE(sk::key("simulation.integrator").store.get(qb::Scenario{}, v));
  EXPECT_EQ(v.text, qb::kScenarioDefaultIntegrator);
  ASSERT_TRUE(sk::key("controller.heading_margin").store.get(qb::Scenario{}, v));
  EXPECT_EQ(v.number, qb::kDefaultHeadingMargin);
  EXPECT_FALSE(sk::key("controller.c1").store.get(qb::Scenario{}, v)) << "absent by default";
  EXPECT_FALSE(sk::key("sensor.seed").store.get(qb::Scenario{}, v)) << "no [sensor] by default";
  const std::string md = sk::markdown();
  EXPECT_NE(md.find("| `max_steps` | integer | steps | no | `10000000` |"), std::string::npos);
}

TEST(Schema, EveryShippedScenarioLoads) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(QUADBENCH_SOURCE_DIR) / "scenarios")) {
    if (entry.path().extension() != ".toml") continue;
    ++n;
    EXPECT_NO_THROW(qb::load_scenario(entry.path().string())) << entry.path();
  }
  EXPECT_GE(n, 10);
}

}  // namespace test_schema
