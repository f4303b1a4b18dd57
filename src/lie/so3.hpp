// SO(3) and unit-quaternion utilities (header-only).
//
// Convention, stated once for the whole project (docs/model.md §1): R maps body
// vectors to world vectors and the attitude kinematics are right-trivialised
// in the body frame, Ṙ = R·hat(Ω).  So a body-frame increment u acts on the
// right: R⁺ = R·exp(hat(u)).  Quaternions are Hamilton, scalar first, active
// body-to-world, q̇ = ½ q ⊗ (0, Ω).
//
// Eigen's AngleAxis/Quaternion cover the conversions; the functions here add
// the pieces Eigen lacks (hat/vee, a log with near-π care, the series-safe
// exp for tiny angles, dexpinv) and fix the conventions in one place.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace quadbench::lie {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// hat(w)·v = w × v.
inline Mat3 hat(const Vec3& w) {
  Mat3 m;
  m << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return m;
}

// Inverse of hat on the skew part; for a general matrix this reads the
// skew-symmetric part's vector (½ of the antisymmetric differences).
inline Vec3 vee(const Mat3& m) {
  return Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)) * 0.5;
}

// Rodrigues: exp(hat(w)) = I + a·W + b·W², a = sin θ/θ, b = (1 − cos θ)/θ²,
// and W² = w·wᵀ − θ²·I.  Below θ = 1 both coefficients come from their
// Taylor series in t = θ², which also avoids 0/0 at θ = 0 and needs neither
// the square root nor sin/cos, because the group integrators take one
// exponential per stage and per interpolated row and libm's sincos was a
// large part of one (see bench/FIELD_SPEEDUP.md, 'lie/so3.hpp').  A stage's
// increment is small, so below θ = 0.1 five terms suffice (k = 0..4; the
// first omitted ones, t⁵/11! ≤ 2.5e-18 and t⁵/12! ≤ 2.1e-19, are below a
// fiftieth of an ulp), summed by Estrin's scheme — three dependent
// multiply-adds instead of Horner's eight — because the exponential sits on
// the critical path between a stage and its field evaluation, so its
// latency, not its operation count, is what a step waits for.  Up to
// θ = 1, nine terms by Horner (1/19!, 1/20! omitted: below 1e-17
// relative); above, the closed forms, which lose at most a few ulp.
inline Mat3 exp(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  double a, b;
  if (theta2 < 1e-2) {
    const double t = theta2, t2 = t * t;
    a = (1.0 - t * (1.0 / 6.0)) + t2 * ((1.0 / 120.0 - t * (1.0 / 5040.0)) + t2 * (1.0 / 362880.0));
    b = (0.5 - t * (1.0 / 24.0)) + t2 * ((1.0 / 720.0 - t * (1.0 / 40320.0)) + t2 * (1.0 / 3628800.0));
  } else if (theta2 < 1.0) {
    constexpr double ka[9] = {1.0,
                              -1.0 / 6.0,
                              1.0 / 120.0,
                              -1.0 / 5040.0,
                              1.0 / 362880.0,
                              -1.0 / 39916800.0,
                              1.0 / 6227020800.0,
                              -1.0 / 1307674368000.0,
                              1.0 / 355687428096000.0};
    constexpr double kb[9] = {1.0 / 2.0,
                              -1.0 / 24.0,
                              1.0 / 720.0,
                              -1.0 / 40320.0,
                              1.0 / 3628800.0,
                              -1.0 / 479001600.0,
                              1.0 / 87178291200.0,
                              -1.0 / 20922789888000.0,
                              1.0 / 6402373705728000.0};
    a = ka[8];
    b = kb[8];
    for (int k = 7; k >= 0; --k) {
      a = a * theta2 + ka[k];
      b = b * theta2 + kb[k];
    }
  } else {
    const double theta = std::sqrt(theta2);
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  Mat3 E = b * (w * w.transpose());
  const double diag = 1.0 - b * theta2;
  E(0, 0) += diag;
  E(1, 1) += diag;
  E(2, 2) += diag;
  const Vec3 aw = a * w;
  E(0, 1) -= aw.z();
  E(1, 0) += aw.z();
  E(0, 2) += aw.y();
  E(2, 0) -= aw.y();
  E(1, 2) -= aw.x();
  E(2, 1) += aw.x();
  return E;
}

// The Cayley map less the identity: cay(c) − I = (I + ĉ)(I − ĉ)⁻¹ − I
// = k(ĉ + ĉ²), k = 2/(1 + |c|²), ĉ² = c·cᵀ − |c|²·I — a rotation for any c,
// with one division and no square root or trigonometry.  Returned without
// the identity so that a caller updates R + R·D, which rounds only the small
// increment, where R·cay(c) rounds O(1) terms every step (lgvi,
// docs/model.md §11; the drift of both is in bench/FIELD_SPEEDUP.md,
// 'lgvi').  cay(c) is also the rotation of the unit
// quaternion (1, c)/|(1, c)|, the seed's Algorithm 4 update (euler-paper).
inline Mat3 cayley_increment(const Vec3& c) {
  const double x = c.x(), y = c.y(), z = c.z();
  const double k = 2.0 / (1.0 + (x * x + y * y + z * z));
  Mat3 D;
  D << -k * (y * y + z * z), k * (x * y - z), k * (x * z + y),  //
      k * (x * y + z), -k * (x * x + z * z), k * (y * z - x),   //
      k * (x * z - y), k * (y * z + x), -k * (x * x + y * y);
  return D;
}

// The unit quaternion of exp(hat(w)): (cos(θ/2), (sin(θ/2)/θ)·w), θ = |w|
// (Hamilton, scalar first; its rotation matrix is exp above).  Both
// coefficients are series in t = θ²/4 below θ = 1, as exp's are:
// cos(θ/2) = Σ (−t)^k/(2k)!, sin(θ/2)/θ = ½ Σ (−t)^k/(2k+1)!.  Below θ = 0.1
// (t < 2.5e-3) five terms (the first omitted, t⁵/10! ≤ 2.7e-20), by
// Estrin's scheme like exp's; up to θ = 1 (t < ¼) eight by Horner
// (t⁸/16! ≤ 7e-19); above, libm's sin and cos of θ/2.
inline Quat quat_exp(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  const double t = 0.25 * theta2;
  double c, s;  // cos(θ/2), sin(θ/2)/θ
  if (theta2 < 1e-2) {
    const double t2 = t * t;
    c = (1.0 - t * (1.0 / 2.0)) + t2 * ((1.0 / 24.0 - t * (1.0 / 720.0)) + t2 * (1.0 / 40320.0));
    s = 0.5 * ((1.0 - t * (1.0 / 6.0)) + t2 * ((1.0 / 120.0 - t * (1.0 / 5040.0)) + t2 * (1.0 / 362880.0)));
  } else if (theta2 < 1.0) {
    constexpr double kc[8] = {1.0,           -1.0 / 2.0,        1.0 / 24.0,          -1.0 / 720.0,
                              1.0 / 40320.0, -1.0 / 3628800.0,  1.0 / 479001600.0,   -1.0 / 87178291200.0};
    constexpr double ks[8] = {1.0,            -1.0 / 6.0,          1.0 / 120.0,           -1.0 / 5040.0,
                              1.0 / 362880.0, -1.0 / 39916800.0,   1.0 / 6227020800.0,    -1.0 / 1307674368000.0};
    c = kc[7];
    s = ks[7];
    for (int k = 6; k >= 0; --k) {
      c = c * t + kc[k];
      s = s * t + ks[k];
    }
    s *= 0.5;
  } else {
    const double theta = std::sqrt(theta2);
    c = std::cos(0.5 * theta);
    s = std::sin(0.5 * theta) / theta;
  }
  return Quat(c, s * w.x(), s * w.y(), s * w.z());
}

// The rotation of a unit quaternion less the identity, R(q) − I = 2w·v^ +
// 2v^², written out; like cayley_increment, for updates R + R·D that round
// only the small increment.
inline Mat3 rotation_increment(const Quat& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  const double xx = x * x, yy = y * y, zz = z * z;
  const double xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  Mat3 D;
  D << -2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),  //
      2.0 * (xy + wz), -2.0 * (xx + zz), 2.0 * (yz - wx),    //
      2.0 * (xz - wy), 2.0 * (yz + wx), -2.0 * (xx + yy);
  return D;
}

