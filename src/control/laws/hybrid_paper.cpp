// The paper's hybrid controller as printed (docs/model.md §3.3, Algorithm 4):
// the z row of Eq. 42 for the thrust and Eq. 43's quaternion law, damping Ω
// itself, toward the Euler-angle attitude reference.  Full vehicle; owns the
// sign rule; Lyapunov functions V1, V2 (x and y show the drift: only z is fed
// back) and V_q.
#include "control/law.hpp"

namespace quadbench {
namespace {

class PaperHybrid final : public ControlLaw {
 public:
  bool has_thrust_command() const override { return true; }
  bool skips_outputs_in_stages() const override { return true; }
  ControlOutput compute(const LawInput& in) const override {
    // Eq. 43 damps Ω itself, so Rd feeds only eR and eΩ (output columns).
    return control_hybrid_paper(in.params, in.vehicle, in.references.position(in.t, in.segment),
                                in.references.attitude(in.t, in.segment, /*need_matrix=*/in.with_outputs), in.x,
                                in.sign, in.with_outputs);
  }
  ThrustCommand thrust_command(const LawInput& in) const override {
    // Eq. 42's z row (docs/model.md §3.3), as control_hybrid_paper forms it.
    const PositionTarget ref = in.references.position(in.t, in.segment);
    const ControllerParams& k = in.params;
    ThrustCommand c;
    c.thrust = in.vehicle.mass * (ref.x[2].z() + in.vehicle.gravity * in.x.R(2, 2)) -
               k.kx.z() * (in.x.p - ref.x[0]).z() - k.kv.z() * (in.x.v - ref.x[1]).z();
    return c;
  }
  void complete_outputs(const LawInput& in, ControlOutput& out) const override {
    // The stage evaluation skipped Rd (need_matrix): it comes from the
    // reference's sines and cosines, not from anything kept.
    out.desired.R = in.references.attitude(in.t, in.segment).R;
    quaternion_law_outputs(/*damps_omega_error=*/false, in.x, out);
  }
};

}  // namespace

ControlLawInfo hybrid_paper_law() {
  using F = LyapunovFunction;
  ControlLawInfo law;
  law.name = "hybrid_paper";
  law.summary = "the paper's hybrid controller as printed (Algorithm 4: Eq. 42 z row, Eq. 43)";
  law.doc = "docs/model.md §3.3";
  law.model = Model::full;
  law.thrust_axis = false;
  law.sign_rule = true;
  law.attitude_reference = AttitudeReferenceUse::always;
  law.keys = {"kx", "kv", "kq", "sign_mode", "hysteresis", "sign_fix"};
  law.lyapunov = {F::V1, F::V2, F::V_q};
  law.lyapunov_cross_terms = false;
  law.hysteresis_decrease_check = false;
  law.make = [](const Scenario&) { return std::make_shared<const PaperHybrid>(); };
  return law;
}

}  // namespace quadbench
