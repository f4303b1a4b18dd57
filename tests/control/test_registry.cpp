// The controller registry (control/registry.hpp): the built-in laws declare
// what they own, the declarations agree with the schema, and a law
// registered from outside src/ is selected by controller.type with its own
// keys, events and Lyapunov functions.
#include "analysis/lyapunov.hpp"
#include "control/controller.hpp"
#include "control/registry.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "scenario/schema.hpp"
#include "sim/closed_loop.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadbench::test_registry {
namespace {

namespace sk = schema;

Scenario helix(const std::vector<std::string>& overrides) {
  return load_scenario(std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/helix.toml", overrides);
}

// The schema row a law's key names (controller.* by its last part).
const sk::Key* schema_row(const std::string& key) {
  const std::string dotted = key.find('.') == std::string::npos ? "controller." + key : key;
  for (const sk::Key& k : sk::keys())
    if (k.name == dotted) return &k;
  return nullptr;
}

TEST(ControllerRegistry, BuiltInLawsDeclareKeysTheSchemaHas) {
  std::vector<std::string> names;
  for (const ControlLawInfo& law : controller_registry())
    if (law.built_in) names.push_back(law.name);
  EXPECT_EQ(names, (std::vector<std::string>{"gtc", "qoatc", "hybrid_paper", "hybrid_geometric"}));
  std::set<std::string> read;
  for (const ControlLawInfo& law : controller_registry()) {
    if (!law.built_in) continue;
    ASSERT_TRUE(law.make) << law.name;
    EXPECT_FALSE(law.summary.empty()) << law.name;
    EXPECT_FALSE(law.lyapunov.empty()) << law.name;
    for (const std::string& key : law.keys) {
      const sk::Key* row = schema_row(key);
      ASSERT_NE(row, nullptr) << law.name << " reads \"" << key << "\", which the schema lacks";
      EXPECT_TRUE(row->law_specific) << key << " applies to every law: " << law.name << " need not list it";
      read.insert(std::string(row->name));
    }
    // Lee's construction of Rd reads the heading ψd; its events need the
    // thrust without the attitude law.
    if (law.thrust_axis) {
      EXPECT_TRUE(law.reads("reference.position.heading")) << law.name;
      Scenario s = helix({});
      s.controller.type = law.name;
      for (const sk::Key& own : law.own_keys)  // what the loader would have kept
        s.controller.law_values.emplace_back(std::string(own.leaf()), own.owned_default.value_or(sk::Value{}));
      EXPECT_TRUE(law.make(s)->has_thrust_command()) << law.name;
    }
  }
  // No schema row is specific to a law that no law reads.
  for (const sk::Key& k : sk::keys()) {
    if (k.law_specific) {
      EXPECT_TRUE(read.count(std::string(k.name))) << k.name << " is read by no law";
    }
  }
}

TEST(ControllerRegistry, RegistrationRefusesBadEntries) {
  ControlLawInfo nameless;
  nameless.make = [](const Scenario&) -> std::shared_ptr<const ControlLaw> { return nullptr; };
  EXPECT_THROW(register_controller(nameless), std::invalid_argument);
  ControlLawInfo taken = nameless;
  taken.name = "gtc";
  EXPECT_THROW(register_controller(taken), std::invalid_argument);
  ControlLawInfo no_factory;
  no_factory.name = "registry_test_no_factory";
  EXPECT_THROW(register_controller(no_factory), std::invalid_argument);
  EXPECT_EQ(find_controller("registry_test_no_factory"), nullptr);
  EXPECT_THROW(controller_info("no_such_law"), std::invalid_argument);
  // Own keys: one-level generic controller.* rows with no store; an
  // optional one needs its default.
  ControlLawInfo own = nameless;
  own.name = "registry_test_bad_own_key";
  own.own_keys = {{.name = "vehicle.drag_scale", .type = sk::Type::number, .need = sk::Need::required}};
  EXPECT_THROW(register_controller(own), std::invalid_argument);
  own.own_keys = {{.name = "controller.window", .type = sk::Type::window, .need = sk::Need::required}};
  EXPECT_THROW(register_controller(own), std::invalid_argument);
  own.own_keys = {{.name = "controller.scale", .type = sk::Type::number, .need = sk::Need::optional}};
  EXPECT_THROW(register_controller(own), std::invalid_argument);
  own.own_keys = {{.name = "controller.scale", .type = sk::Type::number, .need = sk::Need::conditional}};
  EXPECT_THROW(register_controller(own), std::invalid_argument);
  EXPECT_EQ(find_controller("registry_test_bad_own_key"), nullptr);
}

// GTC written against the Controller interface (as a user would copy it).
class GtcAsAUserLaw final : public Controller {
 public:
  ControlOutput compute(const ControllerInput& in) const override {
    return control_gtc(in.params, in.vehicle, in.position, in.x, in.applied, nullptr);
  }
};

// Registered once per process, under a name of its own, with GTC's keys
// but no events: the closed loop must take every fact from this entry.
const ControlLawInfo& user_law() {
  static const ControlLawInfo& info = [] () -> const ControlLawInfo& {
    ControlLawInfo law;
    law.name = "registry_test_gtc";
    law.summary = "GTC through the Controller interface";
    law.model = Model::full;
    law.keys = {"kx", "kv", "kR", "feedforward", "reference.position.heading"};
    law.lyapunov = {LyapunovFunction::V1, LyapunovFunction::V2};
    law.make = [](const Scenario&) { return law_from_controller(std::make_shared<GtcAsAUserLaw>()); };
    register_controller(law);
    return controller_info("registry_test_gtc");
  }();
  return info;
}

TEST(ControllerRegistry, RegisteredLawIsSelectedByTypeAndKeepsWhatItDeclares) {
  const ControlLawInfo& info = user_law();
  EXPECT_FALSE(info.built_in);
  const std::vector<std::string> fixed = {"simulation.integrator=\"rk4\"", "simulation.dt=0.01"};
  std::vector<std::string> by_name = fixed;
  by_name.push_back("controller.type=\"registry_test_gtc\"");
  const Scenario s_user = helix(by_name);
  const Scenario s_gtc = helix(fixed);
  const ClosedLoop user(s_user);
  const ClosedLoop gtc(s_gtc);
  EXPECT_EQ(user.law_info().name, "registry_test_gtc");
  EXPECT_EQ(user.custom_controller(), nullptr);
  // It owns no events (GTC's thrust_singular is GTC's), and its Lyapunov
  // functions are the ones it declared.
  EXPECT_TRUE(user.state_events().empty());
  EXPECT_FALSE(gtc.state_events().empty());
  EXPECT_EQ(applicable_lyapunov_functions(user), (std::vector<LyapunovFunction>{LyapunovFunction::V1, LyapunovFunction::V2}));
  // The same law, so the same trajectory bit for bit.
  const RunSettings settings = RunSettings::from(s_gtc.simulation);
  const RunResult a = find_integrator("rk4").make()->run(gtc, settings);
  const RunResult b = find_integrator("rk4").make()->run(user, settings);
  ASSERT_TRUE(a.completed() && b.completed()) << a.reason << b.reason;
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    ASSERT_EQ(a.samples[i].x.p, b.samples[i].x.p) << "row " << i;
    ASSERT_EQ(a.samples[i].x.R, b.samples[i].x.R) << "row " << i;
  }
  const LyapunovAnalysis lyap = analyse_lyapunov(user, b);
  ASSERT_EQ(lyap.functions.size(), 2u);
  EXPECT_NE(lyap.find(LyapunovFunction::V2), nullptr);
  EXPECT_EQ(lyap.find(LyapunovFunction::V_gtc), nullptr);
}

// A law registered with keys of its own (ControlLawInfo::own_keys).
const ControlLawInfo& law_with_own_keys() {
  static const ControlLawInfo& info = []() -> const ControlLawInfo& {
    ControlLawInfo law = user_law();
    law.name = "registry_test_own_keys";
    sk::Value half;
    half.choice = 1;
    law.own_keys = {
        {.name = "controller.gain_scale", .type = sk::Type::number, .need = sk::Need::required,
         .range = {.min = {.value = 0.0, .open = true}}, .unit = "1", .doc = "a test key"},
        {.name = "controller.variant", .type = sk::Type::choice, .choices = {"full", "half"}, .doc = "a test key",
         .owned_default = half},
    };
    register_controller(law);
    return controller_info("registry_test_own_keys");
  }();
  return info;
}

TEST(ControllerRegistry, OwnKeysAreCheckedAndKeptForTheLaw) {
  const ControlLawInfo& info = law_with_own_keys();
  EXPECT_TRUE(info.reads("gain_scale"));
  EXPECT_TRUE(info.own_keys[0].law_owned);
  const std::string type = "controller.type=\"registry_test_own_keys\"";
  const Scenario s = helix({type, "controller.gain_scale=2.5"});
  EXPECT_EQ(s.controller.law_value("gain_scale").number, 2.5);
  EXPECT_EQ(s.controller.law_value("variant").choice, 1u);  // the default
  EXPECT_EQ(helix({type, "controller.gain_scale=1", "controller.variant=\"full\""}).controller.law_value("variant").choice,
            0u);
  EXPECT_THROW(s.controller.law_value("kx"), std::logic_error);
  const auto refusal = [](const std::vector<std::string>& overrides) -> std::string {
    try {
      helix(overrides);
    } catch (const ConfigError& e) {
      return e.key() + ": " + e.problem();
    }
    return "accepted";
  };
  EXPECT_NE(refusal({type}).find("controller.gain_scale: missing required key"), std::string::npos) << refusal({type});
  EXPECT_NE(refusal({type, "controller.gain_scale=0"}).find("must be > 0, got 0"), std::string::npos)
      << refusal({type, "controller.gain_scale=0"});
  EXPECT_NE(refusal({type, "controller.gain_scale=true"}).find("controller.gain_scale"), std::string::npos);
  EXPECT_NE(refusal({type, "controller.gain_scale=1", "controller.variant=\"quarter\""}).find("controller.variant"),
            std::string::npos);
  // Another law's own key is not applicable, and named as such.
  const std::string on_gtc = refusal({"controller.gain_scale=1"});
  EXPECT_NE(on_gtc.find("not applicable to controller type \"gtc\""), std::string::npos) << on_gtc;
  // A built-in law's own key is a row of the schema (SCHEMA.md lists it).
  const sk::Key* row = schema_row("omega_feedforward");
  ASSERT_NE(row, nullptr);
  EXPECT_TRUE(row->law_owned);
  EXPECT_EQ(schema_row("gain_scale"), nullptr);
}

TEST(ControllerRegistry, KeysALawDoesNotDeclareAreRefusedWithTheirLine) {
  user_law();
  // kq is a key of the quaternion laws, not of this one.
  try {
    helix({"controller.type=\"registry_test_gtc\"", "controller.kq=1"});
    FAIL() << "controller.kq was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key().rfind("controller.kq", 0), 0u) << e.key();
    EXPECT_NE(e.problem().find("not applicable to controller type \"registry_test_gtc\""), std::string::npos)
        << e.problem();
  }
  // A misspelt type names the registered laws.
  try {
    helix({"controller.type=\"registry_test_gtcc\""});
    FAIL() << "an unknown type was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key().rfind("controller.type", 0), 0u) << e.key();
    EXPECT_NE(e.problem().find("did you mean \"registry_test_gtc\""), std::string::npos) << e.problem();
  }
}

}  // namespace
}  // namespace quadbench::test_registry
