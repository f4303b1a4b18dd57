// Controllers term by term: GTC's exact feed-forward against finite
// differences along the flow, the gyroscopic term, QOATC's sign fix, the
// singular cases, and the reference profiles.
#include "control/controllers.hpp"
#include "fixtures.hpp"
#include "test_support.hpp"
#include "lie/so3.hpp"
#include "reference/profile.hpp"
#include "sim/closed_loop.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>

namespace test_control {

using namespace quadbench;
using quadbench::testing::kPi;

namespace {

using quadbench::testing::flow_step;
State rk4_step(const ClosedLoop& loop, double t, const State& x, const Mode& mode, double h) {
  return flow_step(loop, t, x, mode, h);
}

// A state away from the reference so every term of the feed-forward is live.
State perturbed_state(double t) {
  State x;
  x.p = Vec3(0.4 * t + 0.1, 0.4 * std::sin(kPi * t) - 0.2, 0.6 * std::cos(kPi * t) + 0.15);
  x.v = Vec3(0.3, -0.5, 0.8);
  x.R = lie::exp(Vec3(0.3, -0.2, 0.4));
  x.w = Vec3(0.6, -0.4, 0.9);
  return x;
}

double rel(const Vec3& a, const Vec3& b) { return (a - b).norm() / std::max(b.norm(), 1e-12); }

}  // namespace

TEST(Control, GtcFeedforwardMatchesFiniteDifferencesAlongTheFlow) {
  const Scenario s = quadbench::testing::helix_scenario();
  const ClosedLoop loop(s);
  const Mode mode = loop.initial_mode(0.0, loop.initial_state());
  for (double t : {0.3, 1.7, 4.2}) {
    const State x = perturbed_state(t);
    const double h = 2e-5;  // truncation ~h², round-off ~1e-16/h: both well below 1e-6
    const State xp = rk4_step(loop, t, x, mode, h);
    const State xm = rk4_step(loop, t, x, mode, -h);
    const Evaluation e0 = loop.evaluate(t, x, mode);
    const Evaluation ep = loop.evaluate(t + h, xp, mode);
    const Evaluation em = loop.evaluate(t - h, xm, mode);
    const Mat3& Rd = e0.control.desired.R;
    const Mat3 dRd = (ep.control.desired.R - em.control.desired.R) / (2 * h);
    const Vec3 omega_fd = lie::vee(Rd.transpose() * dRd);
    const Vec3 omega_dot_fd = (ep.control.desired.omega - em.control.desired.omega) / (2 * h);
    EXPECT_LT(rel(e0.control.desired.omega, omega_fd), 1e-6)
        << "t=" << t << " exact " << e0.control.desired.omega.transpose() << " fd "
        << omega_fd.transpose();
    EXPECT_LT(rel(e0.control.desired.omega_dot, omega_dot_fd), 1e-6)
        << "t=" << t << " exact " << e0.control.desired.omega_dot.transpose() << " fd "
        << omega_dot_fd.transpose();
    // Rd is a rotation and the feed-forward is not trivially zero.
    EXPECT_LT(lie::orthonormality_error(Rd), 1e-14);
    EXPECT_GT(e0.control.desired.omega.norm(), 0.1);
  }
}

TEST(Control, GtcMomentContainsGyroscopicTermForSpinningBodyWithZeroError) {
  // Hover reference, vehicle exactly on it but spinning about a body axis
  // that is not principal: eR = eΩ = 0 is impossible with Ω ≠ 0 unless Ωd
  // matches, so use the attitude-only check on the law itself.
  Scenario s = quadbench::testing::helix_scenario();
  s.controller.feedforward = Feedforward::none;
  PositionTarget ref;
  ref.x[0] = Vec3::Zero();
  State x;
  x.w = Vec3(3.0, -2.0, 5.0);
  // With feedforward none, Ωd = 0, so eΩ = Ω and M = −kR eR − kΩ Ω + Ω×JΩ.
  const ControlOutput out = control_gtc(s.controller, s.vehicle, ref, x, ThrustMode{}, nullptr);
  const Mat3& J = s.vehicle.inertia;
  const Vec3 expected = -s.controller.kR * out.eR - s.controller.kOmega * x.w + x.w.cross(J * x.w);
  EXPECT_LT((out.torque - expected).norm(), 1e-15);
  EXPECT_GT(x.w.cross(J * x.w).norm(), 1e-3);  // the gyroscopic term is not negligible here
  // Now with zero tracking error: the override reference rotates with the
  // body (Ωd = Ω, Rd = R): M must equal Ω × JΩ exactly (not ω × ω).
  AttitudeTarget spin;
  spin.R = x.R;
  spin.omega = x.w;
  spin.omega_dot = Vec3::Zero();
  const ControlOutput zero = control_gtc(s.controller, s.vehicle, ref, x, ThrustMode{}, &spin);
  EXPECT_LT(zero.eR.norm(), 1e-15);
  EXPECT_LT(zero.eOmega.norm(), 1e-15);
  // M = Ω×JΩ − J(Ω^ Ω) = Ω×JΩ since Ω×Ω = 0.
  EXPECT_LT((zero.torque - x.w.cross(J * x.w)).norm(), 1e-15);
}

TEST(Control, QoatcSameCommandForQAndMinusQWithSignFix) {
  // tests/RELIABILITY.md case 21: q and −q are the same attitude; with the sign fix the
  // command is identical, including at a 180° error.
  Scenario s = quadbench::testing::attitude_regulation_scenario();
  AttitudeTarget target;
  target.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  target.R = target.q.toRotationMatrix();
  Eigen::Quaterniond neg = target.q;
  neg.coeffs() = -neg.coeffs();
  AttitudeTarget target_neg = target;
  target_neg.q = neg;
  for (double angle : {0.5, 3.0, kPi, kPi - 1e-12}) {
    State x;
    x.R = lie::exp(angle * Vec3(1, -1, 2).normalized());
    x.w = Vec3(0.1, 0.2, -0.3);
    const ControlOutput a = control_qoatc(s.controller, s.vehicle, target, x);
    const ControlOutput b = control_qoatc(s.controller, s.vehicle, target_neg, x);
    EXPECT_TRUE(a.torque.allFinite());
    EXPECT_LT((a.torque - b.torque).norm(), 1e-15) << angle;
  }
  // Without the fix (sign_mode = none) the lift decides: ±qd give the same
  // torque under one lift, opposite lifts opposite proportional terms.
  s.controller.sign_mode = SignMode::none;
  State x;
  x.R = lie::exp(2.0 * Vec3::UnitX());
  QuaternionSign plus, minus;
  minus.lift = {-1.0, 0.0, 0.0, 0.0};
  const ControlOutput a = control_qoatc(s.controller, s.vehicle, target, x, plus);
  const ControlOutput b = control_qoatc(s.controller, s.vehicle, target_neg, x, plus);
  const ControlOutput c = control_qoatc(s.controller, s.vehicle, target, x, minus);
  EXPECT_EQ(a.torque, b.torque);
  EXPECT_GT((a.torque - c.torque).norm(), 1e-3);
}

TEST(Control, QoatcLyapunovIdentityHoldsPointwise) {
  // docs/model.md §3.2: Vq = 2kq(1 − s qe.w) + ½ΩᵀJΩ has V̇q = −kΩ|Ω|² (constant qd,
  // no saturation).  Check the derivative along the field at random states.
  const Scenario s = quadbench::testing::attitude_regulation_scenario();
  const ClosedLoop loop(s);
  const Mode mode = loop.initial_mode(0.0, loop.initial_state());
  const double kq = s.controller.kq, kO = s.controller.kOmega;
  const Mat3& J = s.vehicle.inertia;
  auto V = [&](const State& x) {
    Eigen::Quaterniond q = lie::quat_from_matrix(x.R);
    return 2 * kq * (1 - std::abs(q.w())) + 0.5 * x.w.dot(J * x.w);
  };
  for (int i = 0; i < 5; ++i) {
    State x;
    x.R = lie::exp(Vec3(0.5 * i - 1.0, 0.7, 0.3 * i));
    x.w = Vec3(0.2 * i, -0.3, 0.1);
    const double h = 1e-5;
    const State xp = rk4_step(loop, 0.0, x, mode, h);
    const State xm = rk4_step(loop, 0.0, x, mode, -h);
    const double Vdot_fd = (V(xp) - V(xm)) / (2 * h);
    EXPECT_NEAR(Vdot_fd, -kO * x.w.squaredNorm(), 1e-9 + 1e-7 * kO * x.w.squaredNorm()) << i;
  }
}

TEST(Control, ThrustSingularGivesFiniteCommandsAndACondition) {
  // tests/RELIABILITY.md case 19: A = 0 (a commanded free fall that exactly cancels gravity).
  const Scenario s = quadbench::testing::helix_scenario();
  PositionTarget ref;
  ref.x[2] = Vec3(0.0, 0.0, -s.vehicle.gravity);  // ẍd = −g e3 ⇒ A = 0 at zero error
  State x;
  const ControlOutput out = control_gtc(s.controller, s.vehicle, ref, x, ThrustMode{}, nullptr);
  EXPECT_TRUE(out.torque.allFinite());
  EXPECT_TRUE(std::isfinite(out.thrust));
  EXPECT_TRUE(out.conditions & condition_thrust_singular);
  EXPECT_LT(lie::orthonormality_error(out.desired.R), 1e-14);
}

TEST(Control, HeadingParallelToThrustIsFiniteOnlyWithTheHeldAxis) {
  // tests/RELIABILITY.md case 20, docs/model.md §3.1: b3d = e1 = b1c.  Request a horizontal force
  // along x.  Lee's construction is undefined there (the heading_singular
  // event stops or holds before it); the margin says so, and with the
  // heading held (`hold`) Rd is a rotation with b3d = e1 and b1d = h.
  const Scenario s = quadbench::testing::helix_scenario();
  PositionTarget ref;
  ref.x[2] = Vec3(50.0, 0.0, -s.vehicle.gravity);  // A = m(50, 0, 0)
  State x;
  const ControlOutput lee = control_gtc(s.controller, s.vehicle, ref, x, ThrustMode{}, nullptr);
  EXPECT_EQ(lee.heading_margin, 0.0);
  EXPECT_FALSE(lee.desired.R.allFinite());
  ThrustMode held;
  held.heading_hold = true;
  held.held_heading = Vec3::UnitZ();
  const ControlOutput out = control_gtc(s.controller, s.vehicle, ref, x, held, nullptr);
  EXPECT_EQ(out.heading_margin, 0.0);  // still the commanded heading's margin
  EXPECT_TRUE(out.conditions & condition_heading_hold);
  EXPECT_TRUE(out.torque.allFinite());
  EXPECT_TRUE(out.desired.omega.allFinite());
  EXPECT_LT(lie::orthonormality_error(out.desired.R), 1e-14);
  EXPECT_NEAR(out.desired.R.determinant(), 1.0, 1e-14);
  EXPECT_LT((out.desired.R.col(2) - Vec3::UnitX()).norm(), 1e-14);
  EXPECT_LT((out.desired.R.col(0) - Vec3::UnitZ()).norm(), 1e-14);
}

TEST(Reference, ProfileDerivativesMatchFiniteDifferences) {
  ScalarProfile p;
  p.offset = 0.2;
  ProfileTerm a = quadbench::testing::term(ProfileTerm::Kind::smoothstep);
  a.start = 1.0;
  a.end = 3.0;
  a.amount = 2 * kPi;
  ProfileTerm b = quadbench::testing::term(ProfileTerm::Kind::sine);
  b.amplitude = 0.4;
  b.omega = kPi;
  b.phase = 0.3;
  ProfileTerm c = quadbench::testing::term(ProfileTerm::Kind::rate);
  c.start = 0.5;
  c.rate = 0.4;
  p.terms = {a, b, c};
  std::vector<double> bp;
  collect_breakpoints(p, bp);
  const Schedule sched(bp);
  const CompiledProfile cp(p, sched);
  const double t = 1.7, h = 1e-4;
  const int seg = sched.naive_segment(t);
  const Jet j0 = cp.evaluate(t, seg), jp = cp.evaluate(t + h, seg), jm = cp.evaluate(t - h, seg);
  for (int k = 0; k < 4; ++k) {
    const double fd = (jp.d[k] - jm.d[k]) / (2 * h);
    EXPECT_NEAR(j0.d[k + 1], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "derivative " << k + 1;
  }
  // Phases come from the segment: before the start, the smoothstep is absent.
  EXPECT_NEAR(cp.evaluate(0.9, sched.naive_segment(0.9)).d[0], 0.2 + 0.4 * std::sin(kPi * 0.9 + 0.3) + 0.4 * 0.4, 1e-15);
  EXPECT_NEAR(cp.evaluate(3.5, sched.naive_segment(3.5)).d[0],
              0.2 + 2 * kPi + 0.4 * std::sin(kPi * 3.5 + 0.3) + 0.4 * 3.0, 1e-13);
}

// The memo shares a sine and cosine between the terms of one evaluation
// only when the angle is the same number: a sine and a cosine profile at
// the same ωt (the helix's y and z) evaluated with one memo give the bits
// each gives alone, and ±0 are kept apart (sin(−0) = −0).
TEST(Reference, SharedTrigMemoGivesTheBitsOfSeparateEvaluations) {
  auto profile = [](ProfileTerm::Kind kind, double amplitude, double phase) {
    ScalarProfile p;
    ProfileTerm t = quadbench::testing::term(kind);
    t.amplitude = amplitude;
    t.omega = kPi;
    t.phase = phase;
    p.terms = {t};
    return CompiledProfile(p, Schedule(std::vector<double>{}));
  };
  const CompiledProfile y = profile(ProfileTerm::Kind::sine, 0.4, 0.0);
  const CompiledProfile z = profile(ProfileTerm::Kind::cosine, 0.6, 0.0);
  const CompiledProfile w = profile(ProfileTerm::Kind::sine, 0.5, 0.25);  // another angle
  for (double t : {0.0, 0.37, 1.0, 2.5, 9.99}) {
    TrigMemo trig;
    const Jet ys = y.evaluate(t, 0, trig), zs = z.evaluate(t, 0, trig), ws = w.evaluate(t, 0, trig);
    const Jet yz = y.evaluate(t, 0), zz = z.evaluate(t, 0), wz = w.evaluate(t, 0);
    for (int k = 0; k < 5; ++k) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(ys.d[k]), std::bit_cast<std::uint64_t>(yz.d[k])) << t << " " << k;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(zs.d[k]), std::bit_cast<std::uint64_t>(zz.d[k])) << t << " " << k;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(ws.d[k]), std::bit_cast<std::uint64_t>(wz.d[k])) << t << " " << k;
    }
    EXPECT_EQ(ys.d[0], 0.4 * std::sin(kPi * t));
    EXPECT_EQ(zs.d[0], 0.6 * std::cos(kPi * t));
  }
  TrigMemo trig;
  double s = 1.0, c = 0.0;
  trig.sin_cos(0.0, s, c);
  EXPECT_FALSE(std::signbit(s));
  trig.sin_cos(-0.0, s, c);
  EXPECT_TRUE(std::signbit(s));
  EXPECT_EQ(c, 1.0);
}