// R ← R·R(q) for a unit quaternion q, as R + R·(R(q) − I), which rounds
// only the small increment (Eigen forms the product into a temporary, so R
// may be both operand and result).  The product of exponentials of
// Crouch–Grossman and commutator-free methods, R·exp(û₁)···exp(ûₙ), is
// applied as the product of the factors' quaternions (quat_exp; 16
// multiplications each), then this one matrix product, because R·exp(·)
// per factor costs a 3×3 exponential and a matrix product each.
inline void right_multiply(Mat3& R, const Quat& q) { R += R * rotation_increment(q); }

// log: SO(3) → so(3) as a vector with |w| ∈ [0, π].
// Near 0 uses θ/sin θ ≈ 1 + θ²/6; near π (where the skew part vanishes and
// carries no direction) the axis is read from the symmetric part R + I.
inline Vec3 log(const Mat3& R) {
  const double cos_theta = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const Vec3 s = vee(R);  // = sin θ · axis
  const double sin_theta = s.norm();
  const double theta = std::atan2(sin_theta, cos_theta);
  if (theta < 1e-6) {
    return s * (1.0 + theta * theta / 6.0);
  }
  if (cos_theta > -0.99) {
    return s * (theta / sin_theta);
  }
  // Near π: R + I = 2 cos²(θ/2)... use B = (R + Rᵀ)/2 - cos θ·I = (1 - cos θ) a aᵀ.
  const Mat3 B = 0.5 * (R + R.transpose()) - cos_theta * Mat3::Identity();
  int k = 0;
  B.diagonal().maxCoeff(&k);
  Vec3 axis = B.col(k) / std::sqrt(std::max(B(k, k) * (1.0 - cos_theta), 1e-300));
  axis.normalize();
  // Fix the sign with the (small but signed) skew part when it is informative.
  if (axis.dot(s) < 0.0) axis = -axis;
  return axis * theta;
}

