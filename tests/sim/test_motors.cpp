// Motor lag (docs/model.md §15, vehicle.rotors.time_constant τ > 0): the
// four rotor speeds are states, ω̇ = (ω_cmd − ω)/τ.  A step in command is
// the exponential ω_cmd + (ω₀ − ω_cmd)·e^(−t/τ) for rk4, rkmk45, cvode-bdf
// and lgvi; every registered integrator flies a lagging flip and the
// accurate ones agree; the run tends to the τ = 0 run like O(τ); the flat
// packing has 22 numbers only with motors; the law never reads ω; the
// outputs carry omega1..4 and rotor1..4 = k_f ω².
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/trajectory_csv.hpp"

#include "scenario_text.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace quadbench::test_motors {
namespace {

using testing::run_scenario;
using testing::ScenarioRun;

// The Hummingbird's rotors (scenarios/vehicles/hummingbird.toml) under a GTC
// law with kx = kv = 1e-30 (the loader wants them > 0; their terms are far
// below the round-off of m g): at R = I and Ω = 0 it asks for f = m g and
// M = 0 whatever p and v do, so with four equal rotor speeds (no torque: R and Ω
// stay put) the command ω_cmd,i = √(m g / (4 k_f)) is constant while the
// vehicle climbs or falls.  ω₀ = 400 rad/s against ω_cmd ≈ 469.2 rad/s.
const std::string kStep = testing::HoverScenarioText{
    .name = "motor_step",
    .description = "a step in rotor-speed command: kx = kv = 1e-30, equal rotor speeds off hover",
    .inertia = "[3.65e-3, 3.68e-3, 7.03e-3]",
    .rotors = "arm_length = 0.17\nthrust_coefficient = 5.57e-6\ntorque_coefficient = 1.36e-7\nspeed_max = 1500.0\n"
              "time_constant = 0.005\n",
    .kx = "[1e-30, 1e-30, 1e-30]",
    .kv = "[1e-30, 1e-30, 1e-30]",
    .initial_extra = "rotor_speeds = [400.0, 400.0, 400.0, 400.0]\n",
    .simulation = "t_final = 0.05\noutput_step = 0.001\n"}.text();

RunResult run(const Scenario& s, const std::string& integrator, double dt, double tol) {
  Scenario copy = s;
  copy.simulation.integrator = integrator;
  copy.simulation.dt = dt;
  copy.simulation.rtol = copy.simulation.atol = tol;
  const ClosedLoop loop(copy);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(copy.simulation));
}

