// scenarios/SCHEMA.md from the schema table (schema.cpp) and the prose that
// is not about one key (schema_prose.hpp).  `quadbench schema --markdown`
// prints it; tests/scenario/test_schema.cpp compares it with the checked-in
// file.
#include "io/format.hpp"
#include "scenario/schema.hpp"

#include "control/registry.hpp"
#include "scenario/schema_prose.hpp"

#include <string>
#include <string_view>
#include <vector>

// GCC 12 reports -Wrestrict inside libstdc++'s inlined string insert for
// `"literal" + std::string&&` (a false positive: GCC bug 105329, fixed in
// GCC 13); the concatenations here are ordinary.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace quadbench::schema {

namespace {

std::string code(std::string_view s) { return "`" + std::string(s) + "`"; }

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? std::string(sep) : "") + items[i];
  return out;
}

std::string type_text(const Key& k) {
  if (!k.shown_type.empty()) return std::string(k.shown_type);
  switch (k.type) {
    case Type::number: return "float";
    case Type::integer: return "integer";
    case Type::boolean: return "bool";
    case Type::string:
    case Type::choice: return "string";
    case Type::vec3: return "vec3";
    case Type::inertia: return "3 floats, or 3×3 array of arrays";
    case Type::profile: return "[profile](#profiles)";
    case Type::terms: return "array of term tables";
    case Type::window: return "window";
    case Type::attitude: return "table, one form (below)";
    case Type::table: return "table";
    case Type::array: return "array";
    case Type::tables: return "array of tables";
  }
  return "";
}

std::string bound_text(const Bound& b) { return b.ref.empty() ? format_number(*b.value) : std::string(b.ref); }

// The range as the loader checks it, e.g. "`> 0`", "`1e-15 <= rtol <= 1`".
std::string range_text(const Key& k) {
  const Range& r = k.range;
  std::string out;
  if (r.min.present() && r.max.present() && !r.separate) {
    const std::string sym = r.symbol.empty() ? std::string(k.leaf()) : std::string(r.symbol);
    out = code(bound_text(r.min) + (r.min.open ? " < " : " <= ") + sym + (r.max.open ? " < " : " <= ") +
               bound_text(r.max));
  } else {
    std::vector<std::string> parts;
    if (r.min.present()) parts.push_back(code((r.min.open ? "> " : ">= ") + bound_text(r.min)));
    if (r.max.present()) parts.push_back(code((r.max.open ? "< " : "<= ") + bound_text(r.max)));
    out = join(parts, ", ");
  }
  if (!out.empty() && k.type == Type::vec3) out = "each " + out;
  return out;
}

std::string constraint_text(const Key& k) {
  if (k.type == Type::choice) {
    std::vector<std::string> quoted;
    for (std::string_view c : k.choices) quoted.push_back(code("\"" + std::string(c) + "\""));
    return join(quoted, ", ");
  }
  if (k.non_empty) return "non-empty";
  return range_text(k);
}

template <class Root>
std::string stored_default(const Key& k, const Access<Root>& acc) {
  Value v;
  const Root fresh{};
  if (!acc.get || !acc.get(fresh, v)) return "";
  switch (k.type) {
    case Type::number: return code(format_number(v.number));
    case Type::integer: return code(std::to_string(v.integer));
    case Type::boolean: return code(v.boolean ? "true" : "false");
    case Type::string: return code("\"" + v.text + "\"");
    case Type::choice: return code("\"" + std::string(k.choices.at(v.choice)) + "\"");
    default: return "";
  }
}

std::string default_text(const Key& k) {
  if (!k.default_text.empty()) return std::string(k.default_text);
  if (k.need != Need::optional) return "—";
  std::string d = stored_default(k, k.store);
  if (d.empty()) d = stored_default(k, k.term);
  return d.empty() ? "absent" : d;
}

std::string need_text(const Key& k) {
  switch (k.need) {
    case Need::required: return "yes";
    case Need::optional: return "no";
    case Need::conditional: return std::string(k.when);
  }
  return "";
}

// "gtc, hybrid_geometric" from a mask over `selector`'s choices.
std::string applies_text(unsigned mask, const Key& selector) {
  std::vector<std::string> names;
  unsigned all = 0;
  for (std::size_t i = 0; i < selector.choices.size(); ++i) {
    all |= 1u << i;
    if (mask & (1u << i)) names.push_back(code(selector.choices[i]));
  }
  return (mask & all) == all ? "all" : join(names, ", ");
}

// "gtc, hybrid_geometric": the built-in laws a key applies to ("all").
std::string laws_text(const Key& k) {
  std::vector<std::string> names;
  bool all = true;
  for (const ControlLawInfo& law : controller_registry()) {
    if (!law.built_in) continue;
    if (applies_to(k, law))
      names.push_back(code(law.name));
    else
      all = false;
  }
  return all ? "all" : join(names, ", ");
}

// The key table of `parent`'s direct children.  `selector` (controller.type,
// term.kind) adds a column naming the values each key applies to.
std::string key_table(std::string_view parent, const Key* selector = nullptr) {
  std::string out = selector ? "| key | applies to | type | unit | required | default | constraint | meaning |\n"
                               "|---|---|---|---|---|---|---|---|\n"
                             : "| key | type | unit | required | default | constraint | meaning |\n"
                               "|---|---|---|---|---|---|---|\n";
  for (const Key& k : keys()) {
    if (k.parent() != parent || k.selects) continue;
    out += "| " + code(k.leaf()) + " | ";
    if (selector) out += (parent == "term" ? applies_text(k.kinds, *selector) : laws_text(k)) + " | ";
    out += type_text(k) + " | " + std::string(k.unit) + " | " + need_text(k) + " | " + default_text(k) + " | " +
           constraint_text(k) + " | " + std::string(k.doc) + " |\n";
  }
  return out + "\n";
}

