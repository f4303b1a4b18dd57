// The main job's hysteresis study (docs/model.md §10, issue 13): attitude_hysteresis
// under the three sign rules without and with [sensor] noise, and the jump
// time per integrator.  Writes <out>/hysteresis/: one trajectory.csv and
// summary.json per run and study.json, which scripts/figures.py and
// scripts/report.py read.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace quadbench::cli {

// Runs the study would make (for the progress meter).
int hysteresis_study_runs(bool quick);

// Returns the number of runs that failed.  `step` is called after each run.
int run_hysteresis_study(const std::filesystem::path& out, bool quick,
                         const std::function<void(const std::string&)>& step);

}  // namespace quadbench::cli
