#include "studies/mixer_study.hpp"

#include "analysis/summary.hpp"
#include "io/json.hpp"
#include "scenario/schema.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace fs = std::filesystem;

namespace quadbench::studies {
namespace {

// The mixers, as the schema spells them.
std::vector<std::string> mixers() {
  const auto& choices = schema::key("vehicle.rotors.mixer").choices;
  return {choices.begin(), choices.end()};
}

struct FlipOutcome {
  bool recovered = false;
  double height_lost = 0.0;        // m, max (zd − z)
  double t_lowest = 0.0;           // s, where it is lost
  double max_attitude_error = 0.0; // rad
  double final_position_error = 0.0;
  long rotor_saturation_events = 0;
};

FlipOutcome outcome_of(const RunResult& r) {
  FlipOutcome o;
  if (r.samples.empty()) return o;
  const double t_end = r.samples.back().t;
  double worst_late = 0.0;
  for (const Sample& row : r.samples) {
    const double below = row.xd.z() - row.x.p.z();
    if (below > o.height_lost) {
      o.height_lost = below;
      o.t_lowest = row.t;
    }
    o.max_attitude_error = std::max(o.max_attitude_error, 2.0 * std::atan2(row.qe.vec().norm(), std::abs(row.qe.w())));
    if (row.t >= t_end - kRecoveryWindow) worst_late = std::max(worst_late, (row.x.p - row.xd).norm());
  }
  o.final_position_error = (r.samples.back().x.p - r.samples.back().xd).norm();
  o.recovered = r.completed() && worst_late <= kRecoveredPositionError;
  for (const EventRecord& e : r.events) o.rotor_saturation_events += e.name == "rotor_saturation" ? 1 : 0;
  return o;
}

nlohmann::ordered_json run_json(const StudyRun& run) {
  const RunResult& r = run.result;
  const FlipOutcome o = outcome_of(r);
  nlohmann::ordered_json j;
  j["integrator"] = r.integrator;
  j["setting"] = setting_of(run.scenario);
  j["status"] = status_name(r.status);
  j["reason"] = r.reason;
  j["recovered"] = o.recovered;
  j["height_lost_m"] = o.height_lost;
  j["t_lowest_s"] = o.t_lowest;
  j["max_attitude_error_rad"] = o.max_attitude_error;
  j["final_position_error_m"] = o.final_position_error;
  j["rotor_saturation_events"] = o.rotor_saturation_events;
  if (r.rotors) {
    j["saturated_seconds"] = r.rotors->saturated_seconds;
    j["undelivered_wrench"] = r.rotors->undelivered_wrench;
    j["undelivered_force_Ns"] = r.rotors->undelivered_force;
    j["undelivered_torque_Nms"] = r.rotors->undelivered_torque;
  }
  j["steps"] = r.counters.steps;
  j["field_evals_total"] = r.counters.field_evals_total;
  j["wall_s"] = r.wall_seconds;
  return j;
}

}  // namespace

int mixer_study_run_count() { return static_cast<int>(2 * mixers().size()); }

int run_mixer_study(const ScenarioSource& scenarios, const fs::path& out,
                    const std::function<void(const std::string&)>& progress) {
  nlohmann::ordered_json study;
  study["scenario"] = kMixerStudyScenario;
  study["recovery"] = {{"window_s", kRecoveryWindow}, {"position_error_m", kRecoveredPositionError}};
  study["check"] = {{"integrator", kMixerCheckIntegrator}, {"tolerance", kMixerCheckTolerance},
                    {"agreement_m", kMixerAgreement}};
  int defects = 0;
  for (const std::string& mixer : mixers()) {
    const std::string choice = string_override("vehicle.rotors.mixer", mixer);
    const StudyRun own = simulate(scenarios, kMixerStudyScenario, {choice});
    progress("mixer " + mixer + " " + own.result.integrator + ": " + status_name(own.result.status));
    const StudyRun check = simulate(scenarios, kMixerStudyScenario,
                                    {choice, string_override("simulation.integrator", kMixerCheckIntegrator),
                                     number_override("simulation.rtol", kMixerCheckTolerance),
                                     number_override("simulation.atol", kMixerCheckTolerance)});
    progress("mixer " + mixer + " " + check.result.integrator + " (check): " + status_name(check.result.status));
    write_run(out / "mixer" / mixer, own.scenario, own.result);
    const FlipOutcome a = outcome_of(own.result), b = outcome_of(check.result);
    const bool certified = own.result.completed() && check.result.completed() && a.recovered == b.recovered &&
                           std::abs(a.height_lost - b.height_lost) < kMixerAgreement;
    if (!certified) ++defects;
    nlohmann::ordered_json m;
    m["mixer"] = mixer;
    m["run"] = run_json(own);
    m["check"] = run_json(check);
    m["difference_m"] = max_position_difference(own.result, check.result);
    m["certified"] = certified;
    study["mixers"].push_back(m);
  }
  study["versions"] = run_versions_json();
  write_json((out / "mixer" / "mixer.json").string(), study);
  return defects;
}

}  // namespace quadbench::studies
