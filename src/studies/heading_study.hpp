// The main job's heading-singularity study (issue 14; docs/model.md §3.1,
// "Singular points"): GTC's heading margin |b3d × b1c| reaches zero on
// scenarios/helix_fast_start.toml, and the study shows what each
// controller.heading_singularity policy makes of it with every integrator.
//
// Computes: the scenario run under policy "fail" (the run must end at the
// located heading_singular event) and "hold" (it must complete), for every
// registered integrator (--quick: the file's [benchmark] quick_integrators),
// each at the file's own step or tolerance.  From each run's rows it takes
// the smallest heading margin, the largest |Ωd|, and, at the first
// heading_singular and heading_release events, |Ωd| just before and after
// and the angle Rd jumps by (the field evaluated on both sides of the event
// in the row's state).
//
// Writes, under <out>/heading/:
//   heading.csv — one row a run, columns policy, integrator, setting
//     ("dt=…" or "rtol=…"), status (completed/failed), t_heading_singular,
//     t_heading_release, t_end, min_margin, max_omega_d,
//     omega_d_before_switch, omega_d_after_switch, rd_jump_switch,
//     rd_jump_release (rad), heading_events, steps, field_evals_total,
//     event_field_evals, wall_s, reason (empty cells: not defined for the run);
//   <policy>/<integrator>/trajectory.csv and summary.json — each run as
//     `quadbench run` writes it.
// scripts/report.py's heading section reads heading.csv.
#pragma once

#include "studies/inputs.hpp"

#include <filesystem>
#include <functional>
#include <string>

namespace quadbench::studies {

// The study's scenario; its default run (policy "fail", cvode-bdf) is the
// study's first row, so the main job's per-scenario runs leave it out.
inline constexpr const char* kHeadingStudyScenario = "helix_fast_start";

// How many runs run_heading_study makes (for the progress meter).  Throws
// StudyInputError.
int heading_study_run_count(const ScenarioSource& scenarios, bool quick);

// Runs the study; `progress` is called once per run.  Returns the number of
// runs that did not end as their policy should (fail: at heading_singular;
// hold: completed).  Throws StudyInputError.
int run_heading_study(const ScenarioSource& scenarios, const std::filesystem::path& out, bool quick,
                      const std::function<void(const std::string&)>& progress);

}  // namespace quadbench::studies
