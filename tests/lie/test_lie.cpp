// SO(3) and quaternion utilities at the hard points: 0, 1e-8, 1 rad, near π.
#include "fixtures.hpp"
#include "lie/so3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace test_lie {

using namespace quadbench;
using lie::Mat3;
using lie::Vec3;

namespace {

const double kPi = 3.141592653589793;

std::vector<Vec3> hard_rotation_vectors() {
  const Vec3 axis = Vec3(1.0, -2.0, 0.5).normalized();
  return {Vec3::Zero(),         1e-8 * axis,
          1e-4 * axis,          1.0 * axis,
          2.5 * axis,           (kPi - 1e-6) * axis,
          (kPi - 1e-10) * axis, kPi * Vec3::UnitX(),
          kPi * Vec3::UnitY(),  kPi * Vec3(1, 1, 1).normalized()};
}

}  // namespace

TEST(Lie, HatVeeInverseAndCrossProduct) {
  const Vec3 w(0.3, -1.2, 2.0), v(-0.7, 0.1, 0.4);
  EXPECT_LT((lie::hat(w) * v - w.cross(v)).norm(), 1e-15);
  EXPECT_LT((lie::vee(lie::hat(w)) - w).norm(), 1e-15);
  EXPECT_EQ((lie::hat(w) + lie::hat(w).transpose()).norm(), 0.0);
}

TEST(Lie, ExpIsRotationAndMatchesEigenAngleAxis) {
  for (const Vec3& w : hard_rotation_vectors()) {
    const Mat3 R = lie::exp(w);
    EXPECT_LT(lie::orthonormality_error(R), 4e-15) << w.transpose();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
    const double th = w.norm();
    const Mat3 ref = th > 0 ? Eigen::AngleAxisd(th, w / th).toRotationMatrix() : Mat3::Identity();
    EXPECT_LT((R - ref).norm(), 4e-16 * 4) << w.transpose();
  }
}

// exp's coefficients come from a five-term series below θ = 0.1, a nine-term
// one below θ = 1 and sin/cos above (lie/so3.hpp); both sides of each switch,
// and angles down to round-off, agree with Eigen's closed form to a few ulp.
TEST(Lie, ExpSeriesAndClosedFormAgreeAcrossTheSwitch) {
  const Vec3 axes[] = {Vec3::UnitX(), Vec3(1.0, -2.0, 0.5).normalized(), Vec3(-0.3, 0.1, 0.9).normalized()};
  for (const double th : {1e-12, 1e-8, 1e-4, 0.01, 0.05, 0.1 - 1e-9, 0.1 - 1e-15, 0.1,
                          0.1 + 1e-15, 0.1 + 1e-9, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0 - 1e-9, 1.0 - 1e-15,
                          1.0, 1.0 + 1e-15, 1.0 + 1e-9, 1.2, 2.0}) {
    for (const Vec3& n : axes) {
      const Mat3 R = lie::exp(th * n);
      const Mat3 ref = Eigen::AngleAxisd(th, n).toRotationMatrix();
      EXPECT_LT((R - ref).norm(), 2e-15) << "theta " << th << " axis " << n.transpose();
      EXPECT_LT(lie::orthonormality_error(R), 4e-15) << "theta " << th;
    }
  }
}

// cayley_increment(c) + I is the Cayley map (I + ĉ)(I − ĉ)⁻¹ and the rotation
// of the unit quaternion (1, c)/|(1, c)| (what euler-paper and lgvi rely
// on), a rotation for every c.
TEST(Lie, CayleyIncrementIsTheCayleyMapAndTheQuaternionRotation) {
  const Vec3 axes[] = {Vec3::UnitZ(), Vec3(1.0, -2.0, 0.5).normalized(), Vec3(-0.3, 0.1, 0.9).normalized()};
  for (const double r : {0.0, 1e-12, 1e-6, 1e-3, 0.05, 0.3, 1.0, 3.0, 30.0}) {
    for (const Vec3& n : axes) {
      const Vec3 c = r * n;
      const Mat3 F = Mat3::Identity() + lie::cayley_increment(c);
      const Mat3 C = lie::hat(c);
      const Mat3 cayley = (Mat3::Identity() + C) * (Mat3::Identity() - C).inverse();
      const Mat3 of_quaternion = Eigen::Quaterniond(1.0, c.x(), c.y(), c.z()).normalized().toRotationMatrix();
      EXPECT_LT((F - cayley).norm(), 4e-15) << "|c| " << r;
      EXPECT_LT((F - of_quaternion).norm(), 4e-15) << "|c| " << r;
      EXPECT_LT(lie::orthonormality_error(F), 4e-15) << "|c| " << r;
      EXPECT_NEAR(F.determinant(), 1.0, 4e-15) << "|c| " << r;
    }
  }
}

