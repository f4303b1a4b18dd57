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
#include "analysis/compare.hpp"
#include "analysis/lyapunov.hpp"
#include "analysis/summary.hpp"
#include "control/controller.hpp"
#include "integrators/integrator.hpp"
#include "io/json.hpp"
#include "lie/so3.hpp"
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
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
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

// A control law written in Python (qb.run(..., controller=fn), docs/python.md
// "A law of your own"): compute() takes the GIL, writes the input into numpy
// arrays made once (state.p/v/R/w and reference.position/attitude/applied;
// reference.vehicle and reference.params on the first call, they do not
// change during a run), calls fn(t, state, reference) and reads
// (f, M[, Rd]) or a dict back.
//
// An exception raised by fn, a return it cannot read, or a non-finite f, M or
// Rd cannot be thrown through the integrators (CVODE's frames are C): the
// first one is kept, and from then on compute() returns NaN without calling
// Python, so the state turns non-finite at the next step and the run fails
// there.  After the run, simulate() re-raises the exception (with its
// traceback and a note saying where) or marks the run failed with the
// non-finite value as the reason (a saturated mode could clip a NaN command
// into a finite one, so the status does not rely on the driver noticing).
class PythonController final : public Controller {
 public:
  PythonController(py::object law, py::object state, py::object reference)
      : law_(std::move(law)), state_(std::move(state)), reference_(std::move(reference)) {
    py::object position = reference_.attr("position");
    py::object attitude = reference_.attr("attitude");
    p_ = buffer(state_.attr("p"), 3);
    v_ = buffer(state_.attr("v"), 3);
    R_ = buffer(state_.attr("R"), 9);
    w_ = buffer(state_.attr("w"), 3);
    xd_ = buffer(position.attr("x"), 15);
    heading_ = buffer(position.attr("heading"), 5);
    Rd_ = buffer(attitude.attr("R"), 9);
    qd_ = buffer(attitude.attr("q"), 4);
    omega_d_ = buffer(attitude.attr("omega"), 3);
    omega_dot_d_ = buffer(attitude.attr("omega_dot"), 3);
    applied_ = reference_.attr("applied");
  }

  ControlOutput compute(const ControllerInput& in) const override {
    py::gil_scoped_acquire gil;
    ControlOutput out;
    if (failed_) return poisoned();
    ++calls_;
    try {
      write_input(in);
      const py::object result = law_(in.t, state_, reference_);
      read_output(result, out);
    } catch (py::error_already_set& e) {
      keep(std::move(e), in.t);
      return poisoned();
    } catch (py::builtin_exception& e) {  // a return value read_output refused (TypeError, ValueError)
      e.set_error();
      keep(py::error_already_set(), in.t);
      return poisoned();
    } catch (const std::exception& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
      keep(py::error_already_set(), in.t);
      return poisoned();
    }
    if (!finite(out)) {
      failed_ = true;
      failure_time_ = in.t;
      nonfinite_ = describe_nonfinite(out, in.t);
      return poisoned();
    }
    return out;
  }

  // After the run (GIL held): re-raises fn's exception, or fails `result`
  // with the non-finite return as its reason.
  void finish(RunResult& result) const {
    if (error_) {
      py::error_already_set e = std::move(*error_);
      error_.reset();
      throw e;
    }
    if (!nonfinite_.empty()) {
      result.status = RunStatus::failed;
      result.cause = FailureCause::solver;
      result.failure_time = failure_time_;
      result.reason = result.reason.empty() || result.reason == nonfinite_ ? nonfinite_
                                                                            : nonfinite_ + "; " + result.reason;
    }
  }
  long calls() const { return calls_; }

 private:
  // The float64 buffer of a C-contiguous array of `size` elements that the
  // package made (python/quadbench/__init__.py, _LawState/_LawReference).
  // Made read-only for Python (the law cannot write into what the next
  // call overwrites); this class writes through the pointer.
  static double* buffer(const py::object& a, py::ssize_t size) {
    auto arr = py::cast<py::array_t<double>>(a);
    if (arr.ptr() != a.ptr() || arr.size() != size || !(arr.flags() & py::array::c_style))
      throw std::logic_error("quadbench: a law buffer is not a C-contiguous float64 array of the right size");
    double* data = arr.mutable_data();
    arr.attr("flags").attr("writeable") = false;
    return data;
  }

