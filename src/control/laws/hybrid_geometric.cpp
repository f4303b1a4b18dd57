// The project's geometric hybrid (docs/model.md §3.4): thrust and Rd from
// GTC's position loop, torque from QOATC's quaternion law toward qd =
// quat(Rd).  Full vehicle; owns both the thrust-axis events and the sign
// rule; Lyapunov functions V1, V2 and V_q toward quat(Rd) — not W_gtc, whose
// decrease rests on GTC's torque (J ėΩ = −kR eR − kΩ eΩ), which this law
// does not apply.
#include "control/law.hpp"

namespace quadbench {
namespace {

class GeometricHybrid final : public ControlLaw {
 public:
  // controller.omega_feedforward (its row below), read once.
  explicit GeometricHybrid(bool omega_feedforward) : omega_feedforward_(omega_feedforward) {}
  bool has_thrust_command() const override { return true; }
  bool skips_outputs_in_stages() const override { return true; }
  ControlOutput compute(const LawInput& in) const override {
    AttitudeTarget buffer;
    return control_hybrid_geometric(in.params, omega_feedforward_, in.vehicle,
                                    in.references.position(in.t, in.segment), in.x, in.applied,
                                    override_attitude(in, buffer), in.sign, in.with_outputs);
  }
  ThrustCommand thrust_command(const LawInput& in) const override {
    return geometric_thrust_command(in);
  }
  Eigen::Quaterniond sign_rule_target(const LawInput& in, long* field_evals) const override {
    if (in.attitude_override) return in.references.attitude(in.t, in.segment).q;
    // qd = quat(Rd) from GTC's position loop (without the derivatives, which
    // do not change Rd): most of a field evaluation, counted as one.
    if (field_evals) ++*field_evals;
    return geometric_attitude(in.params, in.vehicle, in.references.position(in.t, in.segment), in.x, in.applied,
                              /*exact=*/false)
        .desired.q;
  }
  void complete_outputs(const LawInput& in, ControlOutput& out) const override {
    quaternion_law_outputs(/*damps_omega_error=*/omega_feedforward_, in.x, out);
  }

 private:
  bool omega_feedforward_;
};

}  // namespace

ControlLawInfo hybrid_geometric_law() {
  using F = LyapunovFunction;
  ControlLawInfo law;
  law.name = "hybrid_geometric";
  law.summary = "GTC's thrust and desired attitude with QOATC's torque toward it (underactuated-consistent)";
  law.doc = "docs/model.md §3.4";
  law.model = Model::full;
  law.thrust_axis = true;
  law.sign_rule = true;
  law.attitude_reference = AttitudeReferenceUse::with_override;
  law.keys = {"kx", "kv", "kq", "sign_mode", "hysteresis", "sign_fix", "gyro_compensation", "attitude_override", "heading_singularity", "heading_margin",
      "heading_release_margin", "heading_return_seconds", "reference.position.heading"};
  law.lyapunov = {F::V1, F::V2, F::V_q};
  law.lyapunov_cross_terms = false;
  law.hysteresis_decrease_check = false;
  // The key only this law reads (control/law.hpp: own_keys).
  law.own_keys = {
      {.name = "controller.omega_feedforward", .type = schema::Type::boolean, .need = schema::Need::required,
       .doc = "use `Ωd` in the damping term (docs/model.md §3.4)"},
  };
  law.make = [](const Scenario& s) {
    return std::make_shared<const GeometricHybrid>(s.controller.law_value("omega_feedforward").boolean);
  };
  return law;
}

}  // namespace quadbench
