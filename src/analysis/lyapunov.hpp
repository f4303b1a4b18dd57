// Lyapunov functions of the four controllers and their time derivatives
// along the closed loop (docs/model.md §8; paper §4.1, Eqs. 45–52; Lee, Leok &
// McClamroch 2010).
//
// Every derivative is computed FROM THE MODEL: the analytic gradient of the
// function times the closed-loop field (ClosedLoop::evaluate gives v̇ and Ω̇),
// with the exact derivatives of the references (ẋd, ẍd from the profiles; Ωd,
// Ω̇d of the attitude target).  Nothing here differences samples, except the
// cross-check (`fd_*` below), whose whole point is to compare the two.
//
// The functions (body-frame errors as in docs/model.md §3.1/§3.2):
//   V1     = ½|ex|²                                       ex = p − xd
//   V2     = ½|ex|² + ½|e2|²,  e2 = ex + Kx⁻¹ ev (per axis)  ev = v − ẋd
//   V_gtc  = ½ exᵀKx ex + ½ m|ev|² + c1 ex·ev + W_gtc
//   W_gtc  = ½ eΩᵀJ eΩ + kR Ψ + c2 eR·eΩ,   Ψ = ½ tr(I − RdᵀR)
//   V_q    = 2 kq (1 − s·qe.w) + ½ eΩᵀJ eΩ,  eΩ = Ω − RᵀRd Ωd
// with the derivatives
//   ėx = ev,  ėv = v̇ − ẍd,  Ψ̇ = eR·eΩ,  ėR = ½(tr(RᵀRd) I − RᵀRd) eΩ,
//   ėΩ = Ω̇ + Ω × (RᵀRd Ωd) − RᵀRd Ω̇d,  d(qe.w)/dt = −½ qe.xyz·eΩ.
//
// The attitude target of V_gtc/W_gtc is the one GTC tracks, but ALWAYS with
// its exact Ωd, Ω̇d: with `feedforward = "none"` the law itself uses Ωd = 0,
// so the target is recomputed with geometric_attitude(..., exact = true) —
// otherwise the "derivative" would miss the motion of Rd.  Inside GTC's
// attitude-override window the target is the reference attitude (which
// carries its exact derivatives).  V_q uses the law's own target (qd with its
// Ωd, Ω̇d); its derivative is whatever the field gives, e.g. with the paper's
// hybrid damping −kΩ Ω (not −kΩ eΩ) it is not −kΩ|eΩ|².
#pragma once

#include "model/scenario.hpp"
#include "model/state.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace quadbench {

// LyapunovFunction and kNumLyapunovFunctions: control/law.hpp (a law lists
// the functions that apply to it).

// Column names in lyapunov.csv: "V1"/"Vdot1", "V2"/"Vdot2", "V_gtc"/"Vdot_gtc",
// "W_gtc"/"Vdot_W_gtc", "V_q"/"Vdot_q".
const char* lyapunov_name(LyapunovFunction f);
const char* lyapunov_derivative_name(LyapunovFunction f);

// Which functions apply to the loop's law (docs/model.md §8): the list its
// registry entry declares (ControlLawInfo::lyapunov) — gtc V1, V2, V_gtc,
// W_gtc; qoatc V_q; hybrid_paper and hybrid_geometric V1, V2, V_q — less
// the position functions V1, V2 when the model is attitude only.
std::vector<LyapunovFunction> applicable_lyapunov_functions(const ClosedLoop& loop);

