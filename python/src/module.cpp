// quadbench._core: the Python module's C++ half (docs/python.md).  It only
// calls the core library — the loader, the registry's integrators, the one
// driver, summary_json, the sweep runner — and hands the results to
// python/quadbench/ as numpy arrays over C++ buffers and JSON text; no
// physics lives here.
//
// Runs release the GIL and integrate on a worker std::thread while the
// calling thread waits, checking PyErr_CheckSignals every 50 ms: Ctrl-C sets
// the core's interrupt flag (sim/interrupt.hpp), the run stops at its next
// step, the worker is joined and KeyboardInterrupt is raised.
#include "analysis/catalogue.hpp"
#include "analysis/lyapunov.hpp"
#include "analysis/summary.hpp"
#include "integrators/integrator.hpp"
#include "io/json.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "scenario/schema.hpp"
#include "sim/closed_loop.hpp"
#include "sim/interrupt.hpp"
#include "sim/run.hpp"
#include "sim/trajectory_columns.hpp"
#include "sweep/runner.hpp"

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace quadbench;

namespace {

const fs::path kSourceScenarios = fs::path(QUADBENCH_SOURCE_DIR) / "scenarios";

// A ConfigError on its way to Python (quadbench.ScenarioError).
struct ScenarioFailure {
  std::string message, file, key, problem;
  int line = 0, column = 0;
};

ScenarioFailure from_config_error(const ConfigError& e) {
  return {e.what(), e.file(), e.key(), e.problem(), e.line(), e.column()};
}

// Runs `work` on a worker thread with the GIL released; the calling thread
// checks for Python signals every 50 ms and, when one raised (Ctrl-C:
// KeyboardInterrupt), sets the core's interrupt flag so that the work stops
// at its next step, joins the worker and rethrows the Python exception.
// `tick` (optional) is called with the GIL held at every check.
void run_interruptibly(const std::function<void()>& work, const std::function<void()>& tick = {}) {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::exception_ptr error;
  bool python_error = false;
  {
    py::gil_scoped_release nogil;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      done = true;
      cv.notify_all();
    });
    std::unique_lock<std::mutex> lock(m);
    while (!done) {
      cv.wait_for(lock, std::chrono::milliseconds(50));
      if (done || python_error) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          python_error = true;
        } else if (tick) {
          try {
            tick();
          } catch (py::error_already_set& e) {
            e.restore();
            python_error = true;
          }
        }
      }
      if (python_error) request_interrupt(SIGINT);
      lock.lock();
    }
    lock.unlock();
    worker.join();
  }
  if (python_error) {
    clear_interrupt();
    throw py::error_already_set();
  }
  if (error) std::rethrow_exception(error);
}

// Receives a run's rows into one column-major buffer of doubles (column c
// of row i at data[c * capacity + i]), handed to numpy without a copy.
class ColumnSink final : public SampleSink {
 public:
  explicit ColumnSink(std::size_t capacity) { reserve(std::max<std::size_t>(capacity, 16)); }
  ~ColumnSink() override { std::free(data_); }
  ColumnSink(const ColumnSink&) = delete;
  ColumnSink& operator=(const ColumnSink&) = delete;

  void write(const Sample& row) override {
    if (rows_ == capacity_) reserve(2 * capacity_);
    double values[kTrajectoryColumnCount];
    trajectory_values(row, signs_.next(row), values);
    for (std::size_t c = 0; c < kTrajectoryColumnCount; ++c) data_[c * capacity_ + rows_] = values[c];
    last_ = row;
    ++rows_;
  }

  std::size_t rows() const { return rows_; }
  const Sample* last() const { return rows_ > 0 ? &last_ : nullptr; }

  // A (columns, rows) float64 array owning the buffer.
  py::array release() {
    double* data = data_;
    data_ = nullptr;
    py::capsule owner(data, [](void* p) { std::free(p); });
    const auto itemsize = static_cast<py::ssize_t>(sizeof(double));
    return py::array_t<double>({static_cast<py::ssize_t>(kTrajectoryColumnCount), static_cast<py::ssize_t>(rows_)},
                               {static_cast<py::ssize_t>(capacity_) * itemsize, itemsize}, data, owner);
  }

 private:
  void reserve(std::size_t capacity) {
    auto* next = static_cast<double*>(std::malloc(capacity * kTrajectoryColumnCount * sizeof(double)));
    if (next == nullptr) throw std::bad_alloc();
    if (data_ != nullptr) {
      for (std::size_t c = 0; c < kTrajectoryColumnCount; ++c)
        std::memcpy(next + c * capacity, data_ + c * capacity_, rows_ * sizeof(double));
      std::free(data_);
    }
    data_ = next;
    capacity_ = capacity;
  }

  double* data_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t rows_ = 0;
  ContinuousSigns signs_;
  Sample last_;
};

