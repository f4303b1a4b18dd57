// Rotor drag and wind (docs/model.md §17): the field's drag term, and the
// tracking offset the (uncompensating) controller settles at.
#include "fixtures.hpp"
#include "test_support.hpp"

#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"
#include "lie/so3.hpp"

#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <cmath>

namespace quadbench::test_drag_wind {
namespace {

using testing::kPi;

// The drag term −R D Rᵀ (v − w(t)) / m, w(t) = wind + Σ a sin(2π f t + φ)
// per axis, at a tilted, moving state: the field with drag minus the field
// without, which differ by that term only (the controller does not read it).
TEST(DragWind, FieldAddsTheDragOfTheAirspeedInTheBodyFrame) {
  Scenario plain = testing::helix_scenario();
  Scenario windy = plain;
  const Vec3 d(0.2, 0.3, 0.5);
  windy.vehicle.drag = d;
  Environment env;
  env.wind = Vec3(1.0, -0.5, 0.25);
  env.gust[0] = {{.amplitude = 0.4, .frequency_hz = 0.7, .phase = 0.3}, {.amplitude = -0.1, .frequency_hz = 3.0, .phase = 0.0}};
  env.gust[2] = {{.amplitude = 0.2, .frequency_hz = 1.5, .phase = -1.0}};
  windy.environment = env;
  const ClosedLoop a(plain), b(windy);
  State x = a.initial_state();
  x.p = Vec3(0.3, -0.2, 1.0);
  x.v = Vec3(1.2, 0.4, -0.7);
  x.R = Eigen::AngleAxisd(0.6, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  x.w = Vec3(0.3, -0.1, 0.2);
  for (double t : {0.0, 0.37, 2.5}) {
    const Mode ma = a.initial_mode(t, x), mb = b.initial_mode(t, x);
    const Evaluation ea = a.evaluate(t, x, ma), eb = b.evaluate(t, x, mb);
    // The controller does not see the drag: the same commands.
    EXPECT_TRUE(testing::same_bits(ea.control.thrust, eb.control.thrust));
    EXPECT_TRUE(testing::same_bits(ea.torque, eb.torque));
    Vec3 w = env.wind;
    w[0] += 0.4 * std::sin(2 * kPi * 0.7 * t + 0.3) - 0.1 * std::sin(2 * kPi * 3.0 * t);
    w[2] += 0.2 * std::sin(2 * kPi * 1.5 * t - 1.0);
    const Vec3 expected = -(x.R * d.asDiagonal() * x.R.transpose() * (x.v - w)) / plain.vehicle.mass;
    EXPECT_LT((eb.tangent.v_dot - ea.tangent.v_dot - expected).norm(), 1e-14) << "t = " << t;
    EXPECT_TRUE(testing::same_bits(ea.tangent.w_dot, eb.tangent.w_dot));
    EXPECT_TRUE(testing::same_bits(ea.tangent.p_dot, eb.tangent.p_dot));
  }
}

// A straight line xd = V t at constant velocity against drag D and a
// steady wind w, GTC with the given feed-forward, from p = 0, v = V, R = I.
Scenario straight_line(Feedforward feedforward) {
  Scenario s = testing::helix_scenario();
  const Vec3 V(1.5, -1.0, 0.5);
  for (int i = 0; i < 3; ++i) {
    ProfileTerm r = testing::term(ProfileTerm::Kind::rate);
    r.rate = V[i];
    s.position_reference.axis[static_cast<std::size_t>(i)].terms = {r};
  }
  s.controller.feedforward = feedforward;
  s.vehicle.drag = Vec3(0.25, 0.4, 0.6);
  Environment env;
  env.wind = Vec3(1.0, 2.0, 0.0);
  s.environment = env;
  s.initial.velocity = V;
  s.simulation.t_final = 15.0;
  s.simulation.rtol = 1e-11;
  s.simulation.atol = 1e-11;
  return s;
}

const Vec3 kLineVelocity(1.5, -1.0, 0.5);

// ex = p − xd (docs/model.md §3.1) at the end of runs by two integrators.
std::vector<std::pair<std::string, Sample>> final_rows(const Scenario& s) {
  std::vector<std::pair<std::string, Sample>> out;
  for (const char* integrator : {"cvode-bdf", "rkmk45"}) {
    const ClosedLoop loop(s);
    const RunResult r = find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
    EXPECT_TRUE(r.completed()) << integrator << ": " << r.reason;
    EXPECT_DOUBLE_EQ(r.samples.back().t, s.simulation.t_final);
    out.emplace_back(integrator, r.samples.back());
  }
  return out;
}

// The steady state of the position law with feedforward = "none" (Ωd = Ω̇d
// = 0, so the attitude settles at R = Rd): with ev = 0, ẍd = 0 and
// f R e3 = A, m v̇ = 0 = −m g e3 + A − R D Rᵀ (V − w) and A = −Kx ex + m g e3:
//   ex = −Kx⁻¹ R D Rᵀ (V − w),   R = Rd(b3d = A/|A|, b1c = e1)
// (docs/model.md §3.1's sign: ex = p − xd), a fixed point in R, found by
// iteration.  The runs settle there to 1e-6 m on every axis; the small-tilt
// form −Kx⁻¹ D (V − w) misses it by more than 1e-4 m, so the test tells
// the two apart.
TEST(DragWind, StraightLineSettlesAtTheDragOffset) {
  const Scenario s = straight_line(Feedforward::none);
  const Vec3& V = kLineVelocity;
  const Vec3 d = *s.vehicle.drag, wind = s.environment->wind;
  const Vec3 e3 = Vec3::UnitZ();
  const double m = s.vehicle.mass, g = s.vehicle.gravity;
  Mat3 R = Mat3::Identity();
  Vec3 drag_force = Vec3::Zero();
  for (int it = 0; it < 100; ++it) {
    drag_force = R * d.asDiagonal() * R.transpose() * (V - wind);
    const Vec3 b3 = (m * g * e3 + drag_force).normalized();
    const Vec3 b2 = b3.cross(Vec3::UnitX()).normalized();
    R.col(0) = b2.cross(b3);
    R.col(1) = b2;
    R.col(2) = b3;
  }
  const Vec3 ex_exact = -drag_force.cwiseQuotient(s.controller.kx);
  const Vec3 ex_small_tilt = -(d.asDiagonal() * (V - wind)).cwiseQuotient(s.controller.kx);
  ASSERT_GT((ex_exact - ex_small_tilt).cwiseAbs().maxCoeff(), 1e-4);
  for (const auto& [integrator, last] : final_rows(s)) {
    const Vec3 ex = last.x.p - V * last.t;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(ex[i], ex_exact[i], 1e-6) << integrator << " axis " << i;
    EXPECT_LT((last.x.v - V).norm(), 1e-6) << integrator;
    EXPECT_LT((last.x.R - R).norm(), 1e-6) << integrator;
  }
}

// With the exact feed-forward (the shipped scenarios' setting) the law's
// jets use its drag-free model v̇ = −g e3 + (f/m) R e3 (docs/model.md §3.1):
// in the steady state that model says the vehicle accelerates by
// R D Rᵀ (V − w)/m, so Ȧ = −Kv·that ≠ 0 and the law feeds forward a
// rotation Ωd ≠ 0 that never happens.  The attitude settles where
// −kR eR + kΩ RᵀRd Ωd + J RᵀRd Ω̇d = 0, off Rd, and the offset is not the
// formula above.  The steady state is the field's equilibrium in the frame
// moving with xd, (ex, R) with v = V, Ω = 0: found here by Newton on
// (v̇, Ω̇) = 0; the runs settle there to 1e-6 m, and it differs from the
// feedforward = "none" offset by more than 1 cm (documented in
// docs/model.md §17).
TEST(DragWind, ExactFeedforwardSettlesAtTheFieldsEquilibrium) {
  const Scenario s = straight_line(Feedforward::exact);
  const Vec3& V = kLineVelocity;
  const ClosedLoop loop(s);
  const double t = 15.0;
  auto state_at = [&](const Eigen::Matrix<double, 6, 1>& u, const Mat3& R0) {
    State x = loop.initial_state();
    x.p = V * t + u.head<3>();
    x.v = V;
    x.R = R0 * lie::exp(Vec3(u.tail<3>()));
    x.w = Vec3::Zero();
    return x;
  };
  auto residual = [&](const Eigen::Matrix<double, 6, 1>& u, const Mat3& R0) {
    const State x = state_at(u, R0);
    const Evaluation e = loop.evaluate(t, x, loop.initial_mode(t, x));
    Eigen::Matrix<double, 6, 1> r;
    r << e.tangent.v_dot, e.tangent.w_dot;
    return r;
  };
  Mat3 R0 = Mat3::Identity();
  Eigen::Matrix<double, 6, 1> u = Eigen::Matrix<double, 6, 1>::Zero();
  for (int it = 0; it < 30; ++it) {
    const Eigen::Matrix<double, 6, 1> r = residual(u, R0);
    if (r.norm() < 1e-13) break;
    Eigen::Matrix<double, 6, 6> jac;
    for (int j = 0; j < 6; ++j) {
      Eigen::Matrix<double, 6, 1> du = Eigen::Matrix<double, 6, 1>::Zero();
      du[j] = 1e-7;
      jac.col(j) = (residual(u + du, R0) - residual(u - du, R0)) / 2e-7;
    }
    u -= jac.fullPivLu().solve(r);
    R0 = R0 * lie::exp(Vec3(u.tail<3>()));  // keep the chart centred
    u.tail<3>().setZero();
  }
  ASSERT_LT(residual(u, R0).norm(), 1e-10);
  const Vec3 ex_equilibrium = u.head<3>();
  const Vec3 ex_without_feedforward = -(R0 * s.vehicle.drag->asDiagonal() * R0.transpose() *
                                        (V - s.environment->wind))
                                           .cwiseQuotient(s.controller.kx);
  EXPECT_GT((ex_equilibrium - ex_without_feedforward).norm(), 1e-2);
  for (const auto& [integrator, last] : final_rows(s)) {
    const Vec3 ex = last.x.p - V * last.t;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(ex[i], ex_equilibrium[i], 1e-6) << integrator << " axis " << i;
    EXPECT_LT((last.x.R - R0).norm(), 1e-6) << integrator;
  }
}

}  // namespace
}  // namespace quadbench::test_drag_wind