  void write_input(const ControllerInput& in) const {
    const State& x = in.x;
    for (int i = 0; i < 3; ++i) {
      p_[i] = x.p[i];
      v_[i] = x.v[i];
      w_[i] = x.w[i];
      omega_d_[i] = in.attitude.omega[i];
      omega_dot_d_[i] = in.attitude.omega_dot[i];
      for (int j = 0; j < 3; ++j) {
        R_[3 * i + j] = x.R(i, j);
        Rd_[3 * i + j] = in.attitude.R(i, j);
      }
    }
    for (int k = 0; k < 5; ++k) {
      for (int i = 0; i < 3; ++i) xd_[3 * k + i] = in.position.x[static_cast<std::size_t>(k)][i];
      heading_[k] = in.position.heading.d[static_cast<std::size_t>(k)];
    }
    qd_[0] = in.attitude.q.w();
    qd_[1] = in.attitude.q.x();
    qd_[2] = in.attitude.q.y();
    qd_[3] = in.attitude.q.z();
    // Python objects only when the value changes (the thrust mode is
    // constant between events).
    if (first_ || in.applied.follows_command != follows_command_) {
      follows_command_ = in.applied.follows_command;
      applied_.attr("follows_command") = py::bool_(follows_command_);
    }
    if (first_ || !(in.applied.value == applied_value_)) {
      applied_value_ = in.applied.value;
      applied_.attr("value") = py::float_(applied_value_);
    }
    if (first_) {
      write_constants(in);
      first_ = false;
    }
  }

  void write_constants(const ControllerInput& in) const {
    py::object vehicle = reference_.attr("vehicle");
    vehicle.attr("mass") = in.vehicle.mass;
    vehicle.attr("gravity") = in.vehicle.gravity;
    vehicle.attr("inertia") = matrix(in.vehicle.inertia);
    py::object params = reference_.attr("params");
    params.attr("kx") = vector(in.params.kx);
    params.attr("kv") = vector(in.params.kv);
    params.attr("kR") = in.params.kR;
    params.attr("kOmega") = in.params.kOmega;
    params.attr("kq") = in.params.kq;
    // Read-only: they are the same for every call of the run.
    for (const char* name : {"kx", "kv"}) params.attr(name).attr("flags").attr("writeable") = false;
    vehicle.attr("inertia").attr("flags").attr("writeable") = false;
  }

  static py::array_t<double> vector(const Vec3& v) {
    py::array_t<double> a(3);
    for (int i = 0; i < 3; ++i) a.mutable_data()[i] = v[i];
    return a;
  }
  static py::array_t<double> matrix(const Mat3& m) {
    py::array_t<double> a({3, 3});
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a.mutable_data()[3 * i + j] = m(i, j);
    return a;
  }

