// The rotor-level vehicle's allocation and mixers (docs/model.md §15):
// the controller's wrench request [f; M] becomes four rotor thrusts within
// [T_min, T_max] = [k_f ω_min², k_f ω_max²].
//
// Geometry (body x forward, y left, z up): configuration "x" puts rotor i
// at ℓ/√2·(1, 1, 0), (1, −1, 0), (−1, −1, 0), (−1, 1, 0); "plus" at
// ℓ·(1, 0, 0), (0, −1, 0), (−1, 0, 0), (0, 1, 0).  spin s_i = +1: rotor i's
// reaction torque about body +z is +c·T_i, c = k_m / k_f.  Then
//   [f; M] = B·T,  B = [1 … 1; y_1 … y_4; −x_1 … −x_4; c s_1 … c s_4].
//
// Mixers: `clip` clamps each rotor of T_d = B⁻¹[f; M] (what the public
// simulators do); `prioritized` keeps roll and pitch first, then the
// collective thrust, then yaw (Faessler, Falanga & Scaramuzza, IEEE RA-L
// 2(2) 2017), in four branches (MixerBranch).  The branch and each rotor's
// clamp are what a located rotor_saturation event switches.
#pragma once

#include "model/scenario.hpp"
#include "model/state.hpp"

#include <Eigen/Core>

#include <array>

namespace quadbench {

using Mat4 = Eigen::Matrix4d;

// Which of the prioritized mixer's steps produced the thrusts (clip:
// unsaturated or clamped only).
enum class MixerBranch {
  unsaturated,         // T = B⁻¹[f; M] within bounds: the request delivered
  yaw_reduced,         // B⁻¹[f; Mx; My; λ Mz], λ ∈ [0, 1) the largest within bounds
  collective_shifted,  // B⁻¹[f; Mx; My; 0] + δ·1, δ of least |δ|: roll and pitch kept
  clamped,             // centred on the bounds' midpoint, then each rotor clamped
};

struct MixerOutput {
  Vec4 thrust = Vec4::Zero();  // T_i (N), within [T_min, T_max]
  MixerBranch branch = MixerBranch::unsaturated;
  // Per rotor: −1 / +1 when the branch's thrust was below T_min / above
  // T_max and was clamped to it, 0 otherwise.
  std::array<int, 4> clamp{0, 0, 0, 0};
  double yaw_scale = 1.0;  // λ (yaw_reduced; 1 otherwise, 0 when yaw was dropped)
  double shift = 0.0;      // δ (collective_shifted, clamped), N per rotor
  // The rotor whose bound decided λ (yaw_reduced) or δ (collective_shifted)
  // and that bound (−1: T_min, +1: T_max); the rotors of T⁰'s least and
  // greatest thrust (clamped's centring); −1 / 0 where not used.
  int bound_rotor = -1;
  int bound_side = 0;
  int low_rotor = -1;
  int high_rotor = -1;
};

// The piece of the mixer's piecewise-affine map that holds at a request:
// with the piece fixed, the thrusts are an affine function of [f; M]
// (Mixer::thrust_in), so a field that uses it is smooth.  The piece is the
// mode's (docs/model.md §15); it changes only where one of its margins
// (Mixer::margins) crosses zero, the located event rotor_saturation.
struct MixerPiece {
  MixerBranch branch = MixerBranch::unsaturated;
  // clip, and the prioritized mixer's clamped branch: −1 / +1 for a rotor
  // held at T_min / T_max, 0 for one that follows the formula.
  std::array<int, 4> clamp{0, 0, 0, 0};
  int bound_rotor = -1;  // yaw_reduced, collective_shifted (MixerOutput)
  int bound_side = 0;
  int low_rotor = -1;  // clamped
  int high_rotor = -1;
  bool operator==(const MixerPiece&) const = default;
};

// Margins per piece: clip and unsaturated use 8 (two per rotor), the
// prioritized branches at most 12 (Mixer::margins).
inline constexpr int kMixerMargins = 12;
inline constexpr int kClipMargins = 8;
// Every margin carries this slack (in units of T_max − T_min): two rotors
// equal by symmetry (a pure roll puts rotors 1 and 4 at one thrust) make a
// margin that is zero up to round-off on a whole interval, which without it
// would fire on the round-off's sign.  The mode then differs from the exact
// mixer by at most 1e-12 (T_max − T_min) in a rotor's thrust.
inline constexpr double kMixerMarginSlack = 1e-12;

// The rotor speed of hover, T_i = m g / 4 on every rotor: √(m g / (4 k_f)),
// clamped to [ω_min, ω_max] (a vehicle that cannot hover starts at its
// limit).  The motor states' default start (docs/model.md §15).
double hover_rotor_speed(const Vehicle& vehicle);

class Mixer {
 public:
  explicit Mixer(const RotorSpec& spec);

