#include "studies/stiffness_study.hpp"

#include "analysis/compare.hpp"
#include "analysis/summary.hpp"
#include "io/atomic_file.hpp"
#include "io/format.hpp"
#include "io/json.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

namespace fs = std::filesystem;

namespace quadbench::studies {
namespace {

constexpr const char* kTimeConstantKey = "vehicle.rotors.time_constant";
constexpr const char* kStiffnessCrossCheck = "rkmk45";
// RK4's limit: the bisection's bracket starts at [lo, hi] = [τ, 4τ] and
// halves this many times (a relative width of 3·2⁻¹⁰ ≈ 3e-3).
constexpr int kBisections = 10;
constexpr double kDivergedPosition = 1.0;  // m: a run ending this far from its reference is unstable
constexpr double kBisectionStepBudget = 20.0;

std::vector<double> time_constants(bool quick) {
  return quick ? std::vector<double>{0.005, 0.0005} : kStiffnessTimeConstants;
}
std::vector<double> steps(bool quick) { return quick ? std::vector<double>{1e-3, 2.5e-4} : kStiffnessSteps; }
std::vector<double> tolerances(bool quick) { return quick ? std::vector<double>{1e-6, 1e-8} : kStiffnessTolerances; }

CompareSpec spec_for(bool quick, int repeat) {
  CompareSpec spec;
  spec.integrators = kStiffnessIntegrators;
  spec.dts = steps(quick);
  spec.tols = tolerances(quick);
  spec.repeat = quick ? 1 : repeat;
  // The reference's cross-check: an adaptive method of another family at
  // the reference's tolerance (the scenario's, set to it in
  // scenario_at), not compare's cf4 at a fixed step — a fixed step near
  // RK4's limit 2.785·τ, and the kink of √(T/k_f) where a rotor's thrust
  // nears zero, leave cf4 at dt = 2.5e-4 uncertain by more than the target.
  spec.reference.cross_check_integrator = kStiffnessCrossCheck;
  return spec;
}

// The study's scenario at τ, its own tolerance the reference's (the
// cross-check runs at the scenario's settings, analysis/compare.hpp).
Scenario scenario_at(const ScenarioSource& scenarios, double tau, const CompareSpec& spec) {
  return scenarios.load(kStiffnessStudyScenario, {number_override(kTimeConstantKey, tau),
                                                  number_override("simulation.rtol", spec.reference.tol),
                                                  number_override("simulation.atol", spec.reference.tol)});
}

std::string tau_directory(double tau) { return "tau_" + format_number(tau * 1e3) + "ms"; }

bool implicit(const std::string& name) {
  return std::find(kStiffnessImplicit.begin(), kStiffnessImplicit.end(), name) != kStiffnessImplicit.end();
}

// What a method pays for kStiffnessTarget: the two settings of its ladder
// around it (errors decrease along the ladder where it is resolved), and
// the wall time and field evaluations interpolated log–log at the target.
// A ladder whose first completed setting already meets the target gives
// that setting's cost (an upper bound, `bracketed` false).
struct CostAtTarget {
  bool reached = false;
  bool bracketed = false;
  double wall_s = 0.0;
  double field_evals = 0.0;
  std::string from, to;  // the settings
};

double log_interpolate(double e0, double c0, double e1, double c1, double target) {
  const double s = (std::log(target) - std::log(e0)) / (std::log(e1) - std::log(e0));
  return std::exp(std::log(c0) + s * (std::log(c1) - std::log(c0)));
}

CostAtTarget cost_at_target(const std::vector<const CompareRow*>& ladder) {
  CostAtTarget c;
  const CompareRow* miss = nullptr;  // the last completed setting above the target
  for (const CompareRow* r : ladder) {
    if (!r->completed) {
      miss = nullptr;  // an unstable or failed setting: no bracket across it
      continue;
    }
    const double e = r->primary_error();
    if (e > kStiffnessTarget) {
      miss = r;
      continue;
    }
    c.reached = true;
    c.to = setting_label(r->fixed_step, r->fixed_step ? r->dt : r->rtol);
    const double evals = static_cast<double>(r->counters.field_evals_total);
    if (miss == nullptr || !(e > 0.0)) {
      c.wall_s = r->wall_seconds;
      c.field_evals = evals;
      return c;
    }
    c.bracketed = true;
    c.from = setting_label(miss->fixed_step, miss->fixed_step ? miss->dt : miss->rtol);
    const double e0 = miss->primary_error();
    c.wall_s = log_interpolate(e0, miss->wall_seconds, e, r->wall_seconds, kStiffnessTarget);
    c.field_evals = log_interpolate(e0, static_cast<double>(miss->counters.field_evals_total), e, evals,
                                    kStiffnessTarget);
    return c;
  }
  return c;
}

// RK4's largest stable step on the scenario (bisection; see the header).
struct StabilityLimit {
  double stable = 0.0, unstable = 0.0;  // the final bracket
  int runs = 0;
};

StabilityLimit rk4_limit(const ScenarioSource& scenarios, double tau, double t_final,
                         const std::vector<Sample>& reference) {
  StabilityLimit s{.stable = tau, .unstable = 4.0 * tau, .runs = 0};
  auto stable_at = [&](double dt) {
    // Rows only at the start and the end (and at events), so that no
    // output time shortens a step below dt.  A step budget of
    // kBisectionStepBudget times the steps t_final/dt takes: an unstable
    // step can leave the state finite but bounce between rotor clamps,
    // restarting at every event, and such a run counts as unstable — a
    // deterministic bound where a wall-time one would not be.
    const double budget = std::ceil(kBisectionStepBudget * t_final / dt);
    const StudyRun run =
        simulate(scenarios, kStiffnessStudyScenario,
                 {number_override(kTimeConstantKey, tau), string_override("simulation.integrator", "rk4"),
                  number_override("simulation.dt", dt), number_override("simulation.output_step", t_final),
                  number_override("simulation.max_steps", budget)});
    ++s.runs;
    if (!run.result.completed() || run.result.samples.empty() || reference.empty()) return false;
    return (run.result.samples.back().x.p - reference.back().x.p).norm() < kDivergedPosition;
  };
  for (int k = 0; k < kBisections; ++k) {
    const double mid = 0.5 * (s.stable + s.unstable);
    (stable_at(mid) ? s.stable : s.unstable) = mid;
  }
  return s;
}

nlohmann::ordered_json cost_json(const CostAtTarget& c) {
  nlohmann::ordered_json j;
  j["reached"] = c.reached;
  j["bracketed"] = c.bracketed;
  if (c.reached) {
    j["wall_s"] = c.wall_s;
    j["field_evals"] = c.field_evals;
    j["from"] = c.from;
    j["to"] = c.to;
  }
  return j;
}

}  // namespace

int stiffness_study_run_count(bool quick) {
  const CompareSpec spec = spec_for(quick, 1);
  return static_cast<int>(time_constants(quick).size()) * (comparison_run_count(spec) + kBisections);
}

int run_stiffness_study(const ScenarioSource& scenarios, const fs::path& out, bool quick, int repeat,
                        const std::function<void(const std::string&)>& progress) {
  const CompareSpec spec = spec_for(quick, repeat);
  nlohmann::ordered_json study;
  study["scenario"] = kStiffnessStudyScenario;
  study["target_m"] = kStiffnessTarget;
  study["steps"] = spec.dts;
  study["tolerances"] = spec.tols;
  study["repeat"] = spec.repeat;
  study["implicit"] = kStiffnessImplicit;
  study["rk4_stability_interval"] = kRK4StabilityInterval;
  study["reference"] = {{"integrator", spec.reference.integrator},
                        {"tolerance", spec.reference.tol},
                        {"cross_check", spec.reference.cross_check_integrator},
                        {"cross_check_tolerance", spec.reference.tol}};
  int defects = 0;
  std::optional<double> crossover;
  bool implicit_wins_below = true;  // at every τ so far, from the smallest up
  std::vector<nlohmann::ordered_json> per_tau;
  const std::vector<double> taus = time_constants(quick);
  for (double tau : taus) {
    const Scenario scenario = scenario_at(scenarios, tau, spec);
    const std::string label = "stiffness tau=" + format_number(tau * 1e3) + " ms: ";
    const CompareResult result = run_comparison(scenario, spec, [&](const std::string& what) { progress(label + what); });
    atomic_write((out / "stiffness" / tau_directory(tau) / "compare.csv").string(), compare_csv(result));
    if (!result.reference.available) ++defects;
    nlohmann::ordered_json t;
    t["tau_s"] = tau;
    t["reference"] = {{"available", result.reference.available},
                      {"reason", result.reference.reason},
                      {"uncertainty_pos_m", result.reference.uncertainty_pos}};
    std::map<std::string, std::vector<const CompareRow*>> ladders;
    for (const CompareRow& r : result.rows) {
      ladders[r.integrator].push_back(&r);
      t["runs"].push_back({{"integrator", r.integrator},
                           {"setting", setting_label(r.fixed_step, r.fixed_step ? r.dt : r.rtol)},
                           {"completed", r.completed},
                           {"reason", r.reason},
                           {"err_pos_max", r.completed ? nlohmann::ordered_json(r.primary_error()) : nullptr},
                           {"wall_s", r.wall_seconds},
                           {"field_evals_total", r.counters.field_evals_total},
                           {"steps", r.counters.steps}});
    }
    std::string best_explicit, best_implicit;
    double explicit_wall = INFINITY, implicit_wall = INFINITY;
    for (const std::string& name : kStiffnessIntegrators) {
      const CostAtTarget c = cost_at_target(ladders[name]);
      t["cost_at_target"][name] = cost_json(c);
      if (!c.reached) continue;
      double& best_wall = implicit(name) ? implicit_wall : explicit_wall;
      if (c.wall_s < best_wall) {
        best_wall = c.wall_s;
        (implicit(name) ? best_implicit : best_explicit) = name;
      }
    }
    t["cheapest_explicit"] = best_explicit;
    t["cheapest_implicit"] = best_implicit;
    t["implicit_over_explicit_wall"] =
        std::isfinite(explicit_wall) && std::isfinite(implicit_wall) ? nlohmann::ordered_json(implicit_wall / explicit_wall)
                                                                      : nullptr;
    const StabilityLimit limit = rk4_limit(scenarios, tau, scenario.simulation.t_final, result.reference.solution.samples);
    progress(label + "rk4 stability limit (" + std::to_string(limit.runs) + " runs)");
    t["rk4_limit"] = {{"stable_dt", limit.stable},
                      {"unstable_dt", limit.unstable},
                      {"interval_bound_dt", kRK4StabilityInterval * tau}};
    per_tau.push_back(t);
  }
  // The crossover, read from the smallest τ up: the largest τ below which
  // (and at which) an implicit or IMEX method is cheapest at every τ.
  for (std::size_t k = per_tau.size(); k-- > 0;) {
    const auto& ratio = per_tau[k]["implicit_over_explicit_wall"];
    implicit_wins_below = implicit_wins_below && ratio.is_number() && ratio.get<double>() < 1.0;
    if (implicit_wins_below) crossover = taus[k];
  }
  study["per_tau"] = per_tau;
  study["crossover_tau_s"] = crossover ? nlohmann::ordered_json(*crossover) : nullptr;
  study["versions"] = run_versions_json();
  write_json((out / "stiffness" / "stiffness.json").string(), study);
  return defects;
}

}  // namespace quadbench::studies
