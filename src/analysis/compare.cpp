#include "methods/registry.hpp"
#include "analysis/compare.hpp"

#include "analysis/summary.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "integrators/integrator.hpp"
#include "lie/so3.hpp"
#include "sim/closed_loop.hpp"
#include "sim/interrupt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

namespace quadbench {
namespace {

const char* events_name(EventHandling e) { return e == EventHandling::located ? "located" : "naive"; }

std::vector<std::string> selected_integrators(const CompareSpec& spec) {
  if (!spec.integrators.empty()) {
    for (const auto& n : spec.integrators) find_integrator(n);  // throws with the valid names
    return spec.integrators;
  }
  std::vector<std::string> all;
  for (const auto& info : integrator_registry()) all.push_back(info.name);
  return all;
}

RunResult run_once(const ClosedLoop& loop, const std::string& integrator, RunSettings settings) {
  return find_integrator(integrator).make()->run(loop, settings);
}

std::string setting_label(const CompareRow& r) { return quadbench::setting_label(r.fixed_step, r.fixed_step ? r.dt : r.rtol); }

}  // namespace

std::string setting_label(bool fixed_step, double value) {
  return (fixed_step ? "dt=" : "tol=") + format_number(value);
}

double median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::infinity();
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

ReferenceInfo compute_reference(const ClosedLoop& loop, const RunSettings& base, const ReferenceSpec& spec,
                                const Progress& progress) {
  auto say = [&](const std::string& what) {
    if (progress) progress(what);
  };
  ReferenceInfo out;
  RunSettings s = base;
  s.events = EventHandling::located;
  s.rtol = s.atol = spec.tol;
  say("reference " + spec.integrator + " tol=" + format_number(spec.tol));
  out.solution = run_once(loop, spec.integrator, s);
  if (out.solution.status != RunStatus::interrupted) ++out.runs_finished;
  if (interrupt_requested()) {
    out.reason = "interrupted during the reference run";
    return out;
  }
  RunSettings c = base;
  c.events = EventHandling::located;
  c.dt = spec.cross_check_dt;
  // A fixed-step cross-check runs at cross_check_dt, an adaptive one at the
  // base settings' tolerances (a study sets them to the reference's).
  const bool fixed_check = find_integrator(spec.cross_check_integrator).fixed_step;
  say("cross-check " + spec.cross_check_integrator + " " + setting_label(fixed_check, fixed_check ? c.dt : c.rtol));
  out.cross_check = run_once(loop, spec.cross_check_integrator, c);
  if (out.cross_check.status != RunStatus::interrupted) ++out.runs_finished;
  if (interrupt_requested()) {
    out.reason = "interrupted during the cross-check run";
    return out;
  }
  if (!out.solution.completed()) {
    out.reason = "reference " + spec.integrator + " failed: " + out.solution.reason;
  } else if (!out.cross_check.completed()) {
    out.reason = "cross-check " + spec.cross_check_integrator + " failed: " + out.cross_check.reason;
  } else {
    const ErrorMetrics u = compare_to_reference(out.cross_check.samples, out.solution.samples);
    out.available = u.finite;
    out.uncertainty_pos = u.pos_max;
    out.uncertainty_att = u.att_max;
    out.uncertainty_vel = u.vel_max;
    if (!u.finite) out.reason = "reference and cross-check disagree by a non-finite amount";
  }
  return out;
}

double CompareRow::primary_error() const { return primary_is_attitude ? errors.att_max : errors.pos_max; }

std::string compare_settings_problem(const CompareSpec& spec, double t_final) {
  for (double v : spec.dts)
    if (!(v > 0.0) || !(v <= t_final))
      return "dt: every step must be > 0 and <= t_final (got " + format_number(v) + ")";
  for (double v : spec.tols)
    if (!(v >= 1e-15) || !(v <= 1.0)) return "tol: every tolerance must be in [1e-15, 1] (got " + format_number(v) + ")";
  return {};
}

int comparison_run_count(const CompareSpec& spec) {
  int n = 2;  // reference and cross-check
  for (const auto& name : selected_integrators(spec)) {
    const bool fixed = find_integrator(name).fixed_step;
    n += static_cast<int>((fixed ? spec.dts.size() : spec.tols.size()) * spec.events.size());
  }
  return n;
}

CompareResult run_comparison(const Scenario& scenario, const CompareSpec& spec,
                             const Progress& progress) {
  CompareResult out;
  out.scenario = scenario.name;
  out.runs_planned = comparison_run_count(spec);
  const bool attitude_only = scenario.model == Model::attitude;
  out.primary_metric = attitude_only ? "err_att_max" : "err_pos_max";
  const ClosedLoop loop(scenario);
  const RunSettings base = RunSettings::from(scenario.simulation);
  auto say = [&](const std::string& what) {
    if (progress) progress(what);
  };

  // ---- reference and its uncertainty.
  out.reference = compute_reference(loop, base, spec.reference, progress);
  out.runs_done += out.reference.runs_finished;
  if (interrupt_requested()) {
    out.interrupted = true;
    return out;
  }
  const std::vector<Sample>& ref = out.reference.solution.samples;
  std::unordered_map<double, std::size_t> idx;
  for (std::size_t i = 0; i < ref.size(); ++i) idx.emplace(ref[i].t, i);

  // ---- every run.
  for (const std::string& name : selected_integrators(spec)) {
    const IntegratorInfo& info = find_integrator(name);
    const std::vector<double>& settings_list = info.fixed_step ? spec.dts : spec.tols;
    for (EventHandling ev : spec.events) {
      for (double value : settings_list) {
        CompareRow row;
        row.scenario = scenario.name;
        row.integrator = name;
        row.fixed_step = info.fixed_step;
        row.events = ev;
        row.primary_is_attitude = attitude_only;
        RunSettings s = base;
        s.events = ev;
        if (info.fixed_step) {
          row.dt = s.dt = value;
        } else {
          row.rtol = row.atol = s.rtol = s.atol = value;
        }
        say(name + " " + setting_label(row) + " " + events_name(ev));
        std::vector<double> walls;
        RunResult result;
        for (int k = 0; k < std::max(1, spec.repeat) && !interrupt_requested(); ++k) {
          result = run_once(loop, name, s);
          walls.push_back(result.wall_seconds);
        }
        if (walls.empty()) {  // interrupted before this setting ran
          out.interrupted = true;
          return out;
        }
        if (result.status != RunStatus::interrupted) ++out.runs_done;
        row.wall_seconds = median(walls);
        row.counters = result.counters;
        row.completed = result.completed();
        row.interrupted = result.status == RunStatus::interrupted;
        row.reason = result.reason;
        if (out.reference.available) {
          row.errors = compare_to_reference(result.samples, ref);
          row.resolved = row.primary_error() >
                         (attitude_only ? out.reference.uncertainty_att : out.reference.uncertainty_pos);
          if (!row.errors.finite && row.completed) {
            row.completed = false;
            row.reason = "nonfinite: the trajectory holds NaN/Inf";
          }
        } else {
          row.errors = compare_to_reference(result.samples, {});
          row.resolved = false;
        }
        out.rows.push_back(row);

        // Time series: position error and drift at ~timeseries_points times.
        if (out.reference.available) {
          const double span = base.t_final - base.t0;
          const double every = std::max(base.output_step, span / spec.timeseries_points);
          double next_t = base.t0;
          for (const Sample& smp : result.samples) {
            if (smp.t + 1e-12 < next_t) continue;
            const auto it = idx.find(smp.t);
            if (it == idx.end()) continue;
            const Sample& r = ref[it->second];
            TimeseriesRow ts;
            ts.integrator = name;
            ts.setting = setting_label(row);
            ts.events = ev;
            ts.t = smp.t;
            ts.err_pos = (smp.x.p - r.x.p).norm();
            ts.err_att = lie::geodesic_angle(r.x.R, lie::project_to_so3(smp.x.R));
            ts.orth = lie::orthonormality_error(smp.x.R);
            ts.qnorm = quaternion_norm_defect(smp.x.R);
            out.timeseries.push_back(ts);
            next_t = smp.t + every;
          }
        }
        if (interrupt_requested()) {
          out.interrupted = true;
          return out;
        }
      }
    }
  }
  return out;
}

namespace {

std::string num(double v) { return std::isfinite(v) ? format_number(v) : std::string(std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf")); }

}  // namespace

std::string compare_csv(const CompareResult& result) {
  std::ostringstream s;
  s << "scenario,integrator,dt,rtol,atol,events,err_pos_max,err_pos_final,err_att_max,err_vel_max,"
       "err_rate_max,orth_max,qnorm_max,wall_s,field_evals_total,rhs_evals,steps,status,exponentials,"
       "event_iterations,event_evals,dense_output_evals,output_evals,newton_iterations,rhs_evals_jacobian,"
       "error_test_failures,resolved,reason\n";
  for (const CompareRow& r : result.rows) {
    const bool have_errors = result.reference.available && r.errors.common_rows > 0;
    auto err = [&](double v) { return have_errors ? num(v) : std::string(); };
    std::string reason = r.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    const std::string status = r.completed ? "completed" : r.interrupted ? "interrupted" : "failed";
    s << r.scenario << ',' << r.integrator << ',' << (r.fixed_step ? num(r.dt) : "") << ','
      << (r.fixed_step ? "" : num(r.rtol)) << ',' << (r.fixed_step ? "" : num(r.atol)) << ','
      << events_name(r.events) << ',' << err(r.errors.pos_max) << ',' << err(r.errors.pos_final)
      << ',' << err(r.errors.att_max) << ',' << err(r.errors.vel_max) << ','
      << err(r.errors.rate_max) << ',' << num(r.errors.orth_max) << ',' << num(r.errors.qnorm_max)
      << ',' << num(r.wall_seconds) << ',' << r.counters.field_evals_total << ',' << r.counters.rhs_evals << ',' << r.counters.steps << ','
      << status << ',' << r.counters.exponentials << ',' << r.counters.event_iterations << ','
      << r.counters.event_evals << ',' << r.counters.dense_output_evals << ',' << r.counters.output_evals << ','
      << r.counters.newton_iterations << ',' << r.counters.rhs_evals_jacobian << ','
      << r.counters.error_test_failures << ',' << (r.resolved ? 1 : 0) << ',' << reason << '\n';
  }
  return s.str();
}

std::string timeseries_csv(const CompareResult& result) {
  std::ostringstream s;
  s << "scenario,integrator,setting,events,t,err_pos,err_att,orth,qnorm\n";
  for (const TimeseriesRow& r : result.timeseries) {
    s << result.scenario << ',' << r.integrator << ',' << r.setting << ',' << events_name(r.events)
      << ',' << num(r.t) << ',' << num(r.err_pos) << ',' << num(r.err_att) << ',' << num(r.orth)
      << ',' << num(r.qnorm) << '\n';
  }
  return s.str();
}

nlohmann::ordered_json compare_json(const CompareResult& result, const CompareSpec& spec) {
  nlohmann::ordered_json j;
  j["scenario"] = result.scenario;
  j["complete"] = !result.interrupted;
  if (result.interrupted)
    j["interrupted"] = {{"runs_done", result.runs_done},
                        {"runs_planned", result.runs_planned},
                        {"note", "stopped by SIGINT/SIGTERM: compare.csv holds the runs that finished"}};
  const ReferenceInfo& ref = result.reference;
  j["reference"] = {{"integrator", spec.reference.integrator},
                    {"tol", spec.reference.tol},
                    {"events", "located"},
                    {"status", status_name(ref.solution.status)},
                    {"field_evals_total", ref.solution.counters.field_evals_total},
                    {"steps", ref.solution.counters.steps}};
  j["cross_check"] = {{"integrator", spec.reference.cross_check_integrator},
                      {"dt", spec.reference.cross_check_dt},
                      {"status", status_name(ref.cross_check.status)}};
  if (!find_integrator(spec.reference.cross_check_integrator).fixed_step)
    j["cross_check"]["rtol"] = ref.cross_check.settings.rtol;
  j["reference_available"] = ref.available;
  if (ref.available) {
    j["uncertainty"] = {{"err_pos_max", ref.uncertainty_pos},
                        {"err_att_max", ref.uncertainty_att},
                        {"err_vel_max", ref.uncertainty_vel},
                        {"meaning",
                         "max disagreement between the reference and the cross-check on the "
                         "output grid; errors below it are not resolved"}};
  } else {
    j["reference_reason"] = ref.reason;
  }
  // Observed orders of the fixed-step methods, per event handling.
  nlohmann::ordered_json orders = nlohmann::ordered_json::object();
  std::map<std::pair<std::string, int>, std::pair<std::vector<double>, std::vector<double>>> series;
  std::vector<std::pair<std::string, int>> order_of_keys;
  for (const CompareRow& r : result.rows) {
    if (!r.fixed_step || !r.completed || !result.reference.available) continue;
    const auto key = std::make_pair(r.integrator, static_cast<int>(r.events));
    if (!series.count(key)) order_of_keys.push_back(key);
    series[key].first.push_back(r.dt);
    series[key].second.push_back(r.primary_error());
  }
  const bool attitude_only = result.primary_metric == "err_att_max";
  const double uncertainty = attitude_only ? ref.uncertainty_att : ref.uncertainty_pos;
  for (const auto& key : order_of_keys) {
    const auto& [hs, es] = series[key];
    const OrderFit fit = fit_observed_order(hs, es, uncertainty);
    const std::string label =
        key.first + (key.second == static_cast<int>(EventHandling::located) ? "" : " (naive)");
    nlohmann::ordered_json o;
    o["integrator"] = key.first;
    o["events"] = events_name(static_cast<EventHandling>(key.second));
    if (fit.valid) {
      o["observed_order"] = fit.order;
      o["points"] = fit.points;
      o["h_range"] = {fit.h_min, fit.h_max};
    } else {
      o["observed_order"] = nullptr;
      o["note"] = "fewer than two errors in the asymptotic range";
    }
    orders[label] = o;
  }
  j["primary_metric"] = result.primary_metric;
  j["observed_orders"] = orders;
  j["asymptotic_range"] = "errors between 10x the reference uncertainty and 1 (m or rad); least-squares "
                          "slope of log(" + result.primary_metric + ") over log(dt)";
  j["versions"] = run_versions_json();
  return j;
}

}  // namespace quadbench
