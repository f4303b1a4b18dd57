// Budgets that hold inside a solver's run and the guard against chattering
// events (issue 14): the driver (src/sim/driver.cpp) checks max_steps and
// max_wall_seconds after every step of every method — fixed-step kernels,
// rkmk45/dp45 and CVODE/ARKODE in one-step mode — and ends a run whose
// events fire more than kZenoEvents times within kZenoWindow.
#include "methods/registry.hpp"
#include "integrators/integrator.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "sim/driver.hpp"
#include "sim/stepper.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace test_budgets {

using namespace quadbench;

namespace {

using quadbench::testing::kScenarios;

RunResult run(const std::string& scenario, const std::string& integrator, std::vector<std::string> overrides) {
  overrides.push_back("simulation.integrator=\"" + integrator + "\"");
  const Scenario s = load_scenario(kScenarios + scenario + ".toml", overrides);
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

void expect_partial_trajectory(const RunResult& r) {
  ASSERT_FALSE(r.samples.empty());
  EXPECT_LE(r.samples.back().t, r.failure_time);
  for (const Sample& row : r.samples)
    ASSERT_TRUE(row.x.p.allFinite() && row.x.v.allFinite() && row.x.R.allFinite() && row.x.w.allFinite());
}

}  // namespace

TEST(Budgets, StepBudgetStopsEveryIntegratorAtExactlyMaxSteps) {
  for (const IntegratorInfo& info : integrator_registry()) {
    SCOPED_TRACE(info.name);
    const RunResult r = run("helix", info.name, {"simulation.max_steps=321"});
    ASSERT_FALSE(r.completed());
    EXPECT_EQ(r.counters.steps, 321);
    EXPECT_NE(r.reason.find("step budget exhausted (max_steps = 321)"), std::string::npos) << r.reason;
    EXPECT_GT(r.failure_time, 0.0);
    EXPECT_LT(r.failure_time, 10.0);
    expect_partial_trajectory(r);
  }
}

TEST(Budgets, StepBudgetThatSufficesCompletes) {
  // 10 s at dt = 0.01: exactly 1000 steps is enough.
  const RunResult r = run("helix", "rk4", {"simulation.dt=0.01", "simulation.max_steps=1000"});
  EXPECT_TRUE(r.completed()) << r.reason;
  EXPECT_EQ(r.counters.steps, 1000);
}

// The wall budget inside a solver's run: methods forced into tiny steps
// (CVODE/ARKODE grinding toward the heading singularity with its margin set
// to 1e-13, where Ωd ~ 1e13 rad/s — the reproducer without the event
// — and a fixed-step method at dt = 1e-8; rkmk45 there stops at once with
// its own "step size underflow", and CVODE BDF or rkmk45 at rtol = atol =
// 1e-15 finish the plain helix in under 0.5 s) end within 10 % of the budget plus
// one step, with the named failure and the trajectory so far.  Bounds, not
// ratios: 0.5 s of budget leaves 50 ms for the scheduler of a shared machine.
TEST(Budgets, WallBudgetHoldsInsideSolverRuns) {
  const double budget = 0.5;
  struct Case {
    std::string scenario, integrator;
    std::vector<std::string> overrides;
  };
  const std::string wall = "simulation.max_wall_seconds=0.5";
  const std::vector<Case> cases{
      {"helix_fast_start", "cvode-bdf", {wall, "controller.heading_margin=1e-13"}},
      {"helix_fast_start", "cvode-adams", {wall, "controller.heading_margin=1e-13"}},
      {"helix_fast_start", "arkode-erk", {wall, "controller.heading_margin=1e-13"}},
      {"helix_fast_start", "arkode-imex", {wall, "controller.heading_margin=1e-13"}},
      {"helix", "rk4", {wall, "simulation.dt=1e-8"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.scenario + " " + c.integrator + " " + c.overrides.back());
    const RunResult r = run(c.scenario, c.integrator, c.overrides);
    ASSERT_FALSE(r.completed()) << "the run should have needed more than the budget";
    EXPECT_NE(r.reason.find("wall-clock budget exhausted (max_wall_seconds = 0.5)"), std::string::npos)
        << r.reason;
    ASSERT_GT(r.counters.steps, 0);
    const double one_step = r.wall_seconds / static_cast<double>(r.counters.steps);
    EXPECT_GE(r.wall_seconds, budget);
    EXPECT_LT(r.wall_seconds, 1.1 * budget + one_step) << r.counters.steps << " steps";
    expect_partial_trajectory(r);
  }
}

namespace {

// A trajectory that chatters: each step of 1e-13 s carries v_z across the
// value at which the helix's raw thrust equals thrust_max, so the
// thrust_max event fires at every step (a chattering switching surface,
// reduced to its essentials; no shipped field chatters).  Linear interpolant.
class ChatteringStepper final : public Stepper {
 public:
  void bind(const FieldContext&, const RunSettings&) override {}
  void restart(double t, const State& x, const Evaluation&) override {
    t1_ = t;
    x1_ = x;
  }
  bool step(double t_limit, std::string&) override {
    t0_ = t1_;
    x0_ = x1_;
    t1_ = std::min(t0_ + 1e-13, t_limit);
    x1_ = x0_;
    x1_.v.z() = (++n_ % 2 == 1) ? -0.1 : 0.1;
    return true;
  }
  double t_begin() const override { return t0_; }
  double t_end() const override { return t1_; }
  const State& x_end() const override { return x1_; }
  void interpolate(double t, State& x) override {
    const double th = (t - t0_) / (t1_ - t0_);
    x = x0_;
    x.v = (1.0 - th) * x0_.v + th * x1_.v;
  }

 private:
  double t0_ = 0.0, t1_ = 0.0;
  State x0_, x1_;
  long n_ = 0;
};

}  // namespace

TEST(Budgets, ChatteringEventsEndTheRunAsZeno) {
  // thrust_max at the raw thrust of the state with v_z = 0 (docs/model.md §4).
  Scenario s = load_scenario(kScenarios + "helix.toml", {"initial.velocity=[0.0,0.0,0.1]"});
  const double g = s.vehicle.gravity, m = s.vehicle.mass, pi = 3.141592653589793;
  // A_z at t = 0: −kx (0 − 0.6) − kv (v_z − 0) + m g + m (−0.6 π²); R = I.
  s.vehicle.saturation.thrust_max = 4.0 * 0.6 + m * g - m * 0.6 * pi * pi;
  const ClosedLoop loop(s);
  RunSettings settings = RunSettings::from(s.simulation);
  ChatteringStepper stepper;
  const RunResult r = integrate(loop, settings, stepper, "chattering");
  ASSERT_FALSE(r.completed());
  EXPECT_NE(r.reason.find("event chattering (Zeno): 'thrust_max'"), std::string::npos) << r.reason;
  EXPECT_EQ(static_cast<int>(r.events.size()), kZenoEvents + 1);
  EXPECT_LT(r.failure_time, 1e-10);
  EXPECT_LT(r.counters.steps, 2 * (kZenoEvents + 2));
  ASSERT_FALSE(r.samples.empty());
}

// The chatter a 1e-9 s window missed: RK4 at a step past its stability
// limit on hummingbird_flip with a 50 ms motor lag (the stiffness study's
// bisection meets this step) slides along a rotor clamp with events 1e-13
// to 2e-8 s apart (docs/hybrid.md, "Chattering").
TEST(Budgets, SlowChatteringAlongARotorClampEndsAsZeno) {
  const Scenario s = load_scenario(kScenarios + "hummingbird_flip.toml",
                                   {"vehicle.rotors.time_constant=0.05", "simulation.integrator=\"rk4\"",
                                    "simulation.dt=0.10625", "simulation.output_step=7"});
  const ClosedLoop loop(s);
  const RunResult r = find_integrator("rk4").make()->run(loop, RunSettings::from(s.simulation));
  ASSERT_FALSE(r.completed());
  EXPECT_NE(r.reason.find("event chattering (Zeno)"), std::string::npos) << r.reason;
  EXPECT_LT(r.events.size(), 200u);
  EXPECT_GT(r.failure_time, 3.0);
  EXPECT_LT(r.failure_time, 3.5);
}

}  // namespace test_budgets
