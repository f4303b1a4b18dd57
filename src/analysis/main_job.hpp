// What the main job (`quadbench reproduce`) runs, built from the scenario
// files' [benchmark] tables (model/experiment.hpp; scenarios/SCHEMA.md
// "Experiment"): adding a scenario to the main job is its TOML file alone.
#pragma once

#include "analysis/compare.hpp"
#include "model/experiment.hpp"

#include <string>
#include <vector>

namespace quadbench {

struct ComparePlan {
  std::string scenario;
  CompareSpec spec;
};

struct LyapunovPlan {
  std::string scenario;
  std::vector<std::string> overrides;  // --set strings: integrator and step for the overlays
  std::string directory;               // under <out>/lyapunov/
};

struct MainJobPlan {
  std::vector<std::string> runs;  // scenarios whose default run goes to <out>/runs/
  std::vector<ComparePlan> compares;
  std::vector<LyapunovPlan> lyapunovs;
};

struct NamedExperiment {
  std::string scenario;  // the file's stem, as `quadbench run NAME` takes it
  Experiment experiment;
};

// The plans in the order of `scenarios` (reproduce passes them sorted by
// file name).  --quick: the parts marked quick, the quick steps and
// tolerances, one repeat; otherwise `repeat` timed repeats per setting.
MainJobPlan main_job_plan(const std::vector<NamedExperiment>& scenarios, bool quick, int repeat);

// The overlay's directory under lyapunov/: <scenario>__<integrator>_dt<dt>.
std::string overlay_directory(const std::string& scenario, const LyapunovOverlay& overlay);

}  // namespace quadbench
