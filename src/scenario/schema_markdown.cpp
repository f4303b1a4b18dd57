// scenarios/SCHEMA.md from the schema tables (schema.cpp) and the prose
// that is not about one key (scenarios/SCHEMA.in.md, embedded at build time
// as schema_template.hpp).  `quadbench schema --markdown` prints it;
// tests/scenario/test_schema.cpp compares it with the checked-in file.
#include "io/format.hpp"
#include "scenario/schema.hpp"

#include "control/registry.hpp"
#include "scenario/schema_template.hpp"

#include <span>
#include <stdexcept>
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
  if (!out.empty() && (k.type == Type::vec3 || k.type == Type::array)) out = "each " + out;
  return out;
}

std::string constraint_text(const Key& k) {
  if (!k.choices.empty()) {
    std::vector<std::string> quoted;
    for (std::string_view c : k.choices) quoted.push_back(code("\"" + std::string(c) + "\""));
    return join(quoted, ", ");
  }
  if (k.non_empty) return "non-empty";
  return range_text(k);
}

std::string value_text(const Key& k, const Value& v) {
  switch (k.type) {
    case Type::number: return code(format_number(v.number));
    case Type::integer: return code(std::to_string(v.integer));
    case Type::boolean: return code(v.boolean ? "true" : "false");
    case Type::string: return code("\"" + v.text + "\"");
    case Type::choice: return code("\"" + std::string(k.choices.at(v.choice)) + "\"");
    default: return "";
  }
}

template <class Root>
std::string stored_default(const Key& k, const Access<Root>& acc) {
  Value v;
  const Root fresh{};
  if (!acc.get || !acc.get(fresh, v)) return "";
  return value_text(k, v);
}