// Every output row against the exponential, as a fraction of the step
// |ω₀ − ω_cmd|.  Outputs at 1 ms and (for the fixed steps) a step that does
// not divide it, so most rows come from the interpolants.
TEST(Motors, AStepInCommandIsTheExponential) {
  const Scenario s = parse_scenario(kStep, "motor_step.toml");
  const ClosedLoop loop(s);
  const State x0 = loop.initial_state();
  ASSERT_EQ(x0.rotor_speed, Vec4::Constant(400.0));
  const Evaluation e0 = loop.evaluate(0.0, x0, loop.initial_mode(0.0, x0));
  const Vec4 command = loop.rotor_speed_command(e0);
  const double tau = 0.005;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(command[i], std::sqrt(0.5 * 9.81 / (4.0 * 5.57e-6)), 1e-9);
  struct Case {
    const char* integrator;
    double dt, tol, bound;
  };
  // Measured: rk4 3.9e-12, rkmk45 1.9e-10, cvode-bdf 1.3e-8, lgvi 1.1e-6
  // (its trapezoidal rule: (h/τ)²/12 = 3e-6 at its peak), arkode-imex 2.6e-9.
  for (const Case& c : {Case{"rk4", 3e-5, 0.0, 1e-10}, Case{"rkmk45", 0.0, 1e-10, 1e-9},
                        Case{"cvode-bdf", 0.0, 1e-10, 1e-7}, Case{"lgvi", 3e-5, 0.0, 1e-5},
                        Case{"arkode-imex", 0.0, 1e-10, 1e-8}}) {
    SCOPED_TRACE(c.integrator);
    const RunResult r = run(s, c.integrator, c.dt > 0 ? c.dt : 1e-3, c.tol > 0 ? c.tol : 1e-8);
    ASSERT_TRUE(r.completed()) << r.reason;
    double worst = 0.0;
    for (const Sample& row : r.samples) {
      // The command is constant: the request and the mixer's thrusts do not move.
      ASSERT_TRUE(row.motors);
      EXPECT_LT((row.rotor_mixed - e0.rotor_mixed).cwiseAbs().maxCoeff(), 1e-12 * e0.rotor_mixed.maxCoeff())
          << "t = " << row.t;
      for (int i = 0; i < 4; ++i) {
        const double exact = command[i] + (400.0 - command[i]) * std::exp(-row.t / tau);
        worst = std::max(worst, std::abs(row.x.rotor_speed[i] - exact) / std::abs(400.0 - command[i]));
      }
    }
    EXPECT_LT(worst, c.bound) << "largest error " << worst << " of the step";
    // 10 time constants: within e^-10 of the command.
    EXPECT_NEAR(r.samples.back().x.rotor_speed[0], command[0], 1e-4 * (command[0] - 400.0) + c.bound * 70.0);
  }
}

// The eigenvalue −1/τ: RK4's real stability interval is [−2.785, 0], so at
// h = 2.5τ the step response decays and at h = 3τ it grows without bound;
// lgvi's trapezoidal rule for ω (A-stable) decays at h = 4τ.
TEST(Motors, TheLagIsStiffForExplicitStepsAndNotForLgvi) {
  Scenario s = parse_scenario(kStep, "motor_step.toml");
  s.simulation.t_final = 1.0;  // 66 to 80 steps
  const double tau = 0.005;
  const auto last_error = [&](const RunResult& r, double command) {
    return std::abs(r.samples.back().x.rotor_speed[0] - command);
  };
  const double command = std::sqrt(0.5 * 9.81 / (4.0 * 5.57e-6));
  const RunResult stable = run(s, "rk4", 2.5 * tau, 1e-8);
  ASSERT_TRUE(stable.completed()) << stable.reason;
  EXPECT_LT(last_error(stable, command), 10.0);
  const RunResult unstable = run(s, "rk4", 3.0 * tau, 1e-8);
  EXPECT_TRUE(!unstable.completed() || last_error(unstable, command) > 100.0)
      << "rk4 at h = 3 tau: " << last_error(unstable, command);
  const RunResult implicit = run(s, "lgvi", 4.0 * tau, 1e-8);
  ASSERT_TRUE(implicit.completed()) << implicit.reason;
  EXPECT_LT(last_error(implicit, command), 10.0);
}

