// [benchmark], [expect] and [report] (scenarios/SCHEMA.md "Experiment"): what
// the main job runs with a scenario, what docs/model.md expects of its default run
// and how the report shows it.
#include "scenario/experiment.hpp"

#include "io/format.hpp"
#include "scenario/experiment_toml.hpp"
#include "scenario/toml_errors.hpp"
#include "scenario/toml_reader.hpp"

#include <algorithm>
#include <cstdint>

namespace quadbench {

namespace {

using toml_reader::Table;

// The one TOML reader (scenario/toml_reader.hpp) and the value shapes of
// the experiment tables.
class Reader : public toml_reader::Reader {
 public:
  using toml_reader::Reader::Reader;

  // A key of table `t` at `path` (an element of an array of tables too).
  Table sub(const toml::table& t, const std::string& path) const { return Table{&t, path}; }

  // Refuses the keys of `t` the schema table (scenario/schema.cpp) does not
  // list under `path` (array indices dropped).
  void keys(const toml::table& t, const std::string& path) const {
    check_keys(sub(t, path), schema::children(schema::schema_path(path)));
  }

  std::string nonempty(const toml::node& n, const std::string& key) const {
    std::string s = string(n, key);
    if (s.empty()) fail(&n, key, "must not be empty");
    return s;
  }

  // The number as written (-0.0 kept).
  double number(const toml::node& n, const std::string& key) const { return raw_number(n, key); }

  double positive(const toml::node& n, const std::string& key) const {
    const double v = number(n, key);
    if (!(v > 0.0)) fail(&n, key, "must be > 0, got " + format_number(v));
    return v;
  }

  // A non-empty list of distinct positive numbers (steps or tolerances).
  std::vector<double> positives(const toml::node& n, const std::string& key) const {
    const toml::array& a = array(n, key, "an array of positive numbers");
    if (a.empty()) fail(&n, key, "must not be empty (leave the key out for the default)");
    std::vector<double> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      const double v = positive(*a.get(i), k);
      if (std::find(out.begin(), out.end(), v) != out.end()) fail(a.get(i), k, "repeats " + format_number(v));
      out.push_back(v);
    }
    return out;
  }

  std::vector<std::string> strings(const toml::node& n, const std::string& key) const {
    const toml::array& a = array(n, key, "an array of strings");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a.size(); ++i) out.push_back(nonempty(*a.get(i), key + "[" + std::to_string(i) + "]"));
    return out;
  }

  // The key is kept as messages show it (check_integrator_names fails later).
  NamedIntegrator integrator(const toml::node& n, const std::string& key) const {
    const bool set = from_set(key);
    return {nonempty(n, key), set ? key + " (from --set)" : key, set ? SourcePosition{} : position(&n)};
  }

  // Distinct names; empty means "every registered integrator", so an empty
  // array is refused (leave the key out instead).
  std::vector<NamedIntegrator> integrators(const toml::node& n, const std::string& key) const {
    const toml::array& a = array(n, key, "an array of integrator names");
    if (a.empty()) fail(&n, key, "must not be empty (leave the key out for every registered integrator)");
    std::vector<NamedIntegrator> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      NamedIntegrator ni = integrator(*a.get(i), key + "[" + std::to_string(i) + "]");
      for (const auto& o : out)
        if (o.name == ni.name) fail(a.get(i), key + "[" + std::to_string(i) + "]", "repeats \"" + ni.name + "\"");
      out.push_back(std::move(ni));
    }
    return out;
  }

};

CompareBenchmark read_compare(const Reader& r, const toml::table& t, const std::string& path) {
  r.keys(t, path);
  CompareBenchmark c;  // the tolerance ladders by default (model/experiment.hpp)
  const toml::node* dts = t.get("dts");
  if (!dts) r.fail(&t, path + ".dts", "missing required key (the steps of the fixed-step methods)");
  c.dts = r.positives(*dts, path + ".dts");
  if (auto n = t.get("tols")) c.tols = r.positives(*n, path + ".tols");
  if (auto n = t.get("quick_dts")) c.quick_dts = r.positives(*n, path + ".quick_dts");
  if (auto n = t.get("quick_tols")) c.quick_tols = r.positives(*n, path + ".quick_tols");
  if (auto n = t.get("integrators")) c.integrators = r.integrators(*n, path + ".integrators");
  if (auto n = t.get("events")) {
    const std::string key = path + ".events";
    const toml::array& a = r.array(*n, key, "an array of \"located\" / \"naive\"");
    if (a.empty()) r.fail(n, key, "must not be empty (leave the key out for [\"located\"])");
    c.events.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      const std::string v = r.string(*a.get(i), k);
      if (v != "located" && v != "naive") r.fail(a.get(i), k, "must be \"located\" or \"naive\", got \"" + v + "\"");
      const EventHandling e = v == "located" ? EventHandling::located : EventHandling::naive;
      if (std::find(c.events.begin(), c.events.end(), e) != c.events.end()) r.fail(a.get(i), k, "repeats \"" + v + "\"");
      c.events.push_back(e);
    }
  }
  return c;
}

