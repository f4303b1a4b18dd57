#include "sweep/sweep_file.hpp"

#include "io/format.hpp"
#include "methods/registry.hpp"
#include "scenario/scenario_template.hpp"
#include "scenario/toml_reader.hpp"
#include "sweep/samples.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

namespace quadbench::sweep {

std::uint64_t SweepSpec::grid_cells() const {
  std::uint64_t n = 1;
  for (const VaryEntry& e : vary)
    if (e.is_grid()) n *= e.grid_toml.size();
  return n;
}

bool SweepSpec::has_random() const {
  return std::any_of(vary.begin(), vary.end(), [](const VaryEntry& e) { return !e.is_grid(); });
}

namespace {

// Each [[vary]] entry owns this many draw numbers (a uniform attitude uses
// 3): entries never share a draw, and adding one never shifts another.
constexpr std::uint64_t kDrawsPerEntry = 16;
// A guard on the product of grid sizes and on --samples (64-bit indices,
// but a sweep.csv of more rows than this is a typo).
constexpr std::uint64_t kMaxSamples = std::uint64_t{1} << 40;

// The one TOML reader (scenario/toml_reader.hpp), on toml++ tables named by
// their dotted path.
class Reader : public toml_reader::Reader {
 public:
  using toml_reader::Reader::Reader;

  // Refuses the keys of `t` that the sweep schema (schema::sweep_keys())
  // does not list under `path` (docs/model.md §14: strict like scenarios);
  // `kinds`: the [[vary]] entry's distribution.
  void check_keys(const toml::table& t, const std::string& path, unsigned kinds = schema::kAllKinds) const {
    toml_reader::Reader::check_keys(toml_reader::Table{&t, path},
                                    schema::sweep_children(schema::schema_path(path), kinds));
  }

  // Node `n` checked against the sweep schema's `dotted` key (type, range, choices).
  schema::Value checked(const toml::node& n, std::string_view dotted, const std::string& shown,
                        const RefLookup& ref = nullptr) const {
    return value(n, schema::sweep_key(dotted), shown, ref);
  }

  // Key `key` of table `t` at `path`, "missing required key" at the table.
  const toml::node* req(const toml::table& t, const std::string& path, const std::string& key) const {
    return toml_reader::Reader::req(toml_reader::Table{&t, path}, key);
  }

  // The number as written (-0.0 kept).
  double number(const toml::node& n, const std::string& key) const { return raw_number(n, key); }

  const toml::table& table(const toml::node& n, const std::string& key) const {
    return *toml_reader::Reader::table(n, key).t;
  }

  // A required top-level table.
  const toml::table& top(const toml::table& doc, const std::string& key) const {
    const toml::node* n = doc.get(key);
    if (!n) fail_src(nullptr, key, "missing required table [" + key + "]");
    return table(*n, key);
  }
};

// The value of dotted `key` in the base document, after the fixed overrides
// that name it exactly (the last one wins, as in the loader).
BaseValue base_value(const Reader& r, const toml::node* where, const std::string& what, const toml::table& doc,
                     const std::vector<std::string>& fixed_set, const std::string& key) {
  std::optional<toml::table> set_doc;
  const toml::node* node = doc.at_path(key).node();
  for (const std::string& s : fixed_set) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || s.substr(0, eq) != key) continue;
    try {
      set_doc = toml::parse("v = " + s.substr(eq + 1) + "\n");
    } catch (const toml::parse_error&) {
      r.fail(where, what, "the fixed override \"" + s + "\" is not a TOML value");
    }
    node = set_doc->get("v");
  }
  if (!node) r.fail(where, what, "\"" + key + "\" has no value in the base scenario to scale");
  BaseValue b;
  auto as_number = [](const toml::node& n, double& out) {
    if (auto i = n.as_integer()) out = static_cast<double>(i->get());
    else if (auto f = n.as_floating_point()) out = f->get();
    else return false;
    return true;
  };
  double x = 0.0;
  if (as_number(*node, x)) {
    b.numbers = {x};
    return b;
  }
  const toml::array* a = node->as_array();
  if (!a || a->empty()) r.fail(where, what, "\"" + key + "\" is not a number or an array of numbers: cannot scale it");
  b.rank = (*a)[0].is_array() ? 2 : 1;
  for (const toml::node& el : *a) {
    if (b.rank == 1) {
      if (!as_number(el, x)) r.fail(where, what, "\"" + key + "\" is not an array of numbers: cannot scale it");
      b.numbers.push_back(x);
      continue;
    }
    const toml::array* row = el.as_array();
    if (!row || (b.cols != 0 && row->size() != b.cols) || row->empty())
      r.fail(where, what, "\"" + key + "\" is not a rectangular array of numbers: cannot scale it");
    b.cols = row->size();
    for (const toml::node& c : *row) {
      if (!as_number(c, x)) r.fail(where, what, "\"" + key + "\" is not an array of numbers: cannot scale it");
      b.numbers.push_back(x);
    }
  }
  return b;
}