// crazyflie_flip with τ = 20 ms (its rotors saturate: rotor_saturation
// events on the commanded thrusts) for every registered integrator; the
// accurate ones agree with rkmk45 at 1e-12.  Measured final position errors:
// the 4th-order fixed steps at dt = 2e-4 7.4e-7 m (all alike: near T_i = 0
// an unclamped rotor's ω_cmd = √(T_i/k_f) has an unbounded slope, which the
// adaptive methods resolve with small steps), lgvi 1.4e-6, rkmk45 2.6e-10,
// cvode-bdf 2.4e-7 m; euler 0.033 m.
TEST(Motors, EveryIntegratorFliesWithMotorLag) {
  const std::vector<std::string> lag = {"vehicle.rotors.time_constant=0.02"};
  std::vector<std::string> tight = lag;
  tight.insert(tight.end(), {"simulation.integrator=\"rkmk45\"", "simulation.rtol=1e-12", "simulation.atol=1e-12"});
  const ScenarioRun reference = run_scenario("crazyflie_flip", tight);
  ASSERT_TRUE(reference.result.completed()) << reference.result.reason;
  int saturations = 0;
  for (const EventRecord& e : reference.result.events) saturations += e.name == "rotor_saturation";
  EXPECT_GT(saturations, 4);
  const Sample& end_ref = reference.result.samples.back();
  EXPECT_TRUE(end_ref.motors);
  for (const IntegratorInfo& info : integrator_registry()) {
    SCOPED_TRACE(info.name);
    std::vector<std::string> set = lag;
    set.insert(set.end(), {"simulation.integrator=\"" + info.name + "\"", "simulation.dt=2e-4",
                           "simulation.rtol=1e-9", "simulation.atol=1e-9"});
    const ScenarioRun r = run_scenario("crazyflie_flip", set);
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    const Sample& end = r.result.samples.back();
    const double error = (end.x.p - end_ref.x.p).norm();
    const double speed_error = (end.x.rotor_speed - end_ref.x.rotor_speed).cwiseAbs().maxCoeff();
    if (info.name == "rk4" || info.name == "rkmk45" || info.name == "cvode-bdf" || info.name == "lgvi" ||
        info.name == "arkode-imex") {
      EXPECT_LT(error, 1e-5) << "final position error " << error;
      EXPECT_LT(speed_error, 1e-2) << "final rotor-speed error (rad/s) " << speed_error;
    } else {
      EXPECT_LT(error, 0.05) << "final position error " << error;  // the first-order methods too
    }
  }
}

// docs/model.md §15: ω_i = ω_cmd,i at τ = 0, so a run with lag tends to the
// run without as τ → 0, its distance O(τ) (the rotors lag their command by
// about τ·ω̇_cmd).  helix with rotors that never clamp (tests/sim/test_rotors.cpp),
// CVODE BDF at 1e-10 (the lag is stiff at the smallest τ).
TEST(Motors, TheRunTendsToTheUnlaggedOneLikeTau) {
  const std::vector<std::string> base = testing::unclamped_rotors(
      {"simulation.t_final=2.0", "simulation.integrator=\"cvode-bdf\"", "simulation.rtol=1e-10", "simulation.atol=1e-10"});
  const ScenarioRun unlagged = run_scenario("helix", base);
  ASSERT_TRUE(unlagged.result.completed()) << unlagged.result.reason;
  EXPECT_FALSE(unlagged.result.samples.back().motors);
  // Measured: 5.51e-3, 2.75e-3, 1.37e-3, 6.86e-4 m (ratios 2.006, 2.003, 2.001).
  std::vector<double> errors;
  for (const char* tau : {"4e-3", "2e-3", "1e-3", "5e-4"}) {
    std::vector<std::string> set = base;
    set.push_back(std::string("vehicle.rotors.time_constant=") + tau);
    const ScenarioRun r = run_scenario("helix", set);
    ASSERT_TRUE(r.result.completed()) << tau << ": " << r.result.reason;
    ASSERT_EQ(r.result.samples.size(), unlagged.result.samples.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < r.result.samples.size(); ++i)
      worst = std::max(worst, (r.result.samples[i].x.p - unlagged.result.samples[i].x.p).norm());
    errors.push_back(worst);
  }
  for (std::size_t k = 1; k < errors.size(); ++k) {
    const double ratio = errors[k - 1] / errors[k];
    EXPECT_GT(ratio, 1.8) << "tau halved: error " << errors[k - 1] << " -> " << errors[k];
    EXPECT_LT(ratio, 2.2) << "tau halved: error " << errors[k - 1] << " -> " << errors[k];
  }
}

