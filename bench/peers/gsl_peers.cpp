// GSL odeiv2 peers behind quadbench's driver (peer.hpp): rk4 at a fixed step;
// rk8pd and msbdf through a gsl_odeiv2_driver's evolve/control/step objects
// (y_new control: |err_i| ≤ atol + rtol|y_i|), gsl_odeiv2_evolve_apply one
// step at a time, never past the limit; reset at every restart (first trial
// step settings.dt, or the distance to the limit if shorter).
#include "peers/adapters.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <gsl/gsl_version.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace quadbench::peers {

std::string gsl_version() { return GSL_VERSION; }

namespace {

// GSL's default error handler aborts; the peers report failures instead.
const bool gsl_handler_off = [] {
  gsl_set_error_handler_off();
  return true;
}();

struct Params {
  const FlatField* field = nullptr;
  std::string reason;
};

int gsl_field(double t, const double y[], double dydt[], void* p) {
  auto* params = static_cast<Params*>(p);
  try {
    if (!params->field->eval(t, y, dydt)) {
      params->reason = params->field->reason();
      return GSL_EBADFUNC;  // stops the integration at once
    }
    return GSL_SUCCESS;
  } catch (const std::exception& e) {  // never unwind through GSL's C frames
    params->reason = e.what();
    return GSL_EBADFUNC;
  }
}

// Central-difference Jacobian ∂f/∂y (row-major, dfdy[i·18 + j] = ∂f_i/∂y_j)
// and ∂f/∂t: 2·18 + 2 field evaluations, step cbrt(ε)·max(1, |y_j|).
int gsl_jacobian(double t, const double y[], double* dfdy, double dfdt[], void* p) {
  auto* params = static_cast<Params*>(p);
  Counters& c = params->field->counters();
  const long before = c.rhs_evals;
  constexpr int n = kStateSize;
  const double step = std::cbrt(std::numeric_limits<double>::epsilon());
  double yp[n], fp[n], fm[n];
  std::copy(y, y + n, yp);
  for (int j = 0; j < n; ++j) {
    const double h = step * std::max(1.0, std::abs(y[j]));
    yp[j] = y[j] + h;
    const double hp = yp[j] - y[j];  // the step actually taken (exact in binary)
    if (gsl_field(t, yp, fp, p) != GSL_SUCCESS) return GSL_EBADFUNC;
    yp[j] = y[j] - hp;
    if (gsl_field(t, yp, fm, p) != GSL_SUCCESS) return GSL_EBADFUNC;
    yp[j] = y[j];
    for (int i = 0; i < n; ++i) dfdy[i * n + j] = (fp[i] - fm[i]) / (2.0 * hp);
  }
  const double ht = step * std::max(1.0, std::abs(t));
  if (gsl_field(t + ht, y, fp, p) != GSL_SUCCESS) return GSL_EBADFUNC;
  if (gsl_field(t - ht, y, fm, p) != GSL_SUCCESS) return GSL_EBADFUNC;
  for (int i = 0; i < n; ++i) dfdt[i] = (fp[i] - fm[i]) / (2.0 * ht);
  ++c.jacobian_evals;
  c.rhs_evals_jacobian += c.rhs_evals - before;
  return GSL_SUCCESS;
}

struct DriverDeleter {
  void operator()(gsl_odeiv2_driver* d) const { gsl_odeiv2_driver_free(d); }
};
struct StepDeleter {
  void operator()(gsl_odeiv2_step* s) const { gsl_odeiv2_step_free(s); }
};

std::string gsl_failure(const std::string& name, const char* call, int status, const Params& params) {
  return name + ": " + call + ": " + gsl_strerror(status) + (params.reason.empty() ? "" : " (" + params.reason + ")");
}

class GslAdaptive final : public PeerStepper {
 public:
  GslAdaptive(std::string name, const gsl_odeiv2_step_type* type, bool with_jacobian, const RunSettings& settings)
      : name_(std::move(name)), system_{gsl_field, with_jacobian ? gsl_jacobian : nullptr, kStateSize, &params_} {
    driver_.reset(gsl_odeiv2_driver_alloc_y_new(&system_, type, settings.dt, settings.atol, settings.rtol));
    if (!driver_) throw std::runtime_error(name_ + ": gsl_odeiv2_driver_alloc_y_new failed");
  }
  bool has_dense_output() const override { return false; }
  void finish(Counters& counters) override { counters.error_test_failures += failed_; }