Scenario load(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
              const std::vector<std::string>& overrides) {
  try {
    return text ? parse_scenario(*text, source_name, overrides) : load_scenario(path, overrides);
  } catch (const ConfigError& e) {
    throw from_config_error(e);
  }
}

// The loader, the registry's integrator and the driver, as `quadbench run`
// (src/app/cmd_run.cpp) does them, the integration with the GIL released;
// `after` (optional) runs on
// the same thread right after the integration, with the loop and the result.
// `make_sink` (optional) gives the rows' sink once the scenario is loaded;
// without one the rows are kept in the result.
struct Simulated {
  Scenario scenario;
  RunResult result;
};
using SinkFactory = std::function<SampleSink*(const Scenario&)>;
Simulated simulate(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
                   const std::vector<std::string>& overrides, const SinkFactory& make_sink,
                   const std::function<void(const ClosedLoop&, const RunResult&)>& after = {}) {
  Simulated out;
  {
    py::gil_scoped_release nogil;
    out.scenario = load(path, text, source_name, overrides);
  }
  const Scenario& scenario = out.scenario;
  const IntegratorInfo* info = nullptr;
  try {
    info = &find_integrator(scenario.simulation.integrator);
  } catch (const std::invalid_argument& e) {
    throw ScenarioFailure{e.what(), scenario.source_path, "simulation.integrator", e.what(), 0, 0};
  }
  const ClosedLoop loop(scenario);
  RunSettings settings = RunSettings::from(scenario.simulation);
  settings.sink = make_sink ? make_sink(scenario) : nullptr;
  std::optional<ScenarioFailure> refused;
  run_interruptibly([&] {
    try {
      out.result = info->make()->run(loop, settings);
      if (after) after(loop, out.result);
    } catch (const std::invalid_argument& e) {
      refused = ScenarioFailure{scenario.source_path + ": " + e.what(), scenario.source_path, "", e.what(), 0, 0};
    }
  });
  if (refused) throw *refused;
  return out;
}

// One run, with the rows in memory (a ColumnSink over one buffer, sized by
// the scenario's output grid, which is known once the scenario is loaded).
py::dict run(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
             const std::vector<std::string>& overrides) {
  std::optional<ColumnSink> sink;
  SinkFactory make_sink = [&](const Scenario& scenario) -> SampleSink* {
    const RunSettings grid = RunSettings::from(scenario.simulation);
    sink.emplace(static_cast<std::size_t>(OutputGrid(grid.t0, grid.t_final, grid.output_step).size()) + 16);
    return &*sink;
  };
  const Simulated s = simulate(path, text, source_name, overrides, make_sink);
  const RunResult& result = s.result;
  py::list events;
  for (const EventRecord& e : result.events)
    events.append(py::make_tuple(e.name, e.t, e.kind == EventRecord::Kind::time ? "time" : "state", e.direction));
  py::dict out;
  out["summary"] = json_text(summary_json(s.scenario, result, sink->last(), sink->rows()));
  out["events"] = events;
  out["status"] = status_name(result.status);
  out["reason"] = result.reason;
  out["data"] = sink->release();
  out["name"] = s.scenario.name;
  out["integrator"] = result.integrator;
  return out;
}

// `quadbench lyapunov` (src/app/cmd_lyapunov.cpp) in memory: the run with
// its rows kept, then the analysis; returns the texts of lyapunov.csv and
// lyapunov.json, the status and the reason.
py::tuple lyapunov(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
                   const std::vector<std::string>& overrides) {
  std::string csv, json;
  const Simulated s = simulate(path, text, source_name, overrides, {}, [&](const ClosedLoop& loop, const RunResult& r) {
    const LyapunovAnalysis analysis = analyse_lyapunov(loop, r);
    csv = lyapunov_csv(analysis);
    json = json_text(lyapunov_json(loop.scenario(), r, analysis));
  });
  return py::make_tuple(csv, json, status_name(s.result.status), s.result.reason);
}