// Inverse of the right-trivialised differential of exp (docs/model.md §5, RKMK):
// for Y(t) = Y0·exp(hat(u(t))) with Ẏ = Y·hat(F), u̇ = dexpinv(u, F), with
// dexpinv(u, v) = v + ½ u×v + (1/12) u×(u×v) + O(|u|⁴) for the body-frame
// right action.  The truncated series is enough for an order-4 RKMK because
// u = O(h); the sign of the ½ term is the one the order test checks.
inline Vec3 dexpinv(const Vec3& u, const Vec3& v) {
  const Vec3 uxv = u.cross(v);
  return v + 0.5 * uxv + (1.0 / 12.0) * u.cross(uxv);
}

// Geodesic angle between two rotations, |log(Aᵀ B)| ∈ [0, π].
inline double geodesic_angle(const Mat3& A, const Mat3& B) { return log(A.transpose() * B).norm(); }

namespace detail {
// The nearest rotation to M by SVD (M = UΣVᵀ → UVᵀ, the last column of U
// flipped when det(UVᵀ) < 0): valid for every M, and the slow path of
// project_to_so3.
inline Mat3 project_to_so3_svd(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  const Mat3 V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return U * V.transpose();
}
}  // namespace detail

// Nearest rotation (the orthogonal polar factor, docs/model.md §5 "polar/SVD") to a
// 3×3 matrix; the projections of rk4-proj, CVODE's projection option and the
// attitude error of flat methods.  What a step leaves is close to SO(3)
// (|MᵀM − I| ~ 1e-10 after an rk4 step), where Björck & Bowie's iteration
// (SIAM J. Numer. Anal. 8, 1971) X ← X(I + ½N), N = I − XᵀX, converges
// quadratically to the same polar factor (|N| → ¾|N|²): one or two
// iterations, far cheaper than the SVD, and rk4-proj projects every step
// (bench/FIELD_SPEEDUP.md, 'lie/so3.hpp').  det(M) ≤ 0, |N| ≥ 0.1 or a
// non-finite entry go to the SVD, which is exact for every M; the two agree
// to round-off (test Lie.ProjectionByIterationAgreesWithTheSvd).
inline Mat3 project_to_so3(const Mat3& M) {
  constexpr double kIterateBelow = 0.1;   // |N|max at which the iteration is used (4 iterations at most from there)
  constexpr double kLastIterationBelow = 1e-8;  // then the next |N| ≈ ¾·1e-16: round-off
  if (M.determinant() > 0.0) {
    Mat3 X = M;
    for (int k = 0; k < 6; ++k) {
      Mat3 N = -(X.transpose() * X);
      N.diagonal().array() += 1.0;
      const double residual = N.cwiseAbs().maxCoeff();
      if (!(residual < kIterateBelow)) break;
      X += 0.5 * (X * N);
      if (residual < kLastIterationBelow) return X;
    }
  }
  return detail::project_to_so3_svd(M);
}

