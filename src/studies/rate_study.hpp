// The main job's controller-rate study (issue 29; docs/model.md §16): the
// control law sampled at a rate with its output held (controller.rate),
// against continuous control, on scenarios/hummingbird_flip.toml — how much
// tracking the rate costs, and what each integrator pays per sample.
//
// Computes, for continuous control and each rate of kControlRates:
//   - the flight itself, certified: kRateTruthIntegrator and
//     kRateCheckIntegrator, both at rtol = atol = kRateTruthTolerance; the
//     tracking error (the largest |p − p_d| over the run, and at the end),
//     the largest distance from the continuous flight (on the rows both
//     have), and the two runs' difference;
//   - each kRateMethods method at its setting: steps, field evaluations,
//     restarts (the start and one per event taken: every sample is one) and
//     the wall time (median of `repeat` runs), per simulated second, and its
//     distance from the certified flight at that rate.
// rk4's step 5e-4 s divides every sample period of the list, so its steps
// fall on the samples and a sample costs it no extra step.
//
// Writes <out>/rate/rate.json: the methods, and per rate (0: continuous)
// the flight's figures and `methods[]`.
// scripts/qbrate.py draws and reports it.
#pragma once

#include "studies/inputs.hpp"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace quadbench::studies {

inline constexpr const char* kRateStudyScenario = "hummingbird_flip";
inline const std::vector<double> kControlRates{50.0, 100.0, 250.0, 500.0, 1000.0};  // Hz
inline constexpr const char* kRateTruthIntegrator = "rkmk45";
inline constexpr const char* kRateCheckIntegrator = "cvode-bdf";
inline constexpr double kRateTruthTolerance = 1e-11;

struct RateMethod {
  const char* integrator;
  double value;  // dt (fixed step) or rtol = atol
};
inline const std::vector<RateMethod> kRateMethods{
    {"rk4", 5e-4}, {"rkmk45", 1e-8}, {"cvode-bdf", 1e-8}, {"arkode-erk", 1e-8}, {"arkode-imex", 1e-8}};

// How many runs run_rate_study makes (for the progress meter).
int rate_study_run_count(bool quick, int repeat);

// Runs the study; `progress` is called once per run.  --quick: 100 and
// 1000 Hz, one repeat.  Returns the number of failed runs.  Throws
// StudyInputError.
int run_rate_study(const ScenarioSource& scenarios, const std::filesystem::path& out, bool quick, int repeat,
                   const std::function<void(const std::string&)>& progress);

}  // namespace quadbench::studies
