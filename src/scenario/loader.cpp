// Scenario files: TOML → validated Scenario.  Schema: scenarios/SCHEMA.md.
//
// Three stages, each of which refuses bad input with a ConfigError:
//
//   1. prescan_toml — byte-level checks BEFORE toml++ sees the text
//                    (scenario/prescan.cpp: toml++ 3.3.0 crashes, asserts or
//                    reaches undefined behaviour on some inputs).
//   2. toml::parse — syntax; its errors (duplicate keys, 1e400, 20-digit
//                    integers, nesting > 256) carry line:column and are
//                    rewrapped.  Then the --set overrides are applied to the
//                    document.
//   3. Validator   — the schema: strict keys (unknown → refused, with a
//                    "did you mean"), required keys, types, finiteness,
//                    physical constraints, cross-checks between tables.
#include "scenario/scenario_template.hpp"
#include "scenario/loader.hpp"

#include "control/mixer.hpp"
#include "control/registry.hpp"

#include "scenario/experiment_toml.hpp"

#include "io/format.hpp"
#include "scenario/prescan.hpp"
#include "scenario/schema.hpp"
#include "scenario/toml_errors.hpp"
#include "scenario/toml_reader.hpp"

#include <toml++/toml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

// GCC 12 reports -Wrestrict inside libstdc++'s inlined string insert for
// `"literal" + std::string&&` (a false positive: GCC bug 105329, fixed in
// GCC 13); the concatenations here are ordinary.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace quadbench {

namespace {

std::string format_message(const std::string& file, int line, int column, const std::string& key,
                           const std::string& problem) {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) {
      out += ':' + std::to_string(line);
      if (column > 0) out += ':' + std::to_string(column);
    }
    out += ": ";
  } else if (line > 0) {
    out += "line " + std::to_string(line);
    if (column > 0) out += ':' + std::to_string(column);
    out += ": ";
  }
  if (!key.empty()) out += key + ": ";
  out += problem;
  return out;
}

}  // namespace

