// The scenario files' [benchmark] and [expect] tables (issue 10 item 4;
// src/scenario/experiment.cpp, src/analysis/main_job.cpp): every shipped
// file parses, bad input is refused naming file, line and key, and the main
// job's plans built from the files are the lists cmd_reproduce.cpp spelled
// before the tables existed.
#include "analysis/main_job.hpp"
#include "methods/registry.hpp"
#include "scenario/experiment.hpp"
#include "scenario/schema.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <unistd.h>
#include <vector>

namespace test_experiment {

using namespace quadbench;
namespace fs = std::filesystem;

namespace {

const fs::path kScenarioDir = fs::path(QUADBENCH_SOURCE_DIR) / "scenarios";

std::vector<std::string> registry_names() {
  std::vector<std::string> names;
  for (const IntegratorInfo& info : integrator_registry()) names.push_back(info.name);
  return names;
}

std::vector<NamedExperiment> shipped() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kScenarioDir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<NamedExperiment> out;
  for (const fs::path& f : files) out.push_back({f.stem().string(), load_scenario_experiment(f.string()).experiment});
  return out;
}

// A valid scenario: scenarios/attitude_step.toml without its [benchmark]
// and [expect] tables (the file's last part, from the comment that opens it).
std::string without_experiment() {
  const std::string text = quadbench::testing::slurp(kScenarioDir / "attitude_step.toml");
  const auto cut = text.find("\n# The main job");
  EXPECT_NE(cut, std::string::npos);
  return text.substr(0, cut) + "\n";
}

// The message of the ConfigError parsing `text` throws ("" if none).
std::string refusal(const std::string& text) {
  try {
    const ScenarioExperiment se = parse_scenario_experiment(text, "x.toml");
    check_integrator_names(se.experiment, "x.toml", registry_names());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// The line (1-based) of the first occurrence of `needle` in `text`.
// The line of needle's first occurrence (needles must not occur in the base
// scenario's own text, comments included: "events" does).
int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  return pos == std::string::npos ? 0 : 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}

// A bad table appended to `base`: the message starts at the line of
// `needle` and names the dotted key and the problem.
struct RefusalCase {
  std::string extra, needle, key, problem;
};
void expect_refusals(const std::string& base, const std::vector<RefusalCase>& cases) {
  for (const RefusalCase& c : cases) {
    const std::string text = base + "\n" + c.extra;
    const std::string msg = refusal(text);
    SCOPED_TRACE(c.extra);
    ASSERT_FALSE(msg.empty());
    const std::string where = "x.toml:" + std::to_string(line_of(text, c.needle)) + ":";
    EXPECT_EQ(msg.rfind(where, 0), 0u) << msg << " (expected it to start with " << where << ")";
    EXPECT_NE(msg.find(": " + c.key + ": "), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.problem), std::string::npos) << msg;
  }
}

}  // namespace

TEST(Experiment, EveryShippedScenarioParses) {
  const std::vector<NamedExperiment> all = shipped();
  ASSERT_GE(all.size(), 13u);
  int with_expect = 0;
  for (const NamedExperiment& s : all) {
    SCOPED_TRACE(s.scenario);
    EXPECT_NO_THROW(check_integrator_names(s.experiment, s.scenario, registry_names()));
    if (!s.experiment.expect) continue;
    ++with_expect;
    EXPECT_FALSE(s.experiment.expect->text.empty());
    for (const Expectation& e : s.experiment.expect->checks) {
      EXPECT_FALSE(e.quantity.empty());
      EXPECT_FALSE(e.metric.empty());
      if (e.value) {
        EXPECT_TRUE(e.tolerance.has_value()) << e.quantity;
      }
    }
  }
  // Every scenario of the main job but the heading study's has docs/model.md's
  // expectations (12 of the paper's, hummingbird_helix_wind's drag offset and
  // hummingbird_flip's recovery, docs/model.md §15, §17).
  EXPECT_EQ(with_expect, 14);
}

TEST(Experiment, AbsentTablesAreTheDefaults) {
  const ScenarioExperiment se = parse_scenario_experiment(without_experiment(), "x.toml");
  EXPECT_TRUE(se.experiment.benchmark.in_main_job);
  EXPECT_FALSE(se.experiment.benchmark.quick);
  EXPECT_TRUE(se.experiment.benchmark.quick_integrators.empty());
  EXPECT_FALSE(se.experiment.benchmark.compare.has_value());
  EXPECT_FALSE(se.experiment.benchmark.lyapunov.has_value());
  EXPECT_FALSE(se.experiment.expect.has_value());
}