  // `n` doubles from a sequence or array (any float-convertible items).
  static void read_doubles(const py::handle& obj, double* out, py::ssize_t n, const char* what) {
    if (py::isinstance<py::array>(obj)) {
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
      if (!a || a.size() != n)
        throw py::value_error(std::string("the controller's ") + what + " must have " + std::to_string(n) +
                              " numbers");
      std::memcpy(out, a.data(), static_cast<std::size_t>(n) * sizeof(double));
      return;
    }
    if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj))
      throw py::type_error(std::string("the controller's ") + what + " must be a sequence of " +
                           std::to_string(n) + " numbers");
    const py::sequence s = py::reinterpret_borrow<py::sequence>(obj);
    if (n == 9 && py::len(s) == 3) {  // the rows of a 3×3
      for (py::ssize_t i = 0; i < 3; ++i) read_doubles(s[static_cast<std::size_t>(i)], out + 3 * i, 3, what);
      return;
    }
    if (py::len(s) != static_cast<std::size_t>(n))
      throw py::value_error(std::string("the controller's ") + what + " must have " + std::to_string(n) +
                            " numbers, got " + std::to_string(py::len(s)));
    for (py::ssize_t i = 0; i < n; ++i) out[i] = number(s[static_cast<std::size_t>(i)], what);
  }

  // A float from any number (Python's float(x) rules); TypeError otherwise.
  static double number(const py::handle& x, const char* what) {
    const double v = PyFloat_AsDouble(x.ptr());
    if (v == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      throw py::type_error(std::string("the controller's ") + what + " must be numbers, got " +
                           std::string(py::str(py::type::handle_of(x).attr("__name__"))));
    }
    return v;
  }

  static void read_output(const py::object& result, ControlOutput& out) {
    py::object f, M, Rd, eR, eOmega;
    if (py::isinstance<py::dict>(result)) {
      const py::dict d = py::reinterpret_borrow<py::dict>(result);
      for (auto item : d) {
        const std::string key = py::str(item.first);
        if (key == "f") f = py::reinterpret_borrow<py::object>(item.second);
        else if (key == "M") M = py::reinterpret_borrow<py::object>(item.second);
        else if (key == "Rd") Rd = py::reinterpret_borrow<py::object>(item.second);
        else if (key == "eR") eR = py::reinterpret_borrow<py::object>(item.second);
        else if (key == "eOmega") eOmega = py::reinterpret_borrow<py::object>(item.second);
        else throw py::value_error("the controller returned a dict with the unknown key '" + key +
                                   "' (expected f, M, Rd, eR, eOmega)");
      }
      if (!f || !M) throw py::value_error("the controller returned a dict without 'f' and 'M'");
    } else if (py::isinstance<py::tuple>(result) || py::isinstance<py::list>(result)) {
      const py::sequence s = py::reinterpret_borrow<py::sequence>(result);
      const std::size_t n = py::len(s);
      if (n != 2 && n != 3)
        throw py::value_error("the controller must return (f, M) or (f, M, Rd), got " + std::to_string(n) +
                              " items");
      f = s[0];
      M = s[1];
      if (n == 3) Rd = s[2];
    } else {
      throw py::type_error("the controller must return (f, M), (f, M, Rd) or a dict, got " +
                           std::string(py::str(py::type::handle_of(result).attr("__name__"))));
    }
    out.thrust = number(f, "f");
    read_doubles(M, out.torque.data(), 3, "M");
    if (Rd && !Rd.is_none()) {
      double r[9];
      read_doubles(Rd, r, 9, "Rd");
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) out.desired.R(i, j) = r[3 * i + j];
      // The quaternion the trajectory's qd columns and qe hold, as the
      // C++ example computes it (examples/custom_controller).
      if (out.desired.R.allFinite()) out.desired.q = lie::quat_from_matrix(out.desired.R);
    }
    if (eR && !eR.is_none()) read_doubles(eR, out.eR.data(), 3, "eR");
    if (eOmega && !eOmega.is_none()) read_doubles(eOmega, out.eOmega.data(), 3, "eOmega");
  }

  static bool finite(const ControlOutput& o) {
    return std::isfinite(o.thrust) && o.torque.allFinite() && o.desired.R.allFinite() && o.eR.allFinite() &&
           o.eOmega.allFinite();
  }

  static std::string describe_nonfinite(const ControlOutput& o, double t) {
    std::ostringstream s;
    s.precision(17);
    s << "controller: the Python law returned a non-finite value at t = " << t << " (f = " << o.thrust
      << ", M = [" << o.torque[0] << ", " << o.torque[1] << ", " << o.torque[2] << "]"
      << (o.desired.R.allFinite() ? "" : ", Rd non-finite") << (o.eR.allFinite() ? "" : ", eR non-finite")
      << (o.eOmega.allFinite() ? "" : ", eOmega non-finite") << ")";
    return s.str();
  }

  void keep(py::error_already_set e, double t) const {
    failed_ = true;
    failure_time_ = t;
    note(e, t);
    error_.emplace(std::move(e));
  }

  void note(py::error_already_set& e, double t) const {
    std::ostringstream s;
    s.precision(17);
    s << "quadbench: raised by the controller at t = " << t << "; the run was stopped there";
    const py::object& value = e.value();
    if (py::hasattr(value, "add_note")) value.attr("add_note")(s.str());
  }

  static ControlOutput poisoned() {
    ControlOutput out;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.thrust = nan;
    out.torque.setConstant(nan);
    return out;
  }

  py::object law_, state_, reference_, applied_;
  double *p_, *v_, *R_, *w_, *xd_, *heading_, *Rd_, *qd_, *omega_d_, *omega_dot_d_;
  // Written under the GIL only (compute() holds it throughout).
  mutable bool first_ = true;
  mutable bool follows_command_ = true;
  mutable double applied_value_ = 0.0;
  mutable bool failed_ = false;
  mutable double failure_time_ = 0.0;
  mutable long calls_ = 0;
  mutable std::string nonfinite_;
  mutable std::optional<py::error_already_set> error_;
};

