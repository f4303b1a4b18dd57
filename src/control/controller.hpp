// The controller extension point: a law of your own in place of the four
// built-in ones (docs/model.md §3), run by ClosedLoop on the same plant, references,
// events and integrators (docs/library.md).
#pragma once

#include "control/controllers.hpp"
#include "control/law.hpp"
#include "model/scenario.hpp"
#include "model/state.hpp"
#include "reference/profile.hpp"

#include <memory>

namespace quadbench {

// What a controller sees at one field evaluation.
struct ControllerInput {
  double t = 0.0;
  // The measured state: the plant's, or with [sensor] its attitude rotated
  // by the sample's noise.
  const State& x;
  // The scenario's references at t: xd and its derivatives to the fourth
  // with the heading ψd (position_reference), and the Euler-angle attitude
  // reference as (Rd, qd, Ωd, Ω̇d) (attitude_reference).
  const PositionTarget& position;
  const AttitudeTarget& attitude;
  // The vehicle the controller believes in ([controller.nominal] or the
  // plant's values) and the scenario's gains (free for a law to read).
  const Vehicle& vehicle;
  const ControllerParams& params;
  // The event mode's thrust: follows_command false inside the thrust
  // cut-off or at a thrust limit, where `value` is what the plant gets
  // (a law whose feed-forward differentiates the thrust needs it).
  const ThrustMode& applied;
};

// A control law: (t, measured state, references) → raw thrust and torque.
//
// Fill `thrust` (N, along R e3), `torque` (N·m, body frame) and `desired`
// (the attitude the law tracks, Rd and its quaternion: the trajectory's qd
// columns).  ClosedLoop then writes the bookkeeping from them — ex = p − xd,
// ev = v − ẋd and qe = qd* ⊗ q — so trajectory.csv, the summaries' final
// errors and the sweeps' metrics work unchanged.  The cut-off and input
// saturation are applied afterwards by the closed loop (located events, as
// for the built-in laws).
//
// compute() is called at every field evaluation (the hot path: allocate
// nothing), is const, and must be a pure, smooth function of its input
// between events: integrators assume it, and sweeps call one controller
// from several threads at once.  The built-in laws' own state events (GTC's
// thrust-axis and heading singularities, QOATC's sign rule) do not apply to
// a custom law.  To select it from a scenario file by controller.type,
// register it (control/registry.hpp) with a factory that returns
// law_from_controller(…) (examples/custom_controller).
class Controller {
 public:
  virtual ~Controller() = default;
  virtual ControlOutput compute(const ControllerInput& in) const = 0;
};

// `controller` as a ControlLaw: compute() hands it the references at t and
// writes the bookkeeping above from its output; every evaluation is whole,
// and its thrust comes from the whole law.
std::shared_ptr<const ControlLaw> law_from_controller(std::shared_ptr<const Controller> controller);
// The entry of a Controller given in code in place of the scenario's law
// (ClosedLoop's second constructor): named after the scenario's
// controller.type, on its model, owning no events, keys or Lyapunov
// functions.
ControlLawInfo controller_law_info(const Scenario& scenario);

}  // namespace quadbench