TEST(Experiment, CompareDefaultsAreSpecsTolerances) {
  const std::string base = without_experiment();
  const ScenarioExperiment se = parse_scenario_experiment(base + "\n[benchmark.compare]\ndts = [0.1]\n", "x.toml");
  ASSERT_TRUE(se.experiment.benchmark.compare);
  const CompareBenchmark& c = *se.experiment.benchmark.compare;
  EXPECT_EQ(c.tols, (std::vector<double>{1e-4, 1e-6, 1e-8, 1e-10}));
  EXPECT_EQ(c.quick_tols, (std::vector<double>{1e-6, 1e-8}));
  EXPECT_TRUE(c.quick_dts.empty());
  EXPECT_EQ(c.events, (std::vector<EventHandling>{EventHandling::located}));
  EXPECT_TRUE(c.integrators.empty());
}

// SCHEMA.md's defaults of [benchmark.compare] (the schema rows' default
// text) are the ones the reader fills in.
TEST(Experiment, CompareDefaultsInSchemaMdAreTheReadersDefaults) {
  const ScenarioExperiment se =
      parse_scenario_experiment(without_experiment() + "\n[benchmark.compare]\ndts = [0.1]\n", "x.toml");
  const CompareBenchmark& c = *se.experiment.benchmark.compare;
  // "`[1e-4, 1e-6]`" → {1e-4, 1e-6}.
  auto numbers = [](std::string_view text) {
    std::vector<double> out;
    std::string s(text.substr(2, text.size() - 4));
    for (std::size_t at = 0; at < s.size();) {
      std::size_t used = 0;
      out.push_back(std::stod(s.substr(at), &used));
      at += used;
      while (at < s.size() && (s[at] == ',' || s[at] == ' ')) ++at;
    }
    return out;
  };
  EXPECT_EQ(numbers(schema::key("benchmark.compare.tols").default_text), c.tols);
  EXPECT_EQ(numbers(schema::key("benchmark.compare.quick_tols").default_text), c.quick_tols);
  EXPECT_EQ(schema::key("benchmark.compare.events").default_text, "`[\"located\"]`");
  const Benchmark b;
  EXPECT_EQ(schema::key("benchmark.in_main_job").default_text, b.in_main_job ? "`true`" : "`false`");
  EXPECT_EQ(schema::key("benchmark.quick").default_text, b.quick ? "`true`" : "`false`");
}

// Bad input: the file, the line of the offending value or key, the dotted key.
TEST(Experiment, BadInputNamesFileLineAndKey) {
  const std::string base = without_experiment();
  const std::vector<RefusalCase> cases = {
      {"[benchmark]\nquik = true\n", "quik", "benchmark.quik", "unknown key"},
      {"[benchmark]\nquick = 1\n", "quick = 1", "benchmark.quick", "must be true or false"},
      {"[benchmark.compare]\ndts = [0.1, -0.01]\n", "dts", "benchmark.compare.dts[1]", "must be > 0"},
      {"[benchmark.compare]\ndts = \"0.1\"\n", "dts", "benchmark.compare.dts", "expected an array"},
      {"[benchmark.compare]\ndts = [0.1]\nintegrators = [\"rk4\", \"rk5\"]\n", "integrators",
       "benchmark.compare.integrators[1]", "unknown integrator \"rk5\""},
      {"[benchmark.compare]\ndts = [0.1]\nevents = [\"located\", \"lazy\"]\n", "events = [",
       "benchmark.compare.events[1]", "must be \"located\" or \"naive\""},
      {"[benchmark.compare]\ntols = [1e-6]\n", "[benchmark.compare]", "benchmark.compare.dts", "missing required key"},
      {"[benchmark.lyapunov]\n[[benchmark.lyapunov.overlay]]\nintegrator = \"eular\"\ndt = 0.01\n", "\"eular\"",
       "benchmark.lyapunov.overlay[0].integrator", "unknown integrator \"eular\""},
      {"[benchmark.lyapunov]\n[[benchmark.lyapunov.overlay]]\nintegrator = \"euler\"\ndt = -0.01\n", "dt = -0.01",
       "benchmark.lyapunov.overlay[0].dt", "must be > 0"},
      {"[expect]\ntext = \"t\"\n[[expect.check]]\nquantity = \"q\"\nexpected = \"e\"\nmetric = \"m\"\nvalue = 1.0\n",
       "value = 1.0", "expect.check[0].value", "needs a tolerance"},
      {"[expect]\n[[expect.check]]\nquantity = \"q\"\nexpected = \"e\"\nmetric = \"m\"\nwindow = [2.0, 1.0]\n",
       "window", "expect.check[0].window", "t0 < t1"},
      {"[expect]\n[[expect.check]]\nquantity = \"q\"\nexpected = \"e\"\nmetric = 3\n", "metric = 3",
       "expect.check[0].metric", "must be a string"},
      {"[expect]\n[[expect.check]]\nquantity = \"q\"\nexpected = \"e\"\nmetric = \"m\"\nunits = \"m\"\n", "units",
       "expect.check[0].units", "unknown key"},
  };
  expect_refusals(base, cases);
}