// Receives a run's rows into one column-major buffer of doubles (column c
// of row i at data[c * capacity + i]), handed to numpy without a copy.
// `rotors`: a rotor-level run, whose rows carry rotor_columns() after the
// trajectory columns (as trajectory.csv's do); `motors`: with motor lag,
// then motor_columns() too.
class ColumnSink final : public SampleSink {
 public:
  ColumnSink(std::size_t capacity, bool rotors, bool motors)
      : width_(kTrajectoryColumnCount + (rotors ? kRotorColumnCount + (motors ? kMotorColumnCount : 0) : 0)) {
    reserve(std::max<std::size_t>(capacity, 16));
  }
  ~ColumnSink() override { std::free(data_); }
  ColumnSink(const ColumnSink&) = delete;
  ColumnSink& operator=(const ColumnSink&) = delete;

  void write(const Sample& row) override {
    if (rows_ == capacity_) reserve(2 * capacity_);
    double values[kTrajectoryColumnCount + kRotorColumnCount + kMotorColumnCount];
    trajectory_values(row, signs_.next(row), values);
    if (width_ > kTrajectoryColumnCount) rotor_values(row, values + kTrajectoryColumnCount);
    if (width_ > kTrajectoryColumnCount + kRotorColumnCount)
      motor_values(row, values + kTrajectoryColumnCount + kRotorColumnCount);
    for (std::size_t c = 0; c < width_; ++c) data_[c * capacity_ + rows_] = values[c];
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
    return py::array_t<double>({static_cast<py::ssize_t>(width_), static_cast<py::ssize_t>(rows_)},
                               {static_cast<py::ssize_t>(capacity_) * itemsize, itemsize}, data, owner);
  }

 private:
  void reserve(std::size_t capacity) {
    auto* next = static_cast<double*>(std::malloc(capacity * width_ * sizeof(double)));
    if (next == nullptr) throw std::bad_alloc();
    if (data_ != nullptr) {
      for (std::size_t c = 0; c < width_; ++c)
        std::memcpy(next + c * capacity, data_ + c * capacity_, rows_ * sizeof(double));
      std::free(data_);
    }
    data_ = next;
    capacity_ = capacity;
  }

