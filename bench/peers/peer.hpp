// Peers: other people's ODE solvers on quadbench's own closed loop.
//
// Every peer integrates the same C++ field (ClosedLoop::evaluate on the flat
// 18-number state y = pack(x): p, v, R row-major, Ω) behind quadbench's one
// integration driver (src/sim/driver.hpp) as a Stepper: the output grid, the
// time events (the solver restarted at each breakpoint in the new mode),
// state-event location, budgets and counters are quadbench's, so a peer is
// timed on its method, not on a different driver.  Each adapter uses its
// library the way the library's users do:
//
// Library      name                 method
// Boost.Odeint odeint-rk4           runge_kutta4::do_step at t_origin + k·dt; outputs and
//                                   event probes inside a step are partial steps from its start
//              odeint-dopri5        controlled runge_kutta_dopri5, try_step (no dense output:
//                                   every output time is a step end)
//              odeint-dopri5-dense  dense-output runge_kutta_dopri5: free steps (past a
//                                   breakpoint, then calc_state back to it), outputs interpolated
//              odeint-bs            controlled bulirsch_stoer, try_step (outputs are step ends)
//              odeint-bs-dense      bulirsch_stoer_dense_out (free steps, outputs interpolated)
// GSL odeiv2   gsl-rk4              gsl_odeiv2_step_rk4 at fixed dt, outputs by partial steps.
//                                   GSL's rk4 estimates its error by step doubling:
//                                   a step of h returns two classical RK4 steps of
//                                   h/2 and costs 11 evaluations (so gsl-rk4 at dt
//                                   is quadbench's rk4 at dt/2, at 11/8 the cost)
//              gsl-rk8pd            Prince–Dormand 8(9), gsl_odeiv2_evolve_apply, one step at a
//                                   time, never past the next output time (no dense output)
//              gsl-msbdf            variable-order BDF (1–5), Newton with a
//                                   central-difference Jacobian of the field
//                                   (2·18 + 2 field evaluations each, counted)
// The steppers without dense output cannot locate a state event inside a
// step: the driver fails such a run and says so (no canonical benchmark
// scenario fires one: helix has only the |A| > 0 guard, hybrid_flip none).
// Tolerances: rtol = atol = settings.rtol / settings.atol as each library
// defines them (odeint: |err_i| ≤ atol + rtol(|y_i| + dt|ẏ_i|); GSL y_new:
// |err_i| ≤ atol + rtol|y_i|).
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/field.hpp"
#include "sim/run.hpp"
#include "sim/stepper.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadbench::peers {

using Flat = std::array<double, kStateSize>;

struct PeerInfo {
  std::string name;     // "odeint-rk4", "gsl-msbdf", ...
  std::string library;  // "boost.odeint", "gsl"
  bool fixed_step = false;  // uses settings.dt (otherwise rtol/atol)
  std::string summary;
  std::function<RunResult(const ClosedLoop&, const RunSettings&)> run;
};

// Every C++ peer, in a fixed order.
const std::vector<PeerInfo>& peer_registry();
// The entry for `name`; throws std::invalid_argument listing the valid names.
const PeerInfo& find_peer(const std::string& name);

// Library versions, for perf.json.
std::string boost_version();
std::string gsl_version();

// The closed-loop field on the flat state, through the driver's
// FieldContext (so every evaluation is counted with quadbench's):
// eval() returns false when the field is not finite, with the reason.
class FlatField {
 public:
  explicit FlatField(const FieldContext& field) : field_(field) {}
  bool eval(double t, const double* y, double* dydt) const;
  // odeint's system signature; throws std::runtime_error(reason) on failure.
  void operator()(const Flat& y, Flat& dydt, double t) const {
    if (!eval(t, y.data(), dydt.data())) throw std::runtime_error(reason_);
  }
  const std::string& reason() const { return reason_; }
  Counters& counters() const { return field_.counters(); }

 private:
  const FieldContext& field_;
  mutable std::string reason_;
};

// What every peer adapter shares: the flat state at both ends of the last
// step and the bookkeeping of the Stepper interface.  Subclasses implement
// start() (a restart at (t, y)) and advance() (one step toward t_limit,
// updating t1_, y1_).
class PeerStepper : public Stepper {
 public:
  void bind(const FieldContext& field, const RunSettings& settings) override {
    // The adapters are written for the 18 numbers (Flat); the 22 of motor
    // lag (docs/model.md §15) are refused rather than cut to 18.
    if (field.loop().has_motors())
      throw std::invalid_argument(
          "the peers integrate the 18-number state; a scenario with motor lag (vehicle.rotors.time_constant > 0) "
          "has 22: run it with a quadbench integrator");
    field_.emplace(field);
    settings_ = &settings;
  }
  void restart(double t, const State& x, const Evaluation&) override {
    t0_ = t1_ = t;
    Eigen::Map<FlatState>(y1_.data()) = pack(x);
    y0_ = y1_;
    x1_ = x;
    start(t);
  }
  bool step(double t_limit, std::string& reason) override {
    t0_ = t1_;
    y0_ = y1_;
    try {
      if (!advance(t_limit)) {
        reason = failure_;
        return false;
      }
    } catch (const std::exception& e) {
      reason = e.what();
      return false;
    }
    x1_ = unpack(Eigen::Map<const FlatState>(y1_.data()));
    return true;
  }
  double t_begin() const override { return t0_; }
  double t_end() const override { return t1_; }
  const State& x_end() const override { return x1_; }
  bool uses_restart_evaluation() const override { return false; }
  void interpolate(double t, State& x) override {
    if (t >= t1_) {
      x = x1_;
      return;
    }
    Flat y = y0_;
    if (t > t0_) dense(t, y);
    x = unpack(Eigen::Map<const FlatState>(y.data()));
  }

 protected:
  virtual void start(double t) = 0;
  virtual bool advance(double t_limit) = 0;
  // The flat state at t ∈ (t0_, t1_): the library's interpolant, or a
  // partial step from y0_ (fixed-step peers; its evaluations are counted).
  virtual void dense(double t, Flat& y) = 0;

  const FlatField& field() const { return *field_; }
  std::optional<FlatField> field_;
  const RunSettings* settings_ = nullptr;
  double t0_ = 0.0, t1_ = 0.0;
  Flat y0_{}, y1_{};
  State x1_;
  std::string failure_;
};

// The fixed-step grid of quadbench's fixed-step driver: t_origin + k·h (no
// accumulated sums; the origin moves to each restart), the step before a
// limit shortened to land on it.
struct FixedGrid {
  double origin = 0.0, h = 0.0;
  long k = 0;
  double next(double t_limit) {
    double t_next = origin + static_cast<double>(k + 1) * h;
    if (t_next >= t_limit || close_in_time(t_next, t_limit)) t_next = t_limit;
    ++k;
    return t_next;
  }
};

// Runs `stepper` through quadbench's driver.
RunResult run_peer(const std::string& name, const ClosedLoop& loop, const RunSettings& settings,
                   Stepper& stepper);

}  // namespace quadbench::peers