// quat_exp is exp's quaternion: the same rotation on both sides of its
// series switches (θ = 0.1, 1) and through π; a product of exponentials
// applied by right_multiply (cg3, cf4) is the matrices' product and stays on
// SO(3).
TEST(Lie, QuaternionExponentialIsExpAndComposesProducts) {
  const Vec3 axes[] = {Vec3::UnitX(), Vec3(1.0, -2.0, 0.5).normalized(), Vec3(-0.3, 0.1, 0.9).normalized()};
  for (const double th : {0.0, 1e-12, 1e-8, 1e-4, 0.01, 0.05, 0.1 - 1e-15, 0.1, 0.1 + 1e-15, 0.3, 0.7,
                          1.0 - 1e-15, 1.0, 1.0 + 1e-15, 2.0, kPi - 1e-6, kPi}) {
    for (const Vec3& n : axes) {
      const lie::Quat q = lie::quat_exp(th * n);
      EXPECT_NEAR(q.norm(), 1.0, 2e-16 * 4) << "theta " << th;
      EXPECT_LT((q.toRotationMatrix() - lie::exp(th * n)).norm(), 2e-15) << "theta " << th << " axis " << n.transpose();
      EXPECT_LT((Mat3::Identity() + lie::rotation_increment(q) - q.toRotationMatrix()).norm(), 1e-15) << th;
    }
  }
  const Mat3 R0 = lie::exp(Vec3(0.4, -1.1, 2.3));
  const Vec3 u1(0.01, -0.02, 0.005), u2(-0.003, 0.04, 0.02), u3(0.3, 0.2, -0.6);
  Mat3 R = R0;
  lie::right_multiply(R, lie::quat_exp(u1) * lie::quat_exp(u2) * lie::quat_exp(u3));
  EXPECT_LT((R - R0 * lie::exp(u1) * lie::exp(u2) * lie::exp(u3)).norm(), 4e-15);
  // 1e5 small products: R + R·D rounds only the increment, so R drifts off
  // SO(3) by round-off accumulated as a random walk, not by O(1) terms.
  R = R0;
  for (int k = 0; k < 100000; ++k) lie::right_multiply(R, lie::quat_exp(u1) * lie::quat_exp(u2));
  EXPECT_LT(lie::orthonormality_error(R), 1e-12);
}

TEST(Lie, LogInvertsExpAtHardPoints) {
  for (const Vec3& w : hard_rotation_vectors()) {
    const Vec3 back = lie::log(lie::exp(w));
    const double th = w.norm();
    if (th > kPi - 1e-9) {
      // At π, w and −w are the same rotation: compare the rotations.
      EXPECT_NEAR(back.norm(), th, 1e-9);
      EXPECT_LT((lie::exp(back) - lie::exp(w)).norm(), 1e-12) << w.transpose();
    } else {
      // Relative accuracy, including 1e-8 rad where a naive θ/sinθ loses digits.
      EXPECT_LT((back - w).norm(), 1e-15 + 1e-9 * th) << w.transpose() << " -> " << back.transpose();
      if (th > 0 && th < 1e-3) {
        EXPECT_LT((back - w).norm() / th, 1e-12);
      }
    }
    EXPECT_TRUE(back.allFinite());
  }
}

TEST(Lie, LogNearPiHasNoNaNAndRightAngle) {
  // tests/RELIABILITY.md case 21: exp(π e1) and quaternions with w = 1e-12.
  const Mat3 R = lie::exp(kPi * Vec3::UnitX());
  const Vec3 w = lie::log(R);
  EXPECT_TRUE(w.allFinite());
  EXPECT_NEAR(w.norm(), kPi, 1e-12);
  const Eigen::Quaterniond q(1e-12, 0.0, std::sqrt(1.0 - 1e-24), 0.0);
  const Vec3 wq = lie::log(q.toRotationMatrix());
  EXPECT_TRUE(wq.allFinite());
  EXPECT_NEAR(wq.norm(), kPi - 2e-12, 1e-9);
  EXPECT_NEAR(std::abs(wq.normalized().y()), 1.0, 1e-12);
}

