#include "control/registry.hpp"

#include <stdexcept>
#include <string>

namespace quadbench {

// The built-in laws, in the order `quadbench list` and SCHEMA.md show them:
// one line each, the function its file under control/laws/ defines.
#define QUADBENCH_BUILTIN_CONTROL_LAWS(X) \
  X(gtc_law)                              \
  X(qoatc_law)                            \
  X(hybrid_paper_law)                     \
  X(hybrid_geometric_law)

#define QUADBENCH_DECLARE_LAW(f) ControlLawInfo f();
QUADBENCH_BUILTIN_CONTROL_LAWS(QUADBENCH_DECLARE_LAW)
#undef QUADBENCH_DECLARE_LAW

namespace {

// own_keys (control/law.hpp): one-level generic controller.* rows with no
// store, marked law-owned and listed among the law's keys.
void adopt_own_keys(ControlLawInfo& law) {
  for (schema::Key& k : law.own_keys) {
    const std::string where = "controller type \"" + law.name + "\": own key \"" + std::string(k.name) + "\"";
    if (k.parent() != "controller") throw std::invalid_argument(where + " is not named controller.<name>");
    if (!schema::is_generic(k.type)) throw std::invalid_argument(where + " is not a number, integer, boolean, string, choice or vec3");
    if (k.store || k.term || k.profile) throw std::invalid_argument(where + " has a store: its value goes to law_values");
    if (k.need == schema::Need::conditional) throw std::invalid_argument(where + " is conditional: give it a default or require it");
    if (k.need == schema::Need::optional && !k.owned_default)
      throw std::invalid_argument(where + " is optional without an owned_default");
    k.law_owned = true;
    k.law_specific = true;
    if (!law.reads(k.leaf())) law.keys.emplace_back(k.leaf());
  }
}

std::deque<ControlLawInfo>& mutable_registry() {
#define QUADBENCH_LIST_LAW(f) f(),
  static std::deque<ControlLawInfo> laws = [] {
    std::deque<ControlLawInfo> built_in{QUADBENCH_BUILTIN_CONTROL_LAWS(QUADBENCH_LIST_LAW)};
    for (ControlLawInfo& law : built_in) {
      law.built_in = true;
      adopt_own_keys(law);
    }
    return built_in;
  }();
#undef QUADBENCH_LIST_LAW
  return laws;
}

}  // namespace

const std::deque<ControlLawInfo>& controller_registry() { return mutable_registry(); }

const ControlLawInfo* find_controller(std::string_view name) {
  for (const ControlLawInfo& law : controller_registry())
    if (law.name == name) return &law;
  return nullptr;
}

const ControlLawInfo& controller_info(std::string_view name) {
  if (const ControlLawInfo* law = find_controller(name)) return *law;
  std::string names;
  for (const ControlLawInfo& law : controller_registry()) names += (names.empty() ? "" : ", ") + law.name;
  throw std::invalid_argument("unknown controller type \"" + std::string(name) + "\" (known: " + names + ")");
}

void register_controller(ControlLawInfo info) {
  if (info.name.empty()) throw std::invalid_argument("register_controller: the law has no name");
  if (find_controller(info.name))
    throw std::invalid_argument("register_controller: controller type \"" + info.name + "\" is already registered");
  if (!info.make) throw std::invalid_argument("register_controller: \"" + info.name + "\" has no factory (make)");
  info.built_in = false;
  adopt_own_keys(info);
  mutable_registry().push_back(std::move(info));
}

}  // namespace quadbench
