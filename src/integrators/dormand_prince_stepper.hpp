// Dormand & Prince (1980) 5(4), FSAL, 7 stages (6 new evaluations per step),
// the coefficients of Hairer, Nørsett & Wanner, Solving ODEs I, Table II.5.2,
// with the 4th-order continuous extension of Hairer's DOPRI5 (contd5).
//
// Group form (rkmk45): the increments live in the algebra; for the rotation
//   U_i = h Σ_j a_ij K_j,  Y_i = y·exp(U_i),  F_i = f(t + c_i h, Y_i),
//   K_i = dexpinv_{−U_i}(Ω(F_i))  (exact, body-frame right action),
// and p, v, Ω add (K_i = F_i).  y⁺ = y·exp(h Σ b_i K_i); the 7th stage is
// at Y_7 = y⁺ (a_7j = b_j), so its field is the next step's first stage.
// Flat form (dp45): the same tableau on the 18 numbers of pack(x) (22 with
// the rotor speeds of motor lag, docs/model.md §15).
// The adaptive step loop is the shared one of adaptive_rk.hpp; the
// Integrator is adaptive_rk_integrator.hpp's.
//
// Error: e = h Σ (b_i − b̂_i) K_i, scaled per component by atol + rtol·|y|
// (for the three algebra components |y| := 1, the size of R's columns),
// RMS norm.  Step control: Hairer's PI controller (β = 0.04, α = 0.2 − 0.75β,
// safety 0.9, factor limits [0.2, 10]); after a rejection the step does not
// grow.  First step: Hairer's estimate (one extra evaluation, counted).
//
// The stepper is a template over the form (group or flat) and motor lag
// (docs/model.md §15); each motor case is instantiated in a file of its
// own, dormand_prince.cpp without and dormand_prince_motors.cpp with the rotor
// speeds, so that the 18-number path compiles in a file as large as it was
// before motors existed (and is inlined as it was).
#pragma once

#include "integrators/adaptive_rk.hpp"
#include "integrators/static_sums.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace quadbench::dopri5 {

inline constexpr int kStages = 7;
inline constexpr std::array<double, kStages> c = {0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0};
inline constexpr double a[kStages][kStages] = {
    {0, 0, 0, 0, 0, 0, 0},
    {1.0 / 5.0, 0, 0, 0, 0, 0, 0},
    {3.0 / 40.0, 9.0 / 40.0, 0, 0, 0, 0, 0},
    {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0, 0, 0, 0},
    {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0, 0, 0},
    {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0, 0},
    {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0}};
// b = a[6] (FSAL); e = b − b̂.
inline constexpr std::array<double, kStages> e = {71.0 / 57600.0,      0.0, -71.0 / 16695.0, 71.0 / 1920.0,
                                           -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0};
// Dense output (Hairer's contd5): d_i.
inline constexpr std::array<double, kStages> d = {-12715105075.0 / 11282082432.0, 0.0, 87487479700.0 / 32700410799.0,
                                           -10690763975.0 / 1880347072.0,  701980252875.0 / 199316789632.0,
                                           -1453857185.0 / 822651844.0,    69997945.0 / 29380423.0};

// Dormand–Prince 5(4) on the adaptive stepper base (adaptive_rk.hpp),
// in the group (Group = true) or the flat form.
template <bool Group, bool Motors>
class DormandPrinceStepper final
    : public rk::AdaptiveRkStepper<Group, Motors, kStages, DormandPrinceStepper<Group, Motors>> {
  using Base = rk::AdaptiveRkStepper<Group, Motors, kStages, DormandPrinceStepper<Group, Motors>>;
  using typename Base::Increment;
  using Base::apply, Base::field_, Base::K_, Base::U_, Base::t0_, Base::t1_, Base::x0_, Base::x1_,
      Base::x_try_, Base::e1_, Base::h_last_, Base::dense_ready_, Base::evaluate_end;

 public:
  static constexpr int kOrder = 5;
  // dopri5.f's controller: β = 0.04, α = 0.2 − 0.75β, safety 0.9, h_new/h ∈ [0.2, 10].
  static constexpr rk::StepControl kControl = {0.2 - 0.75 * 0.04, 0.04, 0.9, 0.2, 10.0};

  explicit DormandPrinceStepper(double fixed_step) : Base(fixed_step) {}

  // Stages 2–7; the 7th is at y⁺ = y ⊕ U (a_7j = b_j), so its field is the
  // next step's first stage (FSAL).  Each stage sum is one expression over
  // the row's nonzero a_ij (static_sums.hpp), as in the fixed-step kernels,
  // not a runtime loop over the row (bench/FIELD_SPEEDUP.md,
  // 'integrators/dormand_prince.cpp').
  double trial(double h, double t_end) {
    Increment U;
    static_for<kStages - 2>([&](auto s) {
      constexpr int i = s + 1;
      weighted_sum<i, TableRow<a, i>>(h, K_, U);
      const State Yi = apply(x0_, U);
      K_[i] = Base::C::rate(Yi, (*field_)(t0_ + c[i] * h, Yi), U);
    });
    constexpr int last = kStages - 1;
    weighted_sum<last, TableRow<a, last>>(h, K_, U);
    x_try_ = apply(x0_, U);
    if (!all_finite(x_try_)) return HUGE_VAL;
    evaluate_end(t_end, x_try_);  // the trial's end; kept if the step is accepted
    K_[last] = Base::C::rate(x_try_, e1_->tangent, U);
    U_ = U;
    if (this->at_fixed_step()) return 0.0;
    // e = h Σ (b_i − b̂_i) K_i, scaled RMS norm.
    Increment err;
    weighted_sum<kStages, TableEntries<e>>(h, K_, err);
    return this->rms_norm(err);
  }
  void on_accept(double) {}  // trial() built the end evaluation

  // u(θ) = θ(U + (1−θ)(r3 + θ(r4 + (1−θ) r5))) with r3 = hK1 − U,
  // r4 = U − hK7 − r3, r5 = h Σ d_i K_i (contd5 with y0 → 0 in the algebra);
  // then y(θ) = y_n ⊕ u(θ).
  void interpolate(double t, State& x) override {
    if (!Stepper::inside_step(t, t0_, x0_, t1_, x1_, x)) return;
    const double h = h_last_;
    if (!dense_ready_) {
      r3_ = h * K_[0] - U_;
      r4_ = U_ - h * K_[kStages - 1] - r3_;
      weighted_sum<kStages, TableEntries<d>>(h, K_, r5_);
      dense_ready_ = true;
    }
    const double th = (t - t0_) / (t1_ - t0_);
    const double th1 = 1.0 - th;
    const Increment u = th * (U_ + th1 * (r3_ + th * (r4_ + th1 * r5_)));
    x = apply(x0_, u);
  }

 private:
  Increment r3_, r4_, r5_;
};

}  // namespace quadbench::dopri5
