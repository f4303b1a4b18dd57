// The rotor allocation and the two mixers (control/mixer.hpp,
// docs/model.md §15): B·B⁻¹ = I, hover, a deliverable wrench delivered
// exactly, and each of the prioritized mixer's branches on a request built
// to reach it, keeping roll and pitch, then collective, then yaw.
#include "control/mixer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace quadbench::test_mixer {
namespace {

// The Hummingbird of docs/model.md §15 (rotorpy's parameters).
RotorSpec hummingbird(MixerKind mixer = MixerKind::prioritized,
                      RotorConfiguration configuration = RotorConfiguration::x) {
  RotorSpec s;
  s.configuration = configuration;
  s.arm_length = 0.17;
  s.thrust_coefficient = 5.57e-6;
  s.torque_coefficient = 1.36e-7;
  s.speed_min = 0.0;
  s.speed_max = 1500.0;
  s.time_constant = 0.005;
  s.mixer = mixer;
  return s;
}

constexpr double kMass = 0.5, kGravity = 9.81;

TEST(Mixer, AllocationTimesItsInverseIsTheIdentity) {
  for (RotorConfiguration c : {RotorConfiguration::x, RotorConfiguration::plus}) {
    const Mixer m(hummingbird(MixerKind::clip, c));
    EXPECT_LT((m.allocation() * m.allocation_inverse() - Mat4::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    // Rows: thrust sums, the moments of the positions, the reaction torques.
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(m.allocation()(0, i), 1.0);
      EXPECT_EQ(m.allocation()(1, i), m.rotor_positions()[static_cast<std::size_t>(i)].y());
      EXPECT_EQ(m.allocation()(2, i), -m.rotor_positions()[static_cast<std::size_t>(i)].x());
    }
  }
  // Rotor 1 of "x" sits front left at ℓ/√2 (1, 1): rolls negative, pitches negative.
  const Mixer x(hummingbird());
  EXPECT_NEAR(x.rotor_positions()[0].x(), 0.17 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(x.rotor_positions()[0].y(), 0.17 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(x.thrust_max(), 5.57e-6 * 1500.0 * 1500.0, 1e-12);
}

TEST(Mixer, HoverGivesAQuarterOfTheWeightToEachRotor) {
  for (MixerKind k : {MixerKind::clip, MixerKind::prioritized}) {
    const Mixer m(hummingbird(k));
    const MixerOutput out = m.mix(kMass * kGravity, Vec3::Zero());
    EXPECT_EQ(out.branch, MixerBranch::unsaturated);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(out.thrust[i], kMass * kGravity / 4.0, 1e-15);
  }
}

TEST(Mixer, DeliverableWrenchIsDeliveredExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (MixerKind k : {MixerKind::clip, MixerKind::prioritized}) {
    const Mixer m(hummingbird(k));
    for (int n = 0; n < 500; ++n) {
      // Thrusts inside the bounds, then their wrench as the request.
      Vec4 T;
      for (int i = 0; i < 4; ++i) T[i] = m.thrust_min() + (0.05 + 0.9 * u(rng)) * (m.thrust_max() - m.thrust_min());
      const Vec4 w = m.wrench(T);
      const MixerOutput out = m.mix(w[0], Vec3(w[1], w[2], w[3]));
      ASSERT_EQ(out.branch, MixerBranch::unsaturated);
      EXPECT_LT((m.wrench(out.thrust) - w).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + w.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(Mixer, ClipClampsEachRotorAlone) {
  const Mixer m(hummingbird(MixerKind::clip));
  // A roll torque that pushes two rotors below zero at low collective.
  const MixerOutput out = m.mix(1.0, Vec3(0.5, 0.0, 0.0));
  EXPECT_EQ(out.branch, MixerBranch::clamped);
  int low = 0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(out.thrust[i], m.thrust_min());
    if (out.clamp[static_cast<std::size_t>(i)] == -1) {
      ++low;
      EXPECT_EQ(out.thrust[i], m.thrust_min());
    }
  }
  EXPECT_EQ(low, 2);
}

// Roll and pitch of a wrench, and its collective and yaw.
Vec4 delivered(const Mixer& m, const MixerOutput& out) { return m.wrench(out.thrust); }

TEST(Mixer, PrioritizedReducesYawFirst) {
  const Mixer m(hummingbird());
  const double f = kMass * kGravity;
  const Vec3 M(0.05, -0.03, 0.2);  // a yaw torque far beyond what the rotors can give
  const MixerOutput out = m.mix(f, M);
  ASSERT_EQ(out.branch, MixerBranch::yaw_reduced);
  EXPECT_GT(out.yaw_scale, 0.0);
  EXPECT_LT(out.yaw_scale, 1.0);
  const Vec4 w = delivered(m, out);
  EXPECT_NEAR(w[0], f, 1e-12);
  EXPECT_NEAR(w[1], M.x(), 1e-12);
  EXPECT_NEAR(w[2], M.y(), 1e-12);
  EXPECT_NEAR(w[3], out.yaw_scale * M.z(), 1e-12);
  // λ is the largest: one rotor sits at a bound.
  const double gap = std::min((out.thrust.array() - m.thrust_min()).abs().minCoeff(),
                              (out.thrust.array() - m.thrust_max()).abs().minCoeff());
  EXPECT_LT(gap, 1e-12);
}

TEST(Mixer, PrioritizedThenGivesUpCollectiveAndKeepsRollAndPitch) {
  const Mixer m(hummingbird());
  // More collective than four rotors give, a small roll/pitch, some yaw.
  const double f = 4.2 * m.thrust_max();
  const Vec3 M(0.1, 0.05, 0.01);
  const MixerOutput out = m.mix(f, M);
  ASSERT_EQ(out.branch, MixerBranch::collective_shifted);
  EXPECT_EQ(out.yaw_scale, 0.0);
  EXPECT_LT(out.shift, 0.0);
  const Vec4 w = delivered(m, out);
  EXPECT_NEAR(w[1], M.x(), 1e-12);
  EXPECT_NEAR(w[2], M.y(), 1e-12);
  EXPECT_NEAR(w[3], 0.0, 1e-12);
  EXPECT_LT(w[0], f);
  EXPECT_NEAR(out.thrust.maxCoeff(), m.thrust_max(), 1e-12);  // the least shift that fits
}

TEST(Mixer, PrioritizedClampsAroundTheMiddleWhenRollAndPitchAloneDoNotFit) {
  const Mixer m(hummingbird());
  // A roll torque whose rotor spread exceeds T_max − T_min.
  const double l = 0.17 / std::sqrt(2.0);
  const Vec3 M(3.0 * m.thrust_max() * l, 0.0, 0.0);
  const MixerOutput out = m.mix(2.0 * m.thrust_max(), M);
  ASSERT_EQ(out.branch, MixerBranch::clamped);
  EXPECT_NEAR(out.thrust.maxCoeff(), m.thrust_max(), 0.0);
  EXPECT_NEAR(out.thrust.minCoeff(), m.thrust_min(), 0.0);
  // The roll is still the sign asked for, and as large as the bounds allow.
  const Vec4 w = delivered(m, out);
  EXPECT_GT(w[1], 0.0);
  EXPECT_NEAR(w[1], 2.0 * l * (m.thrust_max() - m.thrust_min()), 1e-12);
}

TEST(Mixer, SpeedCommandInvertsTheThrustLaw) {
  const Mixer m(hummingbird());
  const Vec4 T(1.0, 2.0, 3.0, 4.0);
  const Vec4 w = m.speed_command(T);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(5.57e-6 * w[i] * w[i], T[i], 1e-12);
}

TEST(Mixer, RefusesAGeometryWithoutAnInverse) {
  RotorSpec s = hummingbird();
  s.spin = {1, 1, 1, 1};  // no yaw authority: B singular
  EXPECT_THROW(Mixer{s}, std::invalid_argument);
  s = hummingbird();
  s.arm_length = 0.0;
  EXPECT_THROW(Mixer{s}, std::invalid_argument);
}

// The pieces (docs/model.md §15): at random requests of every branch, the
// piece mix() takes reproduces mix()'s thrusts by its affine formula, and
// every margin of it is ≥ 0 there; across a margin's zero, piece_across
// gives the piece that holds just past it.
TEST(MixerPiece, ThePieceOfARequestReproducesTheMixerAndItsMarginsHold) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (MixerKind k : {MixerKind::clip, MixerKind::prioritized}) {
    const Mixer m(hummingbird(k));
    const double T = m.thrust_max();
    int branches[4] = {0, 0, 0, 0};
    for (int n = 0; n < 20000; ++n) {
      const Vec4 r(2.0 * T * (1.0 + u(rng)), 0.3 * T * u(rng), 0.3 * T * u(rng), 0.05 * T * u(rng));
      const MixerPiece p = m.piece_of(r);
      ++branches[static_cast<int>(p.branch)];
      const Vec4 exact = m.mix(r[0], r.tail<3>()).thrust;
      ASSERT_LT((m.thrust_in(p, r) - exact).cwiseAbs().maxCoeff(), 1e-12 * T) << n;
      double g[kMixerMargins];
      m.margins(p, r, g);
      for (int i = 0; i < m.margin_count(); ++i) ASSERT_GE(g[i], 0.0) << n << " slot " << i;
    }
    if (k == MixerKind::prioritized) {
      for (int b = 0; b < 4; ++b) EXPECT_GT(branches[b], 100) << "branch " << b;
    } else {
      EXPECT_GT(branches[0], 100);
      EXPECT_GT(branches[3], 100);
    }
  }
}

TEST(MixerPiece, AcrossAMarginIsThePieceJustPastIt) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (MixerKind k : {MixerKind::clip, MixerKind::prioritized}) {
    const Mixer m(hummingbird(k));
    const double T = m.thrust_max();
    int crossings = 0;
    for (int n = 0; n < 3000; ++n) {
      // A segment of requests; bisect the first margin of the start's piece
      // that falls through zero, then step across it.
      const Vec4 a(2.0 * T * (1.0 + u(rng)), 0.3 * T * u(rng), 0.3 * T * u(rng), 0.05 * T * u(rng));
      const Vec4 b(2.0 * T * (1.0 + u(rng)), 0.3 * T * u(rng), 0.3 * T * u(rng), 0.05 * T * u(rng));
      const MixerPiece p = m.piece_of(a);
      double g[kMixerMargins];
      m.margins(p, b, g);
      int slot = -1;
      for (int i = 0; i < m.margin_count(); ++i)
        if (g[i] < 0.0) slot = i;
      if (slot < 0) continue;
      double lo = 0.0, hi = 1.0;
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        m.margins(p, a + mid * (b - a), g);
        bool any_negative = false;
        for (int i = 0; i < m.margin_count(); ++i) any_negative |= g[i] < 0.0;
        (any_negative ? hi : lo) = mid;
      }
      const Vec4 root = a + hi * (b - a);
      m.margins(p, root, g);
      slot = -1;
      for (int i = 0; i < m.margin_count(); ++i)
        if (g[i] < 0.0) slot = i;
      ASSERT_GE(slot, 0);
      const MixerPiece next = m.piece_across(p, root, slot);
      EXPECT_FALSE(next == p) << n;
      // Just past the root, along the segment, the new piece is mix()'s.
      const Vec4 past = a + std::min(1.0, hi + 1e-6) * (b - a);
      EXPECT_LT((m.thrust_in(next, past) - m.mix(past[0], past.tail<3>()).thrust).cwiseAbs().maxCoeff(), 1e-6 * T)
          << n;
      ++crossings;
    }
    EXPECT_GT(crossings, 500);
  }
}

TEST(MixerPiece, RotorsAtABoundFollowThePiece) {
  const Mixer m(hummingbird(MixerKind::prioritized));
  const double T = m.thrust_max();
  // A large yaw request alone: yaw reduced, one rotor at a bound.
  const MixerPiece p = m.piece_of(Vec4(2.0 * T, 0.0, 0.0, 0.2 * T));
  ASSERT_EQ(p.branch, MixerBranch::yaw_reduced);
  int bound = 0;
  for (int b : m.at_bound(p)) bound += b != 0;
  EXPECT_GE(bound, 1);
  EXPECT_EQ(m.at_bound(m.piece_of(Vec4(2.0 * T, 0.0, 0.0, 0.0))), (std::array<int, 4>{0, 0, 0, 0}));
}

}  // namespace
}  // namespace quadbench::test_mixer
