// The group family's explicit kernels (integrators/methods.hpp): lie-euler
// and rkmk4 (RungeKuttaMuntheKaas), cg3 (CrouchGrossman) and cf4
// (CommutatorFree4).  Their step() functions are compiled here and only
// here: methods.hpp declares the template instances extern, so no other file
// instantiates and optimises the flattened steps again.
#include "integrators/methods.hpp"

namespace quadbench {

template <const auto& Tab>
void RungeKuttaMuntheKaas<Tab>::step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                                     State& x1) const {
  with_motors(f, [&](auto motors) {
    // Stage rates K_i as Tangents with u̇ = dexpinv(U_i, F_i) in `omega`; the
    // first is f0 itself (u̇ = Ω at U = 0), not a copy (K[0] stays unused).
    std::array<Tangent, S> K;
    const auto rate = [&](auto j) -> const Tangent& {
      if constexpr (j == 0)
        return f0;
      else
        return K[j];
    };
    State Yi;
    GroupIncrement U;
    static_for<S - 1>([&](auto stage) {
      constexpr std::size_t i = stage + 1;
      weighted_increment<i>(h, [](auto j) { return Tab.a[i][j]; }, rate, U, motors);
      apply(x, U, Yi, motors);
      K[i] = f(t + Tab.c[i] * h, Yi);
      K[i].omega = lie::dexpinv(U.u, K[i].omega);
    });
    weighted_increment<S>(h, [](auto j) { return Tab.b[j]; }, rate, U, motors);
    f.count_exponentials(S);
    apply(x, U, x1, motors);
  });
}

template class RungeKuttaMuntheKaas<kEulerTableau>;
template class RungeKuttaMuntheKaas<kRK4Tableau>;

template <const auto& Tab>
void CrouchGrossman<Tab>::step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                               State& x1) const {
  with_motors(f, [&](auto motors) {
    std::array<Tangent, S> F;
    F[0] = f0;
    State Yi;
    static_for<S - 1>([&](auto stage) {
      constexpr std::size_t i = stage + 1;
      compose<i>(x, h, [](auto j) { return Tab.a[i][j]; }, F, Yi, motors);
      F[i] = f(t + Tab.c[i] * h, Yi);
    });
    compose<S>(x, h, [](auto j) { return Tab.b[j]; }, F, x1, motors);
    f.count_exponentials(exponentials());
  });
}

template class CrouchGrossman<kCrouchGrossman3Tableau>;

void CommutatorFree4::step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                           State& x1) const {
  with_motors(f, [&](auto motors) {
    std::array<Tangent, 4> F;
    std::array<State, 4> Y;
    F[0] = f0;
    static_for<3>([&](auto stage) {
      constexpr int i = stage + 1;
      if constexpr (tab.base[i] < 0)
        advance<i, i>(x, F, h, Y[i], motors);
      else
        advance<i, i>(Y[tab.base[i]], F, h, Y[i], motors);
      F[i] = f(t + tab.c[i] * h, Y[i]);
    });
    // y⁺ = y·exp(A)·exp(B): the two exponentials' quaternions multiplied,
    // one matrix product (lie::right_multiply); p, v, Ω add A's then B's part.
    GroupIncrement A, B;
    increment<4, 4>(F, h, A, motors);
    increment<5, 4>(F, h, B, motors);
    x1.p = (x.p + A.p) + B.p;
    x1.v = (x.v + A.v) + B.v;
    x1.w = (x.w + A.w) + B.w;
    if constexpr (decltype(motors)::value) x1.rotor_speed = (x.rotor_speed + A.r) + B.r;
    x1.R = x.R;
    lie::right_multiply(x1.R, lie::quat_exp(A.u) * lie::quat_exp(B.u));
    f.count_exponentials(5);
  });
}

}  // namespace quadbench
