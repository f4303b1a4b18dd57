#include "control/law.hpp"

#include "control/controller.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace quadbench {

ThrustCommand geometric_thrust_command(const LawInput& in) {
  // f = A·Re3 with A = −Kx ex − Kv ev + m g e3 + m ẍd (docs/model.md §3.1),
  // without the attitude law (which the thrust does not depend on).  Must
  // equal ControlOutput's thrust, force_norm and heading_margin (test:
  // ClosedLoop.ThrustCommandMatchesTheField).
  const PositionTarget ref = in.references.position(in.t, in.segment);
  const ControllerParams& k = in.params;
  const State& x = in.x;
  const Vec3 ex = x.p - ref.x[0];
  const Vec3 ev = x.v - ref.x[1];
  const Vec3 A = -k.kx.cwiseProduct(ex) - k.kv.cwiseProduct(ev) + in.vehicle.mass * in.vehicle.gravity * Vec3::UnitZ() +
                 in.vehicle.mass * ref.x[2];
  ThrustCommand c;
  c.thrust = A.dot(x.R.col(2));
  c.force_norm = A.norm();
  // b3d and b1c exactly as the controller forms them (controllers.hpp), so
  // that the margin equals ControlOutput::heading_margin bit for bit.
  c.b3 = desired_thrust_axis(A, c.force_norm, x.R.col(2),
                             in.applied.direction_fallback || c.force_norm < kThrustSingularNewtons);
  c.b1c = heading_axis(ref.heading.d[0]);
  c.heading_margin = heading_margin(c.b3, c.b1c);
  // |A| overflowed: no b3d, no margin (as in the controller's position loop).
  if (!std::isfinite(c.force_norm)) c.heading_margin = std::numeric_limits<double>::quiet_NaN();
  return c;
}

namespace {

class ControllerLaw final : public ControlLaw {
 public:
  explicit ControllerLaw(std::shared_ptr<const Controller> controller) : controller_(std::move(controller)) {}
  ControlOutput compute(const LawInput& in) const override {
    const PositionTarget position = in.references.position(in.t, in.segment);
    const AttitudeTarget attitude = in.references.attitude(in.t, in.segment);
    ControlOutput out = controller_->compute({in.t, in.x, position, attitude, in.vehicle, in.params, in.applied});
    // The errors the outputs and metrics read, from the scenario's
    // reference and the law's Rd (control/controller.hpp).
    out.ex = in.x.p - position.x[0];
    out.ev = in.x.v - position.x[1];
    out.qe = raw_error_quaternion(out.desired.q, in.x.R);
    out.qe_sign = 1.0;
    return out;
  }

 private:
  std::shared_ptr<const Controller> controller_;
};

}  // namespace

std::shared_ptr<const ControlLaw> law_from_controller(std::shared_ptr<const Controller> controller) {
  if (!controller) throw std::invalid_argument("law_from_controller: no controller");
  return std::make_shared<const ControllerLaw>(std::move(controller));
}

ControlLawInfo controller_law_info(const Scenario& scenario) {
  ControlLawInfo law;
  law.name = scenario.controller.type;
  law.summary = "a Controller given in code (control/controller.hpp)";
  law.doc = "docs/library.md";
  law.model = scenario.model;
  return law;
}

}  // namespace quadbench
