// Counter-based random numbers (docs/model.md §14): sweeps draw their samples from
// here and the sensor model (issue 13) its noise, so the one generator lives
// below both (nothing below app/ includes sweep/).
//
// A sweep must give sample i the same values whatever the thread count, the
// MPI rank count or the order in which samples run.  A stateful generator
// shared between samples cannot do that, so every number is a pure function
// of (seed, sample index, draw number): three rounds of the SplitMix64
// finaliser (Steele, Lea & Flood 2014).  The mappings to distributions are
// written out here rather than taken from <random>, whose distributions are
// implementation-defined and differ between standard libraries (docs/model.md §14).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace quadbench {

// SplitMix64's output function applied to z + γ (γ = 2⁶⁴/φ).
constexpr std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The 64 random bits of draw `draw` of sample `index` under `seed`.  Each
// argument goes through a full SplitMix64 round before the next is mixed in,
// so neighbouring seeds, indices and draw numbers give unrelated streams.
constexpr std::uint64_t random_bits(std::uint64_t seed, std::uint64_t index, std::uint64_t draw) {
  return splitmix64(splitmix64(splitmix64(seed) ^ index) ^ draw);
}

// A uniform double in [0, 1): the top 53 bits times 2⁻⁵³ (docs/model.md §14).
constexpr double to_unit(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

// The random numbers of one sample.  Draw numbers are explicit so that a
// sweep can give each varied key its own block of draws: adding a key never
// shifts the numbers another key receives.
class SampleStream {
 public:
  SampleStream(std::uint64_t seed, std::uint64_t index) : seed_(seed), index_(index) {}

  double uniform(std::uint64_t draw) const { return to_unit(random_bits(seed_, index_, draw)); }
  std::uint64_t bits(std::uint64_t draw) const { return random_bits(seed_, index_, draw); }

  // Box–Muller from draws `draw` and `draw + 1` (the cosine branch only, so
  // one normal consumes exactly two draws).  1 − u lies in (0, 1]: the log
  // is finite.
  double normal(std::uint64_t draw) const {
    const double u1 = 1.0 - uniform(draw);
    const double u2 = uniform(draw + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

  // A rotation uniform in Haar measure (Shoemake 1992, "Uniform random
  // rotations", Graphics Gems III) from draws `draw` … `draw + 2`.  Shoemake
  // writes q = (x, y, z, w) = (√(1−u1) sin 2πu2, √(1−u1) cos 2πu2,
  // √u1 sin 2πu3, √u1 cos 2πu3); this keeps his (x, y, z, w) and returns it
  // as Eigen's scalar-first Hamilton quaternion w + xi + yj + zk (docs/model.md §1).
  // Any fixed reordering would be uniform too (S³'s measure is invariant
  // under permutations of coordinates); this one is the one used, always.
  Eigen::Quaterniond uniform_so3(std::uint64_t draw) const {
    const double u1 = uniform(draw), u2 = uniform(draw + 1), u3 = uniform(draw + 2);
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    const double t2 = 2.0 * std::numbers::pi * u2, t3 = 2.0 * std::numbers::pi * u3;
    return Eigen::Quaterniond(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
  }

  // A direction uniform on the unit sphere S² from draws `draw` … `draw + 1`:
  // z uniform on [−1, 1], azimuth uniform (Archimedes' hat-box theorem).
  Eigen::Vector3d uniform_s2(std::uint64_t draw) const {
    const double z = 1.0 - 2.0 * uniform(draw);
    const double phi = 2.0 * std::numbers::pi * uniform(draw + 1);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
  }

 private:
  std::uint64_t seed_;
  std::uint64_t index_;
};

}  // namespace quadbench
