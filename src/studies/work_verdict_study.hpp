// The main job's work–verdict study (docs/sweeps.md "Work–verdict"): how
// coarse may a sweep's integrator be before it changes the verdicts of a
// Monte Carlo study?
//
// Computes, for every shipped sweep (scenarios/sweeps/*.toml), on the same
// samples (all of them, or at most 2,000 of kRegionOfAttractionSweep's and
// 500 of another's, --quick 100, strided through the index range):
//   - the verifier alone ([certify]'s integrator and tolerances): the
//     reference verdicts;
//   - the file as shipped, certified (docs/model.md §14.1): its verdicts
//     must equal the reference's, and its wall time against the same sweep
//     uncertified (three interleaved rounds for kRegionOfAttractionSweep);
//   - uncertified with each fast setting (rk4, rkmk4, cf4, lie-euler at
//     dt = 0.02 … 0.0025 s; rkmk45 at rtol = atol = 1e-4 … 1e-8): the
//     misclassified samples against the reference with their Wilson 95 %
//     interval, the samples whose sign-switch count differs, the largest
//     difference in rotation traversed, and the cost per sample; the
//     cheapest trustworthy setting; for rk4 at dt = 0.01 s what the changed
//     samples demanded of a step (peak |Ω|, |Ωd|, smallest heading margin).
//
// Writes <out>/sweeps/work_verdict.json: description, threads, sweeps[]
// with sweep, sweep_file, samples, shipped_set, reference{integrator, rtol,
// atol, successes, rate, wilson95, median_field_evals, wall_seconds},
// certified{checked, verdict_changes, mismatches_against_reference,
// wall_seconds_certified, wall_seconds_uncertified, median_overhead,
// certified_samples_per_minute, uncertified_samples_per_minute},
// settings[] (one row a fast setting), cheapest_trustworthy(_set) and
// mechanism_rk4_dt_0.01.  scripts/qbsweeps.py reads it.
//
// singular_hold_json makes each sweep's singular.json (docs/sweeps.md
// "Certified verdicts"): the samples whose certified verdict ended at GTC's
// heading singularity under policy "fail", re-run by the verifier under
// "hold".
#pragma once

#include "studies/inputs.hpp"
#include "sweep/runner.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace quadbench::studies {

// The region-of-attraction study: the study whose thread scaling and
// certification cost the main job measures, and the one the work-verdict
// table runs on 2,000 samples (the other sweeps on 500).
inline constexpr const char* kRegionOfAttractionSweep = "region_of_attraction_gtc";

// How many progress steps run_work_verdict_study reports.
int work_verdict_study_step_count(const ScenarioSource& scenarios, bool quick);

// Runs the study on `threads` threads; `progress` is called once per
// setting.  Returns the number of sweeps whose certified verdicts differ
// from the verifier's (a defect: it must be 0).  A sweep file that does not
// load: StudyInputError.
int run_work_verdict_study(const ScenarioSource& scenarios, const std::filesystem::path& out, bool quick,
                           unsigned threads, const std::function<void(const std::string&)>& progress);

// The samples of a certified sweep whose verdict ended at heading_singular
// under policy "fail", each re-run by the verifier under "hold": the
// sweep's singular.json — policy, count, hold_recovered, samples[] (index,
// initial_angle_deg when the sweep varies an attitude angle, fail_reason,
// hold_status, hold_success, hold_final_pos_err, hold_final_att_err_deg,
// hold_reason).
nlohmann::ordered_json singular_hold_json(const sweep::SweepSpec& spec, const std::vector<sweep::SampleOutcome>& outcomes,
                                          unsigned threads);

}  // namespace quadbench::studies
