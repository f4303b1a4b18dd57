// The thrust events read the law's thrust command (ControlLaw::
// thrust_command, without the attitude law); the field reads the whole
// law.  Both must give the same event-function values bit for bit, or an
// event is located where the field's own switch is not — including when
// the controller's model of the vehicle ([controller.nominal]) is not the
// plant.
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace quadbench::test_thrust_command {
namespace {

using testing::shipped_scenario;

void expect_event_functions_agree(const Scenario& s) {
  const ClosedLoop loop(s);
  ASSERT_FALSE(loop.events_need_field());
  ASSERT_GT(loop.num_state_events(), 0);
  RunSettings settings = RunSettings::from(s.simulation);
  settings.t_final = std::min(settings.t_final, 3.0);
  const RunResult r = find_integrator("rk4").make()->run(loop, settings);
  ASSERT_FALSE(r.samples.empty());
  std::vector<double> from_state(static_cast<std::size_t>(loop.num_state_events()));
  std::vector<double> from_field(from_state.size());
  for (std::size_t i = 0; i < r.samples.size(); i += 7) {
    const Sample& smp = r.samples[i];
    long evals = 0;
    loop.state_event_functions(smp.t, smp.x, smp.mode, from_state.data(), &evals);
    loop.state_event_functions(smp.t, loop.evaluate(smp.t, smp.x, smp.mode), smp.mode, from_field.data());
    for (std::size_t k = 0; k < from_state.size(); ++k)
      ASSERT_EQ(from_state[k], from_field[k]) << s.name << " t = " << smp.t << ": " << loop.state_events()[k].name;
  }
}

TEST(ClosedLoop, ThrustCommandMatchesTheField) {
  const std::vector<std::string> limit = {"simulation.integrator=\"rk4\"", "simulation.dt=0.005",
                                          "vehicle.saturation.thrust_max=40.0"};
  for (const char* name : {"helix", "hybrid_flip", "hybrid_flip_geometric_tuned"}) {
    expect_event_functions_agree(shipped_scenario(name, limit));
    // The controller believes in another vehicle (docs/model.md §14 (c)).
    const std::vector<std::string> nominal = {limit[0], limit[1], limit[2],
                                              "controller.nominal={mass=0.6,inertia=[0.6e-2,0.6e-2,1.1e-2]}"};
    expect_event_functions_agree(shipped_scenario(name, nominal));
  }
}

}  // namespace
}  // namespace quadbench::test_thrust_command
