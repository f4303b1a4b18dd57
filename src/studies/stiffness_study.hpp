// The main job's stiffness study (issue 29; docs/model.md §15, "Motors"):
// what the motor lag ω̇ = (ω_cmd − ω)/τ, an eigenvalue near −1/τ, does to the
// integrators' ranking, on scenarios/hummingbird_flip.toml with
// vehicle.rotors.time_constant = τ for each τ of kStiffnessTimeConstants.
//
// Computes, per τ: a comparison (analysis/compare.hpp: the reference and its
// cross-check, then every kStiffnessIntegrators method over the step and
// tolerance ladders below, wall time the median of `repeat` runs); the cost
// each method pays to reach kStiffnessTarget in position (the largest
// |p − p_ref| over the run), interpolated log–log between the two settings
// of its ladder that bracket the target; the cheapest explicit and the
// cheapest implicit or IMEX method at that accuracy; and RK4's measured
// step-size limit (bisection on dt: the largest step whose run completes and
// ends within 1 m of its reference position), next to the 2.785·τ that RK4's
// stability interval on the negative real axis gives for an eigenvalue −1/τ.
// The crossover is the largest τ from which down every τ of the list has an
// implicit or IMEX method cheapest at the target.
//
// Writes, under <out>/stiffness/:
//   stiffness.json — the ladders, the target, and per τ: the reference's
//     uncertainty, every run (integrator, setting, error, wall, field
//     evaluations, steps, status), the cost at the target per method, the
//     winners, the ratio, RK4's limit; then `crossover_tau_s` (null: none);
//   tau_<ms>ms/compare.csv — each comparison's rows, as `quadbench compare`
//     writes them.
// scripts/qbstiffness.py draws and reports it.
#pragma once

#include "studies/inputs.hpp"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace quadbench::studies {

inline constexpr const char* kStiffnessStudyScenario = "hummingbird_flip";
// 50 ms (Flightmare's motors, the Crazyflie's) down to 0.5 ms, and two
// stiffer ones, so that a crossover below 0.5 ms is found, not extrapolated.
inline const std::vector<double> kStiffnessTimeConstants{0.05, 0.02, 0.005, 0.002, 0.001, 0.0005, 0.0002, 0.0001};  // s
inline const std::vector<std::string> kStiffnessIntegrators{"rk4",       "rkmk4",       "rkmk45",     "rkmk853",
                                                            "cvode-bdf", "cvode-adams", "arkode-erk", "arkode-imex"};
// The methods of that list that treat the motor lag implicitly (the rest
// are explicit): BDF entirely, the IMEX pair its −ω/τ part.
inline const std::vector<std::string> kStiffnessImplicit{"cvode-bdf", "arkode-imex"};
inline constexpr double kStiffnessTarget = 1e-6;  // m, the accuracy the costs are compared at
// Fixed steps and tolerances (rtol = atol): wide enough that every method
// brackets the target at every τ (the explicit methods' largest steps are
// unstable at the smallest τ: that is part of the finding).
inline const std::vector<double> kStiffnessSteps{4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5};
inline const std::vector<double> kStiffnessTolerances{1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
// RK4's real stability interval is [−2.785, 0] (Hairer & Wanner, Solving
// ODEs II, §IV.2): h·(1/τ) ≤ 2.785.
inline constexpr double kRK4StabilityInterval = 2.785;

// How many runs run_stiffness_study makes (for the progress meter).
int stiffness_study_run_count(bool quick);

// Runs the study; `progress` is called once per run.  --quick: two τ and
// one repeat.  Returns the number of comparisons without a reference.
// Throws StudyInputError.
int run_stiffness_study(const ScenarioSource& scenarios, const std::filesystem::path& out, bool quick, int repeat,
                        const std::function<void(const std::string&)>& progress);

}  // namespace quadbench::studies
