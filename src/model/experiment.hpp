// What a scenario file says about its own experiment (issue 10 item 4):
// the optional [benchmark] table (what the main job, `quadbench reproduce`,
// runs with the scenario: its default run, the integrator comparison, the
// Lyapunov analysis and its overlays), the optional [expect] table (what
// the model (docs/model.md) expects of the default run, which the report
// checks, scripts/qbscenarios.py) and the
// optional [report] table (the run's figures and its place in the report).
// Parsed by scenario/experiment.cpp; keys in scenarios/SCHEMA.md.
#pragma once

#include "model/scenario.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace quadbench {

// Where a value stood in its file (1-based; 0 when unknown or from --set),
// kept for checks made after loading (integrator names against the
// registry, which lives above scenario/).
struct SourcePosition {
  int line = 0;
  int column = 0;
};

struct NamedIntegrator {
  std::string name;
  std::string key;  // dotted, as messages show it: "benchmark.compare.integrators[2]", "… (from --set)"
  SourcePosition where;
};

// The adaptive methods' tolerances (rtol = atol) of a comparison
// (docs/model.md §7), and the middle two that --quick runs: the defaults of
// [benchmark.compare], of `quadbench compare` and of qb.compare.
inline const std::vector<double> kToleranceLadder{1e-4, 1e-6, 1e-8, 1e-10};
inline const std::vector<double> kQuickToleranceLadder{1e-6, 1e-8};

// [benchmark.compare]: the sweep `quadbench compare` makes (CompareSpec).
struct CompareBenchmark {
  std::vector<NamedIntegrator> integrators;  // empty: every registered integrator
  std::vector<double> dts;                   // fixed-step methods (s)
  std::vector<double> tols = kToleranceLadder;  // adaptive methods, rtol = atol
  // --quick: the comparison runs in the smoke run only when quick_dts is set.
  std::vector<double> quick_dts;
  std::vector<double> quick_tols = kQuickToleranceLadder;
  std::vector<EventHandling> events{EventHandling::located};
};

// [[benchmark.lyapunov.overlay]]: the Lyapunov analysis again under another
// integrator and step (numerical artefacts in V), written to
// lyapunov/<scenario>__<integrator>_dt<dt>/.
struct LyapunovOverlay {
  NamedIntegrator integrator;
  double dt = 0.0;
  bool quick = false;  // also in --quick
};

// [benchmark.lyapunov]: the analysis of the default run (lyapunov/<scenario>/).
struct LyapunovBenchmark {
  bool base = true;               // the analysis of the scenario as written (plus `set`)
  bool quick = false;             // the base analysis also in --quick
  std::vector<std::string> set;   // --set overrides for the base analysis
  std::vector<LyapunovOverlay> overlays;
};

struct Benchmark {
  bool in_main_job = true;  // the default run goes to <out>/runs/<scenario>/
  bool quick = false;       // ... also in --quick
  // --quick: the integrators a study of this scenario runs (the heading
  // study on helix_fast_start); empty: every registered one.
  std::vector<NamedIntegrator> quick_integrators;
  std::optional<CompareBenchmark> compare;
  std::optional<LyapunovBenchmark> lyapunov;
};

// One row of the report's expected / ours / agrees table: `metric` is
// a name scripts/qbscenarios.py computes from the default run (its METRICS), with
// the metric's parameters; the verdict is the predicate below (none: "—").
struct Expectation {
  std::string quantity;  // the row's label
  std::string expected;  // what docs/model.md says, as the report shows it
  std::string metric;
  std::string unit;
  std::optional<double> t;                     // a time (s)
  std::optional<std::array<double, 2>> window; // [t0, t1] (s)
  std::optional<std::array<double, 3>> point;  // a position (m)
  std::optional<double> z;                     // a height (m)
  // Predicate: |v − value| < tolerance, or bounds below (v < ·), at_most
  // (v ≤ · + tolerance), at_least (v ≥ ·); none of them: no verdict.
  std::optional<double> value, tolerance, below, at_most, at_least;
};

struct Expectations {
  std::string text;  // docs/model.md's description of the scenario, shown above the table
  std::vector<Expectation> checks;
};

// [report]: how scripts/figures.py and scripts/report.py show the default
// run, so that neither script names a scenario.
struct ReportFigure {
  std::string kind;   // a figure scripts/qbscenarios.py draws (its FIGURES; an unknown one stops it, exit 2)
  std::string paper;  // the seed paper's figure(s) it reproduces, shown in the caption ("": none)
};
struct ReportLayout {
  int order = 0;  // the scenario's place in REPORT.md and among the paper figures (ties: by name)
  std::vector<ReportFigure> figures;
  // "" or a name: the scenarios giving the same name share one figure,
  // <name>_z_comparison (height and position error; the first in order
  // gives the desired height).
  std::string z_comparison;
};

struct Experiment {
  Benchmark benchmark;  // [benchmark] absent: the defaults (in the main job, no comparison)
  std::optional<Expectations> expect;
  std::optional<ReportLayout> report;  // absent: no paper figures; listed after the others
};

// A scenario with its experiment, as `quadbench reproduce` reads each file.
struct ScenarioExperiment {
  Scenario scenario;
  Experiment experiment;
};

}  // namespace quadbench
