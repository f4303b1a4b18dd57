// Property tests for src/lie/so3.hpp on 1e5 random rotations (issue 11).
//
// The generator is SplitMix64 written out here (not std:: distributions,
// whose output is implementation-defined), so every platform tests the same
// rotations.  Angles are drawn from five classes, cycled by index, so that
// the hard points get as many samples as the bulk:
//   0  θ uniform in [0, π)
//   1  θ = π − δ, δ uniform in [0, 1e-12]        (within 1e-12 of π)
//   2  θ log-uniform in [1e-300, 1e-12], and 0  (within 1e-12 of 0)
//   3  θ log-uniform in [1e-12, 1]               (every small-angle series switch)
//   4  θ = π − δ, δ log-uniform in [1e-16, 1e-2] (the near-π branch of log)
// Each test asserts a bound and prints the worst error it measured (the
// numbers quoted in the final report of issue 11).
//
// Bounds are in units of eps = 2^-52 ≈ 2.2e-16.  A rotation matrix computed
// from a vector carries rounding errors of a few eps per entry, and every
// map here is well conditioned on the sampled set (exp and log have
// derivatives of size O(1) for θ ≤ π, dexp is far from its singularity at
// 2π), so each round trip should hold to a small multiple of eps.  Each
// bound is derived below and sits ~1.5–2.5x above the worst error seen in
// 5e5 samples, so a change that loses even one digit anywhere (e.g. a
// cancellation at a series switch) fails.
#include "lie/so3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>

namespace test_lie_properties {

using namespace quadbench;
using lie::Mat3;
using lie::Quat;
using lie::Vec3;

namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr int kSamples = 100000;

// SplitMix64 (Steele, Lea & Flood 2014; the reference constants of Vigna's
// splitmix64.c).
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform direction on the unit sphere (Archimedes: z uniform in [-1, 1]).
  Vec3 direction() {
    const double z = 2.0 * uniform() - 1.0;
    const double phi = 2.0 * kPi * uniform();
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return Vec3(r * std::cos(phi), r * std::sin(phi), z);
  }
  double log_uniform(double lo, double hi) {
    return std::exp(std::log(lo) + uniform() * (std::log(hi) - std::log(lo)));
  }

 private:
  std::uint64_t s_;
};

double sample_angle(SplitMix64& g, int i) {
  switch (i % 5) {
    case 0: return kPi * g.uniform();
    case 1: return kPi - 1e-12 * g.uniform();
    case 2: return (i % 1000 == 2) ? 0.0 : g.log_uniform(1e-300, 1e-12);
    case 3: return g.log_uniform(1e-12, 1.0);
    default: return kPi - g.log_uniform(1e-16, 1e-2);
  }
}

// A random rotation vector u = θ·axis, θ ∈ [0, π].
Vec3 sample_vector(SplitMix64& g, int i) {
  const double theta = sample_angle(g, i);
  return theta * g.direction();
}

double max_abs(const Mat3& m) { return m.cwiseAbs().maxCoeff(); }

}  // namespace

// log(exp(u)) = u, and exp(log(R)) = R.
//
// Bound, relative to |u| (max over components): 8 eps·max(|u|, 1e-300)
// away from π.  For small θ, exp(u) = I + a·U + b·U² and log reads u back
// from the skew part vee(R) = a·u, so the error is relative (a few eps of
// θ, even at θ = 1e-300), never the absolute eps a naive θ/sin θ gives.
// Near π the direction of u is decided by the sign of the skew part,
// sin θ·axis, which is ~δ = π − θ: for δ ≲ 10 eps that sign is rounding
// noise, and u and −u (|u| ≈ π, the same rotation to O(δ)) are both right.
// There the error is taken modulo that antipodal pair: min(|w−u|, |w+u|)
// ≤ 8 eps·π.  exp(log(R)) = R holds everywhere to 12 eps per entry (near
// π the b·U² term of exp has entries up to ~2; worst seen: 7 eps).
TEST(LieProperties, ExpLogRoundTrip) {
  SplitMix64 g(0x5EED0001);
  double worst_rel = 0.0, worst_pi = 0.0, worst_R = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const Vec3 u = sample_vector(g, i);
    const double th = u.norm();
    const Mat3 R = lie::exp(u);
    const Vec3 w = lie::log(R);
    const double err_direct = (w - u).cwiseAbs().maxCoeff();
    if (kPi - th > 1e-14) {
      const double rel = err_direct / std::max(th, 1e-300);
      worst_rel = std::max(worst_rel, rel);
      ASSERT_LE(rel, 8 * kEps) << "u = " << u.transpose() << " |u| = " << th << " log = " << w.transpose();
    } else {
      const double err = std::min(err_direct, (w + u).cwiseAbs().maxCoeff());
      worst_pi = std::max(worst_pi, err);
      ASSERT_LE(err, 8 * kEps * kPi) << "u = " << u.transpose() << " π - |u| = " << kPi - th;
    }
    const double eR = max_abs(lie::exp(w) - R);
    worst_R = std::max(worst_R, eR);
    ASSERT_LE(eR, 12 * kEps) << "u = " << u.transpose();
  }
  std::cout << "[ measured ] log(exp u) - u: " << worst_rel / kEps << " eps relative (away from pi), "
            << worst_pi / kEps << " eps absolute within 1e-14 of pi; exp(log R) - R: " << worst_R / kEps
            << " eps\n";
}

