#include "studies/work_verdict_study.hpp"

#include "io/format.hpp"
#include "io/json.hpp"
#include "scenario/loader.hpp"
#include "sweep/runner.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace quadbench::studies {
namespace {

using json = nlohmann::ordered_json;

// One fast setting of the table: a fixed step or a tolerance.
struct FastSetting {
  const char* integrator;
  double dt;   // > 0: fixed step
  double tol;  // > 0: rtol = atol
};

// The settings every shipped sweep is run with (issue 27): four fixed-step
// methods, the flat RK4 and three on SO(3), at four steps, and the
// adaptive rkmk45 at five tolerances.
const std::vector<FastSetting>& fast_settings() {
  static const std::vector<FastSetting> settings = [] {
    std::vector<FastSetting> s;
    for (const char* m : {"rk4", "rkmk4", "cf4", "lie-euler"})
      for (double dt : {0.02, 0.01, 0.005, 0.0025}) s.push_back({m, dt, 0.0});
    for (double tol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) s.push_back({"rkmk45", 0.0, tol});
    return s;
  }();
  return settings;
}

std::vector<std::string> setting_set(const FastSetting& s) {
  std::vector<std::string> set{"simulation.integrator=" + sweep::toml_quote(s.integrator)};
  if (s.dt > 0.0) {
    set.push_back("simulation.dt=" + format_number(s.dt));
  } else {
    set.push_back("simulation.rtol=" + format_number(s.tol));
    set.push_back("simulation.atol=" + format_number(s.tol));
  }
  return set;
}

std::string fast_setting_label(const FastSetting& s) {
  return std::string(s.integrator) + (s.dt > 0.0 ? " dt " + format_number(s.dt) : " tol " + format_number(s.tol));
}

// The samples of a sweep the study runs: all of them, or at most 2,000 of
// the region-of-attraction study's and 500 of another's (--quick: 100),
// evenly strided through the index range, so a grid sweep's cells (index
// mod cells) are all visited.
std::vector<std::uint64_t> study_indices(const sweep::SweepSpec& spec, bool quick) {
  const std::uint64_t cap = quick ? 100 : spec.name == kRegionOfAttractionSweep ? 2000 : 500;
  const std::uint64_t n = std::min<std::uint64_t>(spec.samples, cap);
  std::vector<std::uint64_t> indices(n);
  for (std::uint64_t k = 0; k < n; ++k) indices[k] = k * spec.samples / n;
  return indices;
}

// A setting is trustworthy for a sweep when, on the same samples as the
// reference, it misclassifies none, changes no sample's sign-switch count
// and moves no sample's rotation traversed by more than this (rad, 0.06°:
// the report quotes it to three digits in degrees).
constexpr double kRotationTolerance = 1e-3;

// The three cycles of the certification-cost timing (uncertified, then
// certified, in turn): the medians are reported with the spread.
constexpr int kTimingRounds = 3;

struct Timed {
  std::vector<sweep::SampleOutcome> outcomes;
  double wall = 0.0;
};

Timed run_timed(const sweep::SweepSpec& spec, const std::vector<std::uint64_t>& indices, unsigned threads) {
  sweep::PoolOptions pool;
  pool.threads = threads;
  pool.progress = false;
  const auto start = std::chrono::steady_clock::now();
  Timed t;
  t.outcomes = sweep::run_samples(spec, indices, pool);
  t.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

sweep::SweepSpec uncertified_with(const sweep::SweepSpec& base, const std::vector<std::string>& extra) {
  sweep::SweepSpec s = base;
  s.certify.enabled = false;
  s.fixed_set.insert(s.fixed_set.end(), extra.begin(), extra.end());
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return sweep::quantile(v, 0.5);
}

json stats_json(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  json j;
  if (v.empty()) return j;
  j["min"] = v.front();
  j["median"] = sweep::quantile(v, 0.5);
  j["max"] = v.back();
  return j;
}

// The column of a varied attitude's angle, when the sweep has one.
std::optional<std::size_t> angle_column(const sweep::SweepSpec& spec) {
  const auto cols = sweep::varied_columns(spec);
  for (std::size_t i = 0; i < cols.size(); ++i)
    if (cols[i].size() >= 10 && cols[i].compare(cols[i].size() - 10, 10, ".angle_deg") == 0) return i;
  return std::nullopt;
}

// What the trajectories whose verdict a setting changed demanded of a step,
// against every sample: the verifier's peak |Ω|, |Ωd| and smallest
// |b3d × b1c| (the reference run's metrics, so the true trajectory's).
json mechanism_json(const sweep::SweepSpec& spec, const FastSetting& s, const std::vector<sweep::SampleOutcome>& fast,
                    const std::vector<sweep::SampleOutcome>& reference) {
  const auto angle = angle_column(spec);
  std::vector<double> w_all, wd_all, w_changed, wd_changed, margin_changed;
  json samples = json::array();
  for (std::size_t i = 0; i < reference.size(); ++i) {
    const sweep::SampleMetrics& r = reference[i].metrics;
    w_all.push_back(r.peak_omega);
    wd_all.push_back(r.peak_omega_desired);
    if (fast[i].metrics.success == r.success) continue;
    w_changed.push_back(r.peak_omega);
    wd_changed.push_back(r.peak_omega_desired);
    margin_changed.push_back(r.min_heading_margin);
    json e;
    e["index"] = reference[i].draw.index;
    if (angle) e["initial_angle_deg"] = reference[i].draw.shown.at(*angle);
    e["fast_status"] = fast[i].metrics.status;
    e["fast_reason"] = fast[i].metrics.reason;
    e["fast_final_pos_err"] = fast[i].metrics.final_pos_err;
    e["reference_success"] = r.success;
    e["reference_final_pos_err"] = r.final_pos_err;
    e["reference_reason"] = r.reason;
    e["peak_omega"] = r.peak_omega;
    e["peak_omega_d"] = r.peak_omega_desired;
    e["min_heading_margin"] = r.min_heading_margin;
    // |λ|·h for the fastest rotation: RK4's real stability interval ends at
    // 2.785, its accuracy long before it.
    if (s.dt > 0.0) e["peak_omega_d_times_dt"] = r.peak_omega_desired * s.dt;
    samples.push_back(e);
  }
  json j;
  j["setting"] = fast_setting_label(s);
  j["changed"] = samples.size();
  j["peak_omega_all"] = stats_json(w_all);
  j["peak_omega_d_all"] = stats_json(wd_all);
  j["peak_omega_changed"] = stats_json(w_changed);
  j["peak_omega_d_changed"] = stats_json(wd_changed);
  j["min_heading_margin_changed"] = stats_json(margin_changed);
  j["samples"] = samples;
  return j;
}

}  // namespace

int work_verdict_study_step_count(const ScenarioSource& scenarios, bool quick) {
  (void)quick;
  std::error_code ec;
  int sweeps = 0;
  for (const auto& entry : fs::directory_iterator(scenarios.directory() / "sweeps", ec))
    sweeps += entry.path().extension() == ".toml";
  return sweeps * static_cast<int>(fast_settings().size() + 2);
}

json singular_hold_json(const sweep::SweepSpec& spec, const std::vector<sweep::SampleOutcome>& reference,
                        unsigned threads) {
  std::vector<std::uint64_t> indices;
  std::vector<std::size_t> positions;
  for (std::size_t k = 0; k < reference.size(); ++k)
    if (!reference[k].metrics.success && reference[k].metrics.terminal_event == "heading_singular") {
      indices.push_back(reference[k].draw.index);
      positions.push_back(k);
    }
  json j;
  j["policy"] = "fail";
  j["count"] = indices.size();
  json rows = json::array();
  if (indices.empty()) {
    j["samples"] = rows;
    return j;
  }
  sweep::SweepSpec hold = uncertified_with(spec, spec.certify.verifier_set());
  hold.fixed_set.push_back("controller.heading_singularity=\"hold\"");
  sweep::PoolOptions pool;
  pool.threads = threads;
  pool.progress = false;
  const auto held = sweep::run_samples(hold, indices, pool);
  const auto angle = angle_column(spec);
  std::uint64_t recovered = 0;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const sweep::SampleMetrics& f = reference[positions[k]].metrics;
    const sweep::SampleMetrics& h = held[k].metrics;
    recovered += h.success ? 1 : 0;
    json e;
    e["index"] = indices[k];
    if (angle) e["initial_angle_deg"] = reference[positions[k]].draw.shown.at(*angle);
    e["fail_reason"] = f.reason;
    e["hold_status"] = h.status;
    e["hold_success"] = h.success;
    e["hold_final_pos_err"] = h.final_pos_err;
    e["hold_final_att_err_deg"] = h.final_att_err * 180.0 / std::numbers::pi;
    e["hold_reason"] = h.reason;
    rows.push_back(e);
  }
  j["hold_recovered"] = recovered;
  j["samples"] = rows;
  return j;
}

