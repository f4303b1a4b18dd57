// What the adaptive explicit Runge–Kutta codes share (rkmk45/dp45 in
// dormand_prince.cpp, rkmk853/dp853 in dop853.cpp, both on the stepper base
// of adaptive_rk.hpp): the increment of the whole state, x ⊕ U, the stage
// rate K, the error scales and Hairer's starting step.
//
// Group form (RKMK, docs/model.md §13): an increment holds p, v, u ∈ so(3) and Ω
// (12 numbers); x ⊕ U = (p + U_p, v + U_v, R·exp(u^), Ω + U_Ω), and the rate
// of u at a stage with increment U is the exact dexpinv_{−u}(Ω) for the
// body-frame right action (lie/so3.hpp).  Flat form: the 18 numbers of
// pack(x), added.  The form is a template parameter, so each stage
// combination, error norm and interpolant works on exactly the numbers its
// form integrates (12 or 18; an 18-number increment with six unused zeros
// would make rkmk45's vector work half as large again).  So is motor lag
// (Motors, docs/model.md §15): the four rotor speeds follow, Euclidean, as
// increment entries 12..15 (group) or 18..21 (flat, pack<22>), in the error
// norm like every other entry; without it the increment and the norm are
// the 12 or 18 numbers alone, as before motors existed.
#pragma once

#include "lie/so3.hpp"
#include "sim/field.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace quadbench::rk {

template <bool Group, bool Motors = false>
struct Chart;

// RKMK's chart u ↦ R·exp(u^) on the rotation; p, v, Ω (and the rotor
// speeds) add.
template <bool Motors>
struct Chart<true, Motors> {
  static constexpr int kDim = Motors ? 16 : 12;
  using Increment = Eigen::Matrix<double, kDim, 1>;

  // x ⊕ U.
  static State apply(const State& x, const Increment& U) {
    State y;
    y.p = x.p + U.template segment<3>(0);
    y.v = x.v + U.template segment<3>(3);
    y.R = x.R * lie::exp(U.template segment<3>(6));
    y.w = x.w + U.template segment<3>(9);
    if constexpr (Motors) y.rotor_speed = x.rotor_speed + U.template segment<4>(12);
    return y;
  }
  // K: the rate of the increment at stage state Y = x ⊕ U with field F.
  static Increment rate(const State&, const Tangent& F, const Increment& U) {
    Increment K;
    K.template segment<3>(0) = F.p_dot;
    K.template segment<3>(3) = F.v_dot;
    K.template segment<3>(6) = lie::dexpinv_exact(U.template segment<3>(6), F.omega);
    K.template segment<3>(9) = F.w_dot;
    if constexpr (Motors) K.template segment<4>(12) = F.rotor_speed_dot;
    return K;
  }
  // The error weights atol + rtol·max(|y0|, |y1|), in increment order; for
  // the algebra components the size is 1, that of R's columns.
  static void error_scales(const State& x0, const State& x1, double atol, double rtol, Increment& scale) {
    for (int k = 0; k < 3; ++k) {
      scale(k) = atol + rtol * std::max(std::abs(x0.p(k)), std::abs(x1.p(k)));
      scale(3 + k) = atol + rtol * std::max(std::abs(x0.v(k)), std::abs(x1.v(k)));
      scale(6 + k) = atol + rtol * 1.0;
      scale(9 + k) = atol + rtol * std::max(std::abs(x0.w(k)), std::abs(x1.w(k)));
    }
    if constexpr (Motors)
      for (int k = 0; k < 4; ++k)
        scale(12 + k) = atol + rtol * std::max(std::abs(x0.rotor_speed(k)), std::abs(x1.rotor_speed(k)));
  }
  // Exponentials one x ⊕ U costs (the `exponentials` counter).
  static constexpr int kExponentialsPerApply = 1;
};

// The flat embedding: the 18 (with motors 22) numbers of pack(x), added.
template <bool Motors>
struct Chart<false, Motors> {
  static constexpr int kDim = Motors ? kMotorStateSize : kStateSize;
  using Increment = FlatVector<kDim>;

  static State apply(const State& x, const Increment& U) { return unpack(Increment(pack<kDim>(x) + U)); }
  static Increment rate(const State& Y, const Tangent& F, const Increment&) { return flat_derivative<kDim>(Y, F); }
  static void error_scales(const State& x0, const State& x1, double atol, double rtol, Increment& scale) {
    const Increment y0 = pack<kDim>(x0), y1 = pack<kDim>(x1);
    for (int k = 0; k < kDim; ++k) scale(k) = atol + rtol * std::max(std::abs(y0(k)), std::abs(y1(k)));
  }
  static constexpr int kExponentialsPerApply = 0;
};

// Hairer's starting step (Solving ODEs I, §II.4, and HINIT in dopri5.f /
// dop853.f) for a method of order `order`: one Euler probe of size h0 along
// K0 (one field evaluation, counted by `field`), then
// h = min(100·h0, (0.01 / max(|f0|, |f'|))^(1/order), span).  The norms
// are over the flat packing, 18 numbers or with motors 22.
template <bool Group, bool Motors>
double initial_step(const FieldContext& field, double t0, const State& x0, const Tangent& f0_tangent,
                    const typename Chart<Group, Motors>::Increment& K0, double span, double atol, double rtol,
                    int order) {
  constexpr int n = Motors ? kMotorStateSize : kStateSize;
  const FlatVector<n> y0 = pack<n>(x0);
  const FlatVector<n> f0 = flat_derivative<n>(x0, f0_tangent);
  double d0 = 0.0, d1 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double sc = atol + rtol * std::abs(y0(k));
    d0 += (y0(k) / sc) * (y0(k) / sc);
    d1 += (f0(k) / sc) * (f0(k) / sc);
  }
  d0 = std::sqrt(d0 / n);
  d1 = std::sqrt(d1 / n);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, span);
  const State x_probe = Chart<Group, Motors>::apply(x0, h0 * K0);
  field.count_exponentials(Chart<Group, Motors>::kExponentialsPerApply);
  const Tangent f_probe = field(t0 + h0, x_probe);
  const FlatVector<n> f1 = flat_derivative<n>(x_probe, f_probe);
  double d2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double sc = atol + rtol * std::abs(y0(k));
    d2 += ((f1(k) - f0(k)) / sc) * ((f1(k) - f0(k)) / sc);
  }
  d2 = std::sqrt(d2 / n) / h0;
  const double h1 = std::max(d1, d2) <= 1e-15 ? std::max(1e-6, h0 * 1e-3)
                                              : std::pow(0.01 / std::max(d1, d2), 1.0 / order);
  return std::min({100.0 * h0, h1, span});
}

}  // namespace quadbench::rk
