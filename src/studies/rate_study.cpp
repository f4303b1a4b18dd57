#include "studies/rate_study.hpp"

#include "analysis/compare.hpp"
#include "analysis/summary.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "methods/registry.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace fs = std::filesystem;

namespace quadbench::studies {
namespace {

// 0 stands for continuous control (no controller.rate).
std::vector<double> rates(bool quick) {
  std::vector<double> r{0.0};
  for (double hz : quick ? std::vector<double>{100.0, 1000.0} : kControlRates) r.push_back(hz);
  return r;
}

std::vector<std::string> rate_overrides(double hz) {
  if (hz == 0.0) return {};
  return {number_override("controller.rate", hz)};
}

std::vector<std::string> with_method(std::vector<std::string> o, const std::string& integrator, double value) {
  o.push_back(string_override("simulation.integrator", integrator));
  if (find_integrator(integrator).fixed_step) {
    o.push_back(number_override("simulation.dt", value));
  } else {
    o.push_back(number_override("simulation.rtol", value));
    o.push_back(number_override("simulation.atol", value));
  }
  return o;
}

struct Tracking {
  double max_error = 0.0;    // m, max |p − p_d| over the rows
  double final_error = 0.0;  // m, at the last row
};
Tracking tracking_of(const RunResult& r) {
  Tracking t;
  for (const Sample& row : r.samples) t.max_error = std::max(t.max_error, (row.x.p - row.xd).norm());
  if (!r.samples.empty()) t.final_error = (r.samples.back().x.p - r.samples.back().xd).norm();
  return t;
}

}  // namespace

int rate_study_run_count(bool quick, int repeat) {
  const int per_rate = 2 + static_cast<int>(kRateMethods.size()) * (quick ? 1 : std::max(1, repeat));
  return static_cast<int>(rates(quick).size()) * per_rate;
}

int run_rate_study(const ScenarioSource& scenarios, const fs::path& out, bool quick, int repeat,
                   const std::function<void(const std::string&)>& progress) {
  const int repeats = quick ? 1 : std::max(1, repeat);
  nlohmann::ordered_json study;
  study["scenario"] = kRateStudyScenario;
  study["truth"] = {{"integrator", kRateTruthIntegrator},
                    {"check", kRateCheckIntegrator},
                    {"tolerance", kRateTruthTolerance}};
  for (const RateMethod& m : kRateMethods)
    study["methods"].push_back({{"integrator", m.integrator},
                                {"setting", setting_label(find_integrator(m.integrator).fixed_step, m.value)}});
  study["repeat"] = repeats;
  int failures = 0;
  RunResult continuous;
  for (double hz : rates(quick)) {
    const std::string label = hz == 0.0 ? std::string("continuous") : format_number(hz) + " Hz";
    const std::vector<std::string> base = rate_overrides(hz);
    const StudyRun truth =
        simulate(scenarios, kRateStudyScenario, with_method(base, kRateTruthIntegrator, kRateTruthTolerance));
    progress("rate " + label + " " + kRateTruthIntegrator + ": " + status_name(truth.result.status));
    const StudyRun check =
        simulate(scenarios, kRateStudyScenario, with_method(base, kRateCheckIntegrator, kRateTruthTolerance));
    progress("rate " + label + " " + kRateCheckIntegrator + " (check): " + status_name(check.result.status));
    failures += !truth.result.completed() + !check.result.completed();
    if (hz == 0.0) continuous = truth.result;
    const double t_span = truth.scenario.simulation.t_final;  // runs start at t = 0
    const Tracking a = tracking_of(truth.result), b = tracking_of(check.result);
    nlohmann::ordered_json r;
    r["rate_hz"] = hz;
    r["status"] = status_name(truth.result.status);
    r["max_tracking_error_m"] = a.max_error;
    r["final_tracking_error_m"] = a.final_error;
    r["check_max_tracking_error_m"] = b.max_error;
    r["check_difference_m"] = max_position_difference(truth.result, check.result);
    r["from_continuous_m"] = hz == 0.0 ? 0.0 : max_position_difference(truth.result, continuous);
    r["control_samples"] = truth.result.control_samples;
    for (const RateMethod& m : kRateMethods) {
      std::vector<double> walls;
      StudyRun run;
      for (int k = 0; k < repeats; ++k) {
        run = simulate(scenarios, kRateStudyScenario, with_method(base, m.integrator, m.value));
        walls.push_back(run.result.wall_seconds);
        progress("rate " + label + " " + m.integrator + ": " + status_name(run.result.status));
      }
      failures += !run.result.completed();
      const RunResult& x = run.result;
      r["methods"].push_back({{"integrator", m.integrator},
                              {"setting", setting_of(run.scenario)},
                              {"status", status_name(x.status)},
                              {"reason", x.reason},
                              {"steps", x.counters.steps},
                              {"field_evals_total", x.counters.field_evals_total},
                              {"restarts", x.restarts},
                              {"wall_s", median(walls)},
                              {"wall_s_min", *std::min_element(walls.begin(), walls.end())},
                              {"wall_s_max", *std::max_element(walls.begin(), walls.end())},
                              {"field_evals_per_s", static_cast<double>(x.counters.field_evals_total) / t_span},
                              {"wall_per_s", median(walls) / t_span},
                              {"from_truth_m", max_position_difference(x, truth.result)}});
    }
    study["rates"].push_back(r);
  }
  study["versions"] = run_versions_json();
  write_json((out / "rate" / "rate.json").string(), study);
  return failures;
}

}  // namespace quadbench::studies
