#include "analysis/summary.hpp"

#include "analysis/metrics.hpp"
#include "lie/so3.hpp"
#include "sundials/version.hpp"

#include <limits>

namespace quadbench {
namespace {

nlohmann::ordered_json vec(const Vec3& v) { return {v[0], v[1], v[2]}; }

nlohmann::ordered_json state_json(const State& x) {
  nlohmann::ordered_json j;
  j["position"] = vec(x.p);
  j["velocity"] = vec(x.v);
  j["attitude"] = {vec(x.R.row(0).transpose()), vec(x.R.row(1).transpose()), vec(x.R.row(2).transpose())};
  j["angular_velocity"] = vec(x.w);
  j["orthonormality_error"] = lie::orthonormality_error(x.R);
  return j;
}

}  // namespace

nlohmann::ordered_json run_versions_json() { return versions_json(sundials_version()); }

nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result) {
  return summary_json(scenario, result, result.samples.empty() ? nullptr : &result.samples.back(),
                      result.samples.size());
}

nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result, const Sample* last,
                                    std::size_t rows) {
  nlohmann::ordered_json j;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.source_path;
  j["integrator"] = result.integrator;
  j["settings"] = result.settings;
  j["status"] = status_name(result.status);
  j["complete"] = result.completed();
  if (result.status == RunStatus::failed) {
    j["reason"] = result.reason;
    j["failure_time"] = result.failure_time;
    j["trajectory_note"] = "incomplete: rows up to the failure only";
  } else if (result.status == RunStatus::interrupted) {
    j["reason"] = result.reason;
    j["stop_time"] = result.failure_time;
    j["trajectory_note"] = "incomplete: rows up to the interruption only";
  }
  if (last != nullptr) {
    j["final_time"] = last->t;
    j["final_state"] = state_json(last->x);
    // The final errors exactly as a sweep computes them (docs/model.md §14), so a
    // sweep.csv row re-run alone can be compared to the last digit.
    j["final_errors"] = {{"position", scenario.model == Model::full ? position_error(*last)
                                                                    : std::numeric_limits<double>::quiet_NaN()},
                         {"attitude", attitude_error(*last)}};
  }
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const EventRecord& e : result.events) {
    nlohmann::ordered_json ev;
    ev["name"] = e.name;
    ev["time"] = e.t;
    ev["kind"] = e.kind == EventRecord::Kind::time ? "time" : "state";
    if (e.kind == EventRecord::Kind::state) ev["direction"] = e.direction;
    events.push_back(ev);
  }
  j["events"] = events;
  if (scenario.controller.rate) {
    // docs/model.md §16: the samples are counted, not listed (docs/outputs.md).
    nlohmann::ordered_json sampled;
    sampled["rate_hz"] = *scenario.controller.rate;
    sampled["samples"] = result.control_samples;
    sampled["restarts"] = result.restarts;
    j["sampled_control"] = sampled;
  }
  if (result.rotors) {
    // [vehicle.rotors] (docs/model.md §15, docs/outputs.md): RotorTotals.
    const RotorTotals& r = *result.rotors;
    j["rotors"] = {{"saturated_seconds", r.saturated_seconds},
                   {"undelivered_wrench", r.undelivered_wrench},
                   {"undelivered_force", r.undelivered_force},
                   {"undelivered_torque", r.undelivered_torque},
                   // controller.rate: constant over each held period, and summed per period.
                   {"quadrature", scenario.controller.rate ? "exact per held period (controller.rate)"
                                                           : "trapezoid rule on the output rows"}};
  }
  j["counters"] = result.counters;
  j["wall_seconds"] = result.wall_seconds;
  j["rows"] = rows;
  j["versions"] = run_versions_json();
  return j;
}

}  // namespace quadbench