TEST(Lie, GeodesicAngle) {
  const Mat3 A = lie::exp(Vec3(0.1, 0.2, 0.3));
  const Mat3 B = A * lie::exp(Vec3(0.0, 0.0, 0.75));
  EXPECT_NEAR(lie::geodesic_angle(A, B), 0.75, 1e-14);
  EXPECT_NEAR(lie::geodesic_angle(A, A), 0.0, 1e-15);
}

TEST(Lie, DexpinvInvertsTheRightTrivialisedDifferentialOfExp) {
  // For Y(s) = exp(u + s·du): Y⁻¹ dY/ds = dexp_u(du) (body/right form);
  // dexpinv(u, dexp_u(du)) = du up to the O(|u|⁴) truncation.
  const Vec3 u(0.02, -0.03, 0.01), du(0.3, 0.1, -0.2);
  const double s = 1e-6;
  const Mat3 Yp = lie::exp(u + s * du), Ym = lie::exp(u - s * du), Y = lie::exp(u);
  const Vec3 F = lie::vee(Y.transpose() * (Yp - Ym) / (2 * s));
  EXPECT_LT((lie::dexpinv(u, F) - du).norm(), 1e-8);
  // The opposite sign of the ½ term (the left-action formula) is visibly worse.
  const Vec3 wrong = F - 0.5 * u.cross(F) + (1.0 / 12.0) * u.cross(u.cross(F));
  EXPECT_GT((wrong - du).norm(), 1e-3);
}

TEST(Lie, ProjectionRecoversRotation) {
  const Mat3 R = lie::exp(Vec3(0.4, -0.9, 1.3));
  Mat3 noisy = R;
  noisy(0, 1) += 1e-6;
  noisy(2, 2) -= 2e-6;
  const Mat3 P = lie::project_to_so3(noisy);
  EXPECT_LT(lie::orthonormality_error(P), 1e-14);
  EXPECT_LT((P - R).norm(), 3e-6);
  EXPECT_NEAR(lie::project_to_so3(R * 1.001).determinant(), 1.0, 1e-14);
}

TEST(Lie, ProjectionByIterationAgreesWithTheSvd) {
  // Rotations perturbed by 1e-14 … 5e-2 (each path: the iteration below
  // |MᵀM − I| = 0.1, the SVD above it), and reflections (det < 0: the SVD's
  // nearest rotation, det +1): the result is a rotation to round-off and the
  // SVD's polar factor to round-off.
  std::uint64_t seed = 12345;
  const auto uniform = [&seed]() {  // deterministic, in [−1, 1)
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(seed >> 11) / static_cast<double>(1ULL << 52) - 1.0;
  };
  double worst = 0.0, worst_orth = 0.0, worst_orth_svd = 0.0, worst_det = 0.0;
  int cases = 0;
  for (double scale : {1e-14, 1e-10, 1e-6, 1e-3, 1e-2, 5e-2, 0.5}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Mat3 R = lie::exp(Vec3(3.0 * uniform(), 3.0 * uniform(), 3.0 * uniform()));
      Mat3 noise;
      for (int k = 0; k < 9; ++k) noise(k) = scale * uniform();
      for (const double sign : {1.0, -1.0}) {
        const Mat3 M = sign * (R + noise);
        const Mat3 P = lie::project_to_so3(M);
        const Mat3 S = lie::detail::project_to_so3_svd(M);
        worst_orth = std::max(worst_orth, lie::orthonormality_error(P));
        worst_orth_svd = std::max(worst_orth_svd, lie::orthonormality_error(S));
        worst_det = std::max(worst_det, std::abs(P.determinant() - 1.0));
        worst = std::max(worst, (P - S).cwiseAbs().maxCoeff());
        ++cases;
      }
    }
  }
  // Measured over the 700 matrices: |P − S| ≤ 1.1e-15, |PᵀP − I| ≤ 4.0e-15
  // (the SVD's own: 4.0e-15), |det P − 1| ≤ 3.6e-15.
  EXPECT_LT(worst, 2e-15) << "over " << cases << " matrices";
  EXPECT_LT(worst_orth, 6e-15);
  EXPECT_LT(worst_orth, 1.5 * worst_orth_svd);
  EXPECT_LT(worst_det, 6e-15);
  // A rotation is its own projection, to round-off.
  const Mat3 R = lie::exp(Vec3(0.4, -0.9, 1.3));
  EXPECT_LT((lie::project_to_so3(R) - R).cwiseAbs().maxCoeff(), 4e-16);
}

