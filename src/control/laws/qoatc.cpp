// QOATC: quaternion-based attitude tracking (docs/model.md §3.2).  Attitude
// only; owns the sign rule (docs/model.md §10); Lyapunov function V_q, whose
// drop of 4 kq δ at each hysteresis jump the analysis checks.
#include "control/law.hpp"

namespace quadbench {
namespace {

class QuaternionAttitudeTracking final : public ControlLaw {
 public:
  bool has_thrust_command() const override { return true; }
  bool skips_outputs_in_stages() const override { return true; }
  ControlOutput compute(const LawInput& in) const override {
    return control_qoatc(in.params, in.vehicle, in.references.attitude(in.t, in.segment), in.x, in.sign,
                         in.with_outputs);
  }
  // Attitude only: no thrust, so no thrust events.
  ThrustCommand thrust_command(const LawInput&) const override { return ThrustCommand{}; }
  void complete_outputs(const LawInput& in, ControlOutput& out) const override {
    quaternion_law_outputs(/*damps_omega_error=*/true, in.x, out);
  }
};

}  // namespace

ControlLawInfo qoatc_law() {
  ControlLawInfo law;
  law.name = "qoatc";
  law.summary = "quaternion-based attitude tracking with a sign rule (attitude only)";
  law.doc = "docs/model.md §3.2";
  law.model = Model::attitude;
  law.thrust_axis = false;
  law.sign_rule = true;
  law.attitude_reference = AttitudeReferenceUse::always;
  law.keys = {"kq", "sign_mode", "hysteresis", "sign_fix", "gyro_compensation"};
  law.lyapunov = {LyapunovFunction::V_q};
  law.lyapunov_cross_terms = false;
  law.hysteresis_decrease_check = true;
  law.make = [](const Scenario&) { return std::make_shared<const QuaternionAttitudeTracking>(); };
  return law;
}

}  // namespace quadbench
