#include "analysis/lyapunov.hpp"

#include "analysis/summary.hpp"
#include "io/format.hpp"
#include "io/json.hpp"
#include "control/controllers.hpp"
#include "lie/so3.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace quadbench {
namespace {

using lie::vee;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Vec3 e3 = Vec3::UnitZ();

int index(LyapunovFunction f) { return static_cast<int>(f); }

bool is_position_function(LyapunovFunction f) {
  return f == LyapunovFunction::V1 || f == LyapunovFunction::V2;
}

// 1 − cos θ of a rotation P without the cancellation of ½(3 − tr P) near
// P = I: 1 − cos θ = sin²θ / (1 + cos θ), |vee(skew P)| = sin θ.
double one_minus_cos(const Mat3& P) {
  const double cos_theta = 0.5 * (P.trace() - 1.0);
  if (cos_theta > 0.0) return vee(P).squaredNorm() / (1.0 + cos_theta);
  return 1.0 - cos_theta;
}

// Smallest eigenvalue of the symmetric 2×2 [[a, b], [b, d]].
double min_eig2(double a, double b, double d) {
  return 0.5 * (a + d) - std::sqrt(0.25 * (a - d) * (a - d) + b * b);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

const char* lyapunov_name(LyapunovFunction f) {
  switch (f) {
    case LyapunovFunction::V1: return "V1";
    case LyapunovFunction::V2: return "V2";
    case LyapunovFunction::V_gtc: return "V_gtc";
    case LyapunovFunction::W_gtc: return "W_gtc";
    case LyapunovFunction::V_q: return "V_q";
  }
  return "?";
}

const char* lyapunov_derivative_name(LyapunovFunction f) {
  switch (f) {
    case LyapunovFunction::V1: return "Vdot1";
    case LyapunovFunction::V2: return "Vdot2";
    case LyapunovFunction::V_gtc: return "Vdot_gtc";
    case LyapunovFunction::W_gtc: return "Vdot_W_gtc";
    case LyapunovFunction::V_q: return "Vdot_q";
  }
  return "?";
}

std::vector<LyapunovFunction> applicable_lyapunov_functions(const ClosedLoop& loop) {
  // The law's own list (ControlLawInfo::lyapunov, control/laws/*.cpp says
  // why each applies); the position functions (paper Eqs. 45–52, on the
  // full 3-vector errors) need the full model.
  std::vector<LyapunovFunction> out;
  for (LyapunovFunction f : loop.law_info().lyapunov)
    if (!is_position_function(f) || loop.scenario().model == Model::full) out.push_back(f);
  return out;
}

// ------------------------------------------------------ GTC cross terms --

CrossTerms lee_cross_terms(const ControllerParams& c, const Vehicle& vehicle, double psi0) {
  CrossTerms ct;
  ct.psi0 = psi0;
  const double psi1_wanted = std::isfinite(psi0) ? std::max(psi0, 0.0) + 0.01 : HUGE_VAL;
  ct.psi1 = std::min(psi1_wanted, 0.99);
  if (!std::isfinite(psi0)) {
    ct.notes.push_back("initial attitude error Psi(0) is not finite; psi1 = 0.99 used for the bounds");
  } else if (psi1_wanted > 0.99) {
    ct.notes.push_back("initial attitude error Psi(0) = " + fmt(psi0) +
                       " is outside the region Psi < psi1 < 1 of Lee et al. (2010) Proposition 2 "
                       "(Proposition 3 first needs the attitude mode); psi1 = 0.99 used for the bounds");
  }
  ct.alpha = std::sqrt(ct.psi1 * (2.0 - ct.psi1));
  const double a = ct.alpha;
  const double m = vehicle.mass;
  const double kx = c.kx.minCoeff();
  const double kv_min = c.kv.minCoeff();
  const double kv_max = c.kv.maxCoeff();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(vehicle.inertia, Eigen::EigenvaluesOnly);
  const double lm = eig.eigenvalues()(0);
  const double lM = eig.eigenvalues()(2);
  const double kR = c.kR, kO = c.kOmega;

  ct.c1_bound = std::min({kv_min * (1.0 - a),
                          4.0 * m * kx * kv_min * (1.0 - a) * (1.0 - a) /
                              (kv_max * kv_max * (1.0 + a) * (1.0 + a) + 4.0 * m * kx * (1.0 - a)),
                          std::sqrt(kx * m)});
  ct.c2_bound = std::min({kO, 4.0 * kO * kR * lm * lm / (kO * kO * lM + 4.0 * kR * lm * lm),
                          std::sqrt(kR * lm)});
  ct.c1_from_scenario = c.c1.has_value();
  ct.c2_from_scenario = c.c2.has_value();
  // Defaults: half the bound, strictly inside the admissible range.
  ct.c1 = c.c1 ? *c.c1 : 0.5 * ct.c1_bound;
  ct.c2 = c.c2 ? *c.c2 : 0.5 * ct.c2_bound;
  ct.a = {ct.c1 < ct.c1_bound, ct.c1, ct.c1_bound};
  ct.b = {ct.c2 < ct.c2_bound, ct.c2, ct.c2_bound};
  if (!(ct.c1_bound > 0.0) || !(ct.c2_bound > 0.0)) {
    ct.notes.push_back("the bounds of Lee et al. (2010) are not positive and finite for these gains (c1 bound " +
                       fmt(ct.c1_bound) + ", c2 bound " + fmt(ct.c2_bound) + ")");
  }
  // Warnings are for values the user chose; a default is inside its bound
  // whenever the bound is positive and finite.
  if (!ct.a.holds && ct.c1_from_scenario) {
    ct.warnings.push_back(
        "controller.c1 = " + fmt(ct.c1) +
        " violates Lee, Leok & McClamroch (2010) condition c1 < min{kv(1-a), "
        "4 m kx kv (1-a)^2/(kv^2 (1+a)^2 + 4 m kx (1-a)), sqrt(kx m)} = " +
        fmt(ct.c1_bound) + " (kx = " + fmt(kx) + ", kv = " + fmt(kv_min) + ".." + fmt(kv_max) +
        ", m = " + fmt(m) + ", psi1 = " + fmt(ct.psi1) + ", a = " + fmt(a) + ")");
  }
  if (!ct.b.holds && ct.c2_from_scenario) {
    ct.warnings.push_back(
        "controller.c2 = " + fmt(ct.c2) +
        " violates Lee, Leok & McClamroch (2010) condition c2 < min{kOmega, "
        "4 kOmega kR lm^2/(kOmega^2 lM + 4 kR lm^2), sqrt(kR lm)} = " +
        fmt(ct.c2_bound) + " (kR = " + fmt(kR) + ", kOmega = " + fmt(kO) +
        ", lm = " + fmt(lm) + ", lM = " + fmt(lM) + " of J)");
  }
  return ct;
}

void check_lee_coupling(const ControllerParams& c, const Vehicle& vehicle, CrossTerms& ct) {
  const double a = ct.alpha;
  const double m = vehicle.mass;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(vehicle.inertia, Eigen::EigenvaluesOnly);
  const double lm = eig.eigenvalues()(0);
  const double lM = eig.eigenvalues()(2);
  const double kx_min = c.kx.minCoeff(), kx_max = c.kx.maxCoeff();
  const double kv_min = c.kv.minCoeff(), kv_max = c.kv.maxCoeff();
  const double w1 = min_eig2(ct.c1 * kx_min * (1.0 - a) / m, -ct.c1 * kv_max * (1.0 + a) / (2.0 * m),
                             kv_min * (1.0 - a) - ct.c1);
  const double w2 = min_eig2(ct.c2 * c.kR / lM, -ct.c2 * c.kOmega / (2.0 * lm), c.kOmega - ct.c2);
  const double w12 = std::hypot(ct.c1 * ct.B / m, ct.B + kx_max * ct.ex_max);
  LeeCondition cc;
  cc.lhs = w2;
  cc.rhs = w1 > 0.0 ? 4.0 * w12 * w12 / w1 : HUGE_VAL;
  cc.holds = w1 > 0.0 && w2 > cc.rhs;
  ct.c = cc;
  if (!cc.holds) {
    ct.notes.push_back(
        "Lee et al. (2010) coupling condition lambda_min(W2) > 4 |W12|^2 / lambda_min(W1) does not "
        "hold (" + fmt(cc.lhs) + " vs " + fmt(cc.rhs) + ", B = " + fmt(ct.B) + ", ex_max = " +
        fmt(ct.ex_max) +
        "): a gain condition no choice of small c1, c2 can meet; V_gtc is then a candidate whose "
        "decrease is shown by the run, not guaranteed by the proposition");
  }
}

// ------------------------------------------------------ pointwise model --

LyapunovModel::LyapunovModel(const ClosedLoop& loop, EventHandling events, double c1, double c2)
    : loop_(loop), events_(events), c1_(c1), c2_(c2),
      functions_(applicable_lyapunov_functions(loop)) {}

LyapunovValues LyapunovModel::evaluate(double t, const State& x, const Mode& mode) const {
  using F = LyapunovFunction;
  const Scenario& s = loop_.scenario();
  const ControllerParams& c = s.controller;
  const Vehicle& vehicle = s.vehicle;
  const Mat3& J = vehicle.inertia;
  const bool naive = events_ == EventHandling::naive;
  // The field itself: v̇ and Ω̇ come from here and nowhere else.
  const Evaluation e = naive ? loop_.evaluate_naive(t, x) : loop_.evaluate(t, x, mode);
  const int segment = naive ? loop_.schedule().naive_segment(t) : mode.segment;

  LyapunovValues out;
  out.V.fill(kNaN);
  out.Vdot.fill(kNaN);
  const auto has = [&](F f) { return std::find(functions_.begin(), functions_.end(), f) != functions_.end(); };

  // Position errors and their derivatives: ėx = ev, ėv = v̇ − ẍd.
  const PositionTarget ref = loop_.position_target(t, segment);
  const Vec3 ex = x.p - ref.x[0];
  const Vec3 ev = x.v - ref.x[1];
  const Vec3 dev = e.tangent.v_dot - ref.x[2];
  out.ex_norm = ex.norm();
  out.reference_force = (vehicle.mass * (vehicle.gravity * e3 + ref.x[2])).norm();

  if (has(F::V1)) {
    out.V[index(F::V1)] = 0.5 * ex.squaredNorm();
    out.Vdot[index(F::V1)] = ex.dot(ev);
  }
  if (has(F::V2)) {
    // e2 = ex + Kx⁻¹ ev (paper Eq. 49, per axis), ė2 = ev + Kx⁻¹ ėv.
    const Vec3 e2 = ex + ev.cwiseQuotient(c.kx);
    const Vec3 de2 = ev + dev.cwiseQuotient(c.kx);
    out.V[index(F::V2)] = 0.5 * ex.squaredNorm() + 0.5 * e2.squaredNorm();
    out.Vdot[index(F::V2)] = ex.dot(ev) + e2.dot(de2);
  }

  if (has(F::V_gtc) || has(F::W_gtc)) {
    // The attitude target with its TRUE derivatives along the flow.
    AttitudeTarget target;
    if (loop_.override_active(segment)) {
      target = e.control.desired;  // the reference attitude, exact Ωd and Ω̇d
    } else {
      // The thrust the field applies (GTC's feed-forward differentiates it).
      ThrustMode applied;
      if (naive) {
        applied.follows_command = !e.thrust_cut && e.thrust == e.control.thrust;
        applied.direction_fallback = (e.control.conditions & condition_thrust_singular) != 0;
      } else {
        applied.follows_command = !e.thrust_cut && mode.thrust_saturation == 0;
        applied.direction_fallback = mode.thrust_fallback;
        loop_.heading_mode(t, mode, applied);
      }
      applied.value = applied.follows_command ? 0.0 : e.thrust;
      target = geometric_attitude(c, vehicle, ref, x, applied, /*exact=*/true).desired;
    }
    const Mat3 P = target.R.transpose() * x.R;  // RdᵀR
    const Mat3 Q = P.transpose();               // RᵀRd
    const Vec3 eR = 0.5 * vee(P - Q);
    const Vec3 wd = Q * target.omega;            // Ωd in the body frame
    const Vec3 eW = x.w - wd;
    const double psi = one_minus_cos(P);         // Ψ = ½ tr(I − RdᵀR)
    out.psi = psi;
    const Vec3 deR = 0.5 * (Q.trace() * Mat3::Identity() - Q) * eW;
    const Vec3 deW = e.tangent.w_dot + x.w.cross(wd) - Q * target.omega_dot;
    const double W = 0.5 * eW.dot(J * eW) + c.kR * psi + c2_ * eR.dot(eW);
    const double dW = eW.dot(J * deW) + c.kR * eR.dot(eW) + c2_ * (deR.dot(eW) + eR.dot(deW));
    if (has(F::W_gtc)) {
      out.V[index(F::W_gtc)] = W;
      out.Vdot[index(F::W_gtc)] = dW;
    }
    if (has(F::V_gtc)) {
      const double m = vehicle.mass;
      out.V[index(F::V_gtc)] =
          0.5 * ex.dot(c.kx.cwiseProduct(ex)) + 0.5 * m * ev.squaredNorm() + c1_ * ex.dot(ev) + W;
      out.Vdot[index(F::V_gtc)] = ex.dot(c.kx.cwiseProduct(ev)) + m * ev.dot(dev) +
                                  c1_ * (ev.squaredNorm() + ex.dot(dev)) + dW;
    }
  }

  if (has(F::V_q)) {
    // The law's own target (qd with Ωd, Ω̇d) and error quaternion.
    const AttitudeTarget& target = e.control.desired;
    const Eigen::Quaterniond& qe = e.control.qe;
    const double sgn = e.control.qe_sign;
    const Mat3 Q = x.R.transpose() * target.R;  // RᵀRd = R(qe)ᵀ
    const Vec3 wd = Q * target.omega;
    const Vec3 eW = x.w - wd;
    const Vec3 deW = e.tangent.w_dot + x.w.cross(wd) - Q * target.omega_dot;
    // 1 − s·qe.w = |qe.xyz|²/(1 + s·qe.w) when s·qe.w > 0 (no cancellation).
    const double sw = sgn * qe.w();
    const double one_minus = sw > 0.0 ? qe.vec().squaredNorm() / (1.0 + sw) : 1.0 - sw;
    out.V[index(F::V_q)] = 2.0 * c.kq * one_minus + 0.5 * eW.dot(J * eW);
    // d(qe.w)/dt = −½ qe.xyz·eΩ, so d/dt 2kq(1 − s qe.w) = kq s qe.xyz·eΩ.
    out.Vdot[index(F::V_q)] = c.kq * sgn * qe.vec().dot(eW) + eW.dot(J * deW);
    out.qe = Eigen::Vector4d(qe.w(), qe.x(), qe.y(), qe.z());
  }
  return out;
}

// ------------------------------------------------------------ run analysis --

const FunctionAnalysis* LyapunovAnalysis::find(LyapunovFunction f) const {
  for (const auto& fa : functions)
    if (fa.function == f) return &fa;
  return nullptr;
}

namespace {

struct Segment {
  std::size_t begin = 0, end = 0;  // rows [begin, end)
  double t_start = 0.0, t_end = 0.0;
};

// Least-squares fit of log V = a − λ t over the rows with V > 0 and V̇ < 0.
RateFit fit_rate(const Segment& seg, const std::vector<double>& t, const FunctionAnalysis& f,
                 double& sxx_total, double& sxy_total) {
  RateFit r;
  r.t_start = seg.t_start;
  r.t_end = seg.t_end;
  double st = 0.0, sy = 0.0;
  std::vector<std::size_t> used;
  for (std::size_t i = seg.begin; i < seg.end; ++i) {
    if (std::isfinite(f.V[i]) && f.V[i] > 0.0 && std::isfinite(f.Vdot[i]) && f.Vdot[i] < 0.0) {
      used.push_back(i);
      st += t[i];
      sy += std::log(f.V[i]);
    }
  }
  r.rows = static_cast<long>(used.size());
  if (used.size() < 2) return r;
  const double n = static_cast<double>(used.size());
  const double tm = st / n, ym = sy / n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i : used) {
    sxx += (t[i] - tm) * (t[i] - tm);
    sxy += (t[i] - tm) * (std::log(f.V[i]) - ym);
  }
  r.t_first = t[used.front()];
  r.t_last = t[used.back()];
  if (!(sxx > 0.0)) return r;
  const double slope = sxy / sxx;
  r.rate = -slope;
  r.log_V_at_first = ym + slope * (r.t_first - tm);
  sxx_total += sxx;
  sxy_total += sxy;
  return r;
}

// Fourth-order central difference on a uniform five-point stencil.
std::optional<double> central_difference(const std::vector<double>& t, const std::vector<double>& V,
                                         const std::vector<int>& branch, std::size_t i) {
  if (!branch.empty() && branch[i - 2] != branch[i + 2]) return std::nullopt;
  const double h = 0.5 * (t[i + 1] - t[i - 1]);
  for (std::size_t k = i - 2; k < i + 2; ++k) {
    if (std::abs((t[k + 1] - t[k]) - h) > 1e-9 * h) return std::nullopt;
  }
  for (std::size_t k = i - 2; k <= i + 2; ++k)
    if (!std::isfinite(V[k])) return std::nullopt;
  return (V[i - 2] - 8.0 * V[i - 1] + 8.0 * V[i + 1] - V[i + 2]) / (12.0 * h);
}

void analyse_function(FunctionAnalysis& f, const std::vector<double>& t,
                      const std::vector<Segment>& segments) {
  double vdot_max = 0.0;
  for (double d : f.Vdot)
    if (std::isfinite(d)) vdot_max = std::max(vdot_max, std::abs(d));

  // Exponential rates per event interval, and pooled.
  double sxx = 0.0, sxy = 0.0;
  for (const Segment& seg : segments) f.rate_intervals.push_back(fit_rate(seg, t, f, sxx, sxy));
  if (sxx > 0.0) f.overall_rate = -sxy / sxx;

  // Intervals with V̇ > 0, inside each event interval.
  f.positive_threshold = kPositiveFraction * vdot_max;
  for (const Segment& seg : segments) {
    std::size_t i = seg.begin;
    while (i < seg.end) {
      if (!(f.Vdot[i] > f.positive_threshold)) {
        ++i;
        continue;
      }
      std::size_t j = i;
      double peak = f.Vdot[i];
      while (j + 1 < seg.end && f.Vdot[j + 1] > f.positive_threshold) {
        ++j;
        peak = std::max(peak, f.Vdot[j]);
      }
      PositiveInterval p;
      p.first_row = t[i];
      p.last_row = t[j];
      p.start = i > seg.begin ? t[i - 1] : seg.t_start;
      p.end = j + 1 < seg.end ? t[j + 1] : seg.t_end;
      p.rows = static_cast<long>(j - i + 1);
      p.max_Vdot = peak;
      f.positive_intervals.push_back(p);
      i = j + 1;
    }
  }

  // Analytic V̇ against the central difference of V.
  f.fd_floor = kFdFloorFraction * vdot_max;
  const double floor = f.fd_floor > 0.0 ? f.fd_floor : std::numeric_limits<double>::min();
  for (const Segment& seg : segments) {
    if (seg.end - seg.begin < 5) continue;
    for (std::size_t i = seg.begin + 2; i + 2 < seg.end; ++i) {
      const std::optional<double> fd = central_difference(t, f.V, f.branch, i);
      if (!fd || !std::isfinite(f.Vdot[i])) continue;
      const double mismatch = std::abs(f.Vdot[i] - *fd) / std::max(std::abs(f.Vdot[i]), floor);
      ++f.fd_rows_compared;
      if (!f.fd_max_relative_mismatch || mismatch > *f.fd_max_relative_mismatch) {
        f.fd_max_relative_mismatch = mismatch;
        f.fd_worst_t = t[i];
      }
    }
  }
}

}  // namespace

namespace {

HysteresisCheck check_hysteresis(const ClosedLoop& loop, const LyapunovModel& model, const RunResult& result,
                                 const LyapunovAnalysis& a) {
  const Scenario& s = loop.scenario();
  const std::vector<Sample>& samples = result.samples;
  const FunctionAnalysis* vq = a.find(LyapunovFunction::V_q);
  HysteresisCheck h;
  h.delta = s.controller.hysteresis;
  h.expected_drop = 4.0 * s.controller.kq * h.delta;
  if (vq == nullptr || samples.empty()) return h;
  std::vector<double> dissipation(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    // eΩ = Ω − RᵀRd Ωd, the law's own (Ωd = 0 for a constant qd).
    const Evaluation e = loop.evaluate(samples[i].t, samples[i].x, samples[i].mode);
    const double d = s.controller.kOmega * e.control.eOmega.squaredNorm();
    dissipation[i] = d;
    h.flow_scale = std::max(h.flow_scale, d);
    h.flow_residual = std::max(h.flow_residual, std::abs(vq->Vdot[i] + d));
  }
  // A jump row is the first row in the new h (the row at an event shows the
  // mode after it); V before it is V at the same point with h⁻ = −h⁺.
  double drops = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].mode.sign.h == samples[i - 1].mode.sign.h) continue;
    Mode before = samples[i].mode;
    before.sign.h = -before.sign.h;
    HysteresisJump j;
    j.t = samples[i].t;
    j.V_before = model.evaluate(samples[i].t, samples[i].x, before)[LyapunovFunction::V_q];
    j.V_after = vq->V[i];
    j.drop = j.V_before - j.V_after;
    drops += j.drop;
    h.jumps.push_back(j);
  }
  // ∫ kΩ|eΩ|² dt by the trapezoid rule on the rows (two rows at one instant
  // add nothing).
  for (std::size_t i = 1; i < samples.size(); ++i)
    h.balance_dissipated += 0.5 * (dissipation[i] + dissipation[i - 1]) * (samples[i].t - samples[i - 1].t);
  h.balance_V = vq->V.front() - vq->V.back() - drops;
  return h;
}

}  // namespace

