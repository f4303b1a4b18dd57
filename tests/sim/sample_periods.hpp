// The sample periods of controller.rate (docs/model.md §16), for the tests of
// sampled control with and without rotors.
#pragma once

#include <algorithm>
#include <cmath>

namespace quadbench::testing {

// The sample period a row at t lies in (k with t_k <= t < t_{k+1}), and
// whether t is, to round-off, the sample instant t_k itself.
inline long period_of(double t, double rate, bool& at_sample) {
  const double k = std::floor(t * rate + 1e-9);
  at_sample = std::abs(t - k / rate) <= 1e-12 * std::max(1.0, t);
  return static_cast<long>(k);
}

}  // namespace quadbench::testing
