// GTC: Lee, Leok & McClamroch's geometric tracking control on SE(3)
// (docs/model.md §3.1).  Full vehicle; owns the thrust-axis events (Rd is
// built from the desired force and the heading ψd); Lyapunov functions V1,
// V2 and Lee's V_gtc, W_gtc with the cross terms of their Proposition 2.
#include "control/law.hpp"

namespace quadbench {
namespace {

class GeometricTracking final : public ControlLaw {
 public:
  bool has_thrust_command() const override { return true; }
  bool skips_outputs_in_stages() const override { return true; }
  ControlOutput compute(const LawInput& in) const override {
    AttitudeTarget buffer;
    return control_gtc(in.params, in.vehicle, in.references.position(in.t, in.segment), in.x, in.applied,
                       override_attitude(in, buffer), in.with_outputs);
  }
  ThrustCommand thrust_command(const LawInput& in) const override {
    return geometric_thrust_command(in);
  }
  void complete_outputs(const LawInput& in, ControlOutput& out) const override {
    // qd = quat(Rd) where Rd is the position loop's, and qe.
    gtc_output_quaternions(/*rd_from_position_loop=*/!in.attitude_override, in.x, out);
  }
};

}  // namespace

ControlLawInfo gtc_law() {
  using F = LyapunovFunction;
  ControlLawInfo law;
  law.name = "gtc";
  law.summary = "geometric tracking control on SE(3) (Lee, Leok & McClamroch 2010)";
  law.doc = "docs/model.md §3.1";
  law.model = Model::full;
  law.thrust_axis = true;
  law.sign_rule = false;
  law.attitude_reference = AttitudeReferenceUse::with_override;
  law.keys = {"kx", "kv", "kR", "feedforward", "attitude_override", "heading_singularity",
      "heading_margin", "heading_release_margin", "heading_return_seconds", "reference.position.heading"};
  law.lyapunov = {F::V1, F::V2, F::V_gtc, F::W_gtc};
  law.lyapunov_cross_terms = true;
  law.hysteresis_decrease_check = false;
  law.make = [](const Scenario&) { return std::make_shared<const GeometricTracking>(); };
  return law;
}

}  // namespace quadbench