std::string section(std::string_view dotted, std::string_view level = "##") {
  const Key& k = key(dotted);
  const std::string how = k.need == Need::required      ? "required"
                          : k.need == Need::optional    ? "optional"
                                                        : "conditional";
  std::string doc(k.doc);
  if (!doc.empty() && doc[0] >= 'a' && doc[0] <= 'z') doc[0] = static_cast<char>(doc[0] - 'a' + 'A');
  return std::string(level) + " `[" + std::string(dotted) + "]` — " + how + "\n\n" + doc + ".\n\n";
}

// What each term kind adds (docs/model.md §4's reference signals), by enum value.
std::string_view kind_formula(ProfileTerm::Kind kind) {
  switch (kind) {
    case ProfileTerm::Kind::step: return "`amount` for `t > start`";
    case ProfileTerm::Kind::ramp:
      return "0 before `start`, `amount·(t−start)/(end−start)` on `[start, end]`, `amount` after `end`";
    case ProfileTerm::Kind::smoothstep:
      return "as ramp, with `amount·s(τ)`, `τ = (t−start)/(end−start)`, `s = 10τ³ − 15τ⁴ + 6τ⁵` (smooth to the 2nd "
             "derivative)";
    case ProfileTerm::Kind::rate: return "`rate·(t−start)` for `t > start`";
    case ProfileTerm::Kind::sine: return "`amplitude·sin(omega·t + phase)`";
    case ProfileTerm::Kind::cosine: return "`amplitude·cos(omega·t + phase)`";
  }
  return "";
}

std::string controller_types_table() {
  std::string out = "| `type` | required keys | required or refused by other keys | optional keys |\n"
                    "|---|---|---|---|\n";
  for (const ControlLawInfo& law : controller_registry()) {
    if (!law.built_in) continue;
    std::vector<std::string> req, cond, opt;
    for (const Key& k : keys()) {
      if (k.parent() != "controller" || k.selects || !applies_to(k, law)) continue;
      (k.need == Need::required ? req : k.need == Need::conditional ? cond : opt).push_back(code(k.leaf()));
    }
    out += "| " + code("\"" + law.name + "\"") + " | " + join(req, ", ") + " | " + join(cond, ", ") + " | " +
           join(opt, ", ") + " |\n";
  }
  return out + "\n";
}

std::string term_kinds_table() {
  const Key& kind = key("term.kind");
  std::string out = "| `kind` | keys | value added |\n|---|---|---|\n";
  for (std::size_t i = 0; i < kind.choices.size(); ++i) {
    std::vector<std::string> names;
    for (const Key& k : keys())
      if (k.parent() == "term" && !k.selects && (k.kinds & (1u << i)))
        names.push_back(code(k.leaf()) + (k.need == Need::optional ? " (optional, default 0)" : ""));
    out += "| " + code("\"" + std::string(kind.choices[i]) + "\"") + " | " + join(names, ", ") + " | " +
           std::string(kind_formula(static_cast<ProfileTerm::Kind>(i))) + " |\n";
  }
  return out + "\n";
}

}  // namespace

std::string markdown() {
  std::string md = prose::kIntro;
  md += prose::kTypes;
  md += section("scenario") + key_table("scenario");
  md += section("vehicle") + key_table("vehicle");
  md += section("vehicle.saturation", "###") + key_table("vehicle.saturation");

  md += section("controller");
  md += "`type` (" + constraint_text(key("controller.type")) + ": docs/model.md §3.1–§3.4) is required and decides which "
        "other keys exist. A key of another type is refused as *not applicable*.\n\n";
  md += controller_types_table();
  md += key_table("controller", &key("controller.type"));
  md += section("controller.nominal", "###") + key_table("controller.nominal") + prose::kNominalEnd + "\n";
  md += prose::kHeading + std::string("\n");

  md += section("reference") + section("reference.position", "###") + "Required " +
        std::string(key("reference.position").when) + ".\n\n" + key_table("reference.position");
  md += section("reference.attitude", "###") + "Required " + std::string(key("reference.attitude").when) + ".\n\n" +
        key_table("reference.attitude");

  md += prose::kProfilesIntro + std::string("\n") + key_table("profile");
  md += "The signal is `offset + Σ terms`. Each term is a table with `kind` and **exactly** the keys of that kind "
        "(any other key is refused):\n\n";
  md += term_kinds_table() + key_table("term", &key("term.kind")) + prose::kProfilesEnd + "\n";

  md += section("initial") + key_table("initial");
  md += "`attitude` forms (give exactly one; mixing two is refused):\n\n" + key_table("initial.attitude");
  md += prose::kAttitudeSign + std::string("\n");

  md += section("cutoff") + "A window (also the type of `controller.attitude_override`):\n\n" + key_table("window");
  md += section("simulation") + key_table("simulation") + prose::kSimulationEnd + "\n";
  md += section("sensor") + key_table("sensor") + prose::kSensorEnd + "\n";
  md += prose::kExperiment + std::string("\n");
  md += prose::kTail + std::string("\n") + prose::kSweep + "\n";
  // One blank line between blocks, however the pieces end.
  std::string out;
  for (char c : md)
    if (!(c == '\n' && out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n')) out += c;
  while (out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n') out.pop_back();
  return out;
}

}  // namespace quadbench::schema