LyapunovAnalysis analyse_lyapunov(const ClosedLoop& loop, const RunResult& result) {
  const Scenario& s = loop.scenario();
  const std::vector<Sample>& samples = result.samples;
  const EventHandling events = result.settings.events;
  LyapunovAnalysis a;
  const std::vector<LyapunovFunction> fns = applicable_lyapunov_functions(loop);
  const ControlLawInfo& law = loop.law_info();

  double c1 = 0.0, c2 = 0.0;
  if (law.lyapunov_cross_terms) {
    double psi0 = 0.0;
    if (!samples.empty()) {
      const LyapunovModel probe(loop, events, 0.0, 0.0);
      psi0 = probe.evaluate(samples.front().t, samples.front().x, samples.front().mode).psi;
    }
    a.cross_terms = lee_cross_terms(s.controller, s.vehicle, psi0);
    c1 = a.cross_terms->c1;
    c2 = a.cross_terms->c2;
  } else if (s.controller.c1 || s.controller.c2) {
    a.notes.push_back(std::string("controller.c1/c2 are set but unused: no function of controller type \"") +
                      law.name + "\" has cross terms");
  }
  if (law.sign_rule) {
    if (s.controller.sign_mode == SignMode::none)
      a.notes.push_back("sign_mode = none: V_q = 2kq(1 - qe.w) on the continuous lift of qe (docs/model.md §10); past "
                        "180 deg the law unwinds and V_q rises to its maximum 4kq before it falls");
    if (s.controller.sign_mode == SignMode::hysteresis)
      a.notes.push_back("sign_mode = hysteresis: V_q = 2kq(1 - h qe.w) + 1/2 eW'J eW with the mode's memory h "
                        "(Mayhew, Sanfelice & Teel 2011); each hysteresis_jump lowers it by 4 kq delta");
  }
  if (s.vehicle.saturation.any())
    a.notes.push_back("input saturation: the derivatives use the saturated field (V-dot > 0 is expected there)");

  const LyapunovModel model(loop, events, c1, c2);
  a.t.reserve(samples.size());
  for (LyapunovFunction f : fns) {
    FunctionAnalysis fa;
    fa.function = f;
    fa.V.reserve(samples.size());
    fa.Vdot.reserve(samples.size());
    a.functions.push_back(std::move(fa));
  }
  double B = 0.0, ex_max = 0.0;
  Eigen::Vector4d qe_previous(1.0, 0.0, 0.0, 0.0);
  int qe_branch = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& smp = samples[i];
    const LyapunovValues v = model.evaluate(smp.t, smp.x, smp.mode);
    // V_q's kinks (qe.w changes sign) and lift flips (qe → −qe).
    if (i > 0 && ((v.qe[0] < 0.0) != (qe_previous[0] < 0.0) || v.qe.dot(qe_previous) < 0.0)) ++qe_branch;
    qe_previous = v.qe;
    a.t.push_back(smp.t);
    for (FunctionAnalysis& fa : a.functions) {
      fa.V.push_back(v[fa.function]);
      fa.Vdot.push_back(v.dot(fa.function));
      if (fa.function == LyapunovFunction::V_q) fa.branch.push_back(qe_branch);
    }
    B = std::max(B, v.reference_force);
    ex_max = std::max(ex_max, v.ex_norm);
  }
  if (a.cross_terms) {
    a.cross_terms->B = B;
    a.cross_terms->ex_max = ex_max;
    check_lee_coupling(s.controller, s.vehicle, *a.cross_terms);
    a.warnings = a.cross_terms->warnings;
    a.notes.insert(a.notes.end(), a.cross_terms->notes.begin(), a.cross_terms->notes.end());
  }

  // Event intervals: a row at an event time carries the post-event mode, so
  // it starts the next interval; a change of mode between rows (naive event
  // handling reconstructs it per row) starts one too.
  const double t0 = result.settings.t0;
  for (const EventRecord& ev : result.events)
    if (ev.t > t0) a.event_times.push_back(ev.t);
  std::sort(a.event_times.begin(), a.event_times.end());
  a.event_times.erase(std::unique(a.event_times.begin(), a.event_times.end()), a.event_times.end());
  std::vector<Segment> segments;
  std::size_t next_event = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    bool boundary = i == 0;
    while (next_event < a.event_times.size() && a.event_times[next_event] <= samples[i].t) {
      ++next_event;
      boundary = true;
    }
    if (i > 0 && !(samples[i].mode == samples[i - 1].mode)) boundary = true;
    if (boundary) {
      if (!segments.empty()) {
        segments.back().end = i;
        segments.back().t_end = samples[i].t;
      }
      segments.push_back({i, i, samples[i].t, samples[i].t});
    }
  }
  if (!segments.empty()) {
    segments.back().end = samples.size();
    segments.back().t_end = samples.back().t;
  }
  for (FunctionAnalysis& fa : a.functions) analyse_function(fa, a.t, segments);
  if (law.hysteresis_decrease_check && s.controller.sign_mode == SignMode::hysteresis &&
      !s.vehicle.saturation.any() && events == EventHandling::located)
    a.hysteresis = check_hysteresis(loop, model, result, a);
  return a;
}

