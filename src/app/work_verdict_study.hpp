// The main job's work–verdict study (docs/sweeps.md "Work–verdict"): how
// coarse may a sweep's integrator be before it changes the verdicts of a
// Monte Carlo study?  For every shipped sweep (scenarios/sweeps/*.toml), the
// same samples are run
//   - by the verifier alone ([certify]'s integrator and tolerances): the
//     reference verdicts;
//   - as the file ships them, certified: its verdicts must equal the
//     reference's;
//   - uncertified with each fast setting of kWorkVerdictSettings: the
//     misclassification rate against the reference, with its cost;
// and the region-of-attraction study's certification is timed against the
// same sweep uncertified.  Writes <out>/sweeps/work_verdict.json.
#pragma once

#include "sweep/runner.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace quadbench::cli {

// The region-of-attraction study: the study whose thread scaling and
// certification cost the main job measures, and the one the work-verdict
// table runs on 2,000 samples (the other sweeps on 500).
inline constexpr const char* kRegionOfAttractionSweep = "region_of_attraction_gtc";

// How many progress steps run_work_verdict_study reports.
int work_verdict_study_step_count(bool quick);

// Runs the study on `threads` threads; `progress` is called once per
// setting.  Returns the number of sweeps whose certified verdicts differ
// from the verifier's (a defect: it must be 0).
int run_work_verdict_study(const std::filesystem::path& out, bool quick, unsigned threads,
                           const std::function<void(const std::string&)>& progress);

// The samples of a certified sweep whose verdict ended at heading_singular
// under policy "fail", each re-run by the verifier under "hold": the
// sweep's singular.json (docs/sweeps.md).
nlohmann::ordered_json singular_hold_json(const sweep::SweepSpec& spec, const std::vector<sweep::SampleOutcome>& outcomes,
                                          unsigned threads);

}  // namespace quadbench::cli
