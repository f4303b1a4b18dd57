#include "integrators/fixed_step.hpp"

#include "sim/dense.hpp"
#include "sim/driver.hpp"
#include "sim/stepper.hpp"

#include <cmath>
#include <new>
#include <type_traits>
#include <utility>
#include <sstream>
#include <stdexcept>

namespace quadbench {
namespace {

class FixedStepper final : public Stepper {
 public:
  FixedStepper(const StepKernel& kernel, double dt)
      : kernel_(kernel),
        dt_(dt),
        dense_(kernel.keeps_rotation() ? HermiteInterpolant::Geometry::group : HermiteInterpolant::Geometry::flat) {}

  void bind(const FieldContext& field, const RunSettings&) override { field_ = &field; }

  FixedStepper(const FixedStepper&) = delete;  // e0_, e1_ point into the object
  FixedStepper& operator=(const FixedStepper&) = delete;

  void restart(double t, const State& x, const Evaluation& at_x) override {
    t1_ = t;
    x1_ = x;
    *e1_ = at_x;
    origin_ = t;
    k_ = 0;
  }

  bool step(double t_limit, std::string& reason) override {
    t0_ = t1_;
    x0_ = x1_;
    // The last step's end evaluation is this step's first stage: swap the
    // two buffers instead of copying the ~480-byte Evaluation.
    std::swap(e0_, e1_);
    double t_next = origin_ + static_cast<double>(k_ + 1) * dt_;
    if (t_next >= t_limit || close_in_time(t_next, t_limit)) t_next = t_limit;
    const double h = t_next - t0_;
    if (!(h > 0.0)) {
      std::ostringstream s;
      s << "dt = " << dt_ << " is below the time resolution at t = " << t0_;
      reason = s.str();
      return false;
    }
    if (!kernel_.full_step(*field_, t0_, t_next, x0_, *e0_, x1_, *e1_, reason)) {
      x1_ = x0_;  // the run ends at the step's start, whose row is written
      t1_ = t0_;
      *e1_ = *e0_;
      return false;
    }
    t1_ = t_next;
    ++k_;
    dense_.set(t0_, x0_, e0_->tangent, t1_, x1_, e1_->tangent);
    return true;
  }

  double t_begin() const override { return t0_; }
  double t_end() const override { return t1_; }
  const State& x_end() const override { return x1_; }
  const Evaluation* end_evaluation() const override { return e1_; }
  void interpolate(double t, State& x) override {
    if (inside_step(t, t0_, x0_, t1_, x1_, x)) dense_.evaluate(t, x);
  }

 private:
  const StepKernel& kernel_;
  double dt_;
  const FieldContext* field_ = nullptr;
  double t0_ = 0.0, t1_ = 0.0, origin_ = 0.0;
  long k_ = 0;
  State x0_, x1_;
  Evaluation buffers_[2];
  Evaluation* e0_ = &buffers_[0];  // the field at (t0_, x0_)
  Evaluation* e1_ = &buffers_[1];  // the field at (t1_, x1_)
  HermiteInterpolant dense_;
};

}  // namespace

bool StepKernel::full_step(const FieldContext& f, double t, double t1, const State& x, const Evaluation& e0,
                           State& x1, Evaluation& e1, std::string& reason) const {
  const Outcome outcome = advance(f, t, t1, x, e0, x1, e1, reason);
  if (outcome == Outcome::failed) return false;
  if (outcome == Outcome::done && all_finite(x1)) {
    // Built in place (guaranteed elision into the placement new): an
    // assignment would copy the ~480-byte Evaluation member by member, 120–210
    // instructions per step by callgrind, a tenth of a field evaluation.
    static_assert(std::is_trivially_destructible_v<Evaluation>);
    ::new (&e1) Evaluation(f.evaluate(t1, x1));
  }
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
