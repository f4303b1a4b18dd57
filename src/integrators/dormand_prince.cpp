// Dormand & Prince (1980) 5(4), FSAL, 7 stages (6 new evaluations per step),
// the coefficients of Hairer, Nørsett & Wanner, Solving ODEs I, Table II.5.2,
// with the 4th-order continuous extension of Hairer's DOPRI5 (contd5).
//
// Group form (rkmk45): the increments live in the algebra; for the rotation
//   U_i = h Σ_j a_ij K_j,  Y_i = y·exp(U_i),  F_i = f(t + c_i h, Y_i),
//   K_i = dexpinv_{−U_i}(Ω(F_i))  (exact, body-frame right action),
// and p, v, Ω add (K_i = F_i).  y⁺ = y·exp(h Σ b_i K_i); the 7th stage is
// at Y_7 = y⁺ (a_7j = b_j), so its field is the next step's first stage.
// Flat form (dp45): the same tableau on the 18 numbers of pack(x).
//
// Error: e = h Σ (b_i − b̂_i) K_i, scaled per component by atol + rtol·|y|
// (for the three algebra components |y| := 1, the size of R's columns),
// RMS norm.  Step control: Hairer's PI controller (β = 0.04, α = 0.2 − 0.75β,
// safety 0.9, factor limits [0.2, 10]); after a rejection the step does not
// grow.  First step: Hairer's estimate (one extra evaluation, counted).
#include "integrators/dormand_prince.hpp"

#include "integrators/rk_increment.hpp"
#include "lie/so3.hpp"
#include "sim/driver.hpp"
#include "sim/stepper.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadbench {
namespace {

constexpr int kStages = 7;
constexpr std::array<double, kStages> c = {0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0};
constexpr double a[kStages][kStages] = {
    {0, 0, 0, 0, 0, 0, 0},
    {1.0 / 5.0, 0, 0, 0, 0, 0, 0},
    {3.0 / 40.0, 9.0 / 40.0, 0, 0, 0, 0, 0},
    {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0, 0, 0, 0},
    {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0, 0, 0},
    {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0, 0},
    {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0}};
// b = a[6] (FSAL); e = b − b̂.
constexpr std::array<double, kStages> e = {71.0 / 57600.0,      0.0, -71.0 / 16695.0, 71.0 / 1920.0,
                                           -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0};
// Dense output (Hairer's contd5): d_i.
constexpr std::array<double, kStages> d = {-12715105075.0 / 11282082432.0, 0.0, 87487479700.0 / 32700410799.0,
                                           -10690763975.0 / 1880347072.0,  701980252875.0 / 199316789632.0,
                                           -1453857185.0 / 822651844.0,    69997945.0 / 29380423.0};

// An increment of the whole state (integrators/rk_increment.hpp).
using rk::Increment;

class DormandPrinceStepper final : public Stepper {
 public:
  DormandPrinceStepper(bool group, double fixed_step) : group_(group), fixed_(fixed_step) {}

  void bind(const FieldContext& field, const RunSettings& settings) override {
    field_ = &field;
    rtol_ = settings.rtol;
    atol_ = settings.atol;
  }
  void restart(double t, const State& x, const Evaluation& at_x) override {
    t1_ = t;
    x1_ = x;
    e1_ = at_x;
    err_old_ = 1e-4;
    origin_ = t;
    k_ = 0;
    // The step size survives an event (a restart needs no new estimate);
    // only the very first step is estimated.
  }

  bool step(double t_limit, std::string& reason) override {
    t0_ = t1_;
    x0_ = x1_;
    e0_ = e1_;
    K_[0] = increment_rate(x0_, e0_.tangent, Increment::Zero());
    if (fixed_ > 0.0) h_ = origin_ + static_cast<double>(k_ + 1) * fixed_ - t0_;
    if (h_ == 0.0) h_ = initial_step(t_limit);
    bool rejected = false;
    for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
      double h = std::min(h_, t_limit - t0_);
      const bool to_limit = h >= t_limit - t0_ || close_in_time(t0_ + h, t_limit);
      if (to_limit) h = t_limit - t0_;
      if (!(h > 1e-14 * std::max(1.0, std::abs(t0_)))) {
        std::ostringstream s;
        s << "step size underflow: h = " << h << " at t = " << t0_;
        reason = s.str();
        return false;
      }
      Increment U;
      for (int i = 1; i < kStages; ++i) {
        U.setZero();
        for (int j = 0; j < i; ++j)
          if (a[i][j] != 0.0) U += (h * a[i][j]) * K_[j];
        const double ti = i == kStages - 1 ? t0_ + h : t0_ + c[i] * h;
        const State Yi = apply(x0_, U);
        if (i == kStages - 1) {
          x_try_ = Yi;
          if (!finite(Yi)) break;
          e_try_ = field_->evaluate(to_limit ? t_limit : ti, Yi);
          K_[i] = increment_rate(Yi, e_try_.tangent, U);
        } else {
          K_[i] = increment_rate(Yi, (*field_)(ti, Yi), U);
        }
        if (i == kStages - 1) U_ = U;
      }
      if (group_) field_->count_exponentials(kStages);
      const double err = finite(x_try_) ? (fixed_ > 0.0 ? 0.0 : error_norm(h)) : HUGE_VAL;
      if (fixed_ > 0.0 && err == 0.0) {
        ++k_;
        accept(h, to_limit ? t_limit : t0_ + h);
        return true;
      }
      if (err <= 1.0) {
        // Hairer's PI controller on acceptance.
        const double fac11 = std::pow(err, kAlpha);
        double fac = fac11 / std::pow(err_old_, kBeta) / kSafety;
        fac = std::clamp(fac, 1.0 / kMaxFactor, 1.0 / kMinFactor);
        double h_new = h / fac;
        if (rejected) h_new = std::min(h_new, h);
        err_old_ = std::max(err, 1e-4);
        // A step cut short by the limit keeps the natural size for later.
        h_ = to_limit ? std::max(h_new, h_) : h_new;
        accept(h, to_limit ? t_limit : t0_ + h);
        return true;
      }
      ++field_->counters().rejected_steps;
      rejected = true;
      const double fac11 = std::isfinite(err) ? std::pow(err, kAlpha) : 1.0 / kMinFactor * kSafety;
      h_ = h / std::min(1.0 / kMinFactor, fac11 / kSafety);
    }
    std::ostringstream s;
    s << kMaxAttempts << " rejected steps in a row at t = " << t0_;
    reason = s.str();
    return false;
  }

