// Tests of the one TOML reader (src/scenario/toml_reader.hpp): each
// accessor's refusal is a ConfigError at the value's file:line:column and
// dotted key, in the dialect of the scenario loader, for scenario files,
// their experiment tables and sweep files alike.
#include "scenario/toml_reader.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <set>
#include <string>
#include <vector>

namespace quadbench::toml_reader::test_toml_reader {
namespace {

const std::string kFile = "x.toml";

// The ConfigError `f` throws on the table of `text` (FAIL when none).
ConfigError refusal(const std::string& text, const std::function<void(const Reader&, const Table&)>& f,
                    const std::set<std::string>& touched = {}) {
  const toml::table doc = parse_document(text, kFile);
  const Reader r(kFile, touched);
  try {
    f(r, Table{&doc, ""});
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return ConfigError("", 0, 0, "", "");
}

TEST(TomlReader, EachAccessorRefusesInOneDialect) {
  struct Case {
    std::string text;
    std::function<void(const Reader&, const Table&)> read;
    std::string what;  // the whole message
  };
  const std::vector<Case> cases = {
      {"a = \"1\"\n", [](const Reader& r, const Table& t) { r.number(*r.req(t, "a"), "a"); },
       "x.toml:1:5: a: expected a number, got a string \"1\""},
      {"a = inf\n", [](const Reader& r, const Table& t) { r.number(*r.req(t, "a"), "a"); },
       "x.toml:1:5: a: must be a finite number, got inf"},
      {"a = 1.5\n", [](const Reader& r, const Table& t) { r.integer(*r.req(t, "a"), "a"); },
       "x.toml:1:5: a: must be an integer, got the float 1.5"},
      {"a = 1\n", [](const Reader& r, const Table& t) { r.boolean(*r.req(t, "a"), "a"); },
       "x.toml:1:5: a: must be true or false, got an integer"},
      {"a = 1\n", [](const Reader& r, const Table& t) { r.string(*r.req(t, "a"), "a"); },
       "x.toml:1:5: a: must be a string, got an integer"},
      {"a = \"grd\"\n", [](const Reader& r, const Table& t) { r.choice(*r.req(t, "a"), "a", {"grid", "seed"}); },
       "x.toml:1:5: a: must be one of \"grid\", \"seed\", got \"grd\" (did you mean \"grid\"?)"},
      {"a = [1, 2]\n", [](const Reader& r, const Table& t) { r.vec3(*r.req(t, "a"), "a"); },
       "x.toml:1:5: a: expected an array of 3 numbers, got an array of 2 elements"},
      {"[t]\nb = 1\n", [](const Reader& r, const Table& t) { r.req(*r.table(t, "t", true), "a"); },
       "x.toml:1:1: t.a: missing required key"},
      {"b = 1\n", [](const Reader& r, const Table& t) { r.table(t, "t", true); },
       "x.toml: t: missing required table [t]"},
      {"t = 1\n", [](const Reader& r, const Table& t) { r.table(t, "t", false); },
       "x.toml:1:5: t: expected a table, got an integer"},
      {"[t]\nstrat = 1\n", [](const Reader& r, const Table& t) { r.check_keys(*r.table(t, "t", true), {"start", "end"}); },
       "x.toml:2:1: t.strat: unknown key (did you mean \"start\"?)"},
      {"[t]\nzzz = 1\n", [](const Reader& r, const Table& t) { r.check_keys(*r.table(t, "t", true), {"start", "end"}); },
       "x.toml:2:1: t.zzz: unknown key (allowed here: start, end)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_EQ(std::string(refusal(c.text, c.read).what()), c.what);
  }
}

TEST(TomlReader, RangesComeFromTheSchema) {
  auto audit = [](const Reader& r, const Table& t) {
    (void)r.optional_value(*r.table(t, "certify", true), "certify.audit");
  };
  // certify.audit is a sweep key: read through the sweep table.
  auto sweep_audit = [](const Reader& r, const Table& t) {
    const Table c = *r.table(t, "certify", true);
    (void)r.value(*r.req(c, "audit"), schema::sweep_key("certify.audit"), "certify.audit");
  };
  EXPECT_EQ(std::string(refusal("[certify]\naudit = 1.5\n", sweep_audit).what()),
            "x.toml:2:9: certify.audit: must satisfy 0 <= audit <= 1, got 1.5");
  EXPECT_THROW(refusal("[certify]\naudit = 0.5\n", audit), std::logic_error) << "not a scenario key";
  auto order = [](const Reader& r, const Table& t) { (void)r.optional_value(*r.table(t, "report", true), "report.order"); };
  EXPECT_EQ(std::string(refusal("[report]\norder = 1001\n", order).what()),
            "x.toml:2:9: report.order: must satisfy 0 <= order <= 1000, got 1001");
}

TEST(TomlReader, AValueFromSetIsNamedSoWithoutALine) {
  const std::set<std::string> touched{"t.a"};
  const ConfigError e = refusal("[t]\na = \"1\"\n",
                                [](const Reader& r, const Table& t) {
                                  const Table tt = *r.table(t, "t", true);
                                  r.number(*r.req(tt, "a"), "t.a");
                                },
                                touched);
  EXPECT_EQ(std::string(e.what()), "x.toml: t.a (from --set): expected a number, got a string \"1\"");
  EXPECT_EQ(e.line(), 0);
}

TEST(TomlReader, SyntaxErrorsCarryTheirPosition) {
  try {
    (void)parse_document("a = \n", kFile);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(e.problem().find("TOML syntax error"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadbench::toml_reader::test_toml_reader