// Frobenius distance from orthonormality, |RᵀR − I|_F (docs/model.md §7 drift metric).
inline double orthonormality_error(const Mat3& R) {
  return (R.transpose() * R - Mat3::Identity()).norm();
}

// ------------------------------------------------------------ quaternions --

// Hamilton product, scalar first (paper Eq. 22).
inline Quat qmul(const Quat& p, const Quat& q) { return p * q; }

// Quaternion of a rotation matrix.  Eigen uses Shepperd's method (stable for
// every R, including near π).  The result is normalised; sign is whatever
// Eigen's branch gives — callers that need a hemisphere choose it.
inline Quat quat_from_matrix(const Mat3& R) {
  Quat q(R);
  q.normalize();
  return q;
}

inline Mat3 matrix_from_quat(const Quat& q) { return q.normalized().toRotationMatrix(); }

// Euler Z-Y-X (docs/model.md §1, paper Eq. 3): R = Rz(yaw)·Ry(pitch)·Rx(roll).
inline Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
inline Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
inline Mat3 rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

inline Mat3 matrix_from_euler_zyx(double roll, double pitch, double yaw) {
  return rot_z(yaw) * rot_y(pitch) * rot_x(roll);
}

struct EulerZYX {
  double roll, pitch, yaw;
};

// Inverse of matrix_from_euler_zyx with atan2 (paper Eq. 28 with the
// denominators parenthesised, docs/paper.md §4); pitch ∈ [−π/2, π/2].  At gimbal
// lock (|pitch| = π/2) roll is set to 0 and yaw absorbs the rest.
inline EulerZYX euler_zyx_from_matrix(const Mat3& R) {
  const double sp = std::clamp(-R(2, 0), -1.0, 1.0);
  const double pitch = std::asin(sp);
  if (std::abs(sp) > 1.0 - 1e-12) {
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}


// ------------------------------------------------- exact dexp / dexpinv --
//
// Exact differentials of exp for the body-frame right action (the convention
// at the top of this file).  For R(t) = R0·exp(hat(u(t))) with Ṙ = R·hat(Ω):
//
//   Ω = dexp_matrix(u)·u̇,   dexp_matrix(u)   = I − b(θ)·U + c(θ)·U²
//   u̇ = dexpinv_matrix(u)·Ω, dexpinv_matrix(u) = I + ½·U + d(θ)·U²
//
// with U = hat(u), θ = |u| and
//   b = (1 − cos θ)/θ²,  c = (θ − sin θ)/θ³,  d = 1/θ² − cot(θ/2)/(2θ).
// (dexp_matrix(u) is the "right Jacobian" J_r(u) = dexp_{−u}; its inverse is
// dexpinv_{−u}.)  d = 1/12 + θ²/720 + …, so dexpinv_exact agrees with the
// truncated dexpinv() above to O(|u|⁴|v|) (the first dropped term is
// θ²/720 · u×(u×v)).  dexp_matrix is singular at θ = 2π, so these are for
// θ < 2π; near θ = π they are well conditioned (d(π) = 1/π²).
//
// Each coefficient is a difference of nearly equal terms at small θ (c loses
// ~log10(6/θ²) digits, d ~log10(12/θ²)), so below θ = 1 they are evaluated
// from their Taylor series, truncated where the next term is below 1e-17
// relative; above θ = 1 the closed forms lose at most ~12 ulp.

namespace detail {

// b(θ) = (1 − cos θ)/θ² = ½ (sin(θ/2)/(θ/2))²: the half-angle form has no
// cancellation; the series only avoids 0/0.
inline double dexp_b(double theta) {
  const double h = 0.5 * theta;
  if (h < 1e-4) {
    const double h2 = h * h;
    const double s = 1.0 - h2 / 6.0 + h2 * h2 / 120.0;
    return 0.5 * s * s;
  }
  const double s = std::sin(h) / h;
  return 0.5 * s * s;
}

// c(θ) = (θ − sin θ)/θ³ = Σ_k (−1)^k θ^{2k}/(2k+3)!, k = 0..8 below θ = 1
// (1/19! ≈ 8e-18).
inline double dexp_c(double theta) {
  const double x = theta * theta;
  if (theta < 1.0) {
    // Horner in x = θ², from the highest term down.
    constexpr double k[9] = {1.0 / 6.0,        -1.0 / 120.0,          1.0 / 5040.0,
                             -1.0 / 362880.0,  1.0 / 39916800.0,      -1.0 / 6227020800.0,
                             1.0 / 1307674368000.0, -1.0 / 355687428096000.0,
                             1.0 / 121645100408832000.0};
    double r = k[8];
    for (int i = 7; i >= 0; --i) r = r * x + k[i];
    return r;
  }
  return (theta - std::sin(theta)) / (x * theta);
}

// d(θ) = 1/θ² − cot(θ/2)/(2θ) = Σ_{n≥1} |B_2n|/(2n)! θ^{2n−2} (B = Bernoulli
// numbers), n = 1..11 below θ = 1 (the series converges for θ < 2π; its
// terms shrink by ~(θ/2π)² each).  Above θ = 1, cot(θ/2) is written as
// cos/sin of the half angle, which stays accurate up to and through θ = π
// (where 1 + cos θ and sin θ both vanish).
inline double dexpinv_d(double theta) {
  const double x = theta * theta;
  if (theta < 1.0) {
    constexpr double k[11] = {1.0 / 12.0,
                              1.0 / 720.0,
                              1.0 / 30240.0,
                              1.0 / 1209600.0,
                              1.0 / 47900160.0,
                              691.0 / 1307674368000.0,
                              1.0 / 74724249600.0,
                              3617.0 / 10670622842880000.0,
                              43867.0 / 5109094217170944000.0,
                              174611.0 / 802857662698291200000.0,
                              77683.0 / 14101100039391805440000.0};
    double r = k[10];
    for (int i = 9; i >= 0; --i) r = r * x + k[i];
    return r;
  }
  const double h = 0.5 * theta;
  return 1.0 / x - std::cos(h) / (2.0 * theta * std::sin(h));
}

}  // namespace detail

// Ω = dexp_matrix(u)·u̇ for R = R0·exp(hat(u)) (right Jacobian J_r(u)).
inline Mat3 dexp_matrix(const Vec3& u) {
  const double theta = u.norm();
  const Mat3 U = hat(u);
  return Mat3::Identity() - detail::dexp_b(theta) * U + detail::dexp_c(theta) * (U * U);
}

// u̇ = dexpinv_matrix(u)·Ω: the exact inverse of dexp_matrix(u), θ < 2π.
inline Mat3 dexpinv_matrix(const Vec3& u) {
  const double theta = u.norm();
  const Mat3 U = hat(u);
  return Mat3::Identity() + 0.5 * U + detail::dexpinv_d(theta) * (U * U);
}

// dexpinv_matrix(u)·v without forming the matrix; the exact counterpart of
// the truncated dexpinv(u, v) above (same sign convention, same ½ and 1/12).
inline Vec3 dexpinv_exact(const Vec3& u, const Vec3& v) {
  const Vec3 uxv = u.cross(v);
  return v + 0.5 * uxv + detail::dexpinv_d(u.norm()) * u.cross(uxv);
}

}  // namespace quadbench::lie