// ------------------------------------------------------------ outputs --

std::string lyapunov_csv(const LyapunovAnalysis& a) {
  std::string out = "t";
  for (const FunctionAnalysis& f : a.functions) {
    out += ',';
    out += lyapunov_name(f.function);
    out += ',';
    out += lyapunov_derivative_name(f.function);
  }
  out += '\n';
  out.reserve(out.size() + a.t.size() * (1 + 2 * a.functions.size()) * 25);
  for (std::size_t i = 0; i < a.t.size(); ++i) {
    out += format_number(a.t[i]);
    for (const FunctionAnalysis& f : a.functions) {
      out += ',';
      out += format_number(f.V[i]);
      out += ',';
      out += format_number(f.Vdot[i]);
    }
    out += '\n';
  }
  return out;
}

// The rows of lyapunov.json that are a struct as it stands.
QUADBENCH_JSON_FIELDS(PositiveInterval, start, end, first_row, last_row, rows, max_Vdot)
QUADBENCH_JSON_FIELDS(HysteresisJump, t, V_before, V_after, drop)

nlohmann::ordered_json lyapunov_json(const Scenario& scenario, const RunResult& result,
                                     const LyapunovAnalysis& a) {
  using json = nlohmann::ordered_json;
  json j;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.source_path;
  j["controller"] = scenario.controller.type;
  j["integrator"] = result.integrator;
  const RunSettings& st = result.settings;
  j["settings"] = {{"t0", st.t0},
                   {"t_final", st.t_final},
                   {"output_step", st.output_step},
                   {"rtol", st.rtol},
                   {"atol", st.atol},
                   {"dt", st.dt},
                   {"events", st.events},
                   {"project", st.project}};
  j["status"] = status_name(result.status);
  j["complete"] = result.completed();
  if (!result.completed()) {
    j["reason"] = result.reason;
    j["failure_time"] = result.failure_time;
    j["note"] = result.status == RunStatus::interrupted ? "incomplete: rows up to the interruption only"
                                                        : "incomplete: rows up to the failure only";
  }
  j["rows"] = a.t.size();
  json columns = json::array({"t"});
  json names = json::array();
  for (const FunctionAnalysis& f : a.functions) {
    columns.push_back(lyapunov_name(f.function));
    columns.push_back(lyapunov_derivative_name(f.function));
    names.push_back(lyapunov_name(f.function));
  }
  j["columns"] = columns;
  j["functions"] = names;
  json evs = json::array();
  for (const EventRecord& e : result.events) {
    evs.push_back({{"name", e.name},
                   {"time", e.t},
                   {"kind", e.kind == EventRecord::Kind::time ? "time" : "state"}});
  }
  j["events"] = evs;
  if (a.cross_terms) {
    const CrossTerms& ct = *a.cross_terms;
    json c;
    c["c1"] = ct.c1;
    c["c1_source"] = ct.c1_from_scenario ? "scenario" : "default: half of the bound of condition (a)";
    c["c2"] = ct.c2;
    c["c2_source"] = ct.c2_from_scenario ? "scenario" : "default: half of the bound of condition (b)";
    c["psi0"] = ct.psi0;
    c["psi1"] = ct.psi1;
    c["alpha"] = ct.alpha;
    c["condition_a"] = {{"text", "c1 < min{kv(1-a), 4 m kx kv (1-a)^2/(kv^2 (1+a)^2 + 4 m kx (1-a)), sqrt(kx m)}, "
                                 "kx = min kx_i, kv = min kv_i except max kv_i in kv^2"},
                        {"holds", ct.a.holds},
                        {"value", ct.a.lhs},
                        {"bound", ct.a.rhs}};
    c["condition_b"] = {{"text", "c2 < min{kOmega, 4 kOmega kR lm^2/(kOmega^2 lM + 4 kR lm^2), sqrt(kR lm)}, "
                                 "lm, lM the extreme eigenvalues of J"},
                        {"holds", ct.b.holds},
                        {"value", ct.b.lhs},
                        {"bound", ct.b.rhs}};
    if (ct.c) {
      c["condition_c"] = {{"text", "lambda_min(W2) > 4 |W12|^2 / lambda_min(W1), B = max |m g e3 + m xd''| "
                                   "and ex_max = max |ex| over this run"},
                          {"holds", ct.c->holds},
                          {"lambda_min_W2", ct.c->lhs},
                          {"bound", ct.c->rhs},
                          {"B", ct.B},
                          {"ex_max", ct.ex_max}};
    }
    c["reference"] = "T. Lee, M. Leok, N. H. McClamroch, Geometric tracking control of a quadrotor UAV "
                     "on SE(3), IEEE CDC 2010 (arXiv:1003.2005), Proposition 2";
    j["gtc_cross_terms"] = c;
  }
  if (a.hysteresis) {
    const HysteresisCheck& h = *a.hysteresis;
    json jumps = json::array();
    for (const HysteresisJump& jp : h.jumps) {
      json jj = jp;
      jj["drop_minus_expected"] = jp.drop - h.expected_drop;
      jumps.push_back(jj);
    }
    j["hysteresis"] = {
        {"text", "docs/model.md §10: V = 2kq(1 - h eta) + 1/2 eW'J eW; flow: dV/dt = -kOmega |eW|^2; each jump lowers V "
                 "by 4 kq delta"},
        {"delta", h.delta},
        {"expected_drop", h.expected_drop},
        {"jumps", jumps},
        {"flow_max_abs_residual", h.flow_residual},
        {"flow_max_dissipation", h.flow_scale},
        {"balance", {{"V0_minus_VT_minus_drops", h.balance_V},
                     {"integral_kOmega_eW2_trapezoid", h.balance_dissipated}}}};
  }
  j["warnings"] = a.warnings;
  j["notes"] = a.notes;
  j["definitions"] = {
      {"derivative", "gradient of the function times the closed-loop field (ClosedLoop::evaluate), with the "
                     "exact reference derivatives; never a difference of samples"},
      {"rate", "least-squares slope of -log V over the rows of each event interval with V > 0 and "
               "V-dot < 0; overall: pooled fit, common slope with one intercept per interval"},
      {"positive_intervals", "maximal runs of consecutive rows with V-dot > threshold = 1e-12 * max|V-dot| "
                             "inside one event interval; start/end bracket the run by the neighbouring rows "
                             "or the interval's ends (event times)"},
      {"fd_mismatch", "max |V-dot - D V| / max(|V-dot|, floor), D the fourth-order five-point central "
                      "difference on the output grid; rows whose stencil crosses an event (or a mode "
                      "change), a non-uniform spacing or (V_q) a sign change of qe.w are skipped; "
                      "floor = 1e-3 * max|V-dot| over the run: once |V-dot| has fallen below 0.1% of its "
                      "peak the mismatch is measured against that floor, because in the decayed tail the "
                      "difference of V measures the solver's error, not the model. Needs an output grid "
                      "that resolves the dynamics (e.g. simulation.output_step=0.001)"}};
  json fns = json::object();
  for (const FunctionAnalysis& f : a.functions) {
    json fj;
    fj["value_column"] = lyapunov_name(f.function);
    fj["derivative_column"] = lyapunov_derivative_name(f.function);
    if (!f.V.empty()) {
      fj["V_initial"] = f.V.front();
      fj["V_final"] = f.V.back();
      double vmax = 0.0;
      for (double v : f.V)
        if (std::isfinite(v)) vmax = std::max(vmax, v);
      fj["V_max"] = vmax;
    }
    json rates = json::array();
    for (const RateFit& r : f.rate_intervals) {
      json rj = {{"start", r.t_start}, {"end", r.t_end}, {"rows", r.rows}};
      if (r.rate) {
        rj["t_first"] = r.t_first;
        rj["t_last"] = r.t_last;
      }
      rj["rate"] = r.rate;  // null: no row to fit
      if (r.rate) rj["log_V_at_t_first"] = r.log_V_at_first;
      rates.push_back(rj);
    }
    fj["rate"] = {{"overall", f.overall_rate}, {"intervals", rates}};
    fj["positive_derivative"] = {{"threshold", f.positive_threshold}, {"intervals", f.positive_intervals}};
    fj["fd_check"] = {{"max_relative_mismatch", f.fd_max_relative_mismatch},
                      {"at_t", f.fd_max_relative_mismatch ? json(f.fd_worst_t) : json(nullptr)},
                      {"rows_compared", f.fd_rows_compared},
                      {"floor", f.fd_floor}};
    fns[lyapunov_name(f.function)] = fj;
  }
  j["lyapunov"] = fns;
  j["versions"] = run_versions_json();
  return j;
}

}  // namespace quadbench
