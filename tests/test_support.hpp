// Helpers shared by the test files: moving along the closed-loop flow, running
// the quadbench executable, reading files.
#pragma once

#include "methods/registry.hpp"
#include "model/state.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>
#include <unistd.h>

namespace quadbench::testing {

// One classical RK4 step of the closed loop in the flat embedding, written
// out here (independent of src/integrators) to move along the exact flow by
// ±h for finite differences.
inline State flow_step(const ClosedLoop& loop, double t, const State& x, const Mode& mode, double h) {
  auto f = [&](double tt, const FlatState& y) {
    const State s = unpack(y);
    return flat_derivative(s, loop.evaluate(tt, s, mode).tangent);
  };
  const FlatState y = pack(x);
  const FlatState k1 = f(t, y);
  const FlatState k2 = f(t + h / 2, y + h / 2 * k1);
  const FlatState k3 = f(t + h / 2, y + h / 2 * k2);
  const FlatState k4 = f(t + h, y + h * k3);
  return unpack(FlatState(y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)));
}

// The shipped scenarios' folder, ending in '/'.
inline const std::string kScenarios = std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/";

// A shipped scenario, scenarios/<name>.toml, with `--set`-style overrides.
inline Scenario shipped_scenario(const std::string& name, const std::vector<std::string>& overrides = {}) {
  return load_scenario(kScenarios + name + ".toml", overrides);
}

// A shipped scenario (scenarios/<name>.toml, with `--set`-style overrides)
// run with the integrator it names.
struct ScenarioRun {
  Scenario scenario;
  RunResult result;
};

inline ScenarioRun run_scenario(const std::string& name, const std::vector<std::string>& overrides = {}) {
  ScenarioRun r;
  r.scenario = shipped_scenario(name, overrides);
  const ClosedLoop loop(r.scenario);
  r.result = find_integrator(r.scenario.simulation.integrator).make()->run(loop, RunSettings::from(r.scenario.simulation));
  return r;
}

// Rotors that never clamp on helix or the tuned hybrid before its cut-off:
// the Hummingbird's k_f with arms of 1 m, ten times its k_m and a speed
// range up to 1e5 rad/s.  (The Hummingbird itself clamps rotor 1 for the
// first 0.029 s of helix: T_d,1 = −0.55 N at t = 0, measured.)  Only the
// allocation's round-off then separates the run from the plain plant's.
// `--set` lines, then `more`.
inline std::vector<std::string> unclamped_rotors(std::vector<std::string> more = {}) {
  std::vector<std::string> o = {"vehicle.rotors.arm_length=1.0", "vehicle.rotors.thrust_coefficient=5.57e-6",
                                "vehicle.rotors.torque_coefficient=1.36e-6", "vehicle.rotors.speed_max=1e5"};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

// A shipped scenario run with `integrator` at rtol = atol = `tol` (written
// as in the file: "1e-8").
inline RunResult run_at_tolerance(const std::string& name, const std::string& integrator, const std::string& tol) {
  return run_scenario(name, {"simulation.integrator=\"" + integrator + "\"", "simulation.rtol=" + tol,
                             "simulation.atol=" + tol})
      .result;
}

// The times of a run's state events (the thrust_min / thrust_max clips), in
// the order they were located.
inline std::vector<double> state_event_times(const RunResult& r) {
  std::vector<double> times;
  for (const EventRecord& e : r.events)
    if (e.kind == EventRecord::Kind::state) times.push_back(e.t);
  return times;
}

// gtc_flip's thrust-clip times from CVODE BDF at rtol = atol = 1e-12: what
// the integrators' event location (docs/model.md §12) is compared with.  Empty when
// the reference run did not complete (`reason` then says why).
inline std::vector<double> cvode_thrust_clip_times(std::string* reason = nullptr) {
  const RunResult ref = run_at_tolerance("gtc_flip", "cvode-bdf", "1e-12");
  if (!ref.completed()) {
    if (reason) *reason = ref.reason;
    return {};
  }
  return state_event_times(ref);
}

struct CommandOutput {
  int status = -1;
  std::string text;  // stdout and stderr
};

// Runs a shell command, capturing its output and exit status.
inline CommandOutput run_command(const std::string& command) {
  CommandOutput out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) out.text += buf.data();
  const int rc = ::pclose(pipe);
  out.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

// Runs the quadbench executable with `args`.
inline CommandOutput run_quadbench(const std::string& args) {
  return run_command(std::string(QUADBENCH_BINARY) + " " + args);
}

// A fresh, empty scratch folder <tmp>/quadbench_<prefix>_<name>_<pid>.
inline std::filesystem::path scratch_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("quadbench_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace quadbench::testing
