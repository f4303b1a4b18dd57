// A controller of one's own, run by quadbench on a shipped scenario under
// two integrators of its registry.
//
// The law: a PD position loop whose horizontal acceleration command is
// saturated smoothly (a_max·tanh(|a|/a_max), so the field stays smooth and
// the integrators keep their order), the desired attitude built from the
// thrust direction and the heading as in Lee, Leok & McClamroch (CDC 2010,
// Eqs. 11-12: b3d = A/|A|, b2d ∥ b3d × b1c), and a geometric attitude PD
// without feed-forward (Ωd = 0): M = −kR eR − kΩ Ω + Ω × JΩ with
// eR = ½ (RdᵀR − RᵀRd)^∨.  A researcher's first variant of GTC: what the
// tilt limit and the missing feed-forward cost on the helix.
//
//   custom_controller SCENARIO.toml [A_MAX]
//
// The law is registered as controller.type = "saturated_pd" (with the keys
// and Lyapunov functions it declares, and a key of its own,
// controller.max_horizontal_accel), so a scenario file can select it by
// name (helix_saturated_pd.toml beside this file); a_max is then that key's
// value.  A scenario of another controller type is flown by this law in
// place of its own (ClosedLoop's second constructor, a_max from A_MAX,
// default 3), with the same result for the same gains.
//
// prints, for rk4 (the scenario's dt) and rkmk45 (its rtol/atol), the
// maximum and final position error |p − xd| and the maximum angle between
// R and the law's Rd over the output grid, then how closely the two
// integrators agree.
#include "analysis/metrics.hpp"
#include "control/controller.hpp"
#include "control/registry.hpp"
#include "lie/so3.hpp"
#include "methods/registry.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace {

using quadbench::Mat3;
using quadbench::Vec3;

class SaturatedGeometricPD final : public quadbench::Controller {
 public:
  explicit SaturatedGeometricPD(double max_horizontal_accel) : a_max_(max_horizontal_accel) {}

  quadbench::ControlOutput compute(const quadbench::ControllerInput& in) const override {
    const quadbench::State& x = in.x;
    const quadbench::ControllerParams& k = in.params;
    const double m = in.vehicle.mass;
    const Vec3 e3 = Vec3::UnitZ();
    // PD on position with the reference acceleration as feed-forward.
    Vec3 a = -k.kx.cwiseProduct(x.p - in.position.x[0]) - k.kv.cwiseProduct(x.v - in.position.x[1]) +
             in.position.x[2];
    // Smooth saturation of the horizontal part (the tilt the law may ask for).
    const double horizontal = std::hypot(a.x(), a.y());
    if (horizontal > 0.0) {
      const double scale = a_max_ * std::tanh(horizontal / a_max_) / horizontal;
      a.x() *= scale;
      a.y() *= scale;
    }
    const Vec3 A = m * (a + in.vehicle.gravity * e3);
    quadbench::ControlOutput out;
    // Rd = [b2d × b3d, b2d, b3d] from the thrust direction and the heading.
    const Vec3 b3 = A.normalized();
    const double psi = in.position.heading.d[0];
    const Vec3 b1c(std::cos(psi), std::sin(psi), 0.0);
    const Vec3 b2 = b3.cross(b1c).normalized();
    Mat3 Rd;
    Rd.col(0) = b2.cross(b3);
    Rd.col(1) = b2;
    Rd.col(2) = b3;
    out.desired.R = Rd;
    out.desired.q = quadbench::lie::quat_from_matrix(Rd);
    // Thrust along the body axis, attitude PD (no Ωd feed-forward).
    out.thrust = A.dot(x.R.col(2));
    const Mat3 E = Rd.transpose() * x.R - x.R.transpose() * Rd;
    const Vec3 eR = 0.5 * quadbench::lie::vee(E);
    const Mat3& J = in.vehicle.inertia;
    out.torque = -k.kR * eR - k.kOmega * x.w + x.w.cross(J * x.w);
    out.eR = eR;
    out.eOmega = x.w;
    return out;
  }