// ------------------------------------------------------ GTC cross terms --
//
// Lee, Leok & McClamroch, "Geometric tracking control of a quadrotor UAV on
// SE(3)", CDC 2010 (arXiv:1003.2005), Proposition 2.  With Ψ(0) < ψ1 < 1 and
// α = √(ψ1(2 − ψ1)), the function V_gtc is positive definite with a negative
// definite derivative near the origin when
//   (a) c1 < min{ kv(1−α), 4 m kx kv (1−α)² / (kv²(1+α)² + 4 m kx (1−α)), √(kx m) }
//   (b) c2 < min{ kΩ, 4 kΩ kR λm(J)² / (kΩ² λM(J) + 4 kR λm(J)²), √(kR λm(J)) }
//   (c) λm(W2) > 4‖W12‖² / λm(W1)   (the coupling condition; a gain condition)
// with W1 = [[c1 kx(1−α)/m, −c1 kv(1+α)/(2m)], [−c1 kv(1+α)/(2m), kv(1−α) − c1]],
// W2 = [[c2 kR/λM, −c2 kΩ/(2λm)], [−c2 kΩ/(2λm), kΩ − c2]],
// W12 = [[c1 B/m, 0], [B + kx ex_max, 0]], B ≥ ‖m g e3 + m ẍd‖.
// Diagonal Kx, Kv enter conservatively: kx → min kx_i in (a) and the W1
// diagonal, kv → min kv_i where it helps and max kv_i where it hurts (the
// kv² and off-diagonal terms), kx → max kx_i in W12.
struct LeeCondition {
  bool holds = false;
  double lhs = 0.0, rhs = 0.0;  // holds ⇔ lhs < rhs for (a), (b); lhs > rhs for (c)
};

struct CrossTerms {
  double c1 = 0.0, c2 = 0.0;
  bool c1_from_scenario = false, c2_from_scenario = false;
  double psi0 = 0.0;   // Ψ at t0 (attitude error of the GTC target)
  double psi1 = 0.0;   // the ψ1 used (Ψ(0) < ψ1 < 1)
  double alpha = 0.0;  // √(ψ1(2 − ψ1))
  double c1_bound = 0.0, c2_bound = 0.0;  // right-hand sides of (a), (b)
  LeeCondition a, b;
  std::optional<LeeCondition> c;  // filled by analyse_lyapunov (needs B, ex_max of the run)
  double B = 0.0, ex_max = 0.0;
  std::vector<std::string> warnings;  // user-set c1/c2 violating (a)/(b)
  std::vector<std::string> notes;     // everything else worth saying
};

// Defaults c1 = ½·bound(a), c2 = ½·bound(b) unless the scenario sets them;
// ψ1 = min(Ψ0 + 0.01, 0.99) (a note says when Ψ0 is outside Proposition 2's
// region, Ψ0 ≥ 0.99: Lee et al. then need the attitude mode first, Prop. 3).
CrossTerms lee_cross_terms(const ControllerParams& c, const Vehicle& vehicle, double psi0);

// Condition (c) for given cross terms, B and ex_max (fills terms.c).
void check_lee_coupling(const ControllerParams& c, const Vehicle& vehicle, CrossTerms& terms);

// ------------------------------------------------------ pointwise model --

struct LyapunovValues {
  std::array<double, kNumLyapunovFunctions> V{};
  std::array<double, kNumLyapunovFunctions> Vdot{};
  double psi = 0.0;  // Ψ of the GTC target (gtc only)
  Eigen::Vector4d qe = Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);  // (w, x, y, z) of V_q's qe
  double ex_norm = 0.0;
  double reference_force = 0.0;  // ‖m g e3 + m ẍd‖ (for B)
  double operator[](LyapunovFunction f) const { return V[static_cast<int>(f)]; }
  double dot(LyapunovFunction f) const { return Vdot[static_cast<int>(f)]; }
};

// The functions and their derivatives at (t, x) in `mode`, using the closed
// loop's own evaluation (evaluate, or evaluate_naive with naive events).
class LyapunovModel {
 public:
  LyapunovModel(const ClosedLoop& loop, EventHandling events, double c1, double c2);
  LyapunovValues evaluate(double t, const State& x, const Mode& mode) const;
  const std::vector<LyapunovFunction>& functions() const { return functions_; }

 private:
  const ClosedLoop& loop_;
  EventHandling events_;
  double c1_, c2_;
  std::vector<LyapunovFunction> functions_;
};

// ------------------------------------------------------------ run analysis --

struct RateFit {
  double t_start = 0.0, t_end = 0.0;  // the event interval
  long rows = 0;                      // rows used (V > 0, V̇ < 0)
  double t_first = 0.0, t_last = 0.0; // first and last rows used
  std::optional<double> rate;         // λ of V ≈ V0 e^{−λ t} (least squares on log V)
  double log_V_at_first = 0.0;        // the fitted log V at t_first (to draw the line)
};

struct PositiveInterval {
  // Outer bracket of a maximal run of consecutive rows with V̇ > 0 inside one
  // event interval: from the last row before the run (or the interval start)
  // to the first row after it (or the interval end).  first_row/last_row are
  // the rows themselves.
  double start = 0.0, end = 0.0;
  double first_row = 0.0, last_row = 0.0;
  long rows = 0;
  double max_Vdot = 0.0;
};