LyapunovBenchmark read_lyapunov(const Reader& r, const toml::table& t, const std::string& path) {
  r.keys(t, path);
  LyapunovBenchmark l;
  if (auto n = t.get("base")) l.base = r.boolean(*n, path + ".base");
  if (auto n = t.get("quick")) l.quick = r.boolean(*n, path + ".quick");
  if (auto n = t.get("set")) l.set = r.strings(*n, path + ".set");
  if (auto n = t.get("overlay")) {
    const std::string key = path + ".overlay";
    const toml::array& a = r.array(*n, key, "an array of tables ([[" + key + "]])");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      const toml::table& o = *r.table(*a.get(i), k).t;
      r.keys(o, k);
      LyapunovOverlay ov;
      const toml::node* in = o.get("integrator");
      const toml::node* dt = o.get("dt");
      if (!in) r.fail(&o, k + ".integrator", "missing required key");
      if (!dt) r.fail(&o, k + ".dt", "missing required key");
      ov.integrator = r.integrator(*in, k + ".integrator");
      ov.dt = r.positive(*dt, k + ".dt");
      if (auto q = o.get("quick")) ov.quick = r.boolean(*q, k + ".quick");
      l.overlays.push_back(std::move(ov));
    }
  }
  return l;
}

Benchmark read_benchmark(const Reader& r, const toml::table& t) {
  const std::string path = kBenchmarkTable;
  r.keys(t, path);
  Benchmark b;
  if (auto n = t.get("in_main_job")) b.in_main_job = r.boolean(*n, path + ".in_main_job");
  if (auto n = t.get("quick")) b.quick = r.boolean(*n, path + ".quick");
  if (auto n = t.get("quick_integrators")) b.quick_integrators = r.integrators(*n, path + ".quick_integrators");
  if (auto n = t.get("compare")) b.compare = read_compare(r, *r.table(*n, path + ".compare").t, path + ".compare");
  if (auto n = t.get("lyapunov")) b.lyapunov = read_lyapunov(r, *r.table(*n, path + ".lyapunov").t, path + ".lyapunov");
  return b;
}

Expectation read_check(const Reader& r, const toml::table& t, const std::string& path) {
  r.keys(t, path);
  Expectation e;
  for (const char* k : {"quantity", "expected", "metric"})
    if (!t.get(k)) r.fail(&t, path + "." + k, "missing required key");
  e.quantity = r.nonempty(*t.get("quantity"), path + ".quantity");
  e.expected = r.nonempty(*t.get("expected"), path + ".expected");
  e.metric = r.nonempty(*t.get("metric"), path + ".metric");
  if (auto n = t.get("unit")) e.unit = r.string(*n, path + ".unit");
  if (auto n = t.get("t")) e.t = r.number(*n, path + ".t");
  if (auto n = t.get("window")) {
    e.window = r.numbers<2>(*n, path + ".window");
    if (!((*e.window)[0] < (*e.window)[1]))
      r.fail(n, path + ".window", "must be [t0, t1] with t0 < t1, got [" + format_number((*e.window)[0]) + ", " +
                                      format_number((*e.window)[1]) + "]");
  }
  if (auto n = t.get("point")) e.point = r.numbers<3>(*n, path + ".point");
  if (auto n = t.get("z")) e.z = r.number(*n, path + ".z");
  if (auto n = t.get("value")) e.value = r.number(*n, path + ".value");
  if (auto n = t.get("tolerance")) {
    e.tolerance = r.number(*n, path + ".tolerance");
    if (!(*e.tolerance > 0.0)) r.fail(n, path + ".tolerance", "must be > 0, got " + format_number(*e.tolerance));
  }
  if (auto n = t.get("below")) e.below = r.number(*n, path + ".below");
  if (auto n = t.get("at_most")) e.at_most = r.number(*n, path + ".at_most");
  if (auto n = t.get("at_least")) e.at_least = r.number(*n, path + ".at_least");
  // One predicate: value ± tolerance, or bounds (tolerance then widens at_most).
  if (e.value && !e.tolerance) r.fail(t.get("value"), path + ".value", "needs a tolerance (|v − value| < tolerance)");
  if (e.value && (e.below || e.at_most || e.at_least))
    r.fail(t.get("value"), path + ".value", "give either value ± tolerance or bounds (below, at_most, at_least), not both");
  if (e.tolerance && !e.value && !e.at_most)
    r.fail(t.get("tolerance"), path + ".tolerance", "applies to value or at_most only");
  if (e.below && e.at_most) r.fail(t.get("below"), path + ".below", "give below or at_most, not both");
  return e;
}