// An unknown key in [benchmark] or [expect] gets the loader's did-you-mean
// (scenario/toml_errors.hpp) naming the key meant, at the key's
// line:column; with nothing close, the keys allowed there.
TEST(Experiment, UnknownKeyNamesTheKeyMeant) {
  const std::string base = without_experiment();
  struct Case {
    std::string extra, needle, message;
  };
  const std::vector<Case> cases = {
      {"[benchmark]\nquik = true\n", "quik", "benchmark.quik: unknown key (did you mean \"quick\"?)"},
      {"[benchmark]\n  in_mainjob = false\n", "in_mainjob",
       "benchmark.in_mainjob: unknown key (did you mean \"in_main_job\"?)"},
      {"[benchmark.compare]\ndts = [0.1]\ntol = [1e-6]\n", "tol = [1e-6]",
       "benchmark.compare.tol: unknown key (did you mean \"tols\"?)"},
      {"[expect]\ntxet = \"t\"\n", "txet", "expect.txet: unknown key (did you mean \"text\"?)"},
      {"[expect]\n[[expect.check]]\nquantity = \"q\"\nexpected = \"e\"\nmetric = \"m\"\nunits = \"m\"\n", "units",
       "expect.check[0].units: unknown key (did you mean \"unit\"?)"},
      {"[expect]\nzzzzzz = 1\n", "zzzzzz", "expect.zzzzzz: unknown key (allowed here: text, check)"},
  };
  for (const Case& c : cases) {
    const std::string text = base + "\n" + c.extra;
    SCOPED_TRACE(c.extra);
    const auto pos = text.find(c.needle);
    ASSERT_NE(pos, std::string::npos);
    const int column = static_cast<int>(pos - text.rfind('\n', pos));
    const std::string where = "x.toml:" + std::to_string(line_of(text, c.needle)) + ":" + std::to_string(column);
    EXPECT_EQ(refusal(text), where + ": " + c.message);
  }
}

// The lists cmd_reproduce.cpp spelled before the scenario files owned their
// experiment (commit 224b0d1), written down once here.
namespace {

struct OldCompare {
  std::vector<double> dts;
  bool both_events = false;
};

using Lyap = std::tuple<std::string, std::vector<std::string>, std::string>;

Lyap overlay(const std::string& s, const std::string& integrator, const std::string& dt) {
  return {s, {"simulation.integrator=\"" + integrator + "\"", "simulation.dt=" + dt}, s + "__" + integrator + "_dt" + dt};
}

void expect_plan(const MainJobPlan& plan, const std::vector<std::string>& runs,
                 const std::map<std::string, OldCompare>& compares, const std::vector<double>& tols, int repeat,
                 std::vector<Lyap> lyapunovs) {
  std::vector<std::string> got_runs = plan.runs, want_runs = runs;
  std::sort(got_runs.begin(), got_runs.end());
  std::sort(want_runs.begin(), want_runs.end());
  EXPECT_EQ(got_runs, want_runs);

  ASSERT_EQ(plan.compares.size(), compares.size());
  for (const ComparePlan& p : plan.compares) {
    SCOPED_TRACE(p.scenario);
    ASSERT_TRUE(compares.count(p.scenario));
    const OldCompare& o = compares.at(p.scenario);
    EXPECT_EQ(p.spec.dts, o.dts);
    EXPECT_EQ(p.spec.tols, tols);
    EXPECT_EQ(p.spec.repeat, repeat);
    EXPECT_TRUE(p.spec.integrators.empty());  // every registered integrator
    const std::vector<EventHandling> events =
        o.both_events ? std::vector<EventHandling>{EventHandling::located, EventHandling::naive}
                      : std::vector<EventHandling>{EventHandling::located};
    EXPECT_EQ(p.spec.events, events);
    // What the plan leaves to CompareSpec's defaults (the reference) is unchanged.
    const CompareSpec defaults;
    EXPECT_EQ(p.spec.reference.integrator, defaults.reference.integrator);
    EXPECT_EQ(p.spec.reference.tol, defaults.reference.tol);
    EXPECT_EQ(p.spec.reference.cross_check_integrator, defaults.reference.cross_check_integrator);
    EXPECT_EQ(p.spec.reference.cross_check_dt, defaults.reference.cross_check_dt);
  }

  std::vector<Lyap> got;
  for (const LyapunovPlan& l : plan.lyapunovs) got.emplace_back(l.scenario, l.overrides, l.directory);
  std::sort(got.begin(), got.end());
  std::sort(lyapunovs.begin(), lyapunovs.end());
  EXPECT_EQ(got, lyapunovs);
}

}  // namespace

