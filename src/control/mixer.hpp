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

#include <Eigen/Core>

#include <array>

namespace quadbench {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;

enum class RotorConfiguration { x, plus };
enum class MixerKind { clip, prioritized };

// [vehicle.rotors] (docs/model.md §15).
struct RotorSpec {
  RotorConfiguration configuration = RotorConfiguration::x;
  double arm_length = 0.0;               // ℓ (m)
  std::array<int, 4> spin{1, -1, 1, -1};  // s_i ∈ {+1, −1}
  double thrust_coefficient = 0.0;       // k_f (N/(rad/s)²)
  double torque_coefficient = 0.0;       // k_m (N·m/(rad/s)²)
  double speed_min = 0.0;                // ω_min (rad/s)
  double speed_max = 0.0;                // ω_max (rad/s)
  double time_constant = 0.0;            // τ (s): 0 = rotor speed follows its command
  MixerKind mixer = MixerKind::clip;
};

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
};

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
  // ω_cmd,i = √(T_i / k_f).
  Vec4 speed_command(const Vec4& thrust) const;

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