std::string default_text(const Key& k) {
  if (!k.default_text.empty()) return std::string(k.default_text);
  if (k.need != Need::optional) return "—";
  if (k.owned_default) {
    const Value& v = *k.owned_default;
    if (k.type == Type::vec3)
      return code("[" + format_number(v.vec[0]) + ", " + format_number(v.vec[1]) + ", " + format_number(v.vec[2]) + "]");
    return value_text(k, v);
  }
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

// The key table of `parent`'s direct children in `table`.  `selector`
// (controller.type, term.kind, vary.distribution) adds a column naming the
// values each key applies to.
std::string key_table(std::span<const Key> table, std::string_view parent, const Key* selector = nullptr) {
  std::string out = selector ? "| key | applies to | type | unit | required | default | constraint | meaning |\n"
                               "|---|---|---|---|---|---|---|---|\n"
                             : "| key | type | unit | required | default | constraint | meaning |\n"
                               "|---|---|---|---|---|---|---|\n";
  for (const Key& k : table) {
    if (k.parent() != parent || k.selects) continue;
    out += "| " + code(k.leaf()) + " | ";
    if (selector) out += (selector->live_choices ? laws_text(k) : applies_text(k.kinds, *selector)) + " | ";
    out += type_text(k) + " | " + std::string(k.unit) + " | " + need_text(k) + " | " + default_text(k) + " | " +
           constraint_text(k) + " | " + std::string(k.doc) + " |\n";
  }
  return out + "\n";
}

// "## `[vehicle]` — required" and the table's doc; "###" for a sub-table.
std::string section(std::string_view dotted) {
  const Key& k = key(dotted);
  const std::string_view level = dotted.find('.') == std::string_view::npos ? "##" : "###";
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

// The selecting key of a table's keys, if it has one.
const Key* selector_of(std::span<const Key> table, std::string_view parent) {
  for (const Key& k : table)
    if (k.parent() == parent && k.selects) return &k;
  return nullptr;
}

// What each distribution of a sweep gives sample i (docs/model.md §14), by
// sweep::Distribution value.
std::string_view distribution_formula(std::size_t d) {
  static constexpr std::string_view kFormula[] = {
      "`low + (high − low)·u`",
      "`mean + sd·z`",
      "the base value × `(1 + sd·z)`",
      "a Haar-uniform rotation, written `key={quaternion=[w,x,y,z]}` (use `key = \"initial.attitude\"`)",
      "a uniform unit vector `[x,y,z]` (e.g. `initial.attitude.axis`)",
      "one value per grid cell",
      "an integer in [0, 2³¹), the top 31 bits of one draw (e.g. `sensor.seed`: independent noise per sample)",
  };
  return d < std::size(kFormula) ? kFormula[d] : "";
}

// | distribution | keys | value of sample i |, the keys from the sweep table.
std::string distributions_table() {
  const Key& dist = sweep_key("vary.distribution");
  std::string out = "| `distribution` | keys | value of sample i |\n|---|---|---|\n";
  for (std::size_t i = 0; i < dist.choices.size(); ++i) {
    std::vector<std::string> names;
    for (const Key& k : sweep_keys())
      if (k.parent() == "vary" && k.kinds != kAllKinds && (k.kinds & (1u << i)))
        names.push_back(code(k.leaf()) + (k.need == Need::optional ? " (optional)" : ""));
    out += "| " + code("\"" + std::string(dist.choices[i]) + "\"") + " | " + (names.empty() ? "—" : join(names, ", ")) +
           " | " + std::string(distribution_formula(i)) + " |\n";
  }
  return out + "\n";
}

// The text a marker of scenarios/SCHEMA.in.md stands for:
//   section: T          the heading and doc of table T
//   keys: T             the key table of T (scenario file)
//   sweep-keys: T       the key table of T (sweep file)
//   choices: K          K's choices, quoted
//   when: K             when conditional key K is required
//   controller-types    the keys of each controller type
//   term-kinds          the keys and value of each profile-term kind
//   distributions       the keys and value of each sweep distribution
//   template            (nothing: a note to the template's editor)
std::string expand(std::string_view kind, std::string_view arg) {
  if (kind == "section") return section(arg);
  if (kind == "keys") return key_table(keys(), arg, selector_of(keys(), arg));
  if (kind == "sweep-keys") return key_table(sweep_keys(), arg, selector_of(sweep_keys(), arg));
  if (kind == "choices") return constraint_text(key(arg));
  if (kind == "when") return std::string(key(arg).when);
  if (kind == "controller-types") return controller_types_table();
  if (kind == "term-kinds") return term_kinds_table();
  if (kind == "distributions") return distributions_table();
  if (kind == "template") return "";
  throw std::logic_error("scenarios/SCHEMA.in.md: unknown marker \"" + std::string(kind) + "\"");
}

// A marker is an HTML comment whose text starts with a lower-case word and
// ':' or the comment's end ("<!-- keys: vehicle -->"); other comments (the
// "Generated by" note) are prose.
bool parse_marker(std::string_view comment, std::string_view& kind, std::string_view& arg) {
  std::size_t i = 0;
  while (i < comment.size() && ((comment[i] >= 'a' && comment[i] <= 'z') || comment[i] == '-')) ++i;
  if (i == 0) return false;
  kind = comment.substr(0, i);
  if (i == comment.size()) {
    arg = {};
    return true;
  }
  if (comment[i] != ':') return false;
  arg = comment.substr(i + 1);
  while (!arg.empty() && arg.front() == ' ') arg.remove_prefix(1);
  if (kind == "template") return true;
  while (!arg.empty() && arg.back() == ' ') arg.remove_suffix(1);
  return true;
}

}  // namespace

std::string markdown() {
  const std::string_view text = kSchemaTemplate;
  std::string md;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find("<!-- ", at);
    if (open == std::string_view::npos) break;
    const std::size_t close = text.find(" -->", open);
    if (close == std::string_view::npos) break;
    std::string_view kind, arg;
    md += text.substr(at, open - at);
    at = close + 4;
    if (!parse_marker(text.substr(open + 5, close - open - 5), kind, arg)) {
      md += text.substr(open, at - open);
      continue;
    }
    md += expand(kind, arg);
    if (kind == "template" && at < text.size() && text[at] == '\n') ++at;
  }
  md += text.substr(at);
  // One blank line between blocks, however the pieces end.
  std::string out;
  for (char c : md)
    if (!(c == '\n' && out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n')) out += c;
  while (out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n') out.pop_back();
  return out;
}

}  // namespace quadbench::schema
