#include "integrators/fixed_step.hpp"

#include "sim/dense.hpp"
#include "sim/driver.hpp"
#include "sim/stepper.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadbench {
namespace {

class FixedStepper final : public OneStepMethod {
 public:
  FixedStepper(const StepKernel& kernel, double dt)
      : kernel_(kernel),
        dt_(dt),
        dense_(kernel.keeps_rotation() ? HermiteInterpolant::Geometry::group : HermiteInterpolant::Geometry::flat) {}

  void bind(const FieldContext& field, const RunSettings&) override { field_ = &field; }

  void restart(double t, const State& x, const Evaluation& at_x) override {
    restart_at(t, x, at_x);
    origin_ = t;
    k_ = 0;
  }

  bool step(double t_limit, std::string& reason) override {
    begin_step();
    double t_next = origin_ + static_cast<double>(k_ + 1) * dt_;
    if (t_next >= t_limit || close_in_time(t_next, t_limit)) t_next = t_limit;
    const double h = t_next - t0_;
    if (!(h > 0.0)) {
      std::ostringstream s;
      s << "dt = " << dt_ << " is below the time resolution at t = " << t0_;
      reason = s.str();
      end_at_start();
      return false;
    }
    if (!kernel_.full_step(*field_, t0_, t_next, x0_, *e0_, x1_, *e1_, reason)) {
      end_at_start();
      return false;
    }
    t1_ = t_next;
    ++k_;
    dense_.set(t0_, x0_, e0_->tangent, t1_, x1_, e1_->tangent);
    return true;
  }

  void interpolate(double t, State& x) override {
    if (inside_step(t, t0_, x0_, t1_, x1_, x)) dense_.evaluate(t, x);
  }

 private:
  const StepKernel& kernel_;
  double dt_;
  const FieldContext* field_ = nullptr;
  double origin_ = 0.0;
  long k_ = 0;
  HermiteInterpolant dense_;
};

}  // namespace

[[gnu::flatten]] bool StepKernel::full_step(const FieldContext& f, double t, double t1, const State& x, const Evaluation& e0,
                           State& x1, Evaluation& e1, std::string& reason) const {
  const Outcome outcome = advance(f, t, t1, x, e0, x1, e1, reason);
  if (outcome == Outcome::failed) return false;
  // No finiteness check of x1 here: the driver checks every step's end
  // state before it reads anything of the step (driver.cpp, "nonfinite"), so
  // a check here would test the same 18 numbers twice a step.  At a NaN/Inf
  // state the field is evaluated once (counted) before the driver reports
  // it; the field has no loop or integer conversion a NaN could derail, it
  // just propagates.
  if (outcome == Outcome::done) f.evaluate_into(t1, x1, e1);
  return true;
}

RunResult FixedStepIntegrator::run(const ClosedLoop& loop, const RunSettings& settings) const {
  if (!(settings.dt > 0.0) || !std::isfinite(settings.dt)) {
    throw std::invalid_argument(name_ + ": dt must be finite and > 0");
  }
  FixedStepper stepper(*kernel_, settings.dt);
  return integrate(loop, settings, stepper, name_);
}


}  // namespace quadbench