TEST(Experiment, FullPlanIsTheOldHardCodedList) {
  const MainJobPlan plan = main_job_plan(shipped(), false, 3);
  const std::vector<double> attitude = {0.08, 0.04, 0.02, 0.01, 0.005};
  const std::vector<double> helix = {0.02, 0.01, 0.005, 0.0025, 0.00125};
  const std::vector<double> flip = {0.006, 0.003, 0.0015, 0.00075};
  std::vector<Lyap> lyap;
  for (const std::string s : {"helix", "helix_recovery", "gtc_flip", "attitude_step", "attitude_flip",
                              "attitude_circular", "attitude_regulation", "hybrid_flip", "hybrid_flip_geometric",
                              "hybrid_flip_geometric_tuned"})
    lyap.push_back({s, {}, s});
  lyap.push_back({"attitude_hysteresis", {"simulation.output_step=0.001"}, "attitude_hysteresis"});
  lyap.push_back(overlay("attitude_regulation", "euler", "0.05"));
  lyap.push_back(overlay("attitude_regulation", "euler", "0.01"));
  lyap.push_back(overlay("attitude_regulation", "rk4", "0.05"));
  lyap.push_back(overlay("helix", "euler", "0.01"));
  lyap.push_back(overlay("helix", "rk4", "0.01"));
  lyap.push_back(overlay("helix", "cf4", "0.01"));
  // Every scenario file but helix_fast_start (the heading study runs it)
  // and crazyflie_flip (the mixer study runs it); hummingbird_helix_wind
  // and hummingbird_flip (docs/model.md §15, §17) came after the old list.
  expect_plan(plan,
              {"attitude_circular", "attitude_flip", "attitude_hysteresis", "attitude_regulation", "attitude_step",
               "gtc_flip", "helix", "helix_recovery", "hybrid_flip", "hybrid_flip_geometric",
               "hybrid_flip_geometric_hysteresis", "hybrid_flip_geometric_tuned", "hummingbird_helix_wind",
               "hummingbird_flip"},
              {{"helix", {helix}},
               {"helix_recovery", {helix}},
               {"gtc_flip", {{0.004, 0.002, 0.001, 0.0005}}},
               {"attitude_step", {attitude}},
               {"attitude_flip", {attitude}},
               {"attitude_circular", {attitude}},
               {"attitude_regulation", {{0.16, 0.08, 0.04, 0.02, 0.01}}},
               {"hybrid_flip", {flip, true}},
               {"hybrid_flip_geometric_tuned", {{0.002, 0.001, 0.0005, 0.00025}}},
               {"hybrid_flip_geometric_hysteresis", {flip}}},
              {1e-4, 1e-6, 1e-8, 1e-10}, 3, lyap);
}

