#include "studies/hysteresis_study.hpp"

#include "analysis/summary.hpp"
#include "integrators/integrator.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/trajectory_csv.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fs = std::filesystem;

namespace quadbench::studies {
namespace {

using json = nlohmann::ordered_json;

const char* const kScenario = "attitude_hysteresis";
// Rows every 1 ms: the sign switches are counted between rows.
const char* const kRows = "simulation.output_step=0.001";
// The chattering study's sensor (issue 13): 100 Hz samples of the attitude
// with 10° of noise per axis, seed 1.  The hysteresis δ = 0.4 is a margin
// of ≈ 47° in qe.w around the 180° surface, above this noise.
const char* const kSensor = "sensor={attitude_noise_deg=10.0,sample_rate=100.0,seed=1}";
const std::vector<std::string> kRules = {"none", "memoryless", "hysteresis"};

std::string rule_set(const std::string& rule) { return "controller.sign_mode=\"" + rule + "\""; }


long count_events(const RunResult& r, const std::string& name) {
  long n = 0;
  for (const EventRecord& e : r.events) n += e.name == name;
  return n;
}

// The rotation traversed ∫|Ω| dt (docs/model.md §10's unwinding measure), trapezoid
// on the rows.
double rotation_traversed(const std::vector<Sample>& s) {
  double total = 0.0;
  for (std::size_t i = 1; i < s.size(); ++i) total += 0.5 * (s[i].x.w.norm() + s[i - 1].x.w.norm()) * (s[i].t - s[i - 1].t);
  return total;
}

json run_json(const std::string& rule, const std::vector<std::string>& set, const RunResult& r) {
  json j;
  j["sign_mode"] = rule;
  j["set"] = set;
  j["status"] = r.completed() ? "completed" : "failed";
  if (!r.completed()) j["reason"] = r.reason;
  j["rows"] = r.samples.size();
  j["sign_switches_between_rows"] = sign_switches(r.samples);
  j["hysteresis_jumps"] = count_events(r, kHysteresisJumpName);
  j["lift_charts"] = count_events(r, "lift_chart");
  j["rotation_traversed_rad"] = rotation_traversed(r.samples);
  if (!r.samples.empty()) {
    const Eigen::Quaterniond& qe = r.samples.back().qe;
    j["final_attitude_error_deg"] =
        2.0 * std::atan2(qe.vec().norm(), std::abs(qe.w())) * 180.0 / 3.141592653589793;
  }
  j["steps"] = r.counters.steps;
  j["field_evals_total"] = r.counters.field_evals_total;
  return j;
}

struct Run {
  Scenario scenario;
  RunResult result;
};

Run run(const ScenarioSource& scenarios, const std::vector<std::string>& set) {
  Run r{scenarios.load(kScenario, set), {}};
  const ClosedLoop loop(r.scenario);
  r.result = simulate(r.scenario, loop);
  return r;
}

void write_run(const fs::path& dir, const Run& r) {
  atomic_write((dir / "trajectory.csv").string(), trajectory_csv(r.result.samples));
  write_json((dir / "summary.json").string(), summary_json(r.scenario, r.result));
}

// The integrators of the jump-time table and their settings: adaptive ones
// at rtol = atol = 1e-12, fixed-step ones at dt = 1e-3 s (first order at
// 1e-4 s), every registered method.
// --quick: the subset attitude_hysteresis.toml names ([benchmark]
// quick_integrators).
std::vector<std::pair<std::string, std::vector<std::string>>> jump_runs(const ScenarioSource& scenarios, bool quick) {
  std::vector<std::string> subset;
  if (quick)
    for (const NamedIntegrator& n : scenarios.experiment(kScenario).benchmark.quick_integrators) subset.push_back(n.name);
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  for (const IntegratorInfo& info : integrator_registry()) {
    if (!subset.empty() && std::find(subset.begin(), subset.end(), info.name) == subset.end()) continue;
    std::vector<std::string> set = {"simulation.integrator=\"" + info.name + "\"", "simulation.t_final=2"};
    if (info.fixed_step) {
      set.push_back(info.order == 1 ? "simulation.dt=1e-4" : "simulation.dt=1e-3");
    } else {
      set.push_back("simulation.rtol=1e-12");
      set.push_back("simulation.atol=1e-12");
    }
    out.emplace_back(info.name, set);
  }
  return out;
}

}  // namespace

int hysteresis_study_runs(const ScenarioSource& scenarios, bool quick) {
  return static_cast<int>(kRules.size() + 2 + jump_runs(scenarios, quick).size() + (quick ? 0 : 2));
}

int run_hysteresis_study(const ScenarioSource& scenarios, const fs::path& out, bool quick,
                         const std::function<void(const std::string&)>& step) {
  const fs::path dir = out / "hysteresis";
  int failures = 0;
  json study;
  study["scenario"] = kScenario;
  study["spec"] = "docs/model.md §10: attitude_hysteresis (S6) under sign_mode none / memoryless / hysteresis, "
                  "without and with [sensor] noise; the jump time per integrator";
  study["rows"] = kRows;
  study["sign_switches_definition"] =
      "changes of the trajectory's h column between consecutive rows (1 ms apart): the sign the law "
      "applies to qe.xyz, with qe written sign-continuously, so the memoryless rule's switch at qe.w = 0 "
      "counts as one change; a switch and its reversal inside one millisecond are not seen";

  // (a) The three rules without noise.
  json rules = json::object();
  for (const std::string& rule : kRules) {
    const std::vector<std::string> set = {rule_set(rule), kRows};
    const Run r = run(scenarios, set);
    write_run(dir / rule, r);
    rules[rule] = run_json(rule, set, r.result);
    if (rule == "hysteresis") study["delta"] = r.scenario.controller.hysteresis;
    if (!r.result.completed()) ++failures;
    step("hysteresis " + rule + ": " + (r.result.completed() ? "completed" : "FAILED: " + r.result.reason));
  }
  study["rules"] = rules;

  // (b) With measurement noise: the memoryless rule chatters at qe.w = 0.
  json noise = json::object();
  noise["sensor"] = kSensor;
  for (const std::string rule : {"memoryless", "hysteresis"}) {
    const std::vector<std::string> set = {rule_set(rule), kRows, kSensor};
    const Run r = run(scenarios, set);
    write_run(dir / ("noise_" + rule), r);
    noise[rule] = run_json(rule, set, r.result);
    if (!r.result.completed()) ++failures;
    step("hysteresis noise " + rule + ": " + (r.result.completed() ? "completed" : "FAILED: " + r.result.reason));
  }
  study["noise"] = noise;

  // (c) The jump time per integrator.
  json jumps = json::array();
  // The jump times are compared with the scenario's own integrator (its
  // file's simulation.integrator) at 1e-12.
  const std::string reference_integrator = scenarios.load(kScenario, {}).simulation.integrator;
  double reference = std::nan("");
  for (const auto& [name, set] : jump_runs(scenarios, quick)) {
    const Run r = run(scenarios, set);
    json j;
    j["integrator"] = name;
    j["set"] = set;
    j["status"] = r.result.completed() ? "completed" : "failed";
    if (!r.result.completed()) {
      j["reason"] = r.result.reason;
      ++failures;
    }
    json times = json::array();
    for (const EventRecord& e : r.result.events)
      if (e.name == kHysteresisJumpName) times.push_back(e.t);
    j["jump_times"] = times;
    if (name == reference_integrator && times.size() == 1) reference = times[0].get<double>();
    jumps.push_back(j);
    step("hysteresis jump time " + name + ": " + std::to_string(times.size()) + " jump(s)");
  }
  for (json& j : jumps) {
    if (j["jump_times"].size() == 1 && j["jump_times"][0].is_number() && std::isfinite(reference))
      j["minus_cvode_bdf"] = j["jump_times"][0].get<double>() - reference;
  }
  study["jump_reference"] = reference_integrator + " at rtol = atol = 1e-12";
  study["jumps"] = jumps;

  // (d) hybrid_flip_geometric at rtol = atol = 1e-12 under both rules: the
  // memoryless original (expected to fail on its sliding surface) and the
  // hysteretic variant (docs/model.md §10: well posed).
  if (!quick) {
    json flips = json::array();
    for (const std::string name : {"hybrid_flip_geometric", "hybrid_flip_geometric_hysteresis"}) {
      // Each file's own integrator, at 1e-12.
      const std::vector<std::string> set = {
          "simulation.integrator=\"" + scenarios.load(name, {}).simulation.integrator + "\"", "simulation.rtol=1e-12",
          "simulation.atol=1e-12"};
      const Scenario scenario = scenarios.load(name, set);
      const ClosedLoop loop(scenario);
      const RunResult r = simulate(scenario, loop);
      json j;
      j["scenario"] = name;
      j["sign_mode"] = scenario.controller.sign_mode == SignMode::hysteresis ? "hysteresis" : "memoryless";
      j["set"] = set;
      j["status"] = r.completed() ? "completed" : "failed";
      if (!r.completed()) {
        j["reason"] = r.reason;
        j["failure_time"] = r.failure_time;
      }
      j["final_time"] = r.samples.empty() ? json(nullptr) : json(r.samples.back().t);
      j["steps"] = r.counters.steps;
      j["field_evals_total"] = r.counters.field_evals_total;
      j["error_test_failures"] = r.counters.error_test_failures;
      j["hysteresis_jumps"] = count_events(r, kHysteresisJumpName);
      j["lift_charts"] = count_events(r, "lift_chart");
      j["events"] = r.events.size();
      j["wall_seconds"] = r.wall_seconds;
      flips.push_back(j);
      // The memoryless original failing here is its documented verdict, not a failure of the job.
      if (!r.completed() && scenario.controller.sign_mode == SignMode::hysteresis) ++failures;
      step("hysteresis geometric flip " + name + " at 1e-12: " + (r.completed() ? "completed" : "failed: " + r.reason));
    }
    study["geometric_flip_rtol_1e-12"] = flips;
  }
  study["versions"] = run_versions_json();
  write_json((dir / "study.json").string(), study);
  return failures;
}

}  // namespace quadbench::studies