// A sweep as `quadbench sweep FILE` runs it (src/app/cmd_sweep.cpp): the
// same samples on the same pool (sweep::run_samples), in chunks so that
// `progress(done, total)` can be called between them; returns the texts of
// sweep.csv and sweep.json.
py::tuple run_sweep(const std::string& file, std::optional<std::uint64_t> samples, std::optional<std::uint64_t> seed,
                unsigned threads, bool certify, const std::optional<py::function>& progress) {
  sweep::SweepSpec spec;
  try {
    spec = sweep::load_sweep(file, samples, seed);
  } catch (const ConfigError& e) {
    throw from_config_error(e);
  }
  if (!certify) spec.certify.enabled = false;
  if (threads < 1) throw std::invalid_argument("threads must be >= 1");
  const std::uint64_t total = spec.samples;
  std::vector<sweep::SampleOutcome> outcomes;
  outcomes.reserve(total);
  std::atomic<std::uint64_t> done{0};
  std::uint64_t reported = ~std::uint64_t{0};
  sweep::PoolOptions pool;
  pool.threads = threads;
  pool.progress = false;
  const std::uint64_t chunk = std::max<std::uint64_t>(4 * threads, total / 50);
  const auto start = std::chrono::steady_clock::now();
  auto report = [&] {
    const std::uint64_t d = done.load();
    if (progress && d != reported) {
      reported = d;
      (*progress)(d, total);
    }
  };
  run_interruptibly(
      [&] {
        for (std::uint64_t first = 0; first < total && !interrupt_requested(); first += chunk) {
          std::vector<std::uint64_t> indices(std::min(chunk, total - first));
          std::iota(indices.begin(), indices.end(), first);
          std::vector<sweep::SampleOutcome> part = sweep::run_samples(spec, indices, pool);
          for (auto& o : part) outcomes.push_back(std::move(o));
          done = outcomes.size();
        }
      },
      report);
  if (interrupt_requested()) {
    // Interrupted by another thread's Ctrl-C (this thread saw no signal).
    throw std::runtime_error("sweep interrupted before all samples ran");
  }
  report();
  sweep::Throughput t;
  t.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  t.threads = threads;
  return py::make_tuple(sweep::sweep_csv(spec, outcomes), json_text(sweep::sweep_json(spec, outcomes, t)));
}

const char* type_name(schema::Type t) {
  switch (t) {
    case schema::Type::number: return "number";
    case schema::Type::integer: return "integer";
    case schema::Type::boolean: return "boolean";
    case schema::Type::string: return "string";
    case schema::Type::choice: return "choice";
    case schema::Type::vec3: return "vec3";
    case schema::Type::inertia: return "inertia";
    case schema::Type::profile: return "profile";
    case schema::Type::terms: return "terms";
    case schema::Type::window: return "window";
    case schema::Type::attitude: return "attitude";
    case schema::Type::array: return "array";
    case schema::Type::table: return "table";
  }
  return "?";
}

// Every key of the schema table (scenario/schema.hpp) as a list of dicts.
py::list schema_keys() {
  py::list out;
  for (const schema::Key& k : schema::keys()) {
    py::dict d;
    d["name"] = std::string(k.name);
    d["type"] = type_name(k.type);
    d["need"] = k.need == schema::Need::required ? "required" : k.need == schema::Need::optional ? "optional"
                                                                                                 : "conditional";
    if (!k.when.empty()) d["when"] = std::string(k.when);
    if (!k.choices.empty()) {
      py::list choices;
      for (std::string_view c : k.choices) choices.append(std::string(c));
      d["choices"] = choices;
    }
    if (k.range.min.value) d["min"] = *k.range.min.value;
    if (k.range.max.value) d["max"] = *k.range.max.value;
    if (!k.range.min.ref.empty()) d["min_ref"] = std::string(k.range.min.ref);
    if (!k.range.max.ref.empty()) d["max_ref"] = std::string(k.range.max.ref);
    if (k.range.min.present()) d["min_open"] = k.range.min.open;
    if (k.range.max.present()) d["max_open"] = k.range.max.open;
    d["unit"] = std::string(k.unit);
    d["doc"] = std::string(k.doc);
    if (!k.default_text.empty()) d["default"] = std::string(k.default_text);
    out.append(d);
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "quadbench's C++ core (use the quadbench package, not this module)";

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ScenarioFailure& f) {
      py::object cls = py::module_::import("quadbench._errors").attr("ScenarioError");
      py::object line = f.line > 0 ? py::object(py::int_(f.line)) : py::object(py::none());
      py::object column = f.column > 0 ? py::object(py::int_(f.column)) : py::object(py::none());
      py::object key = f.key.empty() ? py::object(py::none()) : py::object(py::str(f.key));
      py::object err = cls(f.message, f.file, line, column, key, f.problem);
      PyErr_SetObject(cls.ptr(), err.ptr());
    }
  });

  m.def("run", &run, py::arg("path"), py::arg("text"), py::arg("source_name"), py::arg("overrides"));
  m.def("lyapunov", &lyapunov, py::arg("path"), py::arg("text"), py::arg("source_name"), py::arg("overrides"));
  m.def("sweep", &run_sweep, py::arg("file"), py::arg("samples"), py::arg("seed"), py::arg("threads"),
        py::arg("certify"), py::arg("progress"));
  m.def("columns", [] {
    py::list out;
    for (const TrajectoryColumn& c : trajectory_columns()) out.append(py::make_tuple(std::string(c.name), c.integer));
    return out;
  });
  m.def("resolve_scenario", [](const std::string& arg) { return resolve_scenario(arg, kSourceScenarios); });
  m.def("list_json", [] { return json_text(list_json(scenario_files(scenarios_dir(kSourceScenarios)))); });
  m.def("schema_keys", &schema_keys);
  m.def("schema_markdown", [] { return schema::markdown(); });
  m.def("default_threads", [] { return sweep::default_threads(); });
  m.attr("state_size") = kStateSize;
}