ConfigError::ConfigError(std::string file, int line, int column, std::string key, std::string problem)
    : std::runtime_error(format_message(file, line, column, key, problem)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_(std::move(key)),
      problem_(std::move(problem)) {}

namespace {

namespace sk = schema;

constexpr std::size_t kMaxOverrideBytes = 64 * 1024;
constexpr double kPi = 3.141592653589793;

// ------------------------------------------------------------ formatting --

// Every number in a message goes through io/format.hpp's shortest
// round-trip form ("1e-300", not std::to_string's "0.000000").
std::string fmt_num(double v) { return format_number(v); }

// The type names and the list joining of every message
// (scenario/toml_errors.hpp, under scenario/toml_reader.hpp).
using toml_errors::describe;
using toml_errors::join_list;
using toml_errors::type_name;

// ============================================================ parsing ==

const std::string kSetSource(toml_errors::kOverrideSource);

toml::table parse_toml(std::string_view text, const std::string& file, const std::string& shown_file) {
  return toml_reader::parse(text, file, shown_file);
}

// Applies one --set override to the document; records the dotted paths it
// touched (including tables it had to create) in `touched`.
void apply_override(toml::table& doc, const std::string& spec, const std::string& file,
                    std::set<std::string>& touched) {
  if (spec.size() > kMaxOverrideBytes)
    throw ConfigError(file, 0, 0, "--set", "override longer than 64 KiB refused");
  const auto eq = spec.find('=');
  auto trim = [](std::string_view v) {
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    return v;
  };
  if (eq == std::string::npos)
    throw ConfigError(file, 0, 0, "--set", "expected \"dotted.key=value\", got " + show_text(spec));
  const std::string_view key = trim(std::string_view(spec).substr(0, eq));
  const std::string_view value = trim(std::string_view(spec).substr(eq + 1));
  std::vector<std::string> parts;
  {
    std::size_t b = 0;
    while (true) {
      const std::size_t d = key.find('.', b);
      const std::string_view part = key.substr(b, d == std::string_view::npos ? std::string_view::npos : d - b);
      const bool ok = !part.empty() && std::all_of(part.begin(), part.end(), [](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
               c == '-';
      });
      if (!ok)
        throw ConfigError(file, 0, 0, "--set",
                          "invalid key " + show_text(key) + " in " + show_text(spec) +
                              " (expected dotted.key of names made of letters, digits, '_' and '-')");
      parts.emplace_back(part);
      if (parts.size() > 64) throw ConfigError(file, 0, 0, "--set", "key with more than 64 parts refused");
      if (d == std::string_view::npos) break;
      b = d + 1;
    }
  }
  const std::string dotted(key);
  const std::string shown = dotted + " (from --set)";
  if (value.empty()) throw ConfigError(file, 0, 0, shown, "empty value (write it in TOML syntax, e.g. 0.6 or \"rk4\")");

  // Parse "v = <value>" as TOML: the value gets TOML's syntax and type rules.
  const std::string doc_text = "v = " + std::string(value) + "\n";
  toml::table vdoc;
  try {
    prescan_toml(doc_text, kSetSource);
    vdoc = parse_toml(doc_text, kSetSource, kSetSource);
  } catch (const ConfigError& e) {
    std::string hint;
    const bool bare_word = std::all_of(value.begin(), value.end(), [](char c) {
      return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
             c == '.';
    });
    if (bare_word) hint = " (a string needs quotes: --set " + dotted + "=\"" + std::string(value) + "\")";
    throw ConfigError(file, 0, 0, shown,
                      "cannot parse value " + show_text(value) + " as TOML: " + e.problem() + hint);
  }
  if (vdoc.size() != 1 || !vdoc.get("v"))
    throw ConfigError(file, 0, 0, shown, "value " + show_text(value) + " is not a single TOML value");
  const toml::node& v = *vdoc.get("v");

  toml::table* t = &doc;
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    path = path.empty() ? parts[i] : path + "." + parts[i];
    toml::node* child = t->get(parts[i]);
    if (!child) {
      t->insert_or_assign(parts[i], toml::table{});
      child = t->get(parts[i]);
      touched.insert(path);
    }
    if (!child->is_table())
      throw ConfigError(file, 0, 0, shown,
                        "cannot set a key inside " + path + ": it is " + type_name(*child) + ", not a table");
    t = child->as_table();
  }
  v.visit([&](const auto& concrete) { t->insert_or_assign(parts.back(), concrete); });
  touched.insert(dotted);
}

// vehicle_file = "vehicles/<name>.toml" (scenarios/SCHEMA.md): a file
// of one [vehicle] table, resolved relative to the scenario's own file, whose
// keys fill the scenario's [vehicle] where it has none (its own keys win,
// table by table: [vehicle.rotors] key by key).  Its nodes keep their
// source, so a bad value there is reported at its file and line.
void include_vehicle_file(toml::table& doc, const std::string& source_name) {
  const toml::node* n = doc.get("vehicle_file");
  if (!n) return;
  const toml_reader::Reader reader(source_name);
  const std::string name = reader.string(*n, "vehicle_file");
  if (name.empty()) reader.fail(n, "vehicle_file", "must name a file (got \"\")");
  std::filesystem::path path(name);
  if (path.is_relative()) path = std::filesystem::path(source_name).parent_path() / path;
  const std::string shown = path.lexically_normal().string();
  if (shown == source_name) reader.fail(n, "vehicle_file", "names the scenario file itself");
  std::string text;
  try {
    text = read_config_file(shown);
  } catch (const ConfigError& e) {
    reader.fail(n, "vehicle_file", "cannot read " + show_text(shown) + ": " + e.problem());
  }
  const std::size_t start = prescan_toml(text, shown);
  toml::table vdoc = parse_toml(std::string_view(text).substr(start), shown, shown);
  const toml_reader::Reader vreader(shown);
  const toml_reader::Table root{&vdoc, ""};
  vreader.check_keys(root, {"vehicle"});
  (void)vreader.table(root, "vehicle", true, " (a vehicle file holds one [vehicle] table)");
  toml::table* target = doc.get_as<toml::table>("vehicle");
  if (doc.get("vehicle") && !target) return;  // not a table: the validator says so at the scenario's line
  if (!target) {
    doc.insert("vehicle", toml::table{});
    target = doc.get_as<toml::table>("vehicle");
  }
  // Moved, not copied: toml++ keeps a node's source only when it moves.
  toml::table& from = *vdoc.get_as<toml::table>("vehicle");
  for (auto&& [key, value] : from) {
    toml::node* own = target->get(key);
    if (!own) {
      target->insert(key, std::move(value));
    } else if (own->is_table() && value.is_table()) {
      for (auto&& [k2, v2] : *value.as_table())
        if (!own->as_table()->get(k2)) own->as_table()->insert(k2, std::move(v2));
    }
  }
}

// ========================================================== validation ==

using Tbl = toml_reader::Table;
using toml_reader::join;

// Everything about a key (its name, type, range, which controller types have
// it, whether it is required) comes from the schema table,
// scenario/schema.cpp.  Only the keys whose value is more
// than a scalar, and the checks that tie several keys together, are written
// out below.
class Validator : public toml_reader::Reader {
 public:
  Validator(const std::string& file, const std::set<std::string>& touched) : Reader(file, touched) {}

  Scenario run(const toml::table& root) {
    Scenario sc;
    const Tbl doc{&root, ""};
    // [benchmark], [expect] and [report] are read by scenario/experiment.cpp.
    check_keys(doc, sk::children(""));

    // [scenario]
    const Tbl st = table(doc, "scenario", true).value();
    check_keys(st, sk::children(st.path));
    read_keys(st, sc);

    // [controller] (first: which keys are legal elsewhere depends on its type)
    const Tbl ct = table(doc, "controller", true).value();
    const toml::node* type_node = read_controller(ct, sc);
    const ControlLawInfo& law = controller_info(sc.controller.type);
    const std::string& type = law.name;
    const std::string model = choice_name("scenario.model", static_cast<std::size_t>(sc.model));
    if (law.model == Model::attitude && sc.model != Model::attitude)
      fail(type_node, "controller.type",
           "controller type \"" + type + "\" controls attitude only and needs scenario.model = \"attitude\" (got \"" +
               model + "\")");
    if (law.model == Model::full && sc.model != Model::full)
      fail(type_node, "controller.type",
           "controller type \"" + type + "\" needs scenario.model = \"full\" (got \"" + model + "\")");

    read_key(doc, sk::key("vehicle_file"), sc);  // read by include_vehicle_file already
    read_vehicle(table(doc, "vehicle", true).value(), sc);
    read_reference(doc, law, sc);
    read_initial(table(doc, "initial", true).value(), sc);
    if (auto cut = table(doc, "cutoff", false)) sc.thrust_cutoff = window(*cut);
    read_simulation(table(doc, "simulation", true).value(), sc);
    if (auto sn = table(doc, "sensor", false)) read_sensor(*sn, sc);
    if (auto et = table(doc, "environment", false)) read_environment(*et, sc);
    check_control_rate(ct, doc, sc);
    return sc;
  }

 private:
  // check_keys for a table whose keys depend on a selecting key's value
  // (controller.type, term.kind): a key the schema has for another value is
  // refused with `not_here` + " (its keys: ...)" rather than as unknown.
  // `all`: every key the table has for some value (default: the schema's
  // children of `shape`).
  void check_selected_keys(const Tbl& t, std::string_view shape, const std::vector<std::string>& allowed,
                           const std::string& not_here, std::vector<std::string> all = {}) const {
    if (all.empty()) all = sk::children(shape);
    check_keys(t, allowed, [&](std::string_view k) -> std::string {
      if (std::find(all.begin(), all.end(), k) == all.end()) return "";
      std::vector<std::string> own;
      const auto selector = [shape](const std::string& a) {
        const std::string dotted = std::string(shape) + "." + a;
        const auto keys = sk::keys();
        return std::any_of(keys.begin(), keys.end(), [&](const sk::Key& k) { return k.name == dotted && k.selects; });
      };
      for (const std::string& a : allowed)
        if (!selector(a)) own.push_back(a);
      return not_here + " (its keys: " + join_list(own) + ")";
    });
  }

  // The keys of [controller] under `law` (all laws: null): the schema's
  // rows (a built-in law's own keys among them), then the own keys of laws
  // registered from outside src/ (ControlLawInfo::own_keys).
  static std::vector<std::string> controller_children(const ControlLawInfo* law) {
    std::vector<std::string> names = sk::children("controller", law);
    const auto add_own = [&names](const ControlLawInfo& l) {
      for (const sk::Key& k : l.own_keys)
        if (std::find(names.begin(), names.end(), k.leaf()) == names.end()) names.emplace_back(k.leaf());
    };
    if (law) {
      add_own(*law);
    } else {
      for (const ControlLawInfo& l : controller_registry()) add_own(l);
    }
    return names;
  }

  static std::string choice_name(std::string_view key, std::size_t index) {
    return std::string(sk::key(key).choices.at(index));
  }

  // Reads schema key `k` from `t` into `root` through its accessor (the
  // member `acc` of the entry: store for Scenario, term for ProfileTerm).
  // Absent and not required: nothing is stored (the default stays).
  template <class Root>
  const toml::node* read_key(const Tbl& t, const sk::Key& k, Root& root, sk::Access<Root> sk::Key::*acc,
                             const std::string& why, bool required) const {
    const std::string_view leaf = k.leaf();
    const toml::node* n = required ? req(t, leaf, why) : opt(t, leaf);
    if (!n) return nullptr;
    const RefLookup ref = [&](std::string_view sibling) -> std::optional<double> {
      sk::Value sv;
      const sk::Key& s = sk::key(std::string(k.parent()) + "." + std::string(sibling));
      if ((s.*acc).get && (s.*acc).get(root, sv)) return sv.number;
      return std::nullopt;
    };
    const sk::Value v = value(*n, k, join(t.path, leaf), ref);
    (k.*acc).set(root, v);
    return n;
  }
  const toml::node* read_key(const Tbl& t, const sk::Key& k, Scenario& sc, const std::string& why = "") const {
    return read_key(t, k, sc, &sk::Key::store, why, k.need == sk::Need::required);
  }

  // A hook for the keys of a table that need more than read_key: called
  // first for each key, returns true when it has read the key itself.
  using Bespoke = std::function<bool(const sk::Key&)>;

  // Reads every key of table `t` that applies to `controllers`, in schema
  // order: plain ones through read_key, the others through `bespoke`.
  void read_keys(const Tbl& t, Scenario& sc, const ControlLawInfo* law = nullptr, const std::string& why = "",
                 const Bespoke& bespoke = nullptr) const {
    for (const sk::Key& k : sk::keys()) {
      if (k.parent() != t.path || (law && !sk::applies_to(k, *law)) || k.selects || k.law_owned) continue;
      if (bespoke && bespoke(k)) continue;
      if (sk::is_generic(k.type) && k.need != sk::Need::conditional) read_key(t, k, sc, why);
    }
  }

  // { start, end } (window.* in the schema).
  TimeWindow window(const Tbl& t) const {
    check_keys(t, sk::children("window"));
    const sk::Key& ks = sk::key("window.start");
    const sk::Key& ke = sk::key("window.end");
    TimeWindow w;
    const toml::node* s = req(t, ks.leaf());
    const toml::node* e = req(t, ke.leaf());
    w.start = value(*s, ks, join(t.path, ks.leaf())).number;
    w.end = value(*e, ke, join(t.path, ke.leaf()), [&](std::string_view) { return std::optional<double>(w.start); })
                .number;
    return w;
  }

  // ---------------------------------------------------------- controller --
  // Returns controller.type's node (for the model cross-check's message).
  const toml::node* read_controller(const Tbl& ct, Scenario& sc) const {
    const toml::node* type_node = read_key(ct, sk::key("controller.type"), sc);
    ControllerParams& c = sc.controller;
    const ControlLawInfo& law = controller_info(c.type);
    const std::string& type = law.name;
    check_selected_keys(ct, "controller", controller_children(&law),
                        "not applicable to controller type \"" + type + "\"", controller_children(nullptr));
    const std::string why = " (required for controller type \"" + type + "\")";
    const toml::node* margin = nullptr;
    read_keys(ct, sc, &law, why, [&](const sk::Key& k) {
      const std::string_view leaf = k.leaf();
      if (leaf == "sign_mode") {
        read_sign_rule(ct, why, sc);
      } else if (leaf == "hysteresis" || leaf == "sign_fix") {
        // read with sign_mode
      } else if (leaf == "attitude_override") {
        if (auto w = table(ct, leaf, false)) c.attitude_override = window(*w);
      } else if (leaf == "nominal") {
        // [controller.nominal]: the model the controller uses, so a sweep can
        // vary the plant while the controller keeps its values (docs/model.md §14 (c)).
        if (auto nt = table(ct, leaf, false)) {
          check_keys(*nt, sk::children(nt->path));
          read_keys(*nt, sc);
          if (auto n = opt(*nt, "inertia")) c.nominal_inertia = inertia(*n, join(nt->path, "inertia"));
        }
      } else if (leaf == "heading_margin") {
        margin = read_key(ct, k, sc);
      } else if (leaf == "heading_release_margin") {
        // GTC's heading singularity (docs/model.md §3.1, issue 14): the release
        // margin defaults to a multiple of the margin, which must stay < 1.
        c.heading_release_margin = kDefaultHeadingReleaseFactor * c.heading_margin;
        if (!read_key(ct, k, sc) && !(c.heading_release_margin < 1.0))
          fail(margin, join(ct.path, "heading_margin"),
               "must be < " + fmt_num(1.0 / kDefaultHeadingReleaseFactor) +
                   " when heading_release_margin is not given (its default is " +
                   fmt_num(kDefaultHeadingReleaseFactor) + " x heading_margin, which must stay < 1), got " +
                   fmt_num(c.heading_margin));
      } else {
        return false;
      }
      return true;
    });
    // The keys the law declares in its own file (ControlLawInfo::own_keys).
    for (const sk::Key& k : law.own_keys) {
      const auto rows = sk::keys();
      if (!law.built_in && std::any_of(rows.begin(), rows.end(), [&](const sk::Key& r) { return r.name == k.name; }))
        throw std::logic_error("controller type \"" + law.name + "\" declares " + std::string(k.name) +
                               ", a row of the scenario schema: list it in ControlLawInfo::keys instead");
      if (const toml::node* n = k.need == sk::Need::required ? req(ct, k.leaf(), why) : opt(ct, k.leaf()))
        c.law_values.emplace_back(std::string(k.leaf()), value(*n, k, join(ct.path, k.leaf())));
      else
        c.law_values.emplace_back(std::string(k.leaf()), *k.owned_default);
    }
    return type_node;
  }

  // QOATC's sign rule (docs/model.md §3.2, §10): sign_mode, or the old spelling
  // sign_fix.  A --set of either spelling replaces the other one in the file
  // (a sweep varying sign_fix keeps working on a file that says sign_mode);
  // both in the file, or both from --set, is refused.
  void read_sign_rule(const Tbl& ct, const std::string& why, Scenario& sc) const {
    ControllerParams& c = sc.controller;
    const sk::Key& mode = sk::key("controller.sign_mode");
    const sk::Key& fix = sk::key("controller.sign_fix");
    const std::string mode_key(mode.name), fix_key(fix.name);
    const toml::node* mode_node = opt(ct, mode.leaf());
    const toml::node* fix_node = opt(ct, fix.leaf());
    if (mode_node && fix_node) {
      const bool mode_set = from_set(mode_key), fix_set = from_set(fix_key);
      if (mode_set == fix_set)
        fail(fix_node, fix_key,
             "give sign_mode or its old spelling sign_fix, not both (sign_fix = true is sign_mode = "
             "\"memoryless\", false is \"none\")");
      (mode_set ? fix_node : mode_node) = nullptr;
    }
    if (!mode_node && !fix_node) {
      std::string list;
      for (std::size_t i = 0; i < mode.choices.size(); ++i)
        list += std::string(i == 0 ? "" : i + 1 == mode.choices.size() ? " or " : ", ") + "\"" +
                std::string(mode.choices[i]) + "\"";
      fail_src(where(ct), mode_key, "missing required key" + why + ": " + list);
    }
    if (mode_node)
      mode.store.set(sc, value(*mode_node, mode, mode_key));
    else
      c.sign_mode = boolean(*fix_node, fix_key) ? SignMode::memoryless : SignMode::none;
    // δ is required with "hysteresis" and allowed (validated, unused) with
    // the other rules, so that one file serves all three through --set
    // (attitude_hysteresis with sign_mode = "memoryless"; a sweep over rules).
    const sk::Key& delta = sk::key("controller.hysteresis");
    if (c.sign_mode == SignMode::hysteresis && !opt(ct, delta.leaf()))
      fail_src(where(ct), std::string(delta.name),
               "missing required key (sign_mode = \"hysteresis\" needs its width delta in (0, 1))");
    read_key(ct, delta, sc, &sk::Key::store, "", false);
  }

  // controller.rate (docs/model.md §16), once t_final and the event handling
  // are known: every sample is a time event, so their number is bounded like
  // the rows; the held output lives in the mode, which naive switching has
  // not got.
  void check_control_rate(const Tbl& ct, const Tbl& doc, const Scenario& sc) const {
    if (!sc.controller.rate) return;
    const toml::node* rate = opt(ct, "rate");
    const double t_final = sc.simulation.t_final;
    if (!(t_final * *sc.controller.rate <= kMaxControlSamples))
      fail(rate, "controller.rate",
           "gives more than 1e6 samples over t_final = " + fmt_num(t_final) + " s (got " +
               fmt_num(*sc.controller.rate) + " Hz)");
    if (sc.simulation.events == EventHandling::naive) {
      const Tbl st = table(doc, "simulation", true).value();
      fail(opt(st, "events"), "simulation.events",
           "\"naive\" cannot run with controller.rate: the held output lives in the event mode, which naive "
           "switching has not got (docs/model.md §16); use \"located\"");
    }
  }
  static constexpr double kMaxControlSamples = 1e6;

  // ---------------------------------------------------------- sensor --
  void read_sensor(const Tbl& st, Scenario& sc) const {
    check_keys(st, sk::children(st.path));
    sc.sensor.emplace();
    read_keys(st, sc, nullptr, "", [&](const sk::Key& k) {
      if (k.leaf() != "sample_rate") return false;
      const toml::node* rate = read_key(st, k, sc);
      // Every sample is a time event: bound their number like the rows.
      const double t_final = sc.simulation.t_final;
      if (!(t_final * sc.sensor->sample_rate <= 1e5))
        fail(rate, join(st.path, k.leaf()),
             "gives more than 1e5 samples over t_final = " + fmt_num(t_final) + " s (got " +
                 fmt_num(sc.sensor->sample_rate) + " Hz)");
      return true;
    });
  }

  // ---------------------------------------------------------- vehicle --
  void read_vehicle(const Tbl& vt, Scenario& sc) const {
    check_keys(vt, sk::children(vt.path));
    read_keys(vt, sc, nullptr, "", [&](const sk::Key& k) {
      if (k.type == sk::Type::inertia) {
        sc.vehicle.inertia = inertia(*req(vt, k.leaf()), std::string(k.name));
      } else if (k.type == sk::Type::table && k.leaf() == "rotors") {
        if (auto rt = table(vt, k.leaf(), false)) read_rotors(vt, *rt, sc);
      } else if (k.type == sk::Type::table) {
        if (auto st = table(vt, k.leaf(), false)) {
          check_keys(*st, sk::children(st->path));
          read_keys(*st, sc);
        }
      } else if (k.name == "vehicle.drag") {
        read_drag(vt, k, sc);
      } else {
        return false;
      }
      return true;
    });
  }

  // vehicle.drag (docs/model.md §17): acts on v, which the attitude model
  // does not integrate.
  void read_drag(const Tbl& vt, const sk::Key& k, Scenario& sc) const {
    const toml::node* n = read_key(vt, k, sc);
    if (n && sc.model != Model::full)
      fail(n, std::string(k.name), "not used when scenario.model = \"attitude\" (remove it: p and v are not integrated)");
  }

  // ---------------------------------------------------------- environment --
  // [environment] (docs/model.md §17): the wind and its gust.  Read after
  // [vehicle]: the air acts through vehicle.drag only, so a wind without
  // drag (which would change nothing) is refused rather than ignored.
  void read_environment(const Tbl& et, Scenario& sc) const {
    check_keys(et, sk::children(et.path));
    if (sc.model != Model::full)
      fail_src(where(et), et.path, "not used when scenario.model = \"attitude\" (remove it: p and v are not integrated)");
    if (!sc.vehicle.drag)
      fail_src(where(et), et.path,
               "the air acts on the vehicle through vehicle.drag only: give vehicle.drag = [d_x, d_y, d_z] (kg/s), "
               "or remove [environment]");
    sc.environment.emplace();
    read_keys(et, sc, nullptr, "", [&](const sk::Key& k) {
      if (k.leaf() != "gust") return false;
      if (auto gt = table(et, k.leaf(), false)) read_gust(*gt, *sc.environment);
      return true;
    });
  }

  // The most gust terms an axis may have: a bound on the field's work per
  // evaluation (one sine a term), far above what a gust model needs.
  static constexpr std::size_t kMaxGustTerms = 64;

  // environment.gust: amplitude, frequency_hz and (optional) phase, each 3
  // arrays (x, y, z) of equal lengths axis by axis.
  void read_gust(const Tbl& gt, Environment& env) const {
    check_keys(gt, sk::children(gt.path));
    const sk::Key& ka = sk::key("environment.gust.amplitude");
    const sk::Key& kf = sk::key("environment.gust.frequency_hz");
    const sk::Key& kp = sk::key("environment.gust.phase");
    const char* axis_names[3] = {"x", "y", "z"};
    // One key's 3 per-axis arrays, each element checked by `check`.
    auto per_axis = [&](const toml::node& n, const sk::Key& key,
                        const std::array<std::size_t, 3>* lengths) -> std::array<std::vector<double>, 3> {
      const std::string name(key.name);
      const toml::array& axes = array_of(n, name, 3, "3 arrays of numbers, one per axis (x, y, z; [] for none)");
      std::array<std::vector<double>, 3> out;
      for (std::size_t i = 0; i < 3; ++i) {
        const std::string ak = name + "[" + std::to_string(i) + "]";
        if (!axes[i].is_array())
          fail(&axes[i], ak, std::string("expected an array of numbers (the ") + axis_names[i] +
                                 " axis's terms; [] for none), got " + type_name(axes[i]));
        const toml::array& terms = *axes[i].as_array();
        if (terms.size() > kMaxGustTerms)
          fail(&axes[i], ak, "has " + std::to_string(terms.size()) + " terms, more than " +
                                 std::to_string(kMaxGustTerms));
        if (lengths && terms.size() != (*lengths)[i])
          fail(&axes[i], ak, "has " + std::to_string(terms.size()) + " terms, but " + std::string(ka.name) + "[" +
                                 std::to_string(i) + "] has " + std::to_string((*lengths)[i]) +
                                 " (term j of an axis is position j in each key)");
        for (std::size_t j = 0; j < terms.size(); ++j) {
          const std::string ek = ak + "[" + std::to_string(j) + "]";
          const double v = number(terms[j], ek);
          if (&key == &kf && !(v > 0.0)) fail(&terms[j], ek, "must be > 0 (Hz), got " + fmt_num(v));
          out[i].push_back(v);
        }
      }
      return out;
    };
    const auto amplitude = per_axis(*req(gt, ka.leaf()), ka, nullptr);
    const std::array<std::size_t, 3> lengths{amplitude[0].size(), amplitude[1].size(), amplitude[2].size()};
    const auto frequency = per_axis(*req(gt, kf.leaf()), kf, &lengths);
    std::array<std::vector<double>, 3> phase;
    if (const toml::node* pn = opt(gt, kp.leaf())) {
      phase = per_axis(*pn, kp, &lengths);
    } else {
      for (std::size_t i = 0; i < 3; ++i) phase[i].assign(lengths[i], 0.0);
    }
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < lengths[i]; ++j)
        env.gust[i].push_back({.amplitude = amplitude[i][j], .frequency_hz = frequency[i][j], .phase = phase[i][j]});
  }

  // [vehicle.rotors] (docs/model.md §15).  Its rotors' limits are the
  // plant's: [vehicle.saturation]'s f and M limits with it would be a
  // second set the mixer does not know, so the two are refused together.
  void read_rotors(const Tbl& vt, const Tbl& rt, Scenario& sc) const {
    check_keys(rt, sk::children(rt.path));
    const toml::source_region* at = where(rt);
    if (table(vt, "saturation", false))
      fail_src(at, rt.path,
               "cannot be combined with [vehicle.saturation]: the rotors' limits (speed_min, speed_max) are the "
               "plant's limits; remove [vehicle.saturation]");
    if (sc.model != Model::full)
      fail_src(at, rt.path, "needs scenario.model = \"full\" (the rotors carry the thrust as well as the torque)");
    sc.vehicle.rotors.emplace();
    read_keys(rt, sc, nullptr, "", [&](const sk::Key& k) {
      if (k.leaf() != "spin") return false;
      if (const toml::node* n = opt(rt, k.leaf())) {
        const std::string key = join(rt.path, k.leaf());
        const toml::array& a = array_of(*n, key, 4, "an array of 4 integers, each 1 or -1");
        for (std::size_t i = 0; i < 4; ++i) {
          const std::string ek = key + "[" + std::to_string(i) + "]";
          const long v = integer(a[i], ek);
          if (v != 1 && v != -1) fail(&a[i], ek, "must be 1 or -1, got " + std::to_string(v));
          sc.vehicle.rotors->spin[i] = static_cast<int>(v);
        }
        int sum = 0;
        for (int v : sc.vehicle.rotors->spin) sum += v;
        if (sum != 0)
          fail(n, key,
               "needs two rotors of each spin (got a sum of " + std::to_string(sum) +
                   "): otherwise the mixer has no yaw authority independent of the thrust");
      }
      return true;
    });
    try {
      (void)Mixer(*sc.vehicle.rotors);
    } catch (const std::invalid_argument& e) {
      fail_src(at, rt.path, e.what());
    }
  }

  Mat3 inertia(const toml::node& n, const std::string& key) const {
    const auto* a = n.as_array();
    const std::string what = "3 numbers (the diagonal) or a 3x3 array of arrays";
    if (!a) fail(&n, key, "expected " + what + ", got " + type_name(n));
    if (a->size() != 3)
      fail(&n, key, "expected " + what + ", got an array of " + std::to_string(a->size()) + " elements");
    Mat3 J = Mat3::Zero();
    if ((*a)[0].is_array()) {
      for (std::size_t r = 0; r < 3; ++r) {
        const std::string rk = key + "[" + std::to_string(r) + "]";
        const toml::array& row = array_of((*a)[r], rk, 3, "a row of 3 numbers");
        for (std::size_t c = 0; c < 3; ++c)
          J(static_cast<int>(r), static_cast<int>(c)) = number(row[c], rk + "[" + std::to_string(c) + "]");
      }
      const double scale = J.cwiseAbs().maxCoeff();
      for (int r = 0; r < 3; ++r)
        for (int c = r + 1; c < 3; ++c)
          if (std::abs(J(r, c) - J(c, r)) > 1e-12 * scale)
            fail(&n, key,
                 "must be symmetric: J[" + std::to_string(r) + "][" + std::to_string(c) + "] = " + fmt_num(J(r, c)) +
                     " but J[" + std::to_string(c) + "][" + std::to_string(r) + "] = " + fmt_num(J(c, r)));
      J = 0.5 * (J + J.transpose()).eval();
    } else {
      for (std::size_t i = 0; i < 3; ++i) {
        const std::string ek = key + "[" + std::to_string(i) + "]";
        const double d = number((*a)[i], ek);
        if (!(d > 0.0)) fail(&(*a)[i], ek, "diagonal inertia must be > 0, got " + fmt_num(d));
        J(static_cast<int>(i), static_cast<int>(i)) = d;
      }
    }
    Eigen::SelfAdjointEigenSolver<Mat3> es(J, Eigen::EigenvaluesOnly);
    const double lmin = es.eigenvalues().minCoeff();
    if (es.info() != Eigen::Success || !(lmin > 0.0))
      fail(&n, key, "must be positive definite (smallest eigenvalue " + fmt_num(lmin) + ")");
    return J;
  }


  // ---------------------------------------------------------- reference --
  ScalarProfile profile(const toml::node& n, const std::string& key) const {
    ScalarProfile p;
    if (n.is_integer() || n.is_floating_point()) {
      p.offset = number(n, key);
      return p;
    }
    if (!n.is_table())
      fail(&n, key,
           "expected a number or a table { offset = ..., terms = [ ... ] }, got " + type_name(n) + describe(n));
    const Tbl t{n.as_table(), key};
    check_keys(t, sk::children("profile"));
    const sk::Key& offset = sk::key("profile.offset");
    const sk::Key& terms = sk::key("profile.terms");
    if (auto o = opt(t, offset.leaf())) p.offset = value(*o, offset, join(key, offset.leaf())).number;
    if (auto tn = opt(t, terms.leaf())) {
      const std::string tk = join(key, terms.leaf());
      const auto* arr = tn->as_array();
      if (!arr) fail(tn, tk, "expected an array of term tables, got " + type_name(*tn));
      for (std::size_t i = 0; i < arr->size(); ++i)
        p.terms.push_back(term((*arr)[i], tk + "[" + std::to_string(i) + "]"));
    }
    return p;
  }

  // One term of a profile (term.* in the schema): its kind decides its keys.
  ProfileTerm term(const toml::node& n, const std::string& key) const {
    if (!n.is_table())
      fail(&n, key, "expected a term table like { kind = \"step\", start = 1.0, amount = 0.5 }, got " + type_name(n));
    const Tbl t{n.as_table(), key};
    const sk::Key& kind_key = sk::key("term.kind");
    if (!t.t->get(kind_key.leaf())) {
      std::string kinds;
      for (std::string_view k : kind_key.choices) kinds += (kinds.empty() ? "" : ", ") + std::string(k);
      fail(&n, join(key, kind_key.leaf()), "missing required key (one of " + kinds + ")");
    }
    ProfileTerm pt;
    read_key(t, kind_key, pt, &sk::Key::term, "", true);
    const std::string kind(kind_key.choices[static_cast<std::size_t>(pt.kind)]);
    const unsigned bit = sk::kind_bit(pt.kind);
    check_selected_keys(t, "term", sk::children("term", nullptr, bit),
                        "not a key of a \"" + kind + "\" term");
    const std::string why = " (required for a \"" + kind + "\" term)";
    for (const sk::Key& k : sk::keys())
      if (k.parent() == "term" && !k.selects && (k.kinds & bit))
        read_key(t, k, pt, &sk::Key::term, why, k.need == sk::Need::required);
    return pt;
  }

  void read_reference(const Tbl& doc, const ControlLawInfo& law, Scenario& sc) const {
    const std::string& type = law.name;
    const bool full = sc.model == Model::full;
    const bool has_override = sc.controller.attitude_override.has_value();
    const bool needs_attitude = law.attitude_reference == AttitudeReferenceUse::always ||
                                (law.attitude_reference == AttitudeReferenceUse::with_override && has_override);
    const sk::Key& heading_key = sk::key("reference.position.heading");
    const bool heading = sk::applies_to(heading_key, law);

    const Tbl rt = table(doc, "reference", true).value();
    check_keys(rt, sk::children(rt.path));
    if (const toml::node* pn = opt(rt, "position"); pn && !full)
      fail(pn, "reference.position", "not used when scenario.model = \"attitude\" (remove it)");
    if (const toml::node* an = opt(rt, "attitude"); an && !needs_attitude)
      fail(an, "reference.attitude",
           "not used by controller type \"" + type +
               "\" without controller.attitude_override (add the override window or remove this table)");

    // Every required profile of `t` (x, y, z; roll, pitch, yaw).
    auto read_profiles = [&](const Tbl& t) {
      for (const sk::Key& k : sk::keys())
        if (k.parent() == t.path && k.type == sk::Type::profile && k.need == sk::Need::required)
          k.profile(sc) = profile(*req(t, k.leaf()), std::string(k.name));
    };
    if (full) {
      const Tbl pt = table(rt, "position", true, " (needed when scenario.model = \"full\")").value();
      check_keys(pt, sk::children(pt.path));
      if (!heading) {
        if (const toml::node* h = opt(pt, heading_key.leaf())) {
          std::vector<std::string> users;
          for (const ControlLawInfo& other : controller_registry())
            if (sk::applies_to(heading_key, other)) users.push_back(other.name);
          std::string who;
          for (std::size_t i = 0; i < users.size(); ++i)
            who += (i == 0 ? "" : i + 1 == users.size() ? " and " : ", ") + users[i];
          fail(h, std::string(heading_key.name),
               "not applicable to controller type \"" + type + "\" (only " + who + " use a heading)");
        }
      }
      read_profiles(pt);
      if (heading)
        heading_key.profile(sc) =
            profile(*req(pt, heading_key.leaf(), " (GTC's heading ψd, required for controller type \"" + type + "\")"),
                    std::string(heading_key.name));
    }
    if (needs_attitude) {
      const std::string why = law.attitude_reference == AttitudeReferenceUse::always
                                  ? " (needed by controller type \"" + type + "\")"
                                  : " (needed because controller.attitude_override is set)";
      const Tbl at = table(rt, "attitude", true, why).value();
      check_keys(at, sk::children(at.path));
      read_profiles(at);
    }
  }

  // ---------------------------------------------------------- initial --
  void read_initial(const Tbl& it, Scenario& sc) const {
    check_keys(it, sk::children(it.path));
    // The conditional keys of [initial] (position, velocity) are the
    // full model's.
    const bool full = sc.model == Model::full;
    read_keys(it, sc, nullptr, "", [&](const sk::Key& k) {
      if (k.need == sk::Need::conditional) {
        if (full) {
          read_key(it, k, sc, &sk::Key::store, " (needed when scenario.model = \"full\")", true);
        } else if (const toml::node* n = opt(it, k.leaf())) {
          fail(n, std::string(k.name), "not used when scenario.model = \"attitude\" (remove it)");
        }
      } else if (k.type == sk::Type::attitude) {
        sc.initial.attitude = attitude(it, sc.initial.attitude_quaternion);
      } else if (k.name == "initial.rotor_speeds") {
        read_rotor_speeds(it, k, sc);
      } else {
        return false;
      }
      return true;
    });
  }

  // initial.rotor_speeds (docs/model.md §15), after [vehicle]: the motor
  // states' start, which exist only with motor lag, within the rotors'
  // speed limits.
  void read_rotor_speeds(const Tbl& it, const sk::Key& k, Scenario& sc) const {
    const toml::node* n = opt(it, k.leaf());
    if (!n) return;
    const std::string key(k.name);
    const RotorSpec* r = sc.vehicle.rotors ? &*sc.vehicle.rotors : nullptr;
    if (!r || !(r->time_constant > 0.0))
      fail(n, key,
           std::string("needs motor lag, vehicle.rotors.time_constant > 0") +
               (r ? " (got 0)" : " (there is no [vehicle.rotors])") +
               ": only then are the rotor speeds states; otherwise they follow their commands. Remove it, or give "
               "the time constant");
    const std::array<double, 4> w = numbers<4>(*n, key);
    const toml::array& a = *n->as_array();
    for (std::size_t i = 0; i < 4; ++i)
      if (!(w[i] >= r->speed_min && w[i] <= r->speed_max))
        fail(&a[i], key + "[" + std::to_string(i) + "]",
             "must be within [speed_min, speed_max] = [" + fmt_num(r->speed_min) + ", " + fmt_num(r->speed_max) +
                 "] rad/s, got " + fmt_num(w[i]));
    sc.initial.rotor_speeds = w;
  }

  Mat3 attitude(const Tbl& it, std::optional<std::array<double, 4>>& quaternion) const {
    const toml::node* an = req(it, "attitude");
    const std::string key = "initial.attitude";
    if (!an->is_table())
      fail(an, key,
           "expected a table: { axis = [1,0,0], angle_deg = 0 }, { quaternion = [w,x,y,z] }, "
           "{ matrix = [[...],[...],[...]] } or { euler_deg = [roll, pitch, yaw] }; got " +
               type_name(*an));
    const Tbl t{an->as_table(), key};
    check_keys(t, sk::children(key));
    std::vector<std::string> forms;
    if (opt(t, "axis") || opt(t, "angle_deg")) forms.push_back("axis/angle_deg");
    if (opt(t, "quaternion")) forms.push_back("quaternion");
    if (opt(t, "matrix")) forms.push_back("matrix");
    if (opt(t, "euler_deg")) forms.push_back("euler_deg");
    if (forms.empty())
      fail(an, key, "give exactly one of axis + angle_deg, quaternion, matrix or euler_deg (got none)");
    if (forms.size() > 1)
      fail(an, key, "give exactly one of axis + angle_deg, quaternion, matrix or euler_deg (got " + join_list(forms) + ")");
    const std::string& form = forms.front();

    if (form == "axis/angle_deg") {
      const toml::node* axn = req(t, "axis", " (angle_deg needs an axis)");
      const toml::node* agn = req(t, "angle_deg", " (axis needs angle_deg)");
      const Vec3 axis = vec3(*axn, key + ".axis");
      const double nrm = axis.stableNorm();
      if (!(nrm > 0.0) || !std::isfinite(nrm)) fail(axn, key + ".axis", "must be a nonzero vector");
      const double deg = number(*agn, key + ".angle_deg");
      // For |deg| > ~5.7e307, deg * π overflows to inf and the rotation
      // would be all NaN, accepted as "validated" (caught by the contract
      // check of tests/fuzz/fuzz_entry.hpp; tests/fuzz/README.md).  Refused rather than
      // rewritten as deg * (π/180): that changes 178° by an ulp, and
      // results must stay byte-identical.
      const double rad = deg * kPi / 180.0;
      if (!std::isfinite(rad))
        fail(agn, key + ".angle_deg", "is too large to convert to radians, got " + fmt_num(deg));
      // The angle also fixes the quaternion's sign, as the quaternion form
      // does: q = (cos θ/2, sin θ/2 n), so 270° about n starts the lift of
      // the sign rules "none" and "hysteresis" (docs/model.md §10) at η < 0 — a 270°
      // error on the lift, not the 90° of the other hemisphere.  R itself is
      // unchanged (the same AngleAxis as always).
      const Vec3 n = axis / nrm;
      quaternion = std::array<double, 4>{std::cos(0.5 * rad), std::sin(0.5 * rad) * n.x(),
                                         std::sin(0.5 * rad) * n.y(), std::sin(0.5 * rad) * n.z()};
      return Eigen::AngleAxisd(rad, n).toRotationMatrix();
    }
    if (form == "quaternion") {
      const toml::node* qn = opt(t, "quaternion");
      const toml::array& a = array_of(*qn, key + ".quaternion", 4, "an array of 4 numbers [w, x, y, z]");
      double q[4];
      for (std::size_t i = 0; i < 4; ++i) q[i] = number(a[i], key + ".quaternion[" + std::to_string(i) + "]");
      Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      const double nrm = quat.norm();
      if (!(std::abs(nrm - 1.0) <= 1e-9))
        fail(qn, key + ".quaternion",
             "must be a unit quaternion (|q| = 1 to 1e-9), got |q| = " + fmt_num(nrm) +
                 "; normalise it in the file (it is not renormalised silently)");
      quat.normalize();  // within 1e-9 of unit: round-off only
      quaternion = std::array<double, 4>{quat.w(), quat.x(), quat.y(), quat.z()};
      return quat.toRotationMatrix();
    }
    if (form == "matrix") {
      const toml::node* mn = opt(t, "matrix");
      const toml::array& a = array_of(*mn, key + ".matrix", 3, "a 3x3 array of arrays");
      Mat3 R;
      for (std::size_t r = 0; r < 3; ++r) {
        const std::string rk = key + ".matrix[" + std::to_string(r) + "]";
        const toml::array& row = array_of(a[r], rk, 3, "a row of 3 numbers");
        for (std::size_t c = 0; c < 3; ++c)
          R(static_cast<int>(r), static_cast<int>(c)) = number(row[c], rk + "[" + std::to_string(c) + "]");
      }
      const double dev = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
      if (!(dev <= 1e-9))
        fail(mn, key + ".matrix", "must be orthonormal (|RᵀR - I| <= 1e-9), got a deviation of " + fmt_num(dev));
      const double det = R.determinant();
      if (!(det > 0.0))
        fail(mn, key + ".matrix",
             "is a reflection (det = " + fmt_num(det) + "), not a rotation: det must be +1");
      // Project to the nearest rotation (a change of at most ~1e-9: round-off).
      Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
      return svd.matrixU() * svd.matrixV().transpose();
    }
    // euler_deg
    const Vec3 e = vec3(*opt(t, "euler_deg"), key + ".euler_deg") * (kPi / 180.0);
    return (Eigen::AngleAxisd(e[2], Vec3::UnitZ()) * Eigen::AngleAxisd(e[1], Vec3::UnitY()) *
            Eigen::AngleAxisd(e[0], Vec3::UnitX()))
        .toRotationMatrix();
  }


  // ---------------------------------------------------------- simulation --
  void read_simulation(const Tbl& st, Scenario& sc) const {
    check_keys(st, sk::children(st.path));
    SimulationSettings& s = sc.simulation;
    const toml::node* tf = nullptr;
    read_keys(st, sc, nullptr, "", [&](const sk::Key& k) {
      const std::string_view leaf = k.leaf();
      if (leaf == "t_final") {
        tf = read_key(st, k, sc);
        return true;
      }
      if (leaf == "max_output_rows") return true;  // read with output_step
      if (leaf != "output_step") return false;
      const toml::node* os = read_key(st, k, sc);
      // The output grid's size is refused here, before anything is
      // integrated or allocated (issue 11: t_final = 1e300 or output_step =
      // 1e-9 were a bad_alloc).  Rows stream to disk, so the cap is about
      // disk and time.
      read_key(st, sk::key("simulation.max_output_rows"), sc);
      if (const double rows = output_row_count(0.0, s.t_final, s.output_step);
          rows > static_cast<double>(s.max_output_rows)) {
        const bool tf_set = from_set("simulation.t_final") && !from_set("simulation.output_step");
        fail(tf_set ? tf : os, tf_set ? "simulation.t_final" : "simulation.output_step",
             "simulation.t_final / simulation.output_step = " + fmt_num(s.t_final) + " / " + fmt_num(s.output_step) +
                 " gives " + fmt_num(rows) + " output rows, more than simulation.max_output_rows = " +
                 std::to_string(s.max_output_rows) + " (raise output_step, or max_output_rows if you mean it)");
      }
      return true;
    });
  }

};