// 22 numbers in the flat packing with motors, 18 without: the loop says so,
// and CVODE's difference-quotient Jacobian spends one evaluation per column.
TEST(Motors, TheFlatStateHas22NumbersOnlyWithMotorLag) {
  const Scenario lagged = parse_scenario(kStep, "motor_step.toml");
  std::string text = kStep;
  text.erase(text.find("time_constant = 0.005\n"), std::string("time_constant = 0.005\n").size());
  text.erase(text.find("rotor_speeds = [400.0, 400.0, 400.0, 400.0]\n"),
             std::string("rotor_speeds = [400.0, 400.0, 400.0, 400.0]\n").size());
  const Scenario plain = parse_scenario(text, "motor_step.toml");
  const ClosedLoop a(lagged), b(plain);
  EXPECT_TRUE(a.has_motors());
  EXPECT_EQ(a.state_size(), kMotorStateSize);
  EXPECT_EQ(a.motor_time_constant(), 0.005);
  EXPECT_FALSE(b.has_motors());
  EXPECT_EQ(b.state_size(), kStateSize);
  EXPECT_EQ(b.motor_time_constant(), 0.0);
  EXPECT_EQ(b.initial_state().rotor_speed, Vec4::Zero());
  for (const auto& [s, n] : {std::pair{&lagged, kMotorStateSize}, std::pair{&plain, kStateSize}}) {
    const RunResult r = run(*s, "cvode-bdf", 1e-3, 1e-8);
    ASSERT_TRUE(r.completed()) << r.reason;
    ASSERT_GT(r.counters.jacobian_evals, 0);
    EXPECT_EQ(r.counters.rhs_evals_jacobian, n * r.counters.jacobian_evals);
  }
  // The packing puts ω in entries 18..21 and back.
  State x = a.initial_state();
  x.rotor_speed = Vec4(1.0, 2.0, 3.0, 4.0);
  const MotorFlatState y = pack<kMotorStateSize>(x);
  EXPECT_EQ(y.segment<4>(18), Vec4(1.0, 2.0, 3.0, 4.0));
  EXPECT_EQ(unpack(y).rotor_speed, x.rotor_speed);
  EXPECT_EQ(unpack(pack(x)).rotor_speed, Vec4::Zero());
}

// What the controller sees (docs/model.md §15): (p, v, R, Ω) only.  Two
// states that differ in the rotor speeds alone get the same control, the
// same request and mixer thrusts; the applied thrusts are k_f ω² and ω̇
// relaxes to the command.
TEST(Motors, TheLawNeverReadsTheRotorSpeeds) {
  const Scenario s = load_scenario(quadbench::testing::kScenarios + "crazyflie_flip.toml",
                                   {"vehicle.rotors.time_constant=0.072"});
  const ClosedLoop loop(s);
  State x = loop.initial_state();
  x.w = Vec3(-3.0, 1.0, 0.5);
  x.v = Vec3(0.2, -0.1, 0.3);
  const Mode mode = loop.initial_mode(0.0, x);
  State y = x;
  y.rotor_speed = Vec4(100.0, 2000.0, 0.0, 2500.0);
  const Evaluation ex = loop.evaluate(2.1, x, mode), ey = loop.evaluate(2.1, y, mode);
  EXPECT_EQ(ex.control.thrust, ey.control.thrust);
  EXPECT_EQ(ex.control.torque, ey.control.torque);
  EXPECT_EQ(ex.rotor_command, ey.rotor_command);
  EXPECT_EQ(ex.rotor_mixed, ey.rotor_mixed);
  EXPECT_NE(ex.rotor_thrust, ey.rotor_thrust);
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(ey.rotor_thrust[i], 2.3e-8 * y.rotor_speed[i] * y.rotor_speed[i]);
    EXPECT_DOUBLE_EQ(ey.tangent.rotor_speed_dot[i], (loop.rotor_speed_command(ey)[i] - y.rotor_speed[i]) / 0.072);
  }
  // The wrench on the body is B·(k_f ω²).
  const Vec4 wrench = loop.mixer()->wrench(ey.rotor_thrust);
  EXPECT_DOUBLE_EQ(ey.thrust, wrench[0]);
  EXPECT_EQ(ey.torque, Vec3(wrench.tail<3>()));
  // Hover start: ω_i = √(m g / (4 k_f)).
  EXPECT_EQ(loop.initial_state().rotor_speed, Vec4::Constant(std::sqrt(0.03 * 9.81 / (4.0 * 2.3e-8))));
}

