// Boost.Odeint peers on the flat 18-state (std::array<double, 18> with
// odeint's array_algebra: the Runge–Kutta steppers allocate nothing; the
// Bulirsch–Stoer ones keep std::vector tables, allocated per restart).
// Each is a PeerStepper behind quadbench's driver (peer.hpp).
#include "peers/adapters.hpp"

#include <boost/numeric/odeint.hpp>
#include <boost/version.hpp>

#include <algorithm>
#include <cmath>
#include <utility>

namespace quadbench::peers {
namespace odeint = boost::numeric::odeint;

std::string boost_version() {
  return std::to_string(BOOST_VERSION / 100000) + "." + std::to_string(BOOST_VERSION / 100 % 1000) + "." +
         std::to_string(BOOST_VERSION % 100);
}

namespace {

// After this many refused trial steps in a row a controlled stepper gives up
// (odeint's own integrate functions use 500 too: failed_step_checker).
constexpr int kMaxFailedTrials = 500;

// runge_kutta4::do_step at t_origin + k·dt.  (integrate_times would
// accumulate t += dt and take sliver steps of ~1e-16 s before output times.)
// odeint's system signature over the peer's counted field.
struct System {
  const FlatField* field;
  void operator()(const Flat& x, Flat& dxdt, double t) const { (*field)(x, dxdt, t); }
};

class OdeintRk4 final : public PeerStepper {
 protected:
  void start(double t) override { grid_ = {t, settings_->dt, 0}; }
  bool advance(double t_limit) override {
    const double t_next = grid_.next(t_limit);
    stepper_.do_step(system(), y1_, t0_, t_next - t0_);
    t1_ = t_next;
    return true;
  }
  void dense(double t, Flat& y) override { stepper_.do_step(system(), y, t0_, t - t0_); }

 private:
  System system() const { return {&field()}; }
  odeint::runge_kutta4<Flat> stepper_;
  FixedGrid grid_;
};

// A controlled stepper (try_step) taking one accepted step per advance,
// never past the limit — integrate_times' step logic, one step at a time.
template <class Controlled>
class OdeintControlled final : public PeerStepper {
 public:
  explicit OdeintControlled(Controlled stepper) : stepper_(std::move(stepper)) {}
  // Built in place from the stepper's own arguments: moving a fresh
  // bulirsch_stoer copies members Boost leaves unset until the first step,
  // which GCC 12 reports as -Wmaybe-uninitialized.
  template <class... Args>
  explicit OdeintControlled(std::in_place_t, Args&&... args) : stepper_(std::forward<Args>(args)...) {}
  bool has_dense_output() const override { return false; }

 protected:
  void start(double) override {
    stepper_.reset();  // FSAL / extrapolation tables are stale after a mode switch
    dt_ = 0.0;
  }
  bool advance(double t_limit) override {
    if (dt_ == 0.0) dt_ = std::min(settings_->dt, t_limit - t0_);
    auto system = [this](const Flat& x, Flat& dxdt, double t) { field()(x, dxdt, t); };
    double t = t0_;
    for (int failed = 0; failed < kMaxFailedTrials; ++failed) {
      double trial = std::min(dt_, t_limit - t);
      if (odeint::controlled_step_result r = stepper_.try_step(system, y1_, t, trial); r == odeint::success) {
        dt_ = std::max(dt_, trial);  // keep the natural step when the limit shortened this one
        t1_ = close_in_time(t, t_limit) ? t_limit : t;
        return true;
      }
      dt_ = trial;
      ++field().counters().rejected_steps;
    }
    failure_ = "odeint: " + std::to_string(kMaxFailedTrials) + " refused trial steps in a row at t = " +
               std::to_string(t0_);
    return false;
  }
  void dense(double, Flat&) override {}

 private:
  Controlled stepper_;
  double dt_ = 0.0;
};

// A dense-output stepper: free steps (it may step past the limit; the driver
// then interpolates back and restarts), outputs from calc_state.
template <class Dense>
class OdeintDense final : public PeerStepper {
 public:
  explicit OdeintDense(Dense stepper) : stepper_(std::move(stepper)) {}
  bool lands_on_limit() const override { return false; }

 protected:
  void start(double) override { initialised_ = false; }
  bool advance(double t_limit) override {
    if (!initialised_) {
      stepper_.initialize(y1_, t0_, std::min(settings_->dt, t_limit - t0_));
      initialised_ = true;
    }
    auto system = [this](const Flat& x, Flat& dxdt, double t) { field()(x, dxdt, t); };
    stepper_.do_step(system);
    t1_ = stepper_.current_time();
    y1_ = stepper_.current_state();
    return true;
  }
  void dense(double t, Flat& y) override { stepper_.calc_state(t, y); }

 private:
  Dense stepper_;
  bool initialised_ = false;
};

template <class S>
RunResult run_with(const std::string& name, const ClosedLoop& loop, const RunSettings& settings, S&& stepper) {
  if (!(settings.dt > 0.0) || !std::isfinite(settings.dt)) throw std::invalid_argument(name + ": dt must be > 0");
  return run_peer(name, loop, settings, stepper);
}

}  // namespace

RunResult run_odeint_rk4(const ClosedLoop& loop, const RunSettings& settings) {
  return run_with("odeint-rk4", loop, settings, OdeintRk4{});
}

RunResult run_odeint_dopri5(const ClosedLoop& loop, const RunSettings& settings) {
  auto c = odeint::make_controlled(settings.atol, settings.rtol, odeint::runge_kutta_dopri5<Flat>());
  return run_with("odeint-dopri5", loop, settings, OdeintControlled<decltype(c)>(c));
}

RunResult run_odeint_dopri5_dense(const ClosedLoop& loop, const RunSettings& settings) {
  auto d = odeint::make_dense_output(settings.atol, settings.rtol, odeint::runge_kutta_dopri5<Flat>());
  return run_with("odeint-dopri5-dense", loop, settings, OdeintDense<decltype(d)>(d));
}

RunResult run_odeint_bulirsch_stoer(const ClosedLoop& loop, const RunSettings& settings) {
  return run_with("odeint-bs", loop, settings,
                  OdeintControlled<odeint::bulirsch_stoer<Flat>>(std::in_place, settings.atol, settings.rtol));
}

RunResult run_odeint_bulirsch_stoer_dense(const ClosedLoop& loop, const RunSettings& settings) {
  return run_with("odeint-bs-dense", loop, settings,
                  OdeintDense<odeint::bulirsch_stoer_dense_out<Flat>>(
                      odeint::bulirsch_stoer_dense_out<Flat>(settings.atol, settings.rtol)));
}

}  // namespace quadbench::peers