TEST(Lie, OrthonormalityErrorOfAKnownMatrix) {
  Mat3 M = Mat3::Identity();
  M(0, 0) = 1.1;  // MᵀM − I has one entry 1.21 − 1 = 0.21
  EXPECT_NEAR(lie::orthonormality_error(M), 0.21, 1e-15);
}

TEST(Lie, QuaternionConventionsMatchSpec) {
  // Hamilton, scalar first, active body-to-world: v_world = q ⊗ (0,v) ⊗ q*.
  const Vec3 axis = Vec3(0.2, 0.5, -1.0).normalized();
  const double angle = 1.1;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis));
  const Mat3 R = lie::exp(angle * axis);
  const Vec3 v(0.3, -0.4, 0.9);
  const Eigen::Quaterniond pv(0.0, v.x(), v.y(), v.z());
  const Eigen::Quaterniond rotated = q * pv * q.conjugate();
  EXPECT_LT((rotated.vec() - R * v).norm(), 1e-15);
  EXPECT_LT((lie::matrix_from_quat(q) - R).norm(), 1e-15);
  // Round trip, up to sign.
  const Eigen::Quaterniond back = lie::quat_from_matrix(R);
  EXPECT_NEAR(std::abs(back.coeffs().dot(q.coeffs())), 1.0, 1e-15);
  // Kinematics: q̇ = ½ q ⊗ (0, Ω) matches Ṙ = R Ω^.
  const Vec3 Om(0.7, -0.2, 0.5);
  const double h = 1e-6;
  const Mat3 Rdot = (R * lie::exp(h * Om) - R * lie::exp(-h * Om)) / (2 * h);
  const Eigen::Quaterniond qdot = q * Eigen::Quaterniond(0.0, Om.x(), Om.y(), Om.z());
  const Eigen::Quaterniond qp(q.coeffs() + h * 0.5 * qdot.coeffs());
  const Eigen::Quaterniond qm(q.coeffs() - h * 0.5 * qdot.coeffs());
  const Mat3 Rdot_q = (qp.toRotationMatrix() - qm.toRotationMatrix()) / (2 * h);
  EXPECT_LT((Rdot - Rdot_q).norm(), 1e-8);
  EXPECT_LT((Rdot - R * lie::hat(Om)).norm(), 1e-8);
}

TEST(Lie, QuaternionFromMatrixNearPi) {
  for (const Vec3& w : hard_rotation_vectors()) {
    const Mat3 R = lie::exp(w);
    const Eigen::Quaterniond q = lie::quat_from_matrix(R);
    EXPECT_TRUE(q.coeffs().allFinite());
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((q.toRotationMatrix() - R).norm(), 1e-14) << w.transpose();
  }
}

TEST(Lie, EulerZYXRoundTripsAndMatchesPaperEq3) {
  const double angles[][3] = {{0.0, 0.0, 0.0},  {0.3, -0.2, 0.1}, {-2.5, 1.2, 3.0},
                              {3.1, -1.5, -3.1}, {1e-8, 1e-8, 1e-8}};
  for (const auto& a : angles) {
    const Mat3 R = lie::matrix_from_euler_zyx(a[0], a[1], a[2]);
    // Paper Eq. 3 entries (Z-Y-X): R31 = −sθ, R32 = cθ sφ, R21 = sψ cθ.
    EXPECT_NEAR(R(2, 0), -std::sin(a[1]), 1e-15);
    EXPECT_NEAR(R(2, 1), std::cos(a[1]) * std::sin(a[0]), 1e-15);
    EXPECT_NEAR(R(1, 0), std::sin(a[2]) * std::cos(a[1]), 1e-15);
    const lie::EulerZYX e = lie::euler_zyx_from_matrix(R);
    EXPECT_NEAR(e.roll, a[0], 1e-12);
    EXPECT_NEAR(e.pitch, a[1], 1e-12);
    EXPECT_NEAR(e.yaw, a[2], 1e-12);
  }
  // Gimbal lock: any decomposition must reproduce R.
  const Mat3 R = lie::matrix_from_euler_zyx(0.4, kPi / 2, 0.9);
  const lie::EulerZYX e = lie::euler_zyx_from_matrix(R);
  EXPECT_LT((lie::matrix_from_euler_zyx(e.roll, e.pitch, e.yaw) - R).norm(), 1e-7);
}

}  // namespace test_lie