struct FunctionAnalysis {
  LyapunovFunction function = LyapunovFunction::V1;
  std::vector<double> V, Vdot;  // one per row
  // Smooth pieces of V between events: V_q has a kink where qe.w changes
  // sign (s flips) and, without the sign fix, a jump where the lift of q
  // flips; rows with different `branch` are not differenced together.
  std::vector<int> branch;
  std::vector<RateFit> rate_intervals;
  std::optional<double> overall_rate;  // pooled fit (common slope, one intercept per interval)
  double positive_threshold = 0.0;     // V̇ > this counts as positive
  std::vector<PositiveInterval> positive_intervals;
  // V̇ against the central difference of V on the output grid.
  double fd_floor = 0.0;
  std::optional<double> fd_max_relative_mismatch;
  double fd_worst_t = 0.0;
  long fd_rows_compared = 0;
};

// docs/model.md §10 on a QOATC run with sign_mode = "hysteresis" (qd constant, no
// saturation): V = 2kq(1 − hη) + ½ΩᵀJΩ flows with V̇ = −kΩ|Ω|² and drops by
// exactly 4kqδ at each jump (h·η = −δ there, h⁺η = +δ).
struct HysteresisJump {
  double t = 0.0;
  double V_before = 0.0, V_after = 0.0;  // V in the pre-jump mode (h⁻ = −h⁺) and the row's own
  double drop = 0.0;                     // V_before − V_after
};
struct HysteresisCheck {
  double delta = 0.0;
  double expected_drop = 0.0;  // 4 kq δ
  std::vector<HysteresisJump> jumps;
  // max over the rows of |V̇ + kΩ|eΩ|²| and of kΩ|eΩ|² (the identity's scale).
  double flow_residual = 0.0, flow_scale = 0.0;
  // V(t0) − V(T) − Σ drops against ∫ kΩ|eΩ|² dt (trapezoid on the rows).
  double balance_V = 0.0, balance_dissipated = 0.0;
};

struct LyapunovAnalysis {
  std::vector<double> t;                 // the rows (= trajectory.csv rows)
  std::vector<double> event_times;       // sorted, unique, inside (t0, t_final]
  std::vector<FunctionAnalysis> functions;
  std::optional<CrossTerms> cross_terms; // gtc only
  std::optional<HysteresisCheck> hysteresis;  // qoatc with sign_mode = hysteresis
  std::vector<std::string> warnings;     // cross-term warnings and others
  std::vector<std::string> notes;
  const FunctionAnalysis* find(LyapunovFunction f) const;
};

// The finite-difference cross-check.  D V is the fourth-order five-point
// central difference of the sampled V on the output grid (stencils that
// cross an event or mode change, a non-uniform spacing, or a kink of V_q are
// skipped); the mismatch at a row is |V̇ − D V| / max(|V̇|, floor) with
// floor = kFdFloorFraction · max over the run of |V̇|.  Why a floor: V decays
// by many orders of magnitude, and once |V̇| is below 0.1% of its peak the
// difference of V is dominated by the solver's error in the samples (CVODE's
// interpolated outputs carry ~rtol·|y| noise), not by the model — a purely
// relative comparison there would test the integrator, not the derivative.
// The check needs a grid that resolves the dynamics (truncation ~h⁴ V⁽⁵⁾).
inline constexpr double kFdFloorFraction = 1e-3;
// V̇ counts as positive above kPositiveFraction · max over the run of |V̇|
// (a numerical zero: e.g. V1 = ½|ex|² at an exact hover gives V̇ ~ ±1e-24).
inline constexpr double kPositiveFraction = 1e-12;

// Evaluates every applicable function on the run's rows and analyses it.
LyapunovAnalysis analyse_lyapunov(const ClosedLoop& loop, const RunResult& result);

// lyapunov.csv: t, then V and V̇ columns of the applicable functions.
std::string lyapunov_csv(const LyapunovAnalysis& analysis);
// lyapunov.json.
nlohmann::ordered_json lyapunov_json(const Scenario& scenario, const RunResult& result,
                                     const LyapunovAnalysis& analysis);

}  // namespace quadbench