 private:
  double a_max_;  // m/s²
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s SCENARIO.toml [MAX_HORIZONTAL_ACCEL]\n", argv[0]);
    return 2;
  }
  try {
    const double a_max = argc == 3 ? std::stod(argv[2]) : 3.0;
    const auto law = std::make_shared<const SaturatedGeometricPD>(a_max);
    // What the law declares (control/law.hpp): the full vehicle, the keys
    // it reads, the Lyapunov functions on its position errors.  It owns no
    // state events: the cut-off and saturation still apply by mode.
    quadbench::ControlLawInfo info;
    info.name = "saturated_pd";
    info.summary = "PD position loop with a smoothly saturated tilt, geometric attitude PD";
    info.doc = "examples/custom_controller/main.cpp";
    info.model = quadbench::Model::full;
    info.keys = {"kx", "kv", "kR", "reference.position.heading"};
    // A key no built-in law has, checked by the loader like any other
    // (file, line and key on a bad value, exit 2).
    quadbench::schema::Value default_accel;
    default_accel.number = 3.0;
    info.own_keys = {{.name = "controller.max_horizontal_accel",
                      .type = quadbench::schema::Type::number,
                      .range = {.min = {.value = 0.0, .open = true}},
                      .unit = "m/s²",
                      .doc = "the horizontal acceleration the law's tanh saturates to",
                      .owned_default = default_accel}};
    info.lyapunov = {quadbench::LyapunovFunction::V1, quadbench::LyapunovFunction::V2};
    info.make = [](const quadbench::Scenario& s) {
      return quadbench::law_from_controller(std::make_shared<const SaturatedGeometricPD>(
          s.controller.law_value("max_horizontal_accel").number));
    };
    quadbench::register_controller(std::move(info));

    const quadbench::Scenario scenario = quadbench::load_scenario(argv[1]);
    const double shown_accel = scenario.controller.type == "saturated_pd"
                                   ? scenario.controller.law_value("max_horizontal_accel").number
                                   : a_max;
    const quadbench::ClosedLoop loop = scenario.controller.type == "saturated_pd"
                                           ? quadbench::ClosedLoop(scenario)
                                           : quadbench::ClosedLoop(scenario, law);
    std::printf("%s with a saturated geometric PD (a_max = %g m/s^2)\n", scenario.name.c_str(), shown_accel);
    // The errors with 17 significant digits (round-trip exact), so that
    // examples/python/custom_controller.py's can be compared with them.
    std::printf("%-8s %-10s %8s %12s %23s %23s %23s\n", "method", "status", "steps", "field_evals",
                "max_pos_err_m", "final_pos_err_m", "max_att_err_deg");
    int status = 0;
    std::vector<quadbench::RunResult> runs;
    for (const char* name : {"rk4", "rkmk45"}) {
      const quadbench::IntegratorInfo& info = quadbench::find_integrator(name);
      runs.push_back(info.make()->run(loop, quadbench::RunSettings::from(scenario.simulation)));
      const quadbench::RunResult& r = runs.back();
      // Errors of each output row: |p − xd| against the scenario's
      // reference, the angle between R and the law's own Rd.
      double pos = 0.0, att = 0.0;
      for (const quadbench::Sample& s : r.samples) {
        pos = std::max(pos, quadbench::position_error(s));
        att = std::max(att, quadbench::attitude_error(s));
      }
      const double final_pos = r.samples.empty() ? std::nan("") : quadbench::position_error(r.samples.back());
      std::printf("%-8s %-10s %8ld %12ld %23.16e %23.16e %23.16e\n", name, quadbench::status_name(r.status),
                  r.counters.steps, r.counters.field_evals_total, pos, final_pos, att * 180.0 / std::numbers::pi);
      if (!r.completed()) {
        std::fprintf(stderr, "%s: %s\n", name, r.reason.c_str());
        status = 3;
      }
    }
    // Both solved the same field: on the common output grid their
    // positions differ by the integrators' errors only.
    double diff = 0.0;
    std::size_t rows = 0;
    for (std::size_t i = 0, j = 0; i < runs[0].samples.size() && j < runs[1].samples.size();) {
      const quadbench::Sample& a = runs[0].samples[i];
      const quadbench::Sample& b = runs[1].samples[j];
      if (a.t < b.t) {
        ++i;
      } else if (b.t < a.t) {
        ++j;
      } else {
        diff = std::max(diff, (a.x.p - b.x.p).norm());
        ++rows, ++i, ++j;
      }
    }
    std::printf("agreement: max |p(rk4) - p(rkmk45)| = %.3e m over %zu rows\n", diff, rows);
    return status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
