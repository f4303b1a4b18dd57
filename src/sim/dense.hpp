// Dense output between two step points (docs/model.md §12): cubic Hermite from the
// states and the field at both ends, so that outputs and event location cost
// no field evaluation.
//   R^n parts (and every entry of a flat state; the rotor speeds of motor
//   lag, docs/model.md §15, zero without it): cubic Hermite from
//     (y_n, h f_n, y_{n+1}, h f_{n+1}).
//   R on SO(3): R(θ) = R_n exp(ξ(θ)^), ξ the cubic Hermite in so(3) with
//     ξ(0) = 0, ξ'(0) = hΩ_n, ξ(1) = L = log(R_nᵀR_{n+1}),
//     ξ'(1) = h·dexpinv_{−L}(Ω_{n+1})   (body-frame right action, exact),
//   so R(θ) stays on SO(3) and is exact for a constant body rate.
// Both are third order in h (local error O(h⁴)).
#pragma once

#include "lie/so3.hpp"
#include "model/state.hpp"

namespace quadbench {

// The cubic Hermite basis on θ ∈ [0, 1]: y(θ) = h00 y0 + h10 d0 + h01 y1 + h11 d1
// with d the end slopes scaled by the step.
struct HermiteBasis {
  double h00, h10, h01, h11;
  explicit HermiteBasis(double th) {
    const double t2 = th * th, t3 = t2 * th;
    h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    h10 = t3 - 2.0 * t2 + th;
    h01 = -2.0 * t3 + 3.0 * t2;
    h11 = t3 - t2;
  }
  template <class V>
  V operator()(const V& y0, const V& d0, const V& y1, const V& d1) const {
    return h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1;
  }
};

// One step's interpolant.  set() stores the ends; the rotation data (log
// and dexpinv, or the flat slopes) are computed on the first query of a
// step only, so a step with no output inside costs nothing.
class HermiteInterpolant {
 public:
  enum class Geometry { group, flat };
  explicit HermiteInterpolant(Geometry g = Geometry::group) : geometry_(g) {}
  void set_geometry(Geometry g) { geometry_ = g; }

  void set(double t0, const State& x0, const Tangent& f0, double t1, const State& x1, const Tangent& f1) {
    t0_ = t0;
    t1_ = t1;
    x0_ = &x0;
    x1_ = &x1;
    f0_ = &f0;
    f1_ = &f1;
    prepared_ = false;
  }

  void evaluate(double t, State& out) {
    const double h = t1_ - t0_;
    const double theta = h > 0.0 ? (t - t0_) / h : 1.0;
    if (!prepared_) prepare(h);
    const HermiteBasis b(theta);
    const State& x0 = *x0_;
    const State& x1 = *x1_;
    out.p = b(x0.p, Vec3(h * f0_->p_dot), x1.p, Vec3(h * f1_->p_dot));
    out.v = b(x0.v, Vec3(h * f0_->v_dot), x1.v, Vec3(h * f1_->v_dot));
    out.w = b(x0.w, Vec3(h * f0_->w_dot), x1.w, Vec3(h * f1_->w_dot));
    out.rotor_speed = b(x0.rotor_speed, Vec4(h * f0_->rotor_speed_dot), x1.rotor_speed, Vec4(h * f1_->rotor_speed_dot));
    if (geometry_ == Geometry::group) {
      const Vec3 xi = b.h10 * slope0_ + b.h01 * log_ + b.h11 * slope1_;
      out.R = x0.R * lie::exp(xi);
    } else {
      out.R = b(x0.R, R_slope0_, x1.R, R_slope1_);
    }
  }

 private:
  void prepare(double h) {
    if (geometry_ == Geometry::group) {
      log_ = lie::log(x0_->R.transpose() * x1_->R);
      slope0_ = h * f0_->omega;
      slope1_ = h * lie::dexpinv_exact(log_, f1_->omega);
    } else {
      // Ṙ = R Ω^ entry by entry: the flat method's own derivative.
      R_slope0_ = h * (x0_->R * lie::hat(f0_->omega));
      R_slope1_ = h * (x1_->R * lie::hat(f1_->omega));
    }
    prepared_ = true;
  }

  Geometry geometry_;
  double t0_ = 0.0, t1_ = 0.0;
  const State* x0_ = nullptr;
  const State* x1_ = nullptr;
  const Tangent* f0_ = nullptr;
  const Tangent* f1_ = nullptr;
  bool prepared_ = false;
  Vec3 log_ = Vec3::Zero(), slope0_ = Vec3::Zero(), slope1_ = Vec3::Zero();
  Mat3 R_slope0_ = Mat3::Zero(), R_slope1_ = Mat3::Zero();
};

}  // namespace quadbench