// True for a --set of the top-level `vehicle_file` (spaces around the key
// allowed, as apply_override allows them).
bool sets_vehicle_file(const std::string& spec) {
  std::string_view key = std::string_view(spec).substr(0, spec.find('='));
  while (!key.empty() && (key.front() == ' ' || key.front() == '\t')) key.remove_prefix(1);
  while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.remove_suffix(1);
  return key == "vehicle_file";
}

}  // namespace

Scenario parse_scenario(std::string_view text, const std::string& source_name,
                        const std::vector<std::string>& overrides, Experiment* experiment) {
  const std::size_t start = prescan_toml(text, source_name);
  toml::table doc = parse_toml(text.substr(start), source_name, source_name);
  std::set<std::string> touched;
  // `--set vehicle_file=…` chooses the file to include (a path relative to
  // the scenario's folder, as in the file): it is applied before the
  // include, every other override after it, over the included keys.
  for (const auto& o : overrides)
    if (sets_vehicle_file(o)) apply_override(doc, o, source_name, touched);
  include_vehicle_file(doc, source_name);
  for (const auto& o : overrides)
    if (!sets_vehicle_file(o)) apply_override(doc, o, source_name, touched);
  Scenario sc = Validator(source_name, touched).run(doc);
  sc.source_path = source_name;
  Experiment e = parse_experiment(doc, source_name, touched);
  if (experiment) *experiment = std::move(e);
  return sc;
}

