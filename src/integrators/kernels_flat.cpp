// The flat family's kernels (integrators/methods.hpp): euler and rk4
// (ExplicitRungeKutta), rk4-proj (ProjectedKernel) and euler-paper.  Their
// step() functions are compiled here and only here: methods.hpp declares
// the two ExplicitRungeKutta instances extern, so no other file
// instantiates and optimises the flattened steps again.
#include "integrators/methods.hpp"

namespace quadbench {

template <const auto& Tab>
void ExplicitRungeKutta<Tab>::step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                                   State& x1) const {
  with_motors(f, [&](auto motors) {
    std::array<Rate, S> k;  // not zero-filled: every entry is written before it is read
    k[0].set(x, f0, motors);
    if constexpr (S > 1) {
      State Yi;
      [&]<std::size_t... I>(std::index_sequence<I...>) {
        ((combine<I + 1>(x, h, k, Yi, motors), k[I + 1].set(Yi, f(t + Tab.c[I + 1] * h, Yi), motors)), ...);
      }(std::make_index_sequence<S - 1>{});
    }
    combine<S>(x, h, k, x1, motors);
  });
}

template class ExplicitRungeKutta<kEulerTableau>;
template class ExplicitRungeKutta<kRK4Tableau>;

void ProjectedKernel::step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                           State& x1) const {
  inner_->step(f, t, h, x, f0, x1);
  x1.R = lie::project_to_so3(x1.R);
}

void EulerPaper::step(const FieldContext& f, double, double h, const State& x, const Tangent& f0, State& next) const {
  const Tangent& F = f0;
  next.w = x.w + h * F.w_dot;
  const Mat3 D = lie::cayley_increment((0.5 * h) * next.w);
  next.R.noalias() = x.R * D;  // R + R·(cay − I); next is not x (StepKernel::step)
  next.R += x.R;
  next.v = x.v + h * F.v_dot;
  next.p = x.p + h * next.v;
  if (f.loop().has_motors()) next.rotor_speed = x.rotor_speed + h * F.rotor_speed_dot;  // once a step
}

}  // namespace quadbench