// scenarios/hummingbird_flip.toml (docs/model.md §15): the Hummingbird with
// τ = 5 ms turns over once, its rotors clamp (T_min = 0 upside down), and it
// recovers and holds (0, 0, 1).  Measured (cvode-bdf 1e-9): 0.825 m of
// height lost, within 2.25e-3 m over the last second and 3.1e-4 m at 7 s.
TEST(Motors, HummingbirdFlipRecoversAndHolds) {
  const ScenarioRun r = run_scenario("hummingbird_flip");
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  ASSERT_TRUE(r.result.samples.back().motors);
  EXPECT_EQ(r.scenario.vehicle.rotors->time_constant, 0.005);
  EXPECT_GT(testing::state_event_times(r.result).size(), 4u);  // rotor_saturation
  double z_min = HUGE_VAL, r33_min = 1.0, hold = 0.0;
  const Vec3 target(0.0, 0.0, 1.0);
  for (const Sample& row : r.result.samples) {
    z_min = std::min(z_min, row.x.p.z());
    r33_min = std::min(r33_min, row.x.R(2, 2));
    if (row.t >= 6.0) hold = std::max(hold, (row.x.p - target).norm());
  }
  EXPECT_LT(r33_min, -0.99);  // upside down during the flip
  EXPECT_GT(1.0 - z_min, 0.7);
  EXPECT_LT(1.0 - z_min, 0.95);
  EXPECT_LT(hold, 5e-3);
  EXPECT_LT((r.result.samples.back().x.p - target).norm(), 1e-3);
  ASSERT_TRUE(r.result.rotors);
  EXPECT_GT(r.result.rotors->saturated_seconds[0], 0.1);
  // The same flight from rkmk45.
  const ScenarioRun other =
      run_scenario("hummingbird_flip", {"simulation.integrator=\"rkmk45\"", "simulation.rtol=1e-10", "simulation.atol=1e-10"});
  ASSERT_TRUE(other.result.completed()) << other.result.reason;
  EXPECT_LT((other.result.samples.back().x.p - r.result.samples.back().x.p).norm(), 1e-5);
}

TEST(Motors, TrajectoryHasOmegaColumnsOnlyWithMotorLag) {
  const ScenarioRun unlagged = run_scenario("crazyflie_flip", {"simulation.t_final=0.05"});
  const ScenarioRun lagged =
      run_scenario("crazyflie_flip", {"simulation.t_final=0.05", "vehicle.rotors.time_constant=0.072"});
  const std::string a = trajectory_csv(unlagged.result.samples), b = trajectory_csv(lagged.result.samples);
  EXPECT_EQ(a.find("omega1"), std::string::npos);
  const std::string header = b.substr(0, b.find('\n'));
  EXPECT_NE(header.find(",rotor_cmd4,omega1,omega2,omega3,omega4"), std::string::npos) << header;
  const auto fields = [](const std::string& line) { return std::count(line.begin(), line.end(), ',') + 1; };
  const std::string second = b.substr(b.find('\n') + 1, b.find('\n', b.find('\n') + 1) - b.find('\n') - 1);
  EXPECT_EQ(fields(second), fields(header));
  for (const Sample& row : lagged.result.samples)
    for (int i = 0; i < 4; ++i)
      EXPECT_DOUBLE_EQ(row.rotor_thrust[i], 2.3e-8 * row.x.rotor_speed[i] * row.x.rotor_speed[i]);
}

}  // namespace
}  // namespace quadbench::test_motors
