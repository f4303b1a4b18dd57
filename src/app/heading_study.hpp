// The main job's heading-singularity study (issue 14, docs/model.md §3.1):
// scenarios/helix_fast_start.toml under controller.heading_singularity =
// "fail" and "hold", for every registered integrator, written to
// <out>/heading/ (heading.csv, and each run's trajectory.csv and
// summary.json under <out>/heading/<policy>/<integrator>/).
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace quadbench::cli {

// The study's scenario; its default run (policy "fail", cvode-bdf) is the
// study's first row, so the main job's per-scenario runs leave it out.
inline constexpr const char* kHeadingStudyScenario = "helix_fast_start";

// How many runs run_heading_study makes (for the progress meter).
int heading_study_run_count(bool quick);

// Runs the study; `progress` is called once per run.  Returns the number of
// runs that did not end as their policy should (fail: at heading_singular;
// hold: completed).
int run_heading_study(const std::filesystem::path& out, bool quick,
                      const std::function<void(const std::string&)>& progress);

}  // namespace quadbench::cli