TEST(Reference, EulerRatesGiveBodyAngularVelocity) {
  // Ṙd = Rd Ωd^ and the derivative of Ωd, for all three angles moving.
  auto jet = [](double a, double b, double c, double t) {
    Jet j;
    j.d[0] = a + b * t + c * t * t;
    j.d[1] = b + 2 * c * t;
    j.d[2] = 2 * c;
    return j;
  };
  auto target = [&](double t) {
    return attitude_from_euler(jet(0.3, 0.8, -0.2, t), jet(-0.4, 0.5, 0.3, t), jet(1.0, -0.6, 0.1, t));
  };
  const double t = 0.7, h = 1e-5;
  const AttitudeTarget a = target(t), p = target(t + h), m = target(t - h);
  const Vec3 omega_fd = lie::vee(a.R.transpose() * (p.R - m.R) / (2 * h));
  EXPECT_LT((a.omega - omega_fd).norm(), 1e-9);
  const Vec3 omega_dot_fd = (p.omega - m.omega) / (2 * h);
  EXPECT_LT((a.omega_dot - omega_dot_fd).norm(), 1e-8);
  EXPECT_LT((a.q.toRotationMatrix() - a.R).norm(), 1e-15);
}

TEST(Reference, HalfAngleQuaternionIsContinuousThroughAFullRoll) {
  Jet roll, zero;
  roll.d[0] = 2 * kPi;
  const AttitudeTarget end = attitude_from_euler(roll, zero, zero);
  EXPECT_NEAR(end.q.w(), -1.0, 1e-15);  // same rotation as identity, opposite lift
  EXPECT_LT((end.R - Mat3::Identity()).norm(), 1e-15);
}

}  // namespace test_control
