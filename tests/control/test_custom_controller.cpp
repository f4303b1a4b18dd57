// The controller extension point (control/controller.hpp, issue 10 item
// 6): a law handed to ClosedLoop replaces the scenario's, sees the right
// inputs, keeps the field's bookkeeping and its events' costs honest.
#include "analysis/metrics.hpp"
#include "control/controller.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>

namespace quadbench::test_custom_controller {
namespace {

using testing::shipped_scenario;

// GTC itself, called through the interface: every input it needs must be
// the one ClosedLoop hands the built-in law.
class GtcThroughTheInterface final : public Controller {
 public:
  ControlOutput compute(const ControllerInput& in) const override {
    calls.fetch_add(1, std::memory_order_relaxed);
    return control_gtc(in.params, in.vehicle, in.position, in.x, in.applied, nullptr);
  }
  mutable std::atomic<long> calls{0};
};

TEST(CustomController, GtcThroughTheInterfaceGivesTheBuiltInTrajectoryBitForBit) {
  const Scenario s = shipped_scenario("helix", {"simulation.integrator=\"rk4\"", "simulation.dt=0.01"});
  const ClosedLoop builtin(s);
  auto law = std::make_shared<GtcThroughTheInterface>();
  const ClosedLoop custom(s, law);
  ASSERT_EQ(custom.custom_controller(), law.get());
  const RunSettings settings = RunSettings::from(s.simulation);
  const RunResult a = find_integrator("rk4").make()->run(builtin, settings);
  const RunResult b = find_integrator("rk4").make()->run(custom, settings);
  ASSERT_TRUE(a.completed() && b.completed()) << a.reason << b.reason;
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const Sample& x = a.samples[i];
    const Sample& y = b.samples[i];
    ASSERT_EQ(x.t, y.t);
    ASSERT_EQ(x.x.p, y.x.p) << "row " << i;
    ASSERT_EQ(x.x.v, y.x.v) << "row " << i;
    ASSERT_EQ(x.x.R, y.x.R) << "row " << i;
    ASSERT_EQ(x.x.w, y.x.w) << "row " << i;
    ASSERT_EQ(x.thrust, y.thrust) << "row " << i;
    // The bookkeeping ClosedLoop fills for a custom law: the same xd, and
    // the same attitude error up to the quaternion's sign.
    ASSERT_EQ(x.xd, y.xd) << "row " << i;
    EXPECT_NEAR(attitude_error(x), attitude_error(y), 1e-12) << "row " << i;
  }
  // Same work (GTC's thrust-axis event reads no field), and the law ran for
  // every counted evaluation and the output columns.
  EXPECT_EQ(a.counters.rhs_evals, b.counters.rhs_evals);
  EXPECT_EQ(a.counters.field_evals_total, b.counters.field_evals_total);
  EXPECT_GE(law->calls.load(), b.counters.field_evals_total);
  // The built-in law's own events are not the custom law's.
  for (const StateEventInfo& e : custom.state_events()) EXPECT_NE(e.kind, StateEventInfo::Kind::thrust_singular);
}

// A constant command: hover thrust plus a ramp, no torque.
class ThrustRamp final : public Controller {
 public:
  ControlOutput compute(const ControllerInput& in) const override {
    ControlOutput out;
    out.thrust = in.vehicle.mass * in.vehicle.gravity * (1.0 + in.t);
    return out;
  }
};

TEST(CustomController, ThrustLimitIsALocatedEventPaidAsFieldEvaluations) {
  // helix with a thrust limit of 1.5 m g: the ramp crosses it at t = 0.5 s.
  const Scenario s = shipped_scenario("helix", {"simulation.integrator=\"rk4\"", "simulation.dt=0.01",
                                       "simulation.t_final=1.0", "vehicle.saturation.thrust_max=7.3575"});
  const ClosedLoop loop(s, std::make_shared<ThrustRamp>());
  const RunResult r = find_integrator("rk4").make()->run(loop, RunSettings::from(s.simulation));
  ASSERT_TRUE(r.completed()) << r.reason;
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].name, "thrust_max");
  EXPECT_NEAR(r.events[0].t, 0.5, 1e-10);
  // Finding it read the custom law's thrust: whole evaluations, counted.
  EXPECT_GT(r.counters.event_field_evals, 0);
  EXPECT_EQ(r.counters.field_evals_total,
            r.counters.rhs_evals + r.counters.event_field_evals + r.counters.dense_output_evals);
  // After the event the plant gets the limit, not the command.
  EXPECT_EQ(r.samples.back().thrust, 7.3575);
}

}  // namespace
}  // namespace quadbench::test_custom_controller