// Quaternion ↔ matrix: quat_from_matrix(matrix_from_quat(q)) = ±q, the
// matrix of q agrees with exp(θ·axis) for q = (cos θ/2, sin θ/2·axis), and
// matrix_from_quat(quat_from_matrix(R)) = R.
//
// Bounds: 4 eps per quaternion component, 8 eps per matrix entry.
// quat_from_matrix is Shepperd's method (it takes the square root of the
// largest of w², x², y², z², so it never divides by a small number) and is
// good to ~1–3 eps per component; each entry of matrix_from_quat is
// 1 − 2(y² + z²)-type sums of doubled products, which turns those few eps
// into ≤ ~5 eps per entry.  Against Rodrigues' exp: 12 eps, because near π
// exp's b·U² term has entries up to ~2 (b ≈ 2/π², |U²| ≤ π²) whose
// rounding adds to the quaternion formula's (worst seen: 7 eps).
TEST(LieProperties, QuaternionMatrixRoundTrip) {
  SplitMix64 g(0x5EED0002);
  double worst_q = 0.0, worst_R = 0.0, worst_exp = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double th = sample_angle(g, i);
    const Vec3 axis = g.direction();
    // The sign of q is random too: q and −q are both in the test set.
    const double sign = (g.next() & 1) ? 1.0 : -1.0;
    const Quat q(sign * std::cos(0.5 * th), sign * std::sin(0.5 * th) * axis.x(),
                 sign * std::sin(0.5 * th) * axis.y(), sign * std::sin(0.5 * th) * axis.z());
    const Mat3 R = lie::matrix_from_quat(q);
    const Quat back = lie::quat_from_matrix(R);
    const double eq = std::min((back.coeffs() - q.coeffs()).cwiseAbs().maxCoeff(),
                               (back.coeffs() + q.coeffs()).cwiseAbs().maxCoeff());
    worst_q = std::max(worst_q, eq);
    ASSERT_LE(eq, 4 * kEps) << "q = " << q.coeffs().transpose() << " θ = " << th;
    const double eR = max_abs(lie::matrix_from_quat(back) - R);
    worst_R = std::max(worst_R, eR);
    ASSERT_LE(eR, 8 * kEps);
    const double ee = max_abs(lie::exp(th * axis) - R);
    worst_exp = std::max(worst_exp, ee);
    ASSERT_LE(ee, 12 * kEps) << "θ = " << th;
  }
  std::cout << "[ measured ] quat->matrix->quat: " << worst_q / kEps << " eps; matrix->quat->matrix: "
            << worst_R / kEps << " eps; matrix_from_quat vs exp: " << worst_exp / kEps << " eps\n";
}

// dexpinv_matrix(u)·dexp_matrix(u) = I and dexpinv_exact = dexpinv_matrix·v.
//
// Bound: 8 eps per entry.  Both factors are I + O(1)·U + O(1)·U² with
// entries ≤ ~1 + π + π², and the product's identity is exact algebra
// (b·θ² − ... cancels symbolically), so only rounding remains: a few eps of
// the largest term.  Measured over θ ∈ [0, π], the class with the largest
// entries (θ ≈ π) dominates.
TEST(LieProperties, DexpinvTimesDexpIsIdentity) {
  SplitMix64 g(0x5EED0003);
  double worst = 0.0, worst_vec = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const Vec3 u = sample_vector(g, i);
    const Vec3 v = g.direction();
    const Mat3 P = lie::dexpinv_matrix(u) * lie::dexp_matrix(u);
    const double e = max_abs(P - Mat3::Identity());
    worst = std::max(worst, e);
    ASSERT_LE(e, 8 * kEps) << "u = " << u.transpose() << " |u| = " << u.norm();
    const double ev = (lie::dexpinv_exact(u, v) - lie::dexpinv_matrix(u) * v).cwiseAbs().maxCoeff();
    worst_vec = std::max(worst_vec, ev);
    ASSERT_LE(ev, 8 * kEps);
  }
  std::cout << "[ measured ] dexpinv*dexp - I: " << worst / kEps << " eps; dexpinv_exact vs matrix: "
            << worst_vec / kEps << " eps\n";
}

