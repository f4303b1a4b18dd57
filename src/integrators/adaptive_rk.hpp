// The stepper base of the adaptive embedded Runge–Kutta pairs (rkmk45/dp45
// in dormand_prince.cpp, rkmk853/dp853 in dop853.cpp): what the driver sees
// (bind, restart, one accepted step per call, the step's ends) and the
// adaptive step loop they share — Hairer's starting step, the attempt loop
// with its step-size underflow and rejection limits, and the step-size
// controller of dopri5.f / dop853.f:
//   accepted: fac = err^expo / err_old^β / safety, limited to
//             [1/max_factor, 1/min_factor], h_new = h / fac, no growth right
//             after a rejection, err_old = max(err, 1e-4);
//   rejected: h_new = h / min(1/min_factor, err^expo / safety).
// A pair supplies its tableau's trial step, its error norm and its
// interpolant (Derived::trial, Derived::on_accept, interpolate), its order
// (for the starting step) and its controller constants.
//
// At a fixed step (fixed_step > 0: t_origin + k·fixed_step, no error
// control) the same code gives the order checks of docs/model.md §13.
#pragma once

#include "integrators/rk_increment.hpp"
#include "sim/driver.hpp"
#include "sim/stepper.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>

namespace quadbench::rk {

struct StepControl {
  double expo;        // err exponent (dopri5.f: 0.2 − 0.75β; dop853.f: 1/8 − 0.2β)
  double beta;        // PI part (Lund stabilisation)
  double safety;      // SAFE
  double min_factor;  // FAC1: smallest h_new / h
  double max_factor;  // FAC2: largest h_new / h
};

// Derived (CRTP) provides
//   static constexpr int kOrder;                // for the starting step
//   static constexpr StepControl kControl;
//   double trial(double h, double t_end);       // stages, x_try_; the scaled
//                                               // error (0 at a fixed step,
//                                               // HUGE_VAL when not finite)
//   void on_accept(double t_end);               // *e1_: the field at x_try_
//                                               // (evaluate_end), unless trial
//                                               // made it
//   void interpolate(double t, State& x);       // the Stepper's
// and uses K_[0..kSlots) for its stage rates (K_[0] is set here).
template <bool Group, bool Motors, int kSlots, class Derived>
class AdaptiveRkStepper : public OneStepMethod {
 public:
  using C = Chart<Group, Motors>;
  using Increment = typename C::Increment;

  explicit AdaptiveRkStepper(double fixed_step) : fixed_(fixed_step) {}

  void bind(const FieldContext& field, const RunSettings& settings) override {
    field_ = &field;
    rtol_ = settings.rtol;
    atol_ = settings.atol;
  }
  void restart(double t, const State& x, const Evaluation& at_x) override {
    restart_at(t, x, at_x);
    err_old_ = 1e-4;
    origin_ = t;
    k_ = 0;
    // The step size survives an event (a restart needs no new estimate);
    // only the very first step is estimated.
  }

  bool step(double t_limit, std::string& reason) override {
    // The last step's end evaluation is this step's first stage; the pair
    // builds the new end evaluation in *e1_ (end_evaluation()).
    begin_step();
    K_[0] = C::rate(x0_, e0_->tangent, Increment::Zero());
    if (fixed_ > 0.0) h_ = origin_ + static_cast<double>(k_ + 1) * fixed_ - t0_;
    if (h_ == 0.0)
      h_ = initial_step<Group, Motors>(*field_, t0_, x0_, e0_->tangent, K_[0], t_limit - t0_, atol_, rtol_,
                               Derived::kOrder);
    constexpr StepControl ctl = Derived::kControl;
    bool rejected = false;
    for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
      double h = std::min(h_, t_limit - t0_);
      const bool to_limit = h >= t_limit - t0_ || close_in_time(t0_ + h, t_limit);
      if (to_limit) h = t_limit - t0_;
      if (!(h > 1e-14 * std::max(1.0, std::abs(t0_)))) {
        std::ostringstream s;
        s << "step size underflow: h = " << h << " at t = " << t0_;
        reason = s.str();
        end_at_start();
        return false;
      }
      const double t_end = to_limit ? t_limit : t0_ + h;
      const double err = derived().trial(h, t_end);
      if (err <= 1.0) {
        derived().on_accept(t_end);
        if (fixed_ > 0.0) {
          ++k_;
        } else {
          double fac = std::pow(err, ctl.expo) / std::pow(err_old_, ctl.beta) / ctl.safety;
          fac = std::clamp(fac, 1.0 / ctl.max_factor, 1.0 / ctl.min_factor);
          double h_new = h / fac;
          if (rejected) h_new = std::min(h_new, h);
          err_old_ = std::max(err, 1e-4);
          // A step cut short by the limit keeps the natural size for later.
          h_ = to_limit ? std::max(h_new, h_) : h_new;
        }
        t1_ = t_end;
        x1_ = x_try_;
        h_last_ = h;
        dense_ready_ = false;
        return true;
      }
      ++field_->counters().rejected_steps;
      rejected = true;
      const double fac11 = std::isfinite(err) ? std::pow(err, ctl.expo) : ctl.safety / ctl.min_factor;
      h_ = h / std::min(1.0 / ctl.min_factor, fac11 / ctl.safety);
    }
    std::ostringstream s;
    s << kMaxAttempts << " rejected steps in a row at t = " << t0_;
    reason = s.str();
    end_at_start();
    return false;
  }

 protected:
  static constexpr int kMaxAttempts = 100;

  // x ⊕ U, counting the exponential of the group form.
  State apply(const State& x, const Increment& U) const {
    if constexpr (C::kExponentialsPerApply > 0) field_->count_exponentials(C::kExponentialsPerApply);
    return C::apply(x, U);
  }
  // The scaled RMS norm of `err` over the integrated components.
  double rms_norm(const Increment& err) const {
    Increment scale;
    C::error_scales(x0_, x_try_, atol_, rtol_, scale);
    double sum = 0.0;
    for (int k = 0; k < C::kDim; ++k) sum += (err(k) / scale(k)) * (err(k) / scale(k));
    return std::sqrt(sum / C::kDim);
  }
  bool at_fixed_step() const { return fixed_ > 0.0; }

  const FieldContext* field_ = nullptr;
  double rtol_ = 1e-6, atol_ = 1e-6;
  double h_last_ = 0.0;
  // The field at the trial end, built in place in *e1_.
  void evaluate_end(double t, const State& y) { emplace_end(*field_, t, y); }

  State x_try_;
  std::array<Increment, kSlots> K_;
  Increment U_ = Increment::Zero();  // the accepted step's increment: x1 = x0 ⊕ U_
  bool dense_ready_ = false;

 private:
  Derived& derived() { return static_cast<Derived&>(*this); }

  double fixed_;  // > 0: fixed step t_origin + k·fixed (no error control)
  double origin_ = 0.0;
  long k_ = 0;
  double h_ = 0.0, err_old_ = 1e-4;
};

// A pair's run: its stepper in the group or the flat form through the
// driver, with or without the motor states (docs/model.md §15; the caller
// chooses by ClosedLoop::has_motors).
template <template <bool, bool> class PairStepper, bool Motors>
RunResult run_pair(const ClosedLoop& loop, const RunSettings& settings, bool group, double fixed_step,
                   const std::string& name) {
  if (group) {
    PairStepper<true, Motors> stepper(fixed_step);
    return integrate(loop, settings, stepper, name);
  }
  PairStepper<false, Motors> stepper(fixed_step);
  return integrate(loop, settings, stepper, name);
}

}  // namespace quadbench::rk