void read_grid(const Reader& r, const toml::table& t, const std::string& p, VaryEntry& e) {
  const toml::node* values = t.get("values");
  const toml::node* lin = t.get("linspace");
  if ((values != nullptr) == (lin != nullptr))
    r.fail(t.get("distribution"), p + ".values", "a grid needs exactly one of `values` or `linspace`");
  std::vector<const toml::node*> nodes;
  std::vector<double> numbers;
  if (values) {
    const toml::array* a = values->as_array();
    if (!a) r.fail(values, p + ".values", "expected an array of values");
    if (a->empty()) r.fail(values, p + ".values", "empty grid: give at least one value");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& v = (*a)[i];
      const std::string vk = p + ".values[" + std::to_string(i) + "]";
      if (v.is_integer() || v.is_floating_point()) {
        const double x = r.number(v, vk);
        numbers.push_back(x);
        e.grid_toml.push_back(v.is_integer() ? std::to_string(v.as_integer()->get()) : format_number(x));
        e.grid_shown.push_back(e.grid_toml.back());
      } else if (auto b = v.as_boolean()) {
        e.grid_toml.push_back(b->get() ? "true" : "false");
        e.grid_shown.push_back(e.grid_toml.back());
      } else if (auto s = v.as_string()) {
        // ';' separates the --set strings of sweep.csv's set column.
        if (s->get().find(';') != std::string::npos) r.fail(&v, vk, "a string value may not contain ';'");
        e.grid_toml.push_back(toml_quote(s->get()));
        e.grid_shown.push_back(s->get());
      } else {
        r.fail(&v, vk, "grid values are numbers, booleans or strings");
      }
    }
  } else {
    const toml::table& lt = r.table(*lin, p + ".linspace");
    r.check_keys(lt, p + ".linspace");
    const double a = r.number(*r.req(lt, p + ".linspace", "start"), p + ".linspace.start");
    const double b = r.number(*r.req(lt, p + ".linspace", "stop"), p + ".linspace.stop");
    const toml::node* cn = r.req(lt, p + ".linspace", "count");
    const std::int64_t n = r.integer(*cn, p + ".linspace.count");
    if (n < 1) r.fail(cn, p + ".linspace.count", "empty grid: count must be >= 1, got " + std::to_string(n));
    if (static_cast<std::uint64_t>(n) > kMaxSamples) r.fail(cn, p + ".linspace.count", "too many values");
    for (std::int64_t k = 0; k < n; ++k) {
      // a + (b − a)·k/(n − 1) directly (no accumulated sum); the last is b.
      const double x = n == 1 ? a : (k == n - 1 ? b : a + (b - a) * static_cast<double>(k) / static_cast<double>(n - 1));
      numbers.push_back(x);
      e.grid_toml.push_back(format_number(x));
      e.grid_shown.push_back(e.grid_toml.back());
    }
  }
  if (e.relative) {
    if (numbers.size() != e.grid_toml.size())
      r.fail(values, p + ".values", "a relative grid takes numbers (factors of the base value) only");
    e.grid_numbers = numbers;
  }
}

}  // namespace

