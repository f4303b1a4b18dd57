#include "studies/heading_study.hpp"

#include "analysis/summary.hpp"
#include "integrators/integrator.hpp"
#include "io/atomic_file.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/trajectory_csv.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace quadbench::studies {
namespace {

const std::vector<std::string> kPolicies = {"fail", "hold"};

// Every registered integrator; --quick: the subset the study's scenario
// file names ([benchmark] quick_integrators).
std::vector<std::string> study_integrators(const ScenarioSource& scenarios, bool quick) {
  std::vector<std::string> names;
  if (quick)
    for (const NamedIntegrator& n : scenarios.experiment(kHeadingStudyScenario).benchmark.quick_integrators)
      names.push_back(n.name);
  if (names.empty())
    for (const IntegratorInfo& info : integrator_registry()) names.push_back(info.name);
  return names;
}

// Rotation angle between two rotation matrices (rad), from ‖A − B‖_F =
// 2√2 sin(θ/2): accurate for small θ (acos of the trace is not).
double angle_between(const Mat3& A, const Mat3& B) {
  return 2.0 * std::asin(std::min(1.0, (A - B).norm() / (2.0 * std::sqrt(2.0))));
}

std::string num(double v) { return std::isfinite(v) ? format_number(v) : ""; }

const EventRecord* first_event(const RunResult& r, const std::string& name) {
  for (const EventRecord& e : r.events)
    if (e.name == name) return &e;
  return nullptr;
}

// Rd and Ωd on both sides of a heading event: the field at the event's
// row state in the mode of the row before (every event writes a row, which
// carries the mode after it).
struct Switch {
  double rd_jump = NAN;       // rad, angle between Rd before and after
  double omega_before = NAN;  // |Ωd| just before (rad/s)
  double omega_after = NAN;   // |Ωd| just after
};
Switch switch_at(const ClosedLoop& loop, const RunResult& r, const EventRecord* e) {
  Switch s;
  if (e == nullptr) return s;
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    const Sample& row = r.samples[k];
    if (row.t != e->t) continue;
    const Evaluation before = loop.evaluate(row.t, row.x, r.samples[k - 1].mode);
    s.omega_before = before.control.desired.omega.norm();
    if (r.samples[k - 1].mode == row.mode) return s;  // the run ended at it (fail)
    const Evaluation after = loop.evaluate(row.t, row.x, row.mode);
    s.omega_after = after.control.desired.omega.norm();
    s.rd_jump = angle_between(before.control.desired.R, after.control.desired.R);
    return s;
  }
  return s;
}

}  // namespace

int heading_study_run_count(const ScenarioSource& scenarios, bool quick) {
  return static_cast<int>(kPolicies.size() * study_integrators(scenarios, quick).size());
}

int run_heading_study(const ScenarioSource& scenarios, const fs::path& out, bool quick,
                      const std::function<void(const std::string&)>& progress) {
  std::ostringstream csv;
  csv << "policy,integrator,setting,status,t_heading_singular,t_heading_release,t_end,min_margin,"
         "max_omega_d,omega_d_before_switch,omega_d_after_switch,rd_jump_switch,rd_jump_release,heading_events,steps,"
         "field_evals_total,event_field_evals,wall_s,reason\n";
  int unexpected = 0;
  for (const std::string& policy : kPolicies) {
    for (const std::string& integrator : study_integrators(scenarios, quick)) {
      const Scenario scenario = scenarios.load(
          kHeadingStudyScenario, {"controller.heading_singularity=\"" + policy + "\"", "simulation.integrator=\"" + integrator + "\""});
      const ClosedLoop loop(scenario);
      const RunResult r = simulate(scenario, loop);
      const fs::path dir = out / "heading" / policy / integrator;
      atomic_write((dir / "trajectory.csv").string(), trajectory_csv(r.samples));
      write_json((dir / "summary.json").string(), summary_json(scenario, r));

      const EventRecord* in = first_event(r, "heading_singular");
      const EventRecord* release = first_event(r, "heading_release");
      // Over the written rows: the smallest margin and the largest |Ωd|
      // the attitude law was handed.
      double min_margin = INFINITY, max_omega_d = 0.0;
      for (const Sample& row : r.samples) {
        const Evaluation e = loop.evaluate(row.t, row.x, row.mode);
        min_margin = std::min(min_margin, e.control.heading_margin);
        max_omega_d = std::max(max_omega_d, e.control.desired.omega.norm());
      }
      const Switch sw = switch_at(loop, r, in);
      const Switch back = switch_at(loop, r, release);
      long heading_events = 0;
      for (const EventRecord& e : r.events) heading_events += e.name.rfind("heading_", 0) == 0 ? 1 : 0;
      const bool fixed = find_integrator(integrator).fixed_step;
      const std::string setting = fixed ? "dt=" + format_number(scenario.simulation.dt)
                                        : "rtol=" + format_number(scenario.simulation.rtol);
      const double t_end = r.samples.empty() ? NAN : r.samples.back().t;
      const bool as_expected = policy == "fail" ? (!r.completed() && in != nullptr && r.failure_time == in->t)
                                                : r.completed();
      if (!as_expected) ++unexpected;
      std::string reason = r.reason;
      std::replace(reason.begin(), reason.end(), '"', '\'');
      csv << policy << ',' << integrator << ',' << setting << ',' << (r.completed() ? "completed" : "failed") << ','
          << (in ? num(in->t) : "") << ',' << (release ? num(release->t) : "") << ',' << num(t_end) << ','
          << num(min_margin) << ',' << num(max_omega_d) << ',' << num(sw.omega_before) << ','
          << num(sw.omega_after) << ',' << num(sw.rd_jump) << ',' << num(back.rd_jump) << ','
          << heading_events << ',' << r.counters.steps << ',' << r.counters.field_evals_total << ',' << r.counters.event_field_evals << ','
          << num(r.wall_seconds) << ",\"" << reason << "\"\n";
      progress("heading " + policy + " " + integrator + ": " +
               (r.completed() ? "completed" : "failed at t = " + format_number(r.failure_time)) +
               (as_expected ? "" : " (UNEXPECTED)"));
    }
  }
  atomic_write((out / "heading" / "heading.csv").string(), csv.str());
  return unexpected;
}

}  // namespace quadbench::studies
