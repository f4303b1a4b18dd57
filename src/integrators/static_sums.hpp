// Compile-time loops over a Butcher tableau's entries, shared by the
// fixed-step kernels (methods.hpp) and the adaptive pairs
// (dormand_prince.cpp, dop853.cpp): every coefficient is a constant, zero
// weights are dropped at compile time, and a stage sum is one Eigen
// expression, so each stage rate is read once per packet and the sum is
// stored once (the pairs' runtime loops, U.setZero() then U += (h·a_ij)·K_j
// per nonzero a_ij, loaded and stored the 12 or 18 numbers of U once per
// term; bench/FIELD_SPEEDUP.md, 'integrators/dormand_prince.cpp').
#pragma once

#include <array>
#include <cstddef>
#include <type_traits>
#include <utility>

namespace quadbench {

// f(integral_constant<I>) for I = 0..N−1 in order.
template <std::size_t N, class F>
constexpr void static_for(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::integral_constant<std::size_t, I>{}), ...);
  }(std::make_index_sequence<N>{});
}

// The indices j < N whose weight W{}(j) is nonzero, in order; W is a
// stateless type with a constexpr operator()(int) (a tableau row).
template <int N, class W>
constexpr auto nonzero_indices() {
  constexpr int count = [] {
    int c = 0;
    for (int j = 0; j < N; ++j) c += W{}(j) != 0.0;
    return c;
  }();
  std::array<int, count> terms{};
  int m = 0;
  for (int j = 0; j < N; ++j)
    if (W{}(j) != 0.0) terms[m++] = j;
  return terms;
}

// Weight types for weighted_sum over constexpr tables: row i of a 2-D
// array (a tableau's a_ij, a dense-output row), and a 1-D array's entries
// (b, error weights).
template <const auto& Table, int i>
struct TableRow {
  constexpr double operator()(int j) const { return Table[i][j]; }
};
template <const auto& Entries>
struct TableEntries {
  constexpr double operator()(int j) const { return Entries[j]; }
};

// out = Σ_j (h·w_j)·K_j over the nonzero weights of the row W among j < N,
// left to right in j (the rounding of summing term by term from the first
// term), as one expression.  At least one weight must be nonzero.
template <int N, class W, class Vec, std::size_t S>
inline void weighted_sum(double h, const std::array<Vec, S>& K, Vec& out) {
  static constexpr auto terms = nonzero_indices<N, W>();
  static_assert(terms.size() > 0, "a row without a nonzero weight");
  [&]<std::size_t... Q>(std::index_sequence<Q...>) {
    out = (... + ((h * W{}(terms[Q])) * K[terms[Q]]));
  }(std::make_index_sequence<terms.size()>{});
}

}  // namespace quadbench