TEST(Experiment, QuickPlanIsTheOldHardCodedList) {
  const MainJobPlan plan = main_job_plan(shipped(), true, 3);
  std::vector<Lyap> lyap;
  for (const std::string s : {"helix", "hybrid_flip", "attitude_regulation"}) lyap.push_back({s, {}, s});
  lyap.push_back({"attitude_hysteresis", {"simulation.output_step=0.001"}, "attitude_hysteresis"});
  lyap.push_back(overlay("attitude_regulation", "euler", "0.05"));
  lyap.push_back(overlay("attitude_regulation", "euler", "0.01"));
  lyap.push_back(overlay("attitude_regulation", "rk4", "0.05"));
  expect_plan(plan, {"helix", "hybrid_flip", "attitude_regulation"},
              {{"helix", {{0.01, 0.005, 0.0025}}}, {"hybrid_flip", {{0.006, 0.003, 0.0015}, true}}}, {1e-6, 1e-8}, 1,
              lyap);
}

// The heading study's --quick subset (studies/heading_study.cpp spelled it before).
TEST(Experiment, HeadingStudyQuickIntegratorsFromItsFile) {
  const Experiment e = load_scenario_experiment((kScenarioDir / "helix_fast_start.toml").string()).experiment;
  EXPECT_FALSE(e.benchmark.in_main_job);
  std::vector<std::string> names;
  for (const NamedIntegrator& n : e.benchmark.quick_integrators) names.push_back(n.name);
  EXPECT_EQ(names, (std::vector<std::string>{"cvode-bdf", "rk4", "rkmk45"}));
}

// `quadbench list --json` carries each scenario's [expect] (what report.py reads).
TEST(Experiment, ListJsonCarriesTheExpectations) {
  const auto out = quadbench::testing::run_quadbench("list --json");
  ASSERT_EQ(out.status, 0) << out.text;
  EXPECT_NE(out.text.find("\"metric\": \"ex_norm_final\""), std::string::npos);
  EXPECT_NE(out.text.find("\"quantity\": \"|ex(10 s)|\""), std::string::npos);
}

// [report]: the shipped files lay out the paper figures (what
// scripts/figures.py drew from its own table before the files said it).
TEST(Experiment, ReportTablesOfTheShippedFiles) {
  const Experiment helix = load_scenario_experiment((kScenarioDir / "helix.toml").string()).experiment;
  ASSERT_TRUE(helix.report);
  EXPECT_EQ(helix.report->order, 10);
  std::vector<std::string> kinds, papers;
  for (const ReportFigure& f : helix.report->figures) {
    kinds.push_back(f.kind);
    papers.push_back(f.paper);
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"position", "euler", "errors", "path3d"}));
  EXPECT_EQ(papers, (std::vector<std::string>{"Figs. 2–4", "Figs. 5–6", "Fig. 8", "Fig. 7"}));
  EXPECT_TRUE(helix.report->z_comparison.empty());
  // The hybrid flips share one comparison; the orders are distinct.
  std::vector<std::string> hybrid;
  std::vector<int> orders;
  for (const NamedExperiment& s : shipped()) {
    if (!s.experiment.report) continue;
    orders.push_back(s.experiment.report->order);
    if (s.experiment.report->z_comparison == "hybrid_flip") hybrid.push_back(s.scenario);
  }
  EXPECT_EQ(hybrid, (std::vector<std::string>{"hybrid_flip", "hybrid_flip_geometric", "hybrid_flip_geometric_tuned"}));
  EXPECT_EQ(orders.size(), 12u);  // the paper's 10, hummingbird_helix_wind and hummingbird_flip (docs/model.md §15, §17)
  std::sort(orders.begin(), orders.end());
  EXPECT_EQ(std::adjacent_find(orders.begin(), orders.end()), orders.end());
}

TEST(Experiment, BadReportTableNamesFileLineAndKey) {
  const std::string base = without_experiment();
  const std::vector<RefusalCase> cases = {
      {"[report]\nfigures = []\n", "[report]", "report.order", "missing required key"},
      {"[report]\norder = 3.0\n", "order = 3.0", "report.order", "must be an integer"},
      {"[report]\norder = -1\n", "order = -1", "report.order", "must satisfy 0 <= order <= 1000, got -1"},
      {"[report]\norder = 1\nfigures = [ { paper = \"Fig. 1\" } ]\n", "figures", "report.figures[0].kind",
       "missing required key"},
      {"[report]\norder = 1\nfigures = [ { kind = \"euler\" }, { kind = \"euler\" } ]\n", "figures",
       "report.figures[1].kind", "repeats \"euler\""},
      {"[report]\norder = 1\nfigures = [ { kind = \"euler\", papr = \"Fig. 1\" } ]\n", "figures",
       "report.figures[0].papr", "unknown key (did you mean \"paper\"?)"},
      {"[report]\norder = 1\nfigures = \"euler\"\n", "figures", "report.figures", "expected an array of tables"},
      {"[report]\norder = 1\nz_comparison = \"\"\n", "z_comparison", "report.z_comparison", "must not be empty"},
      {"[report]\norder = 1\nfigure = []\n", "figure = []", "report.figure", "did you mean \"figures\""},
  };
  expect_refusals(base, cases);
}