// dexpinv_exact agrees with the truncated series dexpinv() used by RKMK4 to
// O(|u|⁴): the difference is (d(θ) − 1/12)·u×(u×v), d(θ) − 1/12 =
// θ²/720 + θ⁴/30240 + …, so for |u| ≤ 1
//   |exact − truncated| ≤ (d(1) − 1/12)·|u|⁴|v| = 1.4227e-3·|u|⁴|v|,
// asserted as 1.43e-3·|u|⁴|v| plus 8 eps for rounding.  The same check
// fixes the sign convention: with the opposite sign of the ½ term the
// difference would be |u||v|, not O(|u|⁴).
TEST(LieProperties, DexpinvExactMatchesTruncatedSeriesToFourthOrder) {
  SplitMix64 g(0x5EED0004);
  double worst_ratio = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double th = (i % 2) ? g.uniform() : g.log_uniform(1e-12, 1.0);
    const Vec3 u = th * g.direction();
    const Vec3 v = g.direction();
    const double diff = (lie::dexpinv_exact(u, v) - lie::dexpinv(u, v)).norm();
    const double th4 = th * th * th * th;
    ASSERT_LE(diff, 1.43e-3 * th4 + 8 * kEps) << "|u| = " << th;
    // Below |u| ~ 0.1 the difference (~1e-7 at 0.1) approaches rounding of
    // the O(1) terms, and the ratio measures noise, not the series.
    if (th > 0.1) worst_ratio = std::max(worst_ratio, diff / th4);
  }
  std::cout << "[ measured ] |dexpinv_exact - dexpinv| / |u|^4 <= " << worst_ratio << " (|u| <= 1, |v| = 1)\n";
}

// Finite differences tie the formulas to the kinematics they claim:
//  * R(t) = exp(u + t·v): Ω = vee(Rᵀ Ṙ) = dexp_matrix(u)·v;
//  * R(t) = exp(u)·exp(t·Ω): u(t) = log(R(t)) has u̇(0) = dexpinv_exact(u, Ω).
// Central differences with h = 1e-5: truncation ~h²·|third derivative|
// (≤ ~1e-10 here) plus rounding ~eps/h ≈ 2e-11; asserted at 1e-9.  The log
// test keeps |u| ≤ 3 so that u(t) stays on log's principal branch.  1e4
// samples (each is 4 exps and 2 logs) from the same five angle classes.
TEST(LieProperties, DexpAndDexpinvMatchFiniteDifferences) {
  SplitMix64 g(0x5EED0005);
  const double h = 1e-5;
  double worst_dexp = 0.0, worst_dexpinv = 0.0;
  for (int i = 0; i < kSamples / 10; ++i) {
    const Vec3 u = sample_vector(g, i);
    const Vec3 v = g.direction();
    const Mat3 R = lie::exp(u);
    const Vec3 omega_fd = lie::vee(R.transpose() * (lie::exp(u + h * v) - lie::exp(u - h * v)) / (2 * h));
    const double e1 = (omega_fd - lie::dexp_matrix(u) * v).norm();
    worst_dexp = std::max(worst_dexp, e1);
    ASSERT_LE(e1, 1e-9) << "u = " << u.transpose();

    const Vec3 uu = u.norm() > 3.0 ? u * (3.0 / u.norm()) : u;
    const Mat3 R0 = lie::exp(uu);
    const Vec3 du_fd = (lie::log(R0 * lie::exp(h * v)) - lie::log(R0 * lie::exp(-h * v))) / (2 * h);
    const double e2 = (du_fd - lie::dexpinv_exact(uu, v)).norm();
    worst_dexpinv = std::max(worst_dexpinv, e2);
    ASSERT_LE(e2, 1e-9) << "u = " << uu.transpose();
  }
  std::cout << "[ measured ] finite differences: dexp " << worst_dexp << ", dexpinv " << worst_dexpinv << "\n";
}

}  // namespace test_lie_properties
