#include "methods/registry.hpp"
#include "sweep/runner.hpp"

#include "analysis/summary.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "sim/trajectory_csv.hpp"
#include "integrators/integrator.hpp"
#include "scenario/loader.hpp"
#include "scenario/scenario_template.hpp"
#include "scenario/schema.hpp"
#include "sim/closed_loop.hpp"
#include "sim/interrupt.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <thread>

namespace quadbench::sweep {

unsigned default_threads() { return std::max(1u, std::thread::hardware_concurrency()); }

namespace {

using Clock = std::chrono::steady_clock;

struct SingleRun {
  SampleMetrics metrics;
  double heading_threshold = std::numeric_limits<double>::quiet_NaN();
  double seconds = 0.0;
};

// One run of the sample: exactly what `quadbench run BASE --set <fixed…>
// --set <sample…> --set <extra…>` does (the base text through the loader
// with the overrides in that order).
SingleRun run_once(const SweepSpec& spec, const SampleDraw& draw, const std::vector<std::string>& extra,
                   std::string* trajectory) {
  const auto start = Clock::now();
  SingleRun out;
  std::vector<std::string> sets = spec.fixed_set;
  sets.insert(sets.end(), draw.set.begin(), draw.set.end());
  sets.insert(sets.end(), extra.begin(), extra.end());
  Scenario scenario;
  try {
    scenario = spec.scenario_template ? spec.scenario_template->with(sets)
                                      : parse_scenario(spec.scenario_text, spec.scenario_path, sets);
  } catch (const ConfigError& e) {
    out.metrics.status = "invalid";
    out.metrics.reason = e.what();
    return out;
  }
  try {
    const ClosedLoop loop(scenario);
    for (const StateEventInfo& e : loop.state_events())
      if (e.kind == StateEventInfo::Kind::heading_singular) out.heading_threshold = scenario.controller.heading_margin;
    const IntegratorInfo& info = find_integrator(scenario.simulation.integrator);
    RunSettings settings = RunSettings::from(scenario.simulation);
    MetricsSink sink(spec.success, scenario.model == Model::full);
    // Streaming (docs/model.md §14): the driver hands rows to the sink and
    // stores none.  A kept trajectory needs the rows, so that run has no sink.
    if (!trajectory) settings.sink = &sink;
    const RunResult result = info.make()->run(loop, settings);
    // Drivers that ignore settings.sink keep the rows in result.samples;
    // feeding them here gives the same metrics either way.
    if (!result.samples.empty())
      for (const Sample& s : result.samples) sink.write(s);
    out.metrics = sink.finish(result);
    if (trajectory) *trajectory = trajectory_csv(result.samples);
  } catch (const std::exception& e) {
    out.metrics = SampleMetrics{};
    out.metrics.status = "error";
    out.metrics.reason = e.what();
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

// v within a factor m of the positive threshold c.
bool within_factor(double v, double c, double m) { return v >= c / m && v <= c * m; }

// The failure kind of a certified failure, from the run that gave it.
const char* failure_kind_of(const SampleMetrics& m) {
  if (m.status == "invalid") return "invalid";
  if (m.status == "error") return "error";
  // A terminal state event is a singular point the law declares fatal
  // (StateEventInfo::terminal: heading_singular under "fail").
  if (m.cause == FailureCause::terminal_event) return "singular";
  if (m.cause == FailureCause::budget) return "budget";
  return "controller";
}

}  // namespace

bool audit_draws(const SweepSpec& spec, std::uint64_t index) {
  return spec.certify.audit > 0.0 && SampleStream(spec.seed, index).uniform(kAuditDraw) < spec.certify.audit;
}

RecheckReason recheck_reason(const SweepSpec& spec, const SampleMetrics& fast, std::uint64_t index,
                             double heading_threshold) {
  const Certification& c = spec.certify;
  if (!c.enabled || fast.status == "invalid") return RecheckReason::none;
  if (!fast.success) return RecheckReason::failure;
  if (c.recheck == Recheck::all) return RecheckReason::all;
  if (c.recheck == Recheck::borderline) {
    const SuccessCriteria& s = spec.success;
    const double m = c.margin;
    const double deg = 180.0 / std::numbers::pi;
    bool near = false;
    if (s.position_error) near |= within_factor(fast.final_pos_err, *s.position_error, m);
    if (s.attitude_error_deg) near |= within_factor(fast.final_att_err * deg, *s.attitude_error_deg, m);
    if (s.settle_by) near |= within_factor(fast.settle_time, *s.settle_by, m);
    if (s.min_altitude) near |= std::abs(fast.min_altitude - *s.min_altitude) <= (m - 1.0) * std::abs(*s.min_altitude);
    // A declared singular event's margin passed close to its threshold: a
    // coarse step can step over the crossing unnoticed.
    if (std::isfinite(heading_threshold)) near |= fast.min_heading_margin < m * heading_threshold;
    if (near) return RecheckReason::borderline;
  }
  return audit_draws(spec, index) ? RecheckReason::audit : RecheckReason::none;
}

SampleOutcome run_sample(const SweepSpec& spec, std::uint64_t index, std::string* trajectory) {
  SampleOutcome o;
  o.draw = draw_sample(spec, index);
  const SingleRun fast = run_once(spec, o.draw, {}, trajectory);
  o.metrics = fast.metrics;
  Certificate& cert = o.cert;
  cert.fast_success = fast.metrics.success;
  cert.fast_field_evals = fast.metrics.field_evals;
  cert.fast_seconds = fast.seconds;
  const RecheckReason why = recheck_reason(spec, fast.metrics, index, fast.heading_threshold);
  if (why != RecheckReason::none) {
    const SingleRun verified = run_once(spec, o.draw, spec.certify.verifier_set(), nullptr);
    cert.checked = true;
    cert.audited = why == RecheckReason::audit;
    cert.borderline = why == RecheckReason::borderline;
    cert.verifier_field_evals = verified.metrics.field_evals;
    cert.verifier_seconds = verified.seconds;
    cert.verdict_changed = verified.metrics.success != fast.metrics.success;
    o.metrics = verified.metrics;
    o.metrics.field_evals = fast.metrics.field_evals;
  }
  if (o.metrics.success)
    cert.failure_kind = cert.fast_success ? "" : "numerical";
  else if (cert.checked || o.metrics.status == "invalid" || o.metrics.status == "error")
    cert.failure_kind = failure_kind_of(o.metrics);
  else
    cert.failure_kind = "unchecked";  // certification off: the fast run's failure, not verified
  return o;
}

std::vector<SampleOutcome> run_samples(const SweepSpec& spec, const std::vector<std::uint64_t>& indices,
                                       const PoolOptions& options) {
  const std::size_t n = indices.size();
  std::vector<SampleOutcome> out(n);
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex mutex;
  std::condition_variable finished;
  std::exception_ptr failure;
  auto worker = [&] {
    std::string trajectory;
    while (true) {
      // SIGINT/SIGTERM: the sample in progress stops at its next step; no
      // new one starts (the caller sees interrupt_requested()).
      if (interrupt_requested()) break;
      const std::size_t j = next.fetch_add(1, std::memory_order_relaxed);
      if (j >= n) break;
      try {
        const std::uint64_t index = indices[j];
        const bool keep = index < options.keep_trajectories;
        out[j] = run_sample(spec, index, keep ? &trajectory : nullptr);
        if (keep) {
          const auto path = std::filesystem::path(options.out_dir) / "trajectories" /
                            ("sample_" + std::to_string(index) + ".csv");
          atomic_write(path.string(), trajectory);
        }
      } catch (...) {
        // run_sample catches every run failure; what is left (no memory, a
        // trajectory that cannot be written) ends the sweep.
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        next.store(n);
      }
      if (done.fetch_add(1) + 1 == n) {
        std::lock_guard lock(mutex);
        finished.notify_all();
      }
    }
  };
  const unsigned threads = std::max(1u, std::min<unsigned>(options.threads, static_cast<unsigned>(std::max<std::size_t>(n, 1))));
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  {
    // Progress every 2 s: done/total, rate, estimate (issue 12).
    std::unique_lock lock(mutex);
    while (!finished.wait_for(lock, std::chrono::seconds(2),
                              [&] { return done.load() >= n || failure || interrupt_requested(); })) {
      if (!options.progress) continue;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::size_t d = done.load();
      const double rate = d / std::max(elapsed, 1e-9);
      std::fprintf(stderr, "%s%zu/%zu samples, %.0f/s, ~%.0f s left\n", options.progress_label.c_str(), d, n, rate,
                   rate > 0 ? static_cast<double>(n - d) / rate : 0.0);
    }
  }
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

// ---------------------------------------------------------------- files --

namespace {

// Successes and Wilson interval of a group of samples.
nlohmann::ordered_json rate_json(std::uint64_t k, std::uint64_t n) {
  const Interval w = wilson95(k, n);
  nlohmann::ordered_json j;
  j["samples"] = n;
  j["successes"] = k;
  j["rate"] = n ? nlohmann::ordered_json(static_cast<double>(k) / static_cast<double>(n)) : nlohmann::ordered_json(nullptr);
  j["wilson95"] = {w.low, w.high};
  return j;
}

constexpr double kQuantiles[] = {0.05, 0.25, 0.5, 0.75, 0.95};
constexpr const char* kQuantileNames[] = {"p05", "p25", "p50", "p75", "p95"};

nlohmann::ordered_json quantiles_json(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  std::sort(v.begin(), v.end());
  nlohmann::ordered_json j;
  j["count"] = v.size();
  if (v.empty()) return j;
  j["min"] = v.front();
  for (std::size_t i = 0; i < std::size(kQuantiles); ++i) j[kQuantileNames[i]] = quantile(v, kQuantiles[i]);
  j["max"] = v.back();
  return j;
}

// The statistics of one group of samples (all, a grid cell, a bin).
nlohmann::ordered_json group_json(const std::vector<const SampleOutcome*>& group) {
  std::uint64_t k = 0;
  std::vector<double> settle, rotation, att, pos, evals, switches;
  std::map<std::string, std::uint64_t> statuses;
  for (const SampleOutcome* o : group) {
    const SampleMetrics& m = o->metrics;
    ++statuses[m.status];
    if (m.success) {
      ++k;
      settle.push_back(m.settle_time);
    }
    if (m.status == "completed") {
      rotation.push_back(m.rotation_traversed);
      att.push_back(m.final_att_err);
      pos.push_back(m.final_pos_err);
      evals.push_back(static_cast<double>(m.field_evals));
      switches.push_back(static_cast<double>(m.sign_switches));
    }
  }
  nlohmann::ordered_json j = rate_json(k, group.size());
  j["status"] = statuses;
  j["quantiles"] = {{"settle_time_of_successes", quantiles_json(settle)},
                    {"final_pos_err", quantiles_json(pos)},
                    {"final_att_err", quantiles_json(att)},
                    {"rotation_traversed", quantiles_json(rotation)},
                    {"field_evals", quantiles_json(evals)},
                    {"sign_switches", quantiles_json(switches)}};
  return j;
}

nlohmann::ordered_json bins_json(const SweepSpec& spec, const std::vector<const SampleOutcome*>& group) {
  const auto cols = varied_columns(spec);
  const std::size_t c = static_cast<std::size_t>(std::find(cols.begin(), cols.end(), spec.bins->column) - cols.begin());
  const auto& edges = spec.bins->edges;
  std::vector<std::vector<const SampleOutcome*>> bins(edges.size() - 1);
  for (const SampleOutcome* o : group) {
    const std::string& s = o->draw.shown.at(c);
    double x = 0.0;
    if (std::from_chars(s.data(), s.data() + s.size(), x).ec != std::errc()) continue;
    // [e_k, e_k+1), the last bin closed on the right.
    for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
      if (x >= edges[b] && (x < edges[b + 1] || (b + 2 == edges.size() && x == edges[b + 1]))) {
        bins[b].push_back(o);
        break;
      }
    }
  }
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (std::size_t b = 0; b < bins.size(); ++b) {
    nlohmann::ordered_json j;
    j["from"] = edges[b];
    j["to"] = edges[b + 1];
    const nlohmann::ordered_json g = group_json(bins[b]);
    for (auto& [k, v] : g.items()) j[k] = v;
    out.push_back(j);
  }
  return out;
}

// The names as sweep files write them: the sweep schema's choices, listed
// in the order of the enums (tests/sweep/test_sweep.cpp).
std::string distribution_name(Distribution d) {
  return std::string(schema::sweep_key("vary.distribution").choices.at(static_cast<std::size_t>(d)));
}

// sweep.json's certification block (docs/model.md §14.1).  Everything but
// verifier_wall_share is a function of the samples' verdicts, so the same
// bytes at any parallelism; the share is a wall field, like throughput.
nlohmann::ordered_json certification_json(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes) {
  const Certification& c = spec.certify;
  nlohmann::ordered_json j;
  j["enabled"] = c.enabled;
  j["verifier"] = {{"integrator", c.integrator}, {"rtol", c.rtol}, {"atol", c.atol}};
  j["recheck"] = std::string(schema::sweep_key("certify.recheck").choices.at(static_cast<std::size_t>(c.recheck)));
  j["margin"] = c.margin;
  j["audit"] = c.audit;
  std::uint64_t checked = 0, failures = 0, borderline = 0, audited = 0, all = 0, audit_changed = 0;
  std::uint64_t false_failures = 0, false_successes = 0;
  std::map<std::string, std::uint64_t> kinds, changed_by_kind;
  double fast_s = 0.0, verifier_s = 0.0;
  long fast_evals = 0, verifier_evals = 0;
  for (const SampleOutcome& o : outcomes) {
    const Certificate& k = o.cert;
    fast_s += k.fast_seconds;
    verifier_s += k.verifier_seconds;
    fast_evals += k.fast_field_evals;
    verifier_evals += k.verifier_field_evals;
    if (!k.failure_kind.empty()) ++kinds[k.failure_kind];
    if (!k.checked) continue;
    ++checked;
    if (!k.fast_success) ++failures;
    else if (k.borderline) ++borderline;
    else if (k.audited) ++audited;
    else ++all;
    if (k.audited && k.verdict_changed) ++audit_changed;
    if (k.verdict_changed) {
      ++changed_by_kind[k.failure_kind];
      if (k.fast_success) ++false_successes;
      else ++false_failures;
    }
  }
  j["checked"] = checked;
  j["rechecked"] = {{"failures", failures}, {"borderline", borderline}, {"all", all}};
  j["audited"] = audited;
  j["verdict_changes"] = {{"total", false_failures + false_successes},
                          {"fast_failure_to_success", false_failures},
                          {"fast_success_to_failure", false_successes},
                          {"by_kind", changed_by_kind}};
  j["failure_kinds"] = kinds;
  const Interval w = wilson95(audit_changed, audited);
  j["audit_false_successes"] = audit_changed;
  j["audit_false_success_rate_upper95"] = audited ? nlohmann::ordered_json(w.high) : nlohmann::ordered_json(nullptr);
  j["field_evals"] = {{"fast", fast_evals}, {"verifier", verifier_evals}};
  j["verifier_wall_share"] = fast_s + verifier_s > 0.0 ? verifier_s / (fast_s + verifier_s) : 0.0;
  return j;
}

}  // namespace

std::string sweep_csv(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes) {
  std::string out = "index";
  for (const auto& c : varied_columns(spec)) {
    out += ',';
    append_csv_field(out, c);
  }
  out += ",set";
  for (auto c : kMetricColumns) {
    out += ',';
    out += c;
  }
  out += '\n';
  for (const SampleOutcome& o : outcomes) {
    out += std::to_string(o.draw.index);
    for (const auto& s : o.draw.shown) {
      out += ',';
      append_csv_field(out, s);
    }
    out += ',';
    append_csv_field(out, join_set(o.draw.set));
    const SampleMetrics& m = o.metrics;
    // In kMetricColumns order.
    out += ',' + m.status + ',' + (m.success ? "1" : "0");
    for (double v : {m.final_pos_err, m.final_att_err, m.max_att_err, m.settle_time, m.min_altitude,
                     m.rotation_traversed}) {
      out += ',';
      out += format_number(v);
    }
    out += ',' + std::to_string(m.field_evals) + ',';
    append_csv_field(out, m.reason);
    const Certificate& c = o.cert;
    out += std::string(",") + (c.fast_success ? "1" : "0") + ',' + (c.checked ? "1" : "0") + ',' +
           (c.verdict_changed ? "1" : "0") + ',' + c.failure_kind + ',' + std::to_string(c.verifier_field_evals);
    for (double v : {m.peak_omega, m.peak_omega_desired, m.min_heading_margin}) {
      out += ',';
      out += format_number(v);
    }
    out += ',' + std::to_string(m.sign_switches);
    out += '\n';
  }
  return out;
}

nlohmann::ordered_json sweep_json(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes,
                                  const Throughput& throughput) {
  nlohmann::ordered_json j;
  j["sweep"] = spec.name;
  j["description"] = spec.description;
  j["sweep_file"] = spec.file;
  j["scenario_file"] = spec.scenario_path;
  j["seed"] = spec.seed;
  j["samples"] = spec.samples;
  j["fixed_set"] = spec.fixed_set;
  nlohmann::ordered_json vary = nlohmann::ordered_json::array();
  for (const VaryEntry& e : spec.vary) {
    nlohmann::ordered_json v;
    v["key"] = e.key;
    v["distribution"] = distribution_name(e.distribution);
    v["columns"] = entry_columns(e);
    if (e.distribution == Distribution::uniform) v["low"] = e.low, v["high"] = e.high;
    if (e.distribution == Distribution::normal) v["mean"] = e.mean, v["sd"] = e.sd;
    if (e.distribution == Distribution::relative_normal) v["sd"] = e.sd;
    if (e.is_grid()) v["values"] = e.grid_shown;
    if (e.is_relative()) v["relative"] = true;
    vary.push_back(v);
  }
  j["vary"] = vary;
  nlohmann::ordered_json success;
  if (spec.success.position_error) success["position_error"] = *spec.success.position_error;
  if (spec.success.attitude_error_deg) success["attitude_error_deg"] = *spec.success.attitude_error_deg;
  if (spec.success.settle_by) success["settle_by"] = *spec.success.settle_by;
  if (spec.success.min_altitude) success["min_altitude"] = *spec.success.min_altitude;
  j["success_criteria"] = success;

  std::vector<const SampleOutcome*> all;
  all.reserve(outcomes.size());
  for (const auto& o : outcomes) all.push_back(&o);
  j["overall"] = group_json(all);
  if (spec.bins) j["overall"]["bins"] = bins_json(spec, all);

  const std::uint64_t ncells = spec.grid_cells();
  if (ncells > 1 || std::any_of(spec.vary.begin(), spec.vary.end(), [](const VaryEntry& e) { return e.is_grid(); })) {
    std::vector<std::vector<const SampleOutcome*>> cells(ncells);
    for (const auto& o : outcomes) cells.at(o.draw.cell).push_back(&o);
    nlohmann::ordered_json cj = nlohmann::ordered_json::array();
    for (std::uint64_t c = 0; c < ncells; ++c) {
      nlohmann::ordered_json cell;
      nlohmann::ordered_json values;
      const auto idx = cell_indices(spec, c);
      std::size_t g = 0;
      for (const VaryEntry& e : spec.vary)
        if (e.is_grid()) values[entry_columns(e)[0]] = e.grid_shown[idx[g++]];
      cell["cell"] = c;
      cell["values"] = values;
      const nlohmann::ordered_json stats = group_json(cells[c]);
      for (auto& [k, v] : stats.items()) cell[k] = v;
      if (spec.bins) cell["bins"] = bins_json(spec, cells[c]);
      cj.push_back(cell);
    }
    j["cells"] = cj;
  }

  nlohmann::ordered_json t;
  t["wall_seconds"] = throughput.wall_seconds;
  t["threads_per_rank"] = throughput.threads;
  t["ranks"] = throughput.ranks;
  const double rate = static_cast<double>(outcomes.size()) / std::max(throughput.wall_seconds, 1e-12);
  t["samples_per_second"] = rate;
  t["samples_per_minute"] = 60.0 * rate;
  t["simulated_seconds_per_sample"] = spec.base.simulation.t_final;
  j["throughput"] = t;
  j["certification"] = certification_json(spec, outcomes);
  j["versions"] = run_versions_json();
  return j;
}

void write_sweep(const SweepSpec& spec, const std::vector<SampleOutcome>& outcomes, const Throughput& throughput,
                 const std::string& out_dir) {
  const std::filesystem::path dir(out_dir);
  atomic_write((dir / "sweep.csv").string(), sweep_csv(spec, outcomes));
  write_json((dir / "sweep.json").string(), sweep_json(spec, outcomes, throughput));
}

// -------------------------------------------------------- serialisation --

namespace {

template <class T>
void put_raw(std::string& out, const T& v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}
void put_str(std::string& out, const std::string& s) {
  put_raw<std::uint64_t>(out, s.size());
  out += s;
}
void put_strs(std::string& out, const std::vector<std::string>& v) {
  put_raw<std::uint64_t>(out, v.size());
  for (const auto& s : v) put_str(out, s);
}

template <class T>
T get_raw(const std::string& in, std::size_t& pos) {
  if (pos + sizeof(T) > in.size()) throw std::runtime_error("sweep: truncated outcome record");
  T v;
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}
std::string get_str(const std::string& in, std::size_t& pos) {
  const auto n = get_raw<std::uint64_t>(in, pos);
  if (n > in.size() - pos) throw std::runtime_error("sweep: truncated outcome record");
  std::string s = in.substr(pos, n);
  pos += n;
  return s;
}
std::vector<std::string> get_strs(const std::string& in, std::size_t& pos) {
  const auto n = get_raw<std::uint64_t>(in, pos);
  std::vector<std::string> v;
  for (std::uint64_t i = 0; i < n; ++i) v.push_back(get_str(in, pos));
  return v;
}

}  // namespace

void serialize(const SampleOutcome& o, std::string& out) {
  put_raw(out, o.draw.index);
  put_raw(out, o.draw.cell);
  put_strs(out, o.draw.set);
  put_strs(out, o.draw.shown);
  const SampleMetrics& m = o.metrics;
  put_str(out, m.status);
  put_raw<std::uint8_t>(out, m.success ? 1 : 0);
  for (double v : {m.final_pos_err, m.final_att_err, m.max_att_err, m.settle_time, m.min_altitude,
                   m.rotation_traversed})
    put_raw(out, v);
  put_raw<std::int64_t>(out, m.field_evals);
  put_str(out, m.reason);
  for (double v : {m.peak_omega, m.peak_omega_desired, m.min_heading_margin}) put_raw(out, v);
  put_raw<std::int64_t>(out, m.sign_switches);
  put_raw<std::uint8_t>(out, static_cast<std::uint8_t>(m.cause));
  put_str(out, m.terminal_event);
  const Certificate& c = o.cert;
  put_raw<std::uint8_t>(out, static_cast<std::uint8_t>((c.fast_success ? 1 : 0) | (c.checked ? 2 : 0) |
                                                       (c.audited ? 4 : 0) | (c.borderline ? 8 : 0) |
                                                       (c.verdict_changed ? 16 : 0)));
  put_str(out, c.failure_kind);
  put_raw<std::int64_t>(out, c.fast_field_evals);
  put_raw<std::int64_t>(out, c.verifier_field_evals);
  put_raw(out, c.fast_seconds);
  put_raw(out, c.verifier_seconds);
}

SampleOutcome deserialize(const std::string& in, std::size_t& pos) {
  SampleOutcome o;
  o.draw.index = get_raw<std::uint64_t>(in, pos);
  o.draw.cell = get_raw<std::uint64_t>(in, pos);
  o.draw.set = get_strs(in, pos);
  o.draw.shown = get_strs(in, pos);
  SampleMetrics& m = o.metrics;
  m.status = get_str(in, pos);
  m.success = get_raw<std::uint8_t>(in, pos) != 0;
  for (double* v : {&m.final_pos_err, &m.final_att_err, &m.max_att_err, &m.settle_time, &m.min_altitude,
                    &m.rotation_traversed})
    *v = get_raw<double>(in, pos);
  m.field_evals = static_cast<long>(get_raw<std::int64_t>(in, pos));
  m.reason = get_str(in, pos);
  for (double* v : {&m.peak_omega, &m.peak_omega_desired, &m.min_heading_margin}) *v = get_raw<double>(in, pos);
  m.sign_switches = static_cast<long>(get_raw<std::int64_t>(in, pos));
  m.cause = static_cast<FailureCause>(get_raw<std::uint8_t>(in, pos));
  m.terminal_event = get_str(in, pos);
  Certificate& c = o.cert;
  const auto flags = get_raw<std::uint8_t>(in, pos);
  c.fast_success = flags & 1;
  c.checked = flags & 2;
  c.audited = flags & 4;
  c.borderline = flags & 8;
  c.verdict_changed = flags & 16;
  c.failure_kind = get_str(in, pos);
  c.fast_field_evals = static_cast<long>(get_raw<std::int64_t>(in, pos));
  c.verifier_field_evals = static_cast<long>(get_raw<std::int64_t>(in, pos));
  c.fast_seconds = get_raw<double>(in, pos);
  c.verifier_seconds = get_raw<double>(in, pos);
  return o;
}

}  // namespace quadbench::sweep
