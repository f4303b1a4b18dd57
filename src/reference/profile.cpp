#include "reference/profile.hpp"

#include "lie/so3.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadbench {

Schedule::Schedule(std::vector<double> times) : times_(std::move(times)) {
  std::sort(times_.begin(), times_.end());
  times_.erase(std::unique(times_.begin(), times_.end()), times_.end());
}

int Schedule::index_of(double t) const {
  const auto it = std::lower_bound(times_.begin(), times_.end(), t);
  if (it == times_.end() || *it != t) throw std::logic_error("Schedule::index_of: not a breakpoint");
  return static_cast<int>(it - times_.begin());
}

int Schedule::naive_segment(double t) const {
  return static_cast<int>(std::lower_bound(times_.begin(), times_.end(), t) - times_.begin());
}

namespace {

// sin a and cos a.  Attitude references mostly leave some angles at 0;
// those skip the libm call, with the same result: sin(±0) = ±0, cos(±0) = 1.
void sin_cos(double a, double& s, double& c) {
  if (a == 0.0) {
    s = a;
    c = 1.0;
  } else {
    s = std::sin(a);
    c = std::cos(a);
  }
}

// Eigen's AngleAxis(angle, axis).toRotationMatrix() with sin and cos of the
// angle given, the same operations in the same order.
Mat3 axis_rotation(double s, double c, const Vec3& axis) {
  const Vec3 sin_axis = s * axis;
  const Vec3 cos1_axis = (1.0 - c) * axis;
  Mat3 r;
  double tmp = cos1_axis.x() * axis.y();
  r(0, 1) = tmp - sin_axis.z();
  r(1, 0) = tmp + sin_axis.z();
  tmp = cos1_axis.x() * axis.z();
  r(0, 2) = tmp + sin_axis.y();
  r(2, 0) = tmp - sin_axis.y();
  tmp = cos1_axis.y() * axis.z();
  r(1, 2) = tmp - sin_axis.x();
  r(2, 1) = tmp + sin_axis.x();
  r.diagonal() = (cos1_axis.cwiseProduct(axis)).array() + c;
  return r;
}

// Eigen's Quaterniond(AngleAxis(angle, axis)) with sin and cos of the half
// angle given.
Eigen::Quaterniond axis_quaternion(double s_half, double c_half, const Vec3& axis) {
  Eigen::Quaterniond q;
  q.w() = c_half;
  q.vec() = s_half * axis;
  return q;
}

bool is_timed(ProfileTerm::Kind k) {
  return k != ProfileTerm::Kind::sine && k != ProfileTerm::Kind::cosine;
}
bool has_end(ProfileTerm::Kind k) {
  return k == ProfileTerm::Kind::ramp || k == ProfileTerm::Kind::smoothstep;
}

}  // namespace

void collect_breakpoints(const ScalarProfile& profile, std::vector<double>& out) {
  for (const auto& term : profile.terms) {
    if (is_timed(term.kind)) out.push_back(term.start);
    if (has_end(term.kind)) out.push_back(term.end);
  }
}

CompiledProfile::CompiledProfile(const ScalarProfile& profile, const Schedule& schedule)
    : offset_(profile.offset) {
  for (const auto& term : profile.terms) {
    Term compiled{term, -1, -1};
    if (is_timed(term.kind)) compiled.start_index = schedule.index_of(term.start);
    if (has_end(term.kind)) compiled.end_index = schedule.index_of(term.end);
    terms_.push_back(compiled);
  }
}

