// A control law as the closed loop sees it: what it computes at one field
// evaluation, and what it declares about itself — the model it controls,
// the event families it owns, the scenario keys it reads and the Lyapunov
// functions that apply to it (docs/extending.md "A control law").
//
// Every law, built in (control/laws/*.cpp) or written outside src/, is one
// ControlLawInfo in the registry (control/registry.hpp).  ClosedLoop, the
// driver, the loader and the Lyapunov analysis ask that entry and its
// ControlLaw; none of them switches on a law's name.
#pragma once

#include "control/controllers.hpp"
#include "model/scenario.hpp"
#include "model/state.hpp"
#include "reference/profile.hpp"

#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace quadbench {

// The Lyapunov functions of docs/model.md §8 (analysis/lyapunov.hpp computes
// them); a law lists those that apply to it.
enum class LyapunovFunction { V1 = 0, V2, V_gtc, W_gtc, V_q };
inline constexpr int kNumLyapunovFunctions = 5;

// The references a law may read at one evaluation.  ClosedLoop supplies
// them from its compiled profiles, on demand: most laws read only some.
class ReferenceSource {
 public:
  // xd and its derivatives to the fourth, with the heading ψd.
  virtual PositionTarget position(double t, int segment) const = 0;
  // The Euler-angle attitude reference (Rd, qd, Ωd, Ω̇d); without
  // `need_matrix` Rd may be left unset (qd and the rates are always set).
  virtual AttitudeTarget attitude(double t, int segment, bool need_matrix = true) const = 0;

 protected:
  ~ReferenceSource() = default;
};

// Everything a law sees at one evaluation.
struct LawInput {
  double t = 0.0;
  int segment = 0;  // the event mode's segment (breakpoints passed)
  // The measured state: the plant's, or with [sensor] its rotated attitude.
  const State& x;
  // The event mode's thrust and heading state (controllers.hpp ThrustMode).
  const ThrustMode& applied;
  // The sign rule's memory and lift (docs/model.md §10).
  const QuaternionSign& sign;
  // Inside controller.attitude_override's window: the attitude reference
  // replaces the attitude the law would build.
  bool attitude_override = false;
  // False for a stage evaluation: the law may skip what only output
  // columns read (complete_outputs fills it in later).
  bool with_outputs = true;
  const ReferenceSource& references;
  // The vehicle the law believes in ([controller.nominal] or the plant's).
  const Vehicle& vehicle;
  const ControllerParams& params;
};

// The raw thrust without the attitude law: what the thrust events read.
struct ThrustCommand {
  double thrust = 0.0;
  double force_norm = 0.0;      // |A| of the geometric laws' desired force (0 elsewhere)
  double heading_margin = 1.0;  // |b3d × b1c| (the heading events)
  Vec3 b3 = Vec3::UnitZ(), b1c = Vec3::UnitX();  // b3d and b1c behind it
};

// Inside the attitude-override window: the attitude reference, written to
// `buffer`; otherwise null (the law builds its own attitude).  What the
// geometric laws hand control_gtc / control_hybrid_geometric.
inline const AttitudeTarget* override_attitude(const LawInput& in, AttitudeTarget& buffer) {
  if (!in.attitude_override) return nullptr;
  buffer = in.references.attitude(in.t, in.segment);
  return &buffer;
}

// The thrust command of the laws built on GTC's position loop (gtc,
// hybrid_geometric): A, f = A·Re3, b3d, b1c and the heading margin.
ThrustCommand geometric_thrust_command(const LawInput& in);

