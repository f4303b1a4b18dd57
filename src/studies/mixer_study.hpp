// The main job's mixer study (issue 29; docs/model.md §15, "Mixer"): a roll
// flip on the Crazyflie (scenarios/crazyflie_flip.toml, thrust to weight
// about 2, so the rotors saturate) under each mixer of vehicle.rotors.mixer:
// `clip`, what the public simulators do, against `prioritized`, which gives
// up yaw, then collective thrust, before roll and pitch torque.
//
// Computes, per mixer: the scenario's own run and a check run of the same
// flight by kMixerCheckIntegrator at rtol = atol = kMixerCheckTolerance.
// From each run's rows: whether it recovered (completed, and every row of
// its last kRecoveryWindow seconds within kRecoveredPositionError of the
// reference position), the height lost (the largest zd − z), when, the
// largest attitude error angle (2·atan2(|qe.xyz|, |qe.w|)), the position
// error at the end, the rotor_saturation events, the time each rotor spent
// saturated and the wrench the mixer did not deliver (summary.json's
// `rotors`), steps, field evaluations and wall time; and the largest
// position difference between the run and its check on the rows they share.
// A verdict is certified when the two runs agree on it and their heights
// lost differ by less than kMixerAgreement.
//
// Writes, under <out>/mixer/:
//   mixer.json — scenario, recovery criterion, check method, and per mixer
//     the two runs' figures above, `difference_m` and `certified`;
//   <mixer>/trajectory.csv and summary.json — the scenario's own run, as
//     `quadbench run` writes it.
// scripts/qbmixer.py draws and reports it.
#pragma once

#include "studies/inputs.hpp"

#include <filesystem>
#include <functional>
#include <string>

namespace quadbench::studies {

inline constexpr const char* kMixerStudyScenario = "crazyflie_flip";
inline constexpr const char* kMixerCheckIntegrator = "cvode-bdf";
inline constexpr double kMixerCheckTolerance = 1e-11;
// Recovered: back within 0.1 m of the hover point over the last second.
inline constexpr double kRecoveryWindow = 1.0;           // s
inline constexpr double kRecoveredPositionError = 0.1;   // m
inline constexpr double kMixerAgreement = 1e-6;          // m

// How many runs run_mixer_study makes (for the progress meter).
int mixer_study_run_count();

// Runs the study; `progress` is called once per run.  Returns the number of
// verdicts that are not certified (the run and its check disagree) or runs
// that failed.  Throws StudyInputError.
int run_mixer_study(const ScenarioSource& scenarios, const std::filesystem::path& out,
                    const std::function<void(const std::string&)>& progress);

}  // namespace quadbench::studies