 protected:
  void start(double) override {
    params_.field = &field();
    gsl_odeiv2_driver* d = driver_.get();
    failed_ += static_cast<long>(d->e->failed_steps);
    gsl_odeiv2_driver_reset(d);  // restart: no history carried over the event
    fresh_ = true;
  }
  bool advance(double t_limit) override {
    gsl_odeiv2_driver* d = driver_.get();
    if (fresh_) {
      gsl_odeiv2_driver_reset_hstart(d, std::min(settings_->dt, t_limit - t0_));
      fresh_ = false;
    }
    double t = t0_;
    const int status = gsl_odeiv2_evolve_apply(d->e, d->c, d->s, &system_, &t, t_limit, &d->h, y1_.data());
    if (status != GSL_SUCCESS) {
      failure_ = gsl_failure(name_, "gsl_odeiv2_evolve_apply", status, params_);
      return false;
    }
    t1_ = close_in_time(t, t_limit) ? t_limit : t;
    return true;
  }
  void dense(double, Flat&) override {}

 private:
  std::string name_;
  Params params_;
  gsl_odeiv2_system system_;
  std::unique_ptr<gsl_odeiv2_driver, DriverDeleter> driver_;
  bool fresh_ = true;
  long failed_ = 0;
};

class GslRk4 final : public PeerStepper {
 public:
  GslRk4() : system_{gsl_field, nullptr, kStateSize, &params_} {
    stepper_.reset(gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk4, kStateSize));
    if (!stepper_) throw std::runtime_error("gsl-rk4: gsl_odeiv2_step_alloc failed");
  }

 protected:
  void start(double t) override {
    params_.field = &field();
    gsl_odeiv2_step_reset(stepper_.get());
    grid_ = {t, settings_->dt, 0};
  }
  bool advance(double t_limit) override {
    const double t_next = grid_.next(t_limit);
    if (!apply(y1_, t_next - t0_)) return false;
    t1_ = t_next;
    return true;
  }
  // Outputs inside a step: a partial step from its start (counted).
  void dense(double t, Flat& y) override {
    if (!apply(y, t - t0_)) throw std::runtime_error(failure_);
  }

 private:
  bool apply(Flat& y, double h) {
    double yerr[kStateSize];
    const int status = gsl_odeiv2_step_apply(stepper_.get(), t0_, h, y.data(), yerr, nullptr, nullptr, &system_);
    if (status != GSL_SUCCESS) {
      failure_ = gsl_failure("gsl-rk4", "gsl_odeiv2_step_apply", status, params_);
      return false;
    }
    return true;
  }
  Params params_;
  gsl_odeiv2_system system_;
  std::unique_ptr<gsl_odeiv2_step, StepDeleter> stepper_;
  FixedGrid grid_;
};

}  // namespace

RunResult run_gsl_rk4(const ClosedLoop& loop, const RunSettings& settings) {
  if (!(settings.dt > 0.0) || !std::isfinite(settings.dt)) throw std::invalid_argument("gsl-rk4: dt must be > 0");
  GslRk4 stepper;
  return run_peer("gsl-rk4", loop, settings, stepper);
}

RunResult run_gsl_rk8pd(const ClosedLoop& loop, const RunSettings& settings) {
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0)) throw std::invalid_argument("gsl-rk8pd: rtol and atol must be > 0");
  GslAdaptive stepper("gsl-rk8pd", gsl_odeiv2_step_rk8pd, false, settings);
  return run_peer("gsl-rk8pd", loop, settings, stepper);
}

RunResult run_gsl_msbdf(const ClosedLoop& loop, const RunSettings& settings) {
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0)) throw std::invalid_argument("gsl-msbdf: rtol and atol must be > 0");
  GslAdaptive stepper("gsl-msbdf", gsl_odeiv2_step_msbdf, true, settings);
  return run_peer("gsl-msbdf", loop, settings, stepper);
}

}  // namespace quadbench::peers