int run_work_verdict_study(const ScenarioSource& scenarios, const fs::path& out, bool quick, unsigned threads,
                           const std::function<void(const std::string&)>& progress) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(scenarios.directory() / "sweeps", ec))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());

  int defects = 0;
  json study;
  study["description"] =
      "Each shipped sweep's samples run by the verifier alone (the reference verdicts), as shipped with "
      "certification, and uncertified with each fast setting: misclassification against the reference, cost per "
      "sample (docs/sweeps.md).";
  study["threads"] = threads;
  json sweeps = json::array();
  for (const fs::path& file : files) {
    sweep::SweepSpec spec;
    try {
      spec = sweep::load_sweep(file.string(), std::nullopt, std::nullopt);
    } catch (const ConfigError& e) {
      throw StudyInputError(e.what());
    }
    const std::vector<std::uint64_t> indices = study_indices(spec, quick);
    const std::uint64_t n = indices.size();
    json sj;
    sj["sweep"] = spec.name;
    sj["sweep_file"] = fs::relative(file, scenarios.directory().parent_path()).string();
    sj["samples"] = n;
    sj["shipped_set"] = spec.fixed_set;

    // The reference: the verifier on every sample.
    const sweep::SweepSpec verifier = uncertified_with(spec, spec.certify.verifier_set());
    const Timed reference = run_timed(verifier, indices, threads);
    std::uint64_t ref_ok = 0;
    std::vector<double> ref_evals;
    for (const auto& o : reference.outcomes) {
      ref_ok += o.metrics.success ? 1 : 0;
      ref_evals.push_back(static_cast<double>(o.metrics.field_evals));
    }
    sj["reference"] = {{"integrator", spec.certify.integrator},
                       {"rtol", spec.certify.rtol},
                       {"atol", spec.certify.atol},
                       {"successes", ref_ok},
                       {"rate", static_cast<double>(ref_ok) / static_cast<double>(std::max<std::uint64_t>(n, 1))},
                       {"wilson95", {sweep::wilson95(ref_ok, n).low, sweep::wilson95(ref_ok, n).high}},
                       {"median_field_evals", median(ref_evals)},
                       {"wall_seconds", reference.wall}};
    progress("work-verdict " + spec.name + ": reference (" + spec.certify.integrator + ", " + std::to_string(n) +
             " samples) " + std::to_string(ref_ok) + " successful");

    // The sweep as shipped, certified, against the reference; and its
    // certification cost against the same sweep uncertified, in turn.
    sweep::SweepSpec shipped = spec;
    shipped.certify.enabled = true;
    const sweep::SweepSpec shipped_fast = uncertified_with(spec, {});
    std::vector<double> certified_walls, uncertified_walls;
    Timed certified;
    for (int round = 0; round < (spec.name == kRegionOfAttractionSweep && !quick ? kTimingRounds : 1); ++round) {
      uncertified_walls.push_back(run_timed(shipped_fast, indices, threads).wall);
      certified = run_timed(shipped, indices, threads);
      certified_walls.push_back(certified.wall);
    }
    std::uint64_t mismatches = 0, checked = 0, changed = 0;
    for (std::size_t i = 0; i < n; ++i) {
      mismatches += certified.outcomes[i].metrics.success != reference.outcomes[i].metrics.success ? 1 : 0;
      checked += certified.outcomes[i].cert.checked ? 1 : 0;
      changed += certified.outcomes[i].cert.verdict_changed ? 1 : 0;
    }
    if (mismatches) ++defects;
    const double cert_med = median(certified_walls), fast_med = median(uncertified_walls);
    sj["certified"] = {
        {"checked", checked},
        {"verdict_changes", changed},
        {"mismatches_against_reference", mismatches},
        {"wall_seconds_certified", certified_walls},
        {"wall_seconds_uncertified", uncertified_walls},
        {"median_overhead", cert_med / std::max(fast_med, 1e-12) - 1.0},
        {"certified_samples_per_minute", 60.0 * static_cast<double>(n) / std::max(cert_med, 1e-12)},
        {"uncertified_samples_per_minute", 60.0 * static_cast<double>(n) / std::max(fast_med, 1e-12)}};
    progress("work-verdict " + spec.name + ": as shipped, certified: " + std::to_string(mismatches) +
             " verdicts differ from the reference (" + std::to_string(checked) + " re-run, " +
             std::to_string(changed) + " changed)");

    // Every fast setting, uncertified.
    json rows = json::array();
    json mechanism;
    std::optional<std::size_t> cheapest;
    double cheapest_cost = 0.0;
    for (std::size_t k = 0; k < fast_settings().size(); ++k) {
      const FastSetting& s = fast_settings()[k];
      const Timed fast = run_timed(uncertified_with(spec, setting_set(s)), indices, threads);
      std::uint64_t wrong = 0, false_success = 0, false_failure = 0, switches_differ = 0;
      double evals = 0.0, rotation_difference = 0.0;
      std::vector<double> ev;
      json changed_indices = json::array();
      for (std::size_t i = 0; i < n; ++i) {
        const bool f = fast.outcomes[i].metrics.success, r = reference.outcomes[i].metrics.success;
        const sweep::SampleMetrics& fm = fast.outcomes[i].metrics;
        const sweep::SampleMetrics& rm = reference.outcomes[i].metrics;
        evals += static_cast<double>(fm.field_evals);
        ev.push_back(static_cast<double>(fm.field_evals));
        switches_differ += fm.sign_switches != rm.sign_switches ? 1 : 0;
        rotation_difference = std::max(rotation_difference, std::abs(fm.rotation_traversed - rm.rotation_traversed));
        if (f == r) continue;
        ++wrong;
        (f ? false_success : false_failure) += 1;
        changed_indices.push_back(fast.outcomes[i].draw.index);
      }
      const sweep::Interval w = sweep::wilson95(wrong, n);
      const double mean_evals = evals / static_cast<double>(std::max<std::uint64_t>(n, 1));
      json row;
      row["setting"] = fast_setting_label(s);
      row["integrator"] = s.integrator;
      if (s.dt > 0.0) row["dt"] = s.dt;
      else row["tol"] = s.tol;
      row["misclassified"] = wrong;
      row["false_successes"] = false_success;
      row["false_failures"] = false_failure;
      // The study's discrete count and its continuous measure, against the
      // reference's: a verdict can be right while the numbers reported
      // beside it (hysteresis_noise's sign switches) are not.
      row["sign_switches_differ"] = switches_differ;
      row["max_rotation_traversed_difference"] = rotation_difference;
      row["rate"] = static_cast<double>(wrong) / static_cast<double>(std::max<std::uint64_t>(n, 1));
      row["wilson95"] = {w.low, w.high};
      row["mean_field_evals"] = mean_evals;
      row["median_field_evals"] = median(ev);
      row["wall_seconds"] = fast.wall;
      row["samples_per_minute"] = 60.0 * static_cast<double>(n) / std::max(fast.wall, 1e-12);
      row["changed_samples"] = changed_indices;
      const bool trustworthy = wrong == 0 && switches_differ == 0 && rotation_difference <= kRotationTolerance;
      row["trustworthy"] = trustworthy;
      rows.push_back(row);
      // The cheapest trustworthy setting (kRotationTolerance), fewest field
      // evaluations a sample (a count, so the choice is reproducible).
      if (trustworthy && (!cheapest || mean_evals < cheapest_cost)) {
        cheapest = k;
        cheapest_cost = mean_evals;
      }
      if (std::string(s.integrator) == "rk4" && s.dt == 0.01)
        mechanism = mechanism_json(spec, s, fast.outcomes, reference.outcomes);
      std::ostringstream line;
      line << "work-verdict " << spec.name << ": " << fast_setting_label(s) << ": " << wrong << " of " << n
           << " misclassified, " << mean_evals << " field evaluations a sample";
      progress(line.str());
    }
    sj["settings"] = rows;
    sj["cheapest_trustworthy"] = cheapest ? json(fast_setting_label(fast_settings()[*cheapest])) : json(nullptr);
    if (cheapest) sj["cheapest_trustworthy_set"] = setting_set(fast_settings()[*cheapest]);
    sj["mechanism_rk4_dt_0.01"] = mechanism;
    sweeps.push_back(sj);
  }
  study["sweeps"] = sweeps;
  write_json((out / "sweeps" / "work_verdict.json").string(), study);
  return defects;
}

}  // namespace quadbench::studies