Expectations read_expect(const Reader& r, const toml::table& t) {
  const std::string path = kExpectTable;
  r.keys(t, path);
  Expectations x;
  if (auto n = t.get("text")) x.text = r.string(*n, path + ".text");
  if (auto n = t.get("check")) {
    const std::string key = path + ".check";
    const toml::array& a = r.array(*n, key, "an array of tables ([[" + key + "]])");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      x.checks.push_back(read_check(r, *r.table(*a.get(i), k).t, k));
    }
  }
  return x;
}

ReportLayout read_report(const Reader& r, const toml::table& t) {
  const std::string path = kReportTable;
  r.keys(t, path);
  ReportLayout layout;
  const toml::node* order = t.get("order");
  if (!order) r.fail(&t, path + ".order", "missing required key");
  layout.order = static_cast<int>(r.value(*order, schema::key("report.order"), path + ".order").integer);
  if (auto n = t.get("figures")) {
    const std::string key = path + ".figures";
    const toml::array& a = r.array(*n, key, "an array of tables { kind = \"…\", paper = \"…\" }");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      const toml::table& f = *r.table(*a.get(i), k).t;
      r.keys(f, k);
      const toml::node* kind = f.get("kind");
      if (!kind) r.fail(&f, k + ".kind", "missing required key");
      ReportFigure figure{r.nonempty(*kind, k + ".kind"), ""};
      for (const ReportFigure& o : layout.figures)
        if (o.kind == figure.kind) r.fail(kind, k + ".kind", "repeats \"" + figure.kind + "\"");
      if (auto p = f.get("paper")) figure.paper = r.nonempty(*p, k + ".paper");
      layout.figures.push_back(std::move(figure));
    }
  }
  if (auto n = t.get("z_comparison")) layout.z_comparison = r.nonempty(*n, path + ".z_comparison");
  return layout;
}

}  // namespace

Experiment parse_experiment(const toml::table& doc, const std::string& file, const std::set<std::string>& touched) {
  const Reader r(file, touched);
  Experiment e;
  if (auto n = doc.get(kBenchmarkTable)) e.benchmark = read_benchmark(r, *r.table(*n, kBenchmarkTable).t);
  if (auto n = doc.get(kExpectTable)) e.expect = read_expect(r, *r.table(*n, kExpectTable).t);
  if (auto n = doc.get(kReportTable)) e.report = read_report(r, *r.table(*n, kReportTable).t);
  return e;
}

ScenarioExperiment parse_scenario_experiment(std::string_view text, const std::string& source_name) {
  ScenarioExperiment se;
  se.scenario = parse_scenario(text, source_name, {}, &se.experiment);
  return se;
}

ScenarioExperiment load_scenario_experiment(const std::string& path) {
  return parse_scenario_experiment(read_config_file(path), path);
}

void check_integrator_names(const Experiment& e, const std::string& file, const std::vector<std::string>& known) {
  auto check = [&](const NamedIntegrator& n) {
    if (std::find(known.begin(), known.end(), n.name) != known.end()) return;
    throw ConfigError(file, n.where.line, n.where.column, n.key,
                      "unknown integrator \"" + n.name + "\" (known: " + toml_errors::join_list(known) + ")");
  };
  for (const auto& n : e.benchmark.quick_integrators) check(n);
  if (const auto& c = e.benchmark.compare)
    for (const auto& n : c->integrators) check(n);
  if (const auto& l = e.benchmark.lyapunov)
    for (const auto& o : l->overlays) check(o.integrator);
}

}  // namespace quadbench
