#include "methods/registry.hpp"
#include "support.hpp"

#include "analysis/metrics.hpp"
#include "io/version.hpp"
#include "sundials/version.hpp"
#include "peers/peer.hpp"
#include "scenario/loader.hpp"

#include <Eigen/Core>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <tuple>
#include <stdexcept>
#include <thread>

#ifndef QUADBENCH_CXX_COMPILER
#define QUADBENCH_CXX_COMPILER "unknown"
#endif
#ifndef QUADBENCH_CXX_FLAGS
#define QUADBENCH_CXX_FLAGS "unknown"
#endif
#ifndef QUADBENCH_BUILD_TYPE
#define QUADBENCH_BUILD_TYPE "unknown"
#endif

namespace quadbench::bench {

std::string scenario_path(const std::string& name) {
  return std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/" + name + ".toml";
}

Scenario load(const std::string& name) { return load_scenario(scenario_path(name)); }

const Problem& problem(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Problem>> cache;
  auto& slot = cache[name];
  if (!slot) {
    auto p = std::make_unique<Problem>();
    p->scenario = load(name);
    p->loop = std::make_unique<ClosedLoop>(p->scenario);
    const RunResult r = find_integrator("rk4").make()->run(*p->loop, RunSettings::from(p->scenario.simulation));
    const double t_half = 0.5 * p->scenario.simulation.t_final;
    const Sample* best = &r.samples.front();
    for (const Sample& s : r.samples)
      if (std::abs(s.t - t_half) < std::abs(best->t - t_half)) best = &s;
    p->t_mid = best->t;
    p->x_mid = best->x;
    p->mode_mid = best->mode;
    slot = std::move(p);
  }
  return *slot;
}

const ReferenceInfo& reference(const std::string& name, const ReferenceSpec& spec) {
  using Key = std::tuple<std::string, std::string, double, std::string, double>;
  static std::map<Key, std::unique_ptr<ReferenceInfo>> cache;
  auto& slot = cache[{name, spec.integrator, spec.tol, spec.cross_check_integrator, spec.cross_check_dt}];
  if (!slot) {
    const Problem& p = problem(name);
    slot = std::make_unique<ReferenceInfo>(
        compute_reference(*p.loop, settings_for(p.scenario, false, spec.tol), spec));
    if (!slot->available) throw std::runtime_error("reference for " + name + ": " + slot->reason);
  }
  return *slot;
}

std::vector<Method> quadbench_methods() {
  std::vector<Method> out;
  for (const IntegratorInfo& info : integrator_registry()) {
    std::shared_ptr<Integrator> integrator = info.make();
    out.push_back({info.name, "quadbench", true, info.fixed_step,
                   [integrator](const ClosedLoop& loop, const RunSettings& s) { return integrator->run(loop, s); }});
  }
  return out;
}

std::vector<Method> peer_methods() {
  std::vector<Method> out;
  for (const peers::PeerInfo& p : peers::peer_registry()) out.push_back({p.name, p.library, false, p.fixed_step, p.run});
  return out;
}

RunSettings settings_for(const Scenario& scenario, bool fixed_step, double value) {
  RunSettings s = RunSettings::from(scenario.simulation);
  s.events = EventHandling::located;
  s.project = false;
  s.max_steps = 100'000'000;
  s.max_wall_seconds = 120.0;
  // Timed runs record the state on the grid, as a peer's user would; the
  // derived columns (one output evaluation per row) are the same for every
  // method and would only blur the ratios.
  s.derived_columns = false;
  if (fixed_step) {
    s.dt = value;
  } else {
    s.rtol = value;
    s.atol = value;
  }
  return s;
}

double err_pos_max(const RunResult& run, const RunResult& ref) {
  if (!run.completed()) return std::numeric_limits<double>::infinity();
  const ErrorMetrics m = compare_to_reference(run.samples, ref.samples);
  if (!m.finite || m.common_rows < static_cast<long>(ref.samples.size() / 2))
    return std::numeric_limits<double>::infinity();
  return m.pos_max;
}

nlohmann::ordered_json machine_json() {
  nlohmann::ordered_json m;
  std::string cpu = "unknown";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) cpu = line.substr(line.find_first_not_of(" \t", colon + 1));
      break;
    }
  }
  m["cpu"] = cpu;
  m["cores"] = std::thread::hardware_concurrency();
  m["compiler"] = QUADBENCH_CXX_COMPILER;
  m["cxx_flags"] = QUADBENCH_CXX_FLAGS;
  m["build_type"] = QUADBENCH_BUILD_TYPE;
#ifdef NDEBUG
  m["ndebug"] = true;
#else
  m["ndebug"] = false;
#endif
  m["quadbench"] = build_version();
  m["sundials"] = sundials_version();
  m["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
               std::to_string(EIGEN_MINOR_VERSION);
  m["boost"] = peers::boost_version();
  m["gsl"] = peers::gsl_version();
  return m;
}

StepProbe::StepProbe(const Problem& p, const std::string& integrator)
    : kernel(make_step_kernel(integrator)),
      mode(p.mode_mid),
      field(*p.loop, mode, false, counters),
      t(p.t_mid),
      h(p.scenario.simulation.dt),
      x(p.x_mid),
      e0(field.evaluate(t, x)) {
  std::string reason;
  take(reason);  // the step a run took before this one (a failure shows again in the timed steps)
  counters = Counters{};
  whole_before_steps = field.whole_evaluations();
}

const std::vector<std::string>& field_scenarios() {
  static const std::vector<std::string> names = {"helix", "hybrid_flip", "attitude_step", "gtc_flip"};
  return names;
}

const std::vector<std::string>& run_scenarios() {
  static const std::vector<std::string> names = {"helix", "hybrid_flip"};
  return names;
}

std::vector<std::string> fixed_step_names() {
  std::vector<std::string> out;
  for (const IntegratorInfo& info : integrator_registry())
    if (info.fixed_step) out.push_back(info.name);
  return out;
}

}  // namespace quadbench::bench