Jet CompiledProfile::evaluate(double t, int segment, TrigMemo& trig) const {
  using K = ProfileTerm::Kind;
  // Each term adds only its non-zero derivatives into `out` (adding the
  // zeros would not change a sum that starts from +0).
  Jet out;
  out.d[0] = offset_;
  for (const auto& [term, start_index, end_index] : terms_) {
    const bool started = start_index < 0 || segment > start_index;
    const bool finished = end_index >= 0 && segment > end_index;
    switch (term.kind) {
      case K::step:
        if (started) out.d[0] += term.amount;
        break;
      case K::rate:
        if (started) {
          out.d[0] += term.rate * (t - term.start);
          out.d[1] += term.rate;
        }
        break;
      case K::ramp:
        if (finished) {
          out.d[0] += term.amount;
        } else if (started) {
          const double slope = term.amount / (term.end - term.start);
          out.d[0] += slope * (t - term.start);
          out.d[1] += slope;
        }
        break;
      case K::smoothstep:
        if (finished) {
          out.d[0] += term.amount;
        } else if (started) {
          // s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its derivatives, chain rule 1/Tᵏ.
          const double T = term.end - term.start;
          const double tau = (t - term.start) / T;
          const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
          const double a = term.amount;
          out.d[0] += a * (10 * t3 - 15 * t4 + 6 * t5);
          out.d[1] += a * (30 * t2 - 60 * t3 + 30 * t4) / T;
          out.d[2] += a * (60 * tau - 180 * t2 + 120 * t3) / (T * T);
          out.d[3] += a * (60 - 360 * tau + 360 * t2) / (T * T * T);
          out.d[4] += a * (-360 + 720 * tau) / (T * T * T * T);
        }
        break;
      case K::sine:
      case K::cosine: {
        const double w = term.omega;
        const double arg = w * t + term.phase;
        double s, c;
        trig.sin_cos(arg, s, c);
        const double A = term.amplitude;
        // sin: s, wc, -w²s, -w³c, w⁴s ; cos: c, -ws, -w²c, w³s, w⁴c.  The
        // amplitude-power products, associated from the left as A·w·w…
        // ((−A)·w = −(A·w) exactly, so the signs need no products of their own).
        const bool sine = term.kind == K::sine;
        const double p = sine ? s : c;  // even derivatives
        const double q = sine ? c : s;  // odd derivatives
        const double Aw = A * w, Aw2 = Aw * w, Aw3 = Aw2 * w, Aw4 = Aw3 * w;
        out.d[0] += A * p;
        out.d[1] += (sine ? Aw : -Aw) * q;
        out.d[2] += -Aw2 * p;
        out.d[3] += (sine ? -Aw3 : Aw3) * q;
        out.d[4] += Aw4 * p;
        break;
      }
    }
  }
  return out;
}

AttitudeTarget attitude_from_euler(const Jet& roll, const Jet& pitch, const Jet& yaw, bool need_matrix) {
  const double phi = roll.d[0], theta = pitch.d[0], psi = yaw.d[0];
  const double dphi = roll.d[1], dtheta = pitch.d[1], dpsi = yaw.d[1];
  const double ddphi = roll.d[2], ddtheta = pitch.d[2], ddpsi = yaw.d[2];
  // One sine and cosine per angle and per half angle, shared by Rd, qd and
  // the rates (zero angles cost no libm call: sin_cos).
  double sf, cf, st, ct, sp, cp;
  sin_cos(phi, sf, cf);
  sin_cos(theta, st, ct);
  sin_cos(psi, sp, cp);
  AttitudeTarget out;
  // Rd = Rz(ψ) Ry(θ) Rx(φ) (docs/model.md §1, paper Eq. 3) and qd = qz ⊗ qy ⊗ qx
  // from the half angles (paper Eq. 27), as lie::matrix_from_euler_zyx and
  // Eigen's AngleAxis build them, bit for bit (signs of zeros included: the
  // sweep metrics take atan2 of quaternion parts), with the sines and
  // cosines above instead of each factor calling libm again.
  if (need_matrix)
    out.R = axis_rotation(sp, cp, Vec3::UnitZ()) * axis_rotation(st, ct, Vec3::UnitY()) *
            axis_rotation(sf, cf, Vec3::UnitX());
  double sfh, cfh, sth, cth, sph, cph;
  sin_cos(0.5 * phi, sfh, cfh);
  sin_cos(0.5 * theta, sth, cth);
  sin_cos(0.5 * psi, sph, cph);
  out.q = axis_quaternion(sph, cph, Vec3::UnitZ()) * axis_quaternion(sth, cth, Vec3::UnitY()) *
          axis_quaternion(sfh, cfh, Vec3::UnitX());
  // Paper Eq. 6: Ω = [φ̇ − ψ̇ sθ,  θ̇ cφ + ψ̇ cθ sφ,  −θ̇ sφ + ψ̇ cθ cφ].
  out.omega = Vec3(dphi - dpsi * st, dtheta * cf + dpsi * ct * sf, -dtheta * sf + dpsi * ct * cf);
  // Its time derivative by the product rule.
  out.omega_dot = Vec3(ddphi - ddpsi * st - dpsi * dtheta * ct,
                       ddtheta * cf - dtheta * dphi * sf + ddpsi * ct * sf - dpsi * dtheta * st * sf +
                           dpsi * dphi * ct * cf,
                       -ddtheta * sf - dtheta * dphi * cf + ddpsi * ct * cf - dpsi * dtheta * st * cf -
                           dpsi * dphi * ct * sf);
  return out;
}

}  // namespace quadbench
