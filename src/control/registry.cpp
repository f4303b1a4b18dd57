#include "control/registry.hpp"

#include <stdexcept>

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

std::deque<ControlLawInfo>& mutable_registry() {
#define QUADBENCH_LIST_LAW(f) f(),
  static std::deque<ControlLawInfo> laws = [] {
    std::deque<ControlLawInfo> built_in{QUADBENCH_BUILTIN_CONTROL_LAWS(QUADBENCH_LIST_LAW)};
    for (ControlLawInfo& law : built_in) law.built_in = true;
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
  mutable_registry().push_back(std::move(info));
}

}  // namespace quadbench