  std::size_t width_;  // columns per row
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
// `law` (optional): a Python law in place of the scenario's controller.
Simulated simulate(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
                   const std::vector<std::string>& overrides, const SinkFactory& make_sink,
                   const std::function<void(const ClosedLoop&, const RunResult&)>& after = {},
                   const std::shared_ptr<const PythonController>& law = nullptr) {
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
  const ClosedLoop loop = law ? ClosedLoop(scenario, law) : ClosedLoop(scenario);
  RunSettings settings = RunSettings::from(scenario.simulation);
  settings.sink = make_sink ? make_sink(scenario) : nullptr;
  std::optional<ScenarioFailure> refused;
  run_interruptibly([&] {
    // With a Python law the worker takes the GIL at every field evaluation:
    // its thread state is made once here (and the GIL released again), so
    // that each compute() only swaps it in.
    std::optional<py::gil_scoped_acquire> thread_state;
    std::optional<py::gil_scoped_release> released;
    if (law) {
      thread_state.emplace();
      released.emplace();
    }
    try {
      out.result = info->make()->run(loop, settings);
      if (after) after(loop, out.result);
    } catch (const std::invalid_argument& e) {
      refused = ScenarioFailure{scenario.source_path + ": " + e.what(), scenario.source_path, "", e.what(), 0, 0};
    }
  });
  if (refused) throw *refused;
  if (law) law->finish(out.result);
  return out;
}

// One run, with the rows in memory (a ColumnSink over one buffer, sized by
// the scenario's output grid, which is known once the scenario is loaded).
// True when the scenario's rotors lag (docs/model.md §15): rows carry omega1..4.
bool has_motor_lag(const Scenario& s) { return s.vehicle.rotors && s.vehicle.rotors->time_constant > 0.0; }

// `law`, `state`, `reference`: a Python law and the objects it is handed
// (None: the scenario's controller).
py::dict run(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
             const std::vector<std::string>& overrides, const py::object& law, const py::object& state,
             const py::object& reference) {
  std::shared_ptr<const PythonController> python_law;
  if (!law.is_none()) python_law = std::make_shared<const PythonController>(law, state, reference);
  std::optional<ColumnSink> sink;
  SinkFactory make_sink = [&](const Scenario& scenario) -> SampleSink* {
    const RunSettings grid = RunSettings::from(scenario.simulation);
    sink.emplace(static_cast<std::size_t>(OutputGrid(grid.t0, grid.t_final, grid.output_step).size()) + 16,
                 scenario.vehicle.rotors.has_value(), has_motor_lag(scenario));
    return &*sink;
  };
  const Simulated s = simulate(path, text, source_name, overrides, make_sink, {}, python_law);
  const RunResult& result = s.result;
  py::list events;
  for (const EventRecord& e : result.events)
    events.append(py::make_tuple(e.name, e.t, e.kind == EventRecord::Kind::time ? "time" : "state", e.direction));
  py::dict out;
  out["summary"] = json_text(summary_json(s.scenario, result, sink->last(), sink->rows()));
  out["events"] = events;
  out["status"] = status_name(result.status);
  out["reason"] = result.reason;
  out["rotors"] = s.scenario.vehicle.rotors.has_value();
  out["motors"] = has_motor_lag(s.scenario);
  out["data"] = sink->release();
  out["name"] = s.scenario.name;
  out["integrator"] = result.integrator;
  out["controller_calls"] = python_law ? py::object(py::int_(python_law->calls())) : py::object(py::none());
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

// `quadbench compare` (src/app/cmd_compare.cpp) in memory: the same spec,
// checks and run_comparison; returns the texts of compare.csv,
// timeseries.csv and compare.json, whether it was interrupted, and the
// reference's availability and reason.  `progress(done, total, what)` is
// called as runs finish.
py::tuple compare(const std::string& path, const std::optional<std::string>& text, const std::string& source_name,
                  const std::vector<std::string>& overrides, const std::vector<std::string>& integrators,
                  const std::optional<std::vector<double>>& dts, const std::optional<std::vector<double>>& tols,
                  const std::string& events, int repeat, const std::optional<py::function>& progress) {
  Scenario scenario;
  {
    py::gil_scoped_release nogil;
    scenario = load(path, text, source_name, overrides);
  }
  CompareSpec spec;
  spec.integrators = integrators;
  if (dts) spec.dts = *dts;
  if (tols) spec.tols = *tols;
  if (repeat < 1 || repeat > 1000) throw py::value_error("repeat: expected 1 to 1000 (got " + std::to_string(repeat) + ")");
  spec.repeat = repeat;
  if (events == "located") {
    spec.events = {EventHandling::located};
  } else if (events == "naive") {
    spec.events = {EventHandling::naive};
  } else if (events == "both") {
    spec.events = {EventHandling::located, EventHandling::naive};
  } else {
    throw py::value_error("events: expected located, naive or both (got '" + events + "')");
  }
  if (const std::string problem = compare_settings_problem(spec, scenario.simulation.t_final); !problem.empty())
    throw py::value_error(problem);
  int total = 0;
  try {
    total = comparison_run_count(spec);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(std::string("integrators: ") + e.what());
  }
  CompareResult result;
  int done = 0;
  std::optional<py::error_already_set> progress_error;
  run_interruptibly([&] {
    result = run_comparison(scenario, spec, [&](const std::string& what) {
      ++done;
      if (!progress || progress_error) return;
      py::gil_scoped_acquire gil;
      try {
        (*progress)(done, total, what);
      } catch (py::error_already_set& e) {
        // Not called again; raised once the comparison is over (it cannot
        // be stopped from here short of the interrupt flag, which is Ctrl-C's).
        progress_error.emplace(std::move(e));
      }
    });
  });
  if (progress_error) throw *progress_error;
  return py::make_tuple(compare_csv(result), timeseries_csv(result), json_text(compare_json(result, spec)),
                        result.interrupted, result.reference.available, result.reference.reason);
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
    case schema::Type::tables: return "tables";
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

  m.def("run", &run, py::arg("path"), py::arg("text"), py::arg("source_name"), py::arg("overrides"),
        py::arg("law") = py::none(), py::arg("state") = py::none(), py::arg("reference") = py::none());
  m.def("compare", &compare, py::arg("path"), py::arg("text"), py::arg("source_name"), py::arg("overrides"),
        py::arg("integrators"), py::arg("dts"), py::arg("tols"), py::arg("events"), py::arg("repeat"),
        py::arg("progress"));
  m.def("lyapunov", &lyapunov, py::arg("path"), py::arg("text"), py::arg("source_name"), py::arg("overrides"));
  m.def("sweep", &run_sweep, py::arg("file"), py::arg("samples"), py::arg("seed"), py::arg("threads"),
        py::arg("certify"), py::arg("progress"));
  m.def("rotor_columns", [] {
    py::list out;
    for (std::string_view name : rotor_columns()) out.append(std::string(name));
    return out;
  });
  m.def("motor_columns", [] {
    py::list out;
    for (std::string_view name : motor_columns()) out.append(std::string(name));
    return out;
  });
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