SweepSpec parse_sweep(const std::string& text, const std::string& source_name, std::optional<std::uint64_t> samples,
                      std::optional<std::uint64_t> seed) {
  namespace fs = std::filesystem;
  const Reader r(source_name);
  const toml::table doc = toml_reader::parse_document(text, source_name);
  r.check_keys(doc, "");

  SweepSpec spec;
  spec.file = source_name;
  const toml::table& st = r.top(doc, "sweep");
  const toml::node* sn = doc.get("sweep");
  r.check_keys(st, "sweep");
  spec.name = r.string(*r.req(st, "sweep", "name"), "sweep.name");
  if (spec.name.empty()) r.fail(st.get("name"), "sweep.name", "must not be empty");
  spec.description = r.string(*r.req(st, "sweep", "description"), "sweep.description");
  const toml::node* scn = r.req(st, "sweep", "scenario");
  const std::string scenario_rel = r.string(*scn, "sweep.scenario");
  // Relative to the sweep file's folder, so a study runs from any directory.
  const fs::path folder = fs::path(source_name).parent_path();
  spec.scenario_path = fs::path(scenario_rel).is_absolute() || folder.empty()
                           ? scenario_rel
                           : (folder / scenario_rel).lexically_normal().string();
  const toml::node* set_node = st.get("set");
  if (set_node) {
    const toml::array* a = set_node->as_array();
    if (!a) r.fail(set_node, "sweep.set", "expected an array of \"dotted.key=value\" strings");
    for (std::size_t i = 0; i < a->size(); ++i)
      spec.fixed_set.push_back(r.string((*a)[i], "sweep.set[" + std::to_string(i) + "]"));
  }
  if (const toml::node* n = st.get("seed")) {
    spec.seed = static_cast<std::uint64_t>(r.checked(*n, "sweep.seed", "sweep.seed").integer);
  }
  const toml::node* samples_node = st.get("samples");
  if (samples_node) {
    spec.samples = static_cast<std::uint64_t>(r.checked(*samples_node, "sweep.samples", "sweep.samples").integer);
  }

  // The base scenario with the fixed overrides must load on its own.
  try {
    spec.scenario_text = read_config_file(spec.scenario_path);
    spec.base = parse_scenario(spec.scenario_text, spec.scenario_path, spec.fixed_set);
    spec.scenario_template = std::make_shared<const ScenarioTemplate>(spec.scenario_text, spec.scenario_path);
  } catch (const ConfigError& e) {
    r.fail(set_node && e.line() == 0 ? set_node : scn, set_node && e.line() == 0 ? "sweep.set" : "sweep.scenario",
           e.what());
  }
  toml::table base_doc = toml::parse(std::string_view(spec.scenario_text).substr(prescan_toml(spec.scenario_text, spec.scenario_path)));

  // [[vary]]
  if (const toml::node* vn = doc.get("vary")) {
    const toml::array* arr = vn->as_array();
    if (!arr || !arr->is_array_of_tables()) r.fail(vn, "vary", "expected [[vary]] tables");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string p = "vary[" + std::to_string(i) + "]";
      const toml::table& t = *(*arr)[i].as_table();
      VaryEntry e;
      const toml::node* kn = r.req(t, p, "key");
      e.key = r.string(*kn, p + ".key");
      e.line = static_cast<int>(kn->source().begin.line);
      e.column = static_cast<int>(kn->source().begin.column);
      for (const VaryEntry& other : spec.vary)
        if (other.key == e.key) r.fail(kn, p + ".key", "\"" + e.key + "\" is varied twice");
      const toml::node* dn = r.req(t, p, "distribution");
      // The schema lists the distributions in the order of Distribution.
      const std::size_t d = r.checked(*dn, "vary.distribution", p + ".distribution").choice;
      e.distribution = static_cast<Distribution>(d);
      r.check_keys(t, p, 1u << d);
      if (const toml::node* rn = t.get("relative")) e.relative = r.boolean(*rn, p + ".relative");
      switch (e.distribution) {
        case Distribution::uniform: {
          e.low = r.number(*r.req(t, p, "low"), p + ".low");
          e.high = r.checked(*r.req(t, p, "high"), "vary.high", p + ".high", [&](std::string_view) {
                      return std::optional<double>(e.low);
                    }).number;
          break;
        }
        case Distribution::normal:
        case Distribution::relative_normal: {
          if (e.distribution == Distribution::normal) e.mean = r.number(*r.req(t, p, "mean"), p + ".mean");
          e.sd = r.checked(*r.req(t, p, "sd"), "vary.sd", p + ".sd").number;
          break;
        }
        case Distribution::grid:
          read_grid(r, t, p, e);
          break;
        case Distribution::uniform_so3:
        case Distribution::uniform_s2:
        case Distribution::seed:
          break;
      }
      if (e.is_relative()) e.base = base_value(r, kn, p + ".key", base_doc, spec.fixed_set, e.key);
      e.first_draw = kDrawsPerEntry * i;
      spec.vary.push_back(std::move(e));
    }
  }

  // Trial loads: each grid value and each random entry's neutral value on
  // the base, so a key the scenario schema lacks, or a value it refuses,
  // is reported at the entry's line before any sample runs.
  for (std::size_t i = 0; i < spec.vary.size(); ++i) {
    const VaryEntry& e = spec.vary[i];
    const std::size_t n = e.is_grid() ? e.grid_toml.size() : 1;
    for (std::size_t g = 0; g < n; ++g) {
      std::vector<std::string> sets = spec.fixed_set;
      sets.push_back(draw_entry(e, nullptr, g).set);
      try {
        (void)parse_scenario(spec.scenario_text, spec.scenario_path, sets);
      } catch (const ConfigError& err) {
        const std::string at = e.is_grid() ? " (grid value " + e.grid_shown[g] + ")" : "";
        throw ConfigError(source_name, e.line, e.column, "vary[" + std::to_string(i) + "].key",
                          "\"" + e.key + "\"" + at + " is refused by the scenario schema: " + err.problem());
      }
    }
  }

  if (spec.grid_cells() > kMaxSamples) throw ConfigError(source_name, 0, 0, "vary", "grid product too large");
  if (samples) {
    if (*samples < 1 || *samples > kMaxSamples) throw ConfigError(source_name, 0, 0, "--samples", "must be >= 1");
    spec.samples = *samples;
  }
  if (seed) spec.seed = *seed;
  if (spec.samples == 0) {
    if (spec.has_random())
      throw ConfigError(source_name, static_cast<int>(sn->source().begin.line), 0, "sweep.samples",
                        "required when a [[vary]] entry is random (or give --samples)");
    spec.samples = spec.grid_cells();
  }

  // [success]
  const toml::table& su = r.top(doc, "success");
  const toml::node* sun = doc.get("success");
  r.check_keys(su, "success");
  auto positive = [&](const char* k, std::optional<double>& out) {
    if (const toml::node* n = su.get(k)) {
      const std::string dotted = std::string("success.") + k;
      out = r.checked(*n, dotted, dotted).number;
    }
  };
  positive("position_error", spec.success.position_error);
  positive("attitude_error_deg", spec.success.attitude_error_deg);
  positive("settle_by", spec.success.settle_by);
  if (const toml::node* n = su.get("min_altitude")) spec.success.min_altitude = r.number(*n, "success.min_altitude");
  if (!spec.success.position_error && !spec.success.attitude_error_deg)
    r.fail(sun, "success", "give position_error and/or attitude_error_deg");
  if (spec.success.position_error && spec.base.model != Model::full)
    r.fail(su.get("position_error"), "success.position_error",
           "the base scenario is attitude-only: there is no position to check");

  // [bins]
  if (const toml::node* bn = doc.get("bins")) {
    const toml::table& bt = r.table(*bn, "bins");
    r.check_keys(bt, "bins");
    Bins b;
    const toml::node* cn = r.req(bt, "bins", "column");
    b.column = r.string(*cn, "bins.column");
    const auto cols = varied_columns(spec);
    if (std::find(cols.begin(), cols.end(), b.column) == cols.end()) {
      std::string list;
      for (const auto& c : cols) list += (list.empty() ? "" : ", ") + c;
      r.fail(cn, "bins.column", "\"" + b.column + "\" is not a varied column (" + list + ")");
    }
    const toml::node* en = r.req(bt, "bins", "edges");
    const toml::array* ea = en->as_array();
    if (!ea || ea->size() < 2) r.fail(en, "bins.edges", "expected an array of at least 2 increasing numbers");
    for (std::size_t i = 0; i < ea->size(); ++i) {
      b.edges.push_back(r.number((*ea)[i], "bins.edges[" + std::to_string(i) + "]"));
      if (i > 0 && !(b.edges[i] > b.edges[i - 1])) r.fail(&(*ea)[i], "bins.edges", "edges must increase");
    }
    spec.bins = std::move(b);
  }

  // [certify] (docs/model.md §14.1): on by default, with the defaults of
  // struct Certification.
  if (const toml::node* cn = doc.get("certify")) {
    const toml::table& ct = r.table(*cn, "certify");
    r.check_keys(ct, "certify");
    Certification& c = spec.certify;
    if (const toml::node* n = ct.get("enabled")) c.enabled = r.boolean(*n, "certify.enabled");
    if (const toml::node* n = ct.get("integrator")) {
      c.integrator = r.string(*n, "certify.integrator");
      const auto& reg = integrator_registry();
      const auto it = std::find_if(reg.begin(), reg.end(), [&](const IntegratorInfo& i) { return i.name == c.integrator; });
      std::string adaptive;
      for (const IntegratorInfo& i : reg)
        if (!i.fixed_step) adaptive += (adaptive.empty() ? "" : ", ") + i.name;
      if (it == reg.end())
        r.fail(n, "certify.integrator", "unknown integrator \"" + c.integrator + "\" (a tolerance-controlled one: " + adaptive + ")");
      if (it->fixed_step)
        r.fail(n, "certify.integrator", "\"" + c.integrator + "\" has a fixed step; the verifier must control its error (one of: " + adaptive + ")");
    }
    auto tolerance = [&](const char* k, double& out) {
      if (const toml::node* n = ct.get(k)) {
        const std::string dotted = std::string("certify.") + k;
        out = r.checked(*n, dotted, dotted).number;
      }
    };
    tolerance("rtol", c.rtol);
    tolerance("atol", c.atol);
    if (const toml::node* n = ct.get("recheck")) {
      // The schema lists the rules in the order of Recheck.
      c.recheck = static_cast<Recheck>(r.checked(*n, "certify.recheck", "certify.recheck").choice);
    }
    if (const toml::node* n = ct.get("margin")) {
      c.margin = r.checked(*n, "certify.margin", "certify.margin").number;
    }
    if (const toml::node* n = ct.get("audit")) {
      c.audit = r.checked(*n, "certify.audit", "certify.audit").number;
    }
    // The verifier's settings must load on the base scenario.
    if (c.enabled) {
      std::vector<std::string> sets = spec.fixed_set;
      for (const std::string& s : c.verifier_set()) sets.push_back(s);
      try {
        (void)parse_scenario(spec.scenario_text, spec.scenario_path, sets);
      } catch (const ConfigError& e) {
        r.fail(cn, "certify", std::string("the verifier's settings do not load on the base scenario: ") + e.what());
      }
    }
  }
  return spec;
}

std::vector<std::string> Certification::verifier_set() const {
  return {"simulation.integrator=" + toml_quote(integrator), "simulation.rtol=" + format_number(rtol),
          "simulation.atol=" + format_number(atol)};
}

SweepSpec load_sweep(const std::string& path, std::optional<std::uint64_t> samples, std::optional<std::uint64_t> seed) {
  return parse_sweep(read_config_file(path), path, samples, seed);
}

}  // namespace quadbench::sweep
