// What the adaptive explicit Runge–Kutta codes share (rkmk45/dp45 in
// dormand_prince.cpp, rkmk853/dp853 in dop853.cpp): the increment of the
// whole state, x ⊕ U, the stage rate K, the error scales and Hairer's
// starting step.
//
// Group form (RKMK, SPEC §13): an increment holds p, v, u ∈ so(3), Ω and
// three unused numbers; x ⊕ U = (p + U_p, v + U_v, R·exp(u^), Ω + U_Ω), and
// the rate of u at a stage with increment U is the exact dexpinv_{−u}(Ω)
// for the body-frame right action (lie/so3.hpp).  Flat form: the 18
// numbers of pack(x), added.
#pragma once

#include "lie/so3.hpp"
#include "sim/field.hpp"

#include <algorithm>
#include <cmath>

namespace quadbench::rk {

using Increment = FlatState;

inline bool finite(const State& x) {
  return x.p.allFinite() && x.v.allFinite() && x.R.allFinite() && x.w.allFinite();
}

// x ⊕ U.
inline State apply(bool group, const State& x, const Increment& U) {
  if (!group) return unpack(FlatState(pack(x) + U));
  State y;
  y.p = x.p + U.segment<3>(0);
  y.v = x.v + U.segment<3>(3);
  y.R = x.R * lie::exp(U.segment<3>(6));
  y.w = x.w + U.segment<3>(9);
  return y;
}

// K: the rate of the increment at stage state Y = x ⊕ U with field F.
inline Increment rate(bool group, const State& Y, const Tangent& F, const Increment& U) {
  if (!group) return flat_derivative(Y, F);
  Increment K = Increment::Zero();
  K.segment<3>(0) = F.p_dot;
  K.segment<3>(3) = F.v_dot;
  K.segment<3>(6) = lie::dexpinv_exact(U.segment<3>(6), F.omega);
  K.segment<3>(9) = F.w_dot;
  return K;
}

// The error weights atol + rtol·max(|y0|, |y1|) of the integrated
// components, in increment order; returns how many there are (12 in the
// group form: p, v, u, Ω — for u the size is 1, that of R's columns; 18
// flat).
inline int error_scales(bool group, const State& x0, const State& x1, double atol, double rtol,
                        Increment& scale) {
  const FlatState y0 = pack(x0), y1 = pack(x1);
  const int n = group ? 12 : kStateSize;
  for (int k = 0; k < n; ++k) {
    double size = 1.0;  // algebra components: |R e_i| = 1
    if (!group || k < 6 || k >= 9) {
      // Group form: k indexes p, v (0–5), u (6–8), Ω (9–11 ↔ flat 15–17).
      const int flat = group && k >= 9 ? k + 6 : k;
      size = std::max(std::abs(y0(flat)), std::abs(y1(flat)));
    }
    scale(k) = atol + rtol * size;
  }
  return n;
}

// Hairer's starting step (Solving ODEs I, §II.4, and HINIT in dopri5.f /
// dop853.f) for a method of order `order`: one Euler probe of size h0 along
// K0 (one field evaluation, counted by `field`), then
// h = min(100·h0, (0.01 / max(|f0|, |f'|))^(1/order), span).
inline double initial_step(bool group, const FieldContext& field, double t0, const State& x0, const Tangent& f0_tangent,
                           const Increment& K0, double span, double atol, double rtol, int order) {
  const FlatState y0 = pack(x0);
  const FlatState f0 = flat_derivative(x0, f0_tangent);
  double d0 = 0.0, d1 = 0.0;
  for (int k = 0; k < kStateSize; ++k) {
    const double sc = atol + rtol * std::abs(y0(k));
    d0 += (y0(k) / sc) * (y0(k) / sc);
    d1 += (f0(k) / sc) * (f0(k) / sc);
  }
  d0 = std::sqrt(d0 / kStateSize);
  d1 = std::sqrt(d1 / kStateSize);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, span);
  const State x_probe = apply(group, x0, h0 * K0);
  const Tangent f_probe = field(t0 + h0, x_probe);
  const FlatState f1 = flat_derivative(x_probe, f_probe);
  double d2 = 0.0;
  for (int k = 0; k < kStateSize; ++k) {
    const double sc = atol + rtol * std::abs(y0(k));
    d2 += ((f1(k) - f0(k)) / sc) * ((f1(k) - f0(k)) / sc);
  }
  d2 = std::sqrt(d2 / kStateSize) / h0;
  const double h1 = std::max(d1, d2) <= 1e-15 ? std::max(1e-6, h0 * 1e-3)
                                              : std::pow(0.01 / std::max(d1, d2), 1.0 / order);
  return std::min({100.0 * h0, h1, span});
}

}  // namespace quadbench::rk
