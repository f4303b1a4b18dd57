// Reference signals: piecewise-smooth scalar profiles and the attitude
// reference built from Euler Z-Y-X angles.
//
// Every discontinuity of a profile (a step, the ends of a ramp) sits at a
// breakpoint.  The closed loop turns breakpoints into time events (docs/model.md §4);
// which side of a breakpoint a term is on is decided by the event "segment"
// (how many breakpoints have been passed), never by comparing t inside a
// step, so each integrator sees a smooth field between events.
#pragma once

#include "model/scenario.hpp"

#include <Eigen/Geometry>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace quadbench {

// Value and the first four time derivatives of a scalar signal.
struct Jet {
  std::array<double, 5> d{};  // d[k] = k-th derivative
  Jet& operator+=(const Jet& o) {
    for (int k = 0; k < 5; ++k) d[k] += o.d[k];
    return *this;
  }
};

// The sorted, de-duplicated breakpoint times of a scenario.  segment k means
// "breakpoints 0..k-1 have been passed".
class Schedule {
 public:
  Schedule() = default;
  explicit Schedule(std::vector<double> times);  // sorts and de-duplicates
  const std::vector<double>& times() const { return times_; }
  int size() const { return static_cast<int>(times_.size()); }
  // Index of a breakpoint time (it must be one of the times).
  int index_of(double t) const;
  // Segment a time belongs to when switching naively on t (paper Algorithm
  // 4's `if 4 < t < 8`): the number of breakpoints strictly before t.
  int naive_segment(double t) const;

 private:
  std::vector<double> times_;
};

// sin and cos of the last angle asked for, so that the sine and cosine terms
// of one evaluation of a reference share them when their arguments are the
// same number (the helix's y = 0.4 sin πt and z = 0.6 cos πt: one libm
// sincos instead of two).  Compared bit for bit: ±0 are different angles
// here (sin(−0) = −0).  A reference without such a pair pays a little for
// the memo, and choosing at construction whether to use one was worse
// (bench/FIELD_SPEEDUP.md, 'reference/profile.hpp').
class TrigMemo {
 public:
  void sin_cos(double a, double& s, double& c) {
    if (std::bit_cast<std::uint64_t>(a) != arg_bits_) {
      arg_bits_ = std::bit_cast<std::uint64_t>(a);
      s_ = std::sin(a);
      c_ = std::cos(a);
    }
    s = s_;
    c = c_;
  }

 private:
  // No angle yet: NaN's bits are no angle's.  s_ and c_ are written before
  // they are read, so not zero-filled (two stores an evaluation).
  std::uint64_t arg_bits_ = std::bit_cast<std::uint64_t>(std::numeric_limits<double>::quiet_NaN());
  double s_, c_;
};

// A profile compiled against a schedule: terms with their breakpoint indices.
class CompiledProfile {
 public:
  CompiledProfile() = default;
  CompiledProfile(const ScalarProfile& profile, const Schedule& schedule);
  // `trig` may be shared by the profiles of one reference evaluated at t.
  Jet evaluate(double t, int segment, TrigMemo& trig) const;
  Jet evaluate(double t, int segment) const {
    TrigMemo trig;
    return evaluate(t, segment, trig);
  }
  bool is_constant() const { return terms_.empty(); }

 private:
  struct Term {
    ProfileTerm term;
    int start_index = -1;  // breakpoint index of term.start (-1: none)
    int end_index = -1;    // breakpoint index of term.end (-1: none)
  };
  double offset_ = 0.0;
  std::vector<Term> terms_;
};

// Breakpoints a profile contributes (starts and ends of timed terms).
void collect_breakpoints(const ScalarProfile& profile, std::vector<double>& out);

// Desired attitude with its body-frame rate and acceleration.
struct AttitudeTarget {
  Mat3 R = Mat3::Identity();
  // The desired quaternion.  From Euler angles it is built from the half
  // angles (paper Eq. 27), so it is continuous along the reference and a
  // 360° roll ends at qd = −1: what QOATC without the sign fix unwinds.
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Vec3 omega = Vec3::Zero();      // Ωd, desired body frame
  Vec3 omega_dot = Vec3::Zero();  // Ω̇d
};

// Euler Z-Y-X angles (with first and second derivatives) to (Rd, Ωd, Ω̇d).
// Ω = W(η) η̇ with W the matrix of paper Eq. 6 for Z-Y-X angles.  With
// `need_matrix` false Rd is left at identity (the hybrid paper law's stage
// evaluations: it steers by qd, and Rd feeds only its output columns).
AttitudeTarget attitude_from_euler(const Jet& roll, const Jet& pitch, const Jet& yaw, bool need_matrix = true);

}  // namespace quadbench
