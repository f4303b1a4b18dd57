// The main job's hysteresis study (issue 13; docs/model.md §10, "S6
// attitude_hysteresis"): how the three QOATC sign rules — none, memoryless,
// hysteresis — turn a body through the 180° error, and whether every
// integrator locates the hysteresis jump at the same time.
//
// Computes, on scenarios/attitude_hysteresis.toml with rows every 1 ms:
//   (a) each sign rule without noise, (b) memoryless and hysteresis with a
//   noisy 100 Hz attitude sensor (seed 1): per run the rows, the sign
//   switches between rows (the h column, sim/trajectory_csv.hpp), the
//   located hysteresis_jump and lift_chart events, the rotation traversed
//   ∫|Ω| dt (trapezoid on the rows), the final attitude error, steps and
//   field evaluations;
//   (c) the jump time per integrator over t ∈ [0, 2] s (adaptive methods at
//   rtol = atol = 1e-12, fixed-step ones at dt = 1e-3 s, first order at
//   1e-4 s; --quick: the file's [benchmark] quick_integrators), each minus
//   the scenario's own integrator's;
//   (d) without --quick, hybrid_flip_geometric and its hysteretic variant
//   at rtol = atol = 1e-12 (docs/model.md §10: the memoryless original
//   slides along qe.w = 0, the hysteretic one is well posed).
//
// Writes, under <out>/hysteresis/:
//   study.json — keys scenario, spec, rows, sign_switches_definition, delta,
//     rules.{none,memoryless,hysteresis}, noise.{sensor,memoryless,
//     hysteresis}, jump_reference, jumps[] (integrator, set, status,
//     jump_times, minus_cvode_bdf), geometric_flip_rtol_1e-12[] (not in
//     --quick), versions;
//   <rule>/ and noise_<rule>/trajectory.csv and summary.json — the runs of
//     (a) and (b) as `quadbench run` writes them.
// scripts/figures.py and scripts/report.py read study.json.
#pragma once

#include "studies/inputs.hpp"

#include <filesystem>
#include <functional>
#include <string>

namespace quadbench::studies {

// Runs the study would make (for the progress meter).  Throws
// StudyInputError.
int hysteresis_study_runs(const ScenarioSource& scenarios, bool quick);

// Returns the number of runs that failed.  `step` is called after each run.
// Throws StudyInputError.
int run_hysteresis_study(const ScenarioSource& scenarios, const std::filesystem::path& out, bool quick,
                         const std::function<void(const std::string&)>& step);

}  // namespace quadbench::studies