// One law at one scenario's parameters: a const object called from every
// integrator and from several sweep threads at once.  compute() is the hot
// path (allocate nothing) and, between events, a pure smooth function of
// its input.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;

  // Raw thrust and torque (before the cut-off and saturation, which the
  // closed loop applies by mode), the errors and the attitude it tracks.
  virtual ControlOutput compute(const LawInput& in) const = 0;

  // Whether thrust_command() exists.  Without it only the whole law knows
  // its thrust: the closed loop calls compute() where the thrust events
  // need it, counting a field evaluation.  A law that owns the thrust-axis
  // events must have it.
  virtual bool has_thrust_command() const { return false; }
  // The thrust (and for the geometric laws |A|, b3d, b1c and the heading
  // margin) without the attitude law, equal to compute()'s bit for bit.
  virtual ThrustCommand thrust_command(const LawInput&) const { return {}; }

  // Whether compute(with_outputs = false) leaves output-only members at
  // their defaults (then complete_outputs fills them in).  False: every
  // evaluation is whole.
  virtual bool skips_outputs_in_stages() const { return false; }

  // The attitude target qd the sign rule measures qe = qd* ⊗ q against
  // (laws that own the sign rule).  The default is the attitude reference;
  // a law whose qd comes from its position loop counts that evaluation in
  // `field_evals` (when given).
  virtual Eigen::Quaterniond sign_rule_target(const LawInput& in, long* field_evals) const {
    (void)field_evals;
    return in.references.attitude(in.t, in.segment).q;
  }

  // Fills in what compute(with_outputs = false) left at its defaults, so
  // that `out` is then the with_outputs = true result bit for bit
  // (Simulation.CompletedStageEvaluationIsTheWholeOne).
  virtual void complete_outputs(const LawInput& in, ControlOutput& out) const {
    (void)in;
    (void)out;
  }
};

// How a law uses the Euler-angle attitude reference [reference.attitude].
enum class AttitudeReferenceUse {
  never,          // refused
  always,         // required (the law tracks it)
  with_override,  // required exactly when controller.attitude_override is set
};

// A law's entry in the registry: its name, its facts and its factory.
struct ControlLawInfo {
  std::string name;     // the value of controller.type
  std::string summary;  // one line for `quadbench list` and SCHEMA.md
  std::string doc;      // where it is specified, e.g. "docs/model.md §3.1"
  Model model = Model::full;  // the plant it controls (scenario.model)

  // The event families it owns (docs/model.md §4).  thrust_axis: GTC's
  // construction of Rd from the desired force — the thrust-axis fallback
  // (thrust_singular) and the heading singularity (heading_singular, and
  // under "hold" heading_release and heading_returned), with their mode
  // updates; it reads reference.position.heading.  sign_rule: QOATC's sign
  // rule (docs/model.md §10) — the lift chart (lift_chart) for the lifting
  // rules and, with sign_mode = "hysteresis", the jump (hysteresis_jump).
  bool thrust_axis = false;
  bool sign_rule = false;
  AttitudeReferenceUse attitude_reference = AttitudeReferenceUse::never;

  // The law-specific keys it reads: controller.* keys by their last name
  // part ("kx"), others by their whole name ("reference.position.heading",
  // ψd for b1c), besides those every law has (controller.type, nominal,
  // c1, c2).  The loader refuses the others as "not applicable".  Each is a
  // row of the schema table (scenario/schema.cpp) or of own_keys; the
  // registry adds own_keys' names here.
  std::vector<std::string> keys;
  // The keys no other law reads, declared in the law's own file: generic
  // controller.* rows (number, integer, boolean, string, choice, vec3) with
  // no `store`.  The loader checks them like any row and keeps their values
  // in ControllerParams::law_values; make() reads them there, once
  // (ControllerParams::law_value), not per evaluation.  SCHEMA.md lists a
  // built-in law's own keys with the controller table's rows.
  std::vector<schema::Key> own_keys;

  // The Lyapunov functions that apply (docs/model.md §8), in lyapunov.csv's
  // column order.  lyapunov_cross_terms: V_gtc's c1, c2 are chosen by Lee's
  // Proposition 2 (controller.c1/c2 otherwise draw a note).
  // hysteresis_decrease_check: V_q falls by 4 kq δ at each jump, checked
  // (the attitude-only law, where V_q is the whole function).
  std::vector<LyapunovFunction> lyapunov;
  bool lyapunov_cross_terms = false;
  bool hysteresis_decrease_check = false;

  // Set by the registry for the laws of src/control/laws/ (SCHEMA.md
  // documents those); false for a register_controller() law.
  bool built_in = false;

  // Builds the law for a validated scenario.
  std::function<std::shared_ptr<const ControlLaw>(const Scenario&)> make;

  bool reads(std::string_view key) const {
    for (const std::string& k : keys)
      if (k == key) return true;
    return false;
  }
};

}  // namespace quadbench