  double t_begin() const override { return t0_; }
  double t_end() const override { return t1_; }
  const State& x_end() const override { return x1_; }
  const Evaluation* end_evaluation() const override { return &e1_; }

  // u(θ) = θ(U + (1−θ)(r3 + θ(r4 + (1−θ) r5))) with r3 = hK1 − U,
  // r4 = U − hK7 − r3, r5 = h Σ d_i K_i (contd5 with y0 → 0 in the algebra);
  // then y(θ) = y_n ⊕ u(θ).
  void interpolate(double t, State& x) override {
    if (t <= t0_) {
      x = x0_;
      return;
    }
    if (t >= t1_) {
      x = x1_;
      return;
    }
    const double h = h_last_;
    if (!dense_ready_) {
      r3_ = h * K_[0] - U_;
      r4_ = U_ - h * K_[kStages - 1] - r3_;
      r5_.setZero();
      for (int i = 0; i < kStages; ++i)
        if (d[i] != 0.0) r5_ += (h * d[i]) * K_[i];
      dense_ready_ = true;
    }
    const double th = (t - t0_) / (t1_ - t0_);
    const double th1 = 1.0 - th;
    const Increment u = th * (U_ + th1 * (r3_ + th * (r4_ + th1 * r5_)));
    x = apply(x0_, u);
    if (group_) field_->count_exponentials(1);
  }

 private:
  static constexpr int kMaxAttempts = 100;
  static constexpr double kBeta = 0.04;
  static constexpr double kAlpha = 0.2 - 0.75 * kBeta;
  static constexpr double kSafety = 0.9;
  static constexpr double kMinFactor = 0.2, kMaxFactor = 10.0;

  // The trial step of size h becomes the step [t0, t1].
  void accept(double h, double t1) {
    t1_ = t1;
    x1_ = x_try_;
    e1_ = e_try_;
    h_last_ = h;
    dense_ready_ = false;
  }

  State apply(const State& x, const Increment& U) const { return rk::apply(group_, x, U); }
  Increment increment_rate(const State& Y, const Tangent& F, const Increment& U) const {
    return rk::rate(group_, Y, F, U);
  }
  static bool finite(const State& x) { return rk::finite(x); }
  // Scaled RMS norm of h Σ e_i K_i over the integrated components.
  double error_norm(double h) const {
    Increment err = Increment::Zero();
    for (int i = 0; i < kStages; ++i)
      if (e[i] != 0.0) err += (h * e[i]) * K_[i];
    Increment scale;
    const int n = rk::error_scales(group_, x0_, x_try_, atol_, rtol_, scale);
    double sum = 0.0;
    for (int k = 0; k < n; ++k) sum += (err(k) / scale(k)) * (err(k) / scale(k));
    return std::sqrt(sum / n);
  }
  double initial_step(double t_limit) {
    return rk::initial_step(group_, *field_, t0_, x0_, e0_.tangent, K_[0], t_limit - t0_, atol_, rtol_, 5);
  }

  bool group_;
  double fixed_;     // > 0: fixed step t_origin + k·fixed (no error control)
  double origin_ = 0.0;
  long k_ = 0;
  const FieldContext* field_ = nullptr;
  double rtol_ = 1e-6, atol_ = 1e-6;
  double t0_ = 0.0, t1_ = 0.0, h_ = 0.0, h_last_ = 0.0, err_old_ = 1e-4;
  State x0_, x1_, x_try_;
  Evaluation e0_, e1_, e_try_;
  std::array<Increment, kStages> K_;
  Increment U_ = Increment::Zero(), r3_, r4_, r5_;
  bool dense_ready_ = false;
};

}  // namespace

RunResult DormandPrinceIntegrator::run(const ClosedLoop& loop, const RunSettings& settings) const {
  if (!(settings.rtol > 0.0) || !(settings.atol > 0.0))
    throw std::invalid_argument(name_ + ": rtol and atol must be > 0");
  if (settings.project) throw std::invalid_argument(name_ + " has no projection option");
  DormandPrinceStepper stepper(geometry_ == Geometry::group, 0.0);
  return integrate(loop, settings, stepper, name_);
}

RunResult DormandPrinceIntegrator::run_fixed_step(const ClosedLoop& loop, const RunSettings& settings) const {
  if (!(settings.dt > 0.0)) throw std::invalid_argument(name_ + " at a fixed step: dt must be > 0");
  DormandPrinceStepper stepper(geometry_ == Geometry::group, settings.dt);
  return integrate(loop, settings, stepper, name_);
}

}  // namespace quadbench