// A bad value that --set wrote into [benchmark], [expect] or [report] is
// named "(from --set)" without a line, as in the rest of the file (the
// loader's tables); an unknown integrator too, found after loading.
TEST(Experiment, OverriddenValuesAreNamedFromSet) {
  const std::string path = (kScenarioDir / "helix.toml").string();
  const std::string text = quadbench::testing::slurp(path);
  struct Case {
    std::string set, message;
  };
  const std::vector<Case> cases = {
      {"benchmark.compare.dts=[-1.0]", ": benchmark.compare.dts[0] (from --set): must be > 0, got -1"},
      {"benchmark.quick=1", ": benchmark.quick (from --set): must be true or false"},
      {"expect.text=3", ": expect.text (from --set): must be a string"},
      {"report.order=2.5", ": report.order (from --set): must be an integer"},
      {"benchmark.compare.integrators=[\"rk5\"]",
       ": benchmark.compare.integrators[0] (from --set): unknown integrator \"rk5\""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.set);
    std::string msg;
    try {
      Experiment e;
      parse_scenario(text, path, {c.set}, &e);
      check_integrator_names(e, path, registry_names());
    } catch (const ConfigError& e) {
      msg = e.what();
      EXPECT_EQ(e.line(), 0);
    }
    EXPECT_EQ(msg.rfind(path + c.message, 0), 0u) << msg;
  }
  // A bad value the file wrote keeps its line and is not marked when
  // another key of the same table was overridden.
  const std::string own = without_experiment() + "\n[benchmark]\nquick = 1\n";
  try {
    Experiment e;
    parse_scenario(own, "x.toml", {"benchmark.in_main_job=true"}, &e);
    ADD_FAILURE() << "benchmark.quick = 1 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), line_of(own, "quick = 1"));
    EXPECT_EQ(e.key(), "benchmark.quick");
  }
}

// Every figure kind the shipped files name is one scripts/figures.py draws
// (figures.py --check reads `quadbench list --json`, as the main job's
// results/list.json), and a kind it does not draw stops it with exit 2.
TEST(Experiment, FiguresPyDrawsEveryKindTheFilesName) {
  const fs::path dir = fs::temp_directory_path() / ("qb_report_layout_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto list = quadbench::testing::run_quadbench("list --json > " + (dir / "list.json").string());
  ASSERT_EQ(list.status, 0) << list.text;
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string figures = python + " " + (fs::path(QUADBENCH_SOURCE_DIR) / "scripts" / "figures.py").string();
  const auto kinds = quadbench::testing::run_command(figures + " --kinds");
  if (kinds.status != 0 && kinds.text.find("matplotlib") != std::string::npos) {
    fs::remove_all(dir);
    GTEST_SKIP() << "no python3-matplotlib: " << kinds.text;
  }
  ASSERT_EQ(kinds.status, 0) << kinds.text;
  EXPECT_NE(kinds.text.find("quaternion_rates\n"), std::string::npos) << kinds.text;
  const auto ok = quadbench::testing::run_command(figures + " --check --results " + dir.string());
  EXPECT_EQ(ok.status, 0) << ok.text;
  // The same list with one kind misspelt.
  std::string text = quadbench::testing::slurp(dir / "list.json");
  const auto at = text.find("\"kind\": \"torques\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("\"kind\": \"torques\"").size(), "\"kind\": \"torque\"");
  {
    std::ofstream(dir / "list.json") << text;
  }
  const auto bad = quadbench::testing::run_command(figures + " --check --results " + dir.string());
  EXPECT_EQ(bad.status, 2) << bad.text;
  EXPECT_NE(bad.text.find(".toml: report.figures["), std::string::npos) << bad.text;
  EXPECT_NE(bad.text.find("'torque' is not a figure figures.py draws"), std::string::npos) << bad.text;
  fs::remove_all(dir);
}

}  // namespace test_experiment