struct ScenarioTemplate::Document {
  toml::table doc;
};

ScenarioTemplate::ScenarioTemplate(std::string_view text, std::string source_name)
    : source_name_(std::move(source_name)) {
  const std::size_t start = prescan_toml(text, source_name_);
  toml::table doc = parse_toml(text.substr(start), source_name_, source_name_);
  include_vehicle_file(doc, source_name_);
  doc_ = std::make_unique<const Document>(Document{std::move(doc)});
}

ScenarioTemplate::~ScenarioTemplate() = default;

// The steps of parse_scenario after the parse, on a copy of the document.
Scenario ScenarioTemplate::with(const std::vector<std::string>& overrides) const {
  toml::table doc = doc_->doc;
  std::set<std::string> touched;
  for (const auto& o : overrides) {
    // The template included its vehicle file when it was built.
    if (sets_vehicle_file(o))
      throw ConfigError(source_name_, 0, 0, "vehicle_file",
                        "cannot be overridden here: the vehicle file was included when the scenario was read "
                        "(set it in the scenario file, or with --set when the scenario is loaded)");
    apply_override(doc, o, source_name_, touched);
  }
  Scenario sc = Validator(source_name_, touched).run(doc);
  sc.source_path = source_name_;
  (void)parse_experiment(doc, source_name_, touched);
  return sc;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_scenario(read_config_file(path), path, overrides);
}

std::string read_config_file(const std::string& path) {
  if (path.empty()) throw ConfigError("", 0, 0, "", "no scenario file given (empty path)");
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found)
    throw ConfigError(path, 0, 0, "", "cannot open: no such file");
  if (ec) throw ConfigError(path, 0, 0, "", "cannot open: " + ec.message());
  if (std::filesystem::is_directory(st))
    throw ConfigError(path, 0, 0, "", "cannot read: is a directory, not a scenario file");
  if (!std::filesystem::is_regular_file(st))
    throw ConfigError(path, 0, 0, "", "cannot read: not a regular file");

  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw ConfigError(path, 0, 0, "", std::string("cannot open: ") + std::strerror(errno));
  std::string text;
  char buf[65536];
  while (true) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f.get());
    text.append(buf, n);
    if (text.size() > kMaxConfigFileBytes)
      throw ConfigError(path, 0, 0, "",
                        "file is larger than 1 MiB (limit 1048576 bytes): refused before parsing");
    if (n < sizeof buf) {
      if (std::ferror(f.get())) throw ConfigError(path, 0, 0, "", std::string("read error: ") + std::strerror(errno));
      break;
    }
  }
  return text;
}

}  // namespace quadbench