  const RotorSpec& spec() const { return spec_; }
  // B and its inverse (computed once; B is invertible for ℓ > 0, c ≠ 0 and
  // a spin pattern that sums to zero).
  const Mat4& allocation() const { return allocation_; }
  const Mat4& allocation_inverse() const { return inverse_; }
  // The rotor positions r_i in the body frame (z = 0).
  const std::array<Vec3, 4>& rotor_positions() const { return positions_; }
  double thrust_min() const { return thrust_min_; }
  double thrust_max() const { return thrust_max_; }

  // [f; Mx; My; Mz] of thrusts T.
  Vec4 wrench(const Vec4& thrust) const { return allocation_ * thrust; }
  // The thrusts for the request (f, M) by the spec's mixer.  Allocates
  // nothing (a field evaluation calls it).
  MixerOutput mix(double f, const Vec3& M) const;
  // ω_cmd,i = √(T_i / k_f), with T_i below 0 read as 0: a piece's formula
  // may leave a rotor at T_min = 0 by up to kMixerMarginSlack·(T_max − T_min)
  // on the wrong side, where the square root would be NaN.
  Vec4 speed_command(const Vec4& thrust) const;

  // The piece mix() takes at the request r = [f; Mx; My; Mz].
  MixerPiece piece_of(const Vec4& request) const;
  // The thrusts of piece p at r: mix()'s wherever p is r's piece, and the
  // same affine formula (clamped flags held) beyond it.  Allocates nothing.
  Vec4 thrust_in(const MixerPiece& p, const Vec4& request) const;
  // margin_count(p.mixer) values g (O(1): thrust over T_max − T_min, plus
  // kMixerMarginSlack), all ≥ 0 while p is r's piece; p changes where one
  // falls through zero.  Unused slots of a piece read 1.
  void margins(const MixerPiece& p, const Vec4& request, double* g) const;
  int margin_count() const { return spec_.mixer == MixerKind::clip ? kClipMargins : kMixerMargins; }
  // How many of p's margins are below zero at r: 0 where p still holds
  // (sampled control's piece, docs/model.md §16).  Allocates nothing.
  int margins_crossed(const MixerPiece& p, const Vec4& request) const;
  // The piece past margin `slot` of p at r (r on, or just across, the
  // margin's zero).  clip: that rotor's clamp state changes, the others'
  // stay.  prioritized: r is moved along the margin's gradient until the
  // margin reads −1e-9 (then −1e-11, −1e-13, for the first piece that also
  // holds at r) and classified there (piece_of), so a root located to
  // round-off never leaves the old piece in place.
  MixerPiece piece_across(const MixerPiece& p, const Vec4& request, int slot) const;
  // Per rotor, −1 / +1 when piece p holds it at T_min / T_max, 0 otherwise
  // (the time saturated of summary.json).
  std::array<int, 4> at_bound(const MixerPiece& p) const;
  // The prioritized mixer's step 2 fails (no λ ∈ [0, 1] in bounds) where
  // this is > 0: the gap of the yaw moments μ = λ·Mz all four rotors allow,
  // in thrust units over T_max − T_min (continuous in r).
  double yaw_infeasibility(const Vec4& request) const;

 private:
  MixerOutput clip(const Vec4& request) const;
  MixerOutput prioritized(double f, const Vec3& M) const;
  bool within(const Vec4& thrust) const;
  void mark_clamps(MixerOutput& out) const;

  RotorSpec spec_;
  std::array<Vec3, 4> positions_;
  Mat4 allocation_ = Mat4::Zero();
  Mat4 inverse_ = Mat4::Zero();
  double thrust_min_ = 0.0, thrust_max_ = 0.0;
};

}  // namespace quadbench
