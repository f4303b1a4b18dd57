// The fixed-step methods of docs/model.md §5, as step kernels over compile-time
// tableaux.  State conventions: "flat" methods see y = pack(x) ∈ R^18 and
// integrate Ṙ = R·hat(Ω) entry by entry (R drifts off SO(3)); "group"
// methods move R by right multiplication with exponentials of body-frame
// increments (R stays on SO(3) to round-off) and act additively on
// p, v, Ω — so on R^n each reduces to its underlying Runge–Kutta method.
// The rotor speeds (State::rotor_speed, docs/model.md §15) are Euclidean
// like p, v, Ω in every method, carried by the same sums when the loop has
// motor lag.  Each kernel's step is compiled twice, with and without them
// (with_motors, chosen once a step): without, they are zero in every state
// and no kernel touches them, so the 18-number path does the arithmetic it
// did before motors existed.
#pragma once

#include "integrators/fixed_step.hpp"
#include "integrators/static_sums.hpp"
#include "lie/so3.hpp"
#include "model/state.hpp"

#include <array>
#include <type_traits>
#include <utility>

namespace quadbench {

// body(std::true_type{}) when the loop has motor lag (ClosedLoop::has_motors),
// body(std::false_type{}) otherwise: the kernels' helpers take the type as
// their `motors` argument and test it with `if constexpr`.
template <class Body>
inline void with_motors(const FieldContext& f, Body&& body) {
  if (f.loop().has_motors())
    body(std::true_type{});
  else
    body(std::false_type{});
}

// An explicit Butcher tableau: a strictly lower triangular.
template <int S>
struct Tableau {
  std::array<std::array<double, S>, S> a;
  std::array<double, S> b;
  std::array<double, S> c;
  int order;
};

// Forward Euler: b = (1), c = (0).  Order 1.
inline constexpr Tableau<1> kEulerTableau{{{{0.0}}}, {1.0}, {0.0}, 1};

// Classical RK4 (Kutta 1901): c = (0, ½, ½, 1), b = (⅙, ⅓, ⅓, ⅙).  Order 4.
inline constexpr Tableau<4> kRK4Tableau{
    {{{0.0, 0.0, 0.0, 0.0}, {0.5, 0.0, 0.0, 0.0}, {0.0, 0.5, 0.0, 0.0}, {0.0, 0.0, 1.0, 0.0}}},
    {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0},
    {0.0, 0.5, 0.5, 1.0},
    4};

// Crouch & Grossman (1993), 3 stages, order 3 (docs/model.md §5):
// c = (0, 3/4, 17/24), a21 = 3/4, a31 = 119/216, a32 = 17/108,
// b = (13/51, −2/3, 24/17).
inline constexpr Tableau<3> kCrouchGrossman3Tableau{
    {{{0.0, 0.0, 0.0}, {3.0 / 4.0, 0.0, 0.0}, {119.0 / 216.0, 17.0 / 108.0, 0.0}}},
    {13.0 / 51.0, -2.0 / 3.0, 24.0 / 17.0},
    {0.0, 3.0 / 4.0, 17.0 / 24.0},
    3};

// The kernels' step() functions are [[gnu::flatten]]: everything they call
// but the field is inlined into them.  GCC's inliner otherwise leaves small
// pieces out of line as a kernel grows (the group increments' sums,
// all_finite, Eigen's 3-vector assignments), and the calls cost more than
// the arithmetic they wrap (bench/FIELD_SPEEDUP.md, 'methods.hpp').
//
// static_for (static_sums.hpp) loops over a compile-time tableau's
// entries, so `if constexpr` drops the zero weights and every coefficient
// is a constant, not a load from a copied tableau (bench/FIELD_SPEEDUP.md,
// 'methods.hpp').  The group methods accumulate term by term with it
// (weighted_increment);
// ExplicitRungeKutta instead needs its nonzero indices as a pack
// (nonzero_terms), to write x + Σ as one Eigen expression per block (one
// pass); summing into the stage term by term would make a pass per term,
// and summing the terms before adding x, as the group sums do, rounds
// differently (the flat methods' bytes would move).

// ------------------------------------------------------------ flat RK --

// Explicit Runge–Kutta in the flat embedding (R as 9 numbers).
//   euler: Tableau kEulerTableau, order 1, 1 field evaluation per step.
//   rk4:   Tableau kRK4Tableau,   order 4, 4 field evaluations per step.
// No projection: |RᵀR − I| grows like the method's local error.
// Reference: Hairer, Nørsett & Wanner, Solving ODEs I, §II.1.
//
// The arithmetic is that of the 18-number packing, entry by entry, but done
// on the state's own blocks: a stage's rate is its tangent (ṗ, v̇, Ω̇) and
// Ṙ = R·hat(Ω), so nothing is packed into 18 numbers and unpacked again
// (bench/FIELD_SPEEDUP.md, 'methods.hpp').  The tableau is a template
// argument, so the zero weights are skipped at compile time and each stage
// sum is one expression per block
// (x + c₁k₁ + c₂k₂ + …, left to right: the rounding of summing term by term,
// hence the same bytes, in one pass instead of one per term).
template <const auto& Tab>
class ExplicitRungeKutta final : public StepKernel {
  static constexpr int S = static_cast<int>(Tab.b.size());

 public:
  [[gnu::flatten]] void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                              State& x1) const override;
  int stages() const override { return S; }
  int exponentials() const override { return 0; }
  bool keeps_rotation() const override { return false; }

 private:
  // A stage's rate in the state's shape.  No default member initialisers
  // (Tangent's and State's zero-fill 12 and 18 numbers each, and every
  // entry here is written before it is read).
  struct Rate {
    Vec3 p, v, w;
    Mat3 R;
    Vec4 r;  // with motors only
    template <class Motors>
    void set(const State& y, const Tangent& F, Motors) {
      p = F.p_dot;
      v = F.v_dot;
      R = rotation_rate(y.R, F.omega);
      w = F.w_dot;
      if constexpr (Motors::value) r = F.rotor_speed_dot;
    }
  };
  // Row `Row` of the weights (a's rows for the stages, Row == S: b) and the
  // indices j < Row of its nonzero entries.
  template <int Row>
  static constexpr double weight(int j) {
    if constexpr (Row == S)
      return Tab.b[j];
    else
      return Tab.a[Row][j];
  }
  template <int Row>
  struct RowWeights {
    constexpr double operator()(int j) const { return weight<Row>(j); }
  };
  template <int Row>
  static constexpr auto nonzero_terms() {
    return nonzero_indices<Row == S ? S : Row, RowWeights<Row>>();
  }
  // out = x + Σ_j (h·w_j)·k_j over the row's nonzero weights, in j order
  // (the rotor speeds with motors only).
  template <int Row, class Motors>
  static void combine(const State& x, double h, const std::array<Rate, S>& k, State& out, Motors) {
    static constexpr auto terms = nonzero_terms<Row>();
    if constexpr (terms.empty()) {
      out = x;
    } else {
      [&]<std::size_t... Q>(std::index_sequence<Q...>) {
        out.p = (x.p + ... + ((h * weight<Row>(terms[Q])) * k[terms[Q]].p));
        out.v = (x.v + ... + ((h * weight<Row>(terms[Q])) * k[terms[Q]].v));
        out.R = (x.R + ... + ((h * weight<Row>(terms[Q])) * k[terms[Q]].R));
        out.w = (x.w + ... + ((h * weight<Row>(terms[Q])) * k[terms[Q]].w));
        if constexpr (Motors::value) out.rotor_speed = (x.rotor_speed + ... + ((h * weight<Row>(terms[Q])) * k[terms[Q]].r));
      }(std::make_index_sequence<terms.size()>{});
    }
  }
};

// A kernel followed by the projection of R onto SO(3) (the polar factor,
// lie::project_to_so3).
//   rk4-proj: RK4 + projection; order 4, 4 field evaluations, 1 projection per step.
// Reference: Hairer, Lubich & Wanner, Geometric Numerical Integration, §IV.4.
class ProjectedKernel final : public StepKernel {
 public:
  explicit ProjectedKernel(std::unique_ptr<StepKernel> inner) : inner_(std::move(inner)) {}
  void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
            State& x1) const override;
  int stages() const override { return inner_->stages(); }
  int exponentials() const override { return 0; }
  bool keeps_rotation() const override { return true; }

 private:
  std::unique_ptr<StepKernel> inner_;
};

// ------------------------------------------------------- group methods --

// Body-frame increments on SO(3) × R^9 (× R^4 with motors): u acts as
// R·exp(hat(u)), the rest (p, v, Ω and the rotor speeds r) add.
// No default member initialisers: every sum writes its first term whole
// (r with motors only).
struct GroupIncrement {
  Vec3 p, v, u, w;
  Vec4 r;
  static GroupIncrement zero() { return {Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec4::Zero()}; }
};

// d = Σ_{j<N} (h·w(j))·rate(j) over the nonzero weights w(j) (constexpr), in
// j order; a rate is a Tangent whose `omega` is the algebra part's rate.  The
// first term is assigned rather than added to zero, which saves the
// zero-fill and its 12 additions; the values are the same but for the sign
// of an exact zero.
template <int N, class Weight, class RateOf, class Motors>
inline void weighted_increment(double h, Weight w, RateOf rate, GroupIncrement& d, Motors) {
  bool first = true;
  static_for<N>([&](auto j) {
    if constexpr (w(j) != 0.0) {
      const double s = h * w(j);
      const Tangent& r = rate(j);
      if (first) {
        d.p = s * r.p_dot;
        d.v = s * r.v_dot;
        d.u = s * r.omega;
        d.w = s * r.w_dot;
        if constexpr (Motors::value) d.r = s * r.rotor_speed_dot;
        first = false;
      } else {
        d.p += s * r.p_dot;
        d.v += s * r.v_dot;
        d.u += s * r.omega;
        d.w += s * r.w_dot;
        if constexpr (Motors::value) d.r += s * r.rotor_speed_dot;
      }
    }
  });
  if (first) d = GroupIncrement::zero();
}

// y = x ⊕ d (y must not be x); the rotor speeds with motors only.
template <class Motors>
inline void apply(const State& x, const GroupIncrement& d, State& y, Motors) {
  y.p = x.p + d.p;
  y.v = x.v + d.v;
  y.R.noalias() = x.R * lie::exp(d.u);
  y.w = x.w + d.w;
  if constexpr (Motors::value) y.rotor_speed = x.rotor_speed + d.r;
}

// Runge–Kutta–Munthe-Kaas (Munthe-Kaas 1998) on SO(3) × R^9:
//   U_i = h Σ_j a_ij K_j,  Y_i = y·exp(U_i),  F_i = f(t + c_i h, Y_i),
//   K_i = dexpinv(U_i, F_i)  (R^n parts: K_i = F_i),
//   y⁺ = y·exp(h Σ_i b_i K_i).
// dexpinv(u, v) = v + ½ u×v + (1/12) u×(u×v) (sign for the body-frame right
// action Ṙ = RΩ^; truncation O(h⁴) keeps order 4).
//   lie-euler: Euler tableau — R⁺ = R·exp(hΩ); order 1; 1 evaluation, 1 exponential.
//   rkmk4:     RK4 tableau; order 4; 4 evaluations, 4 exponentials per step.
template <const auto& Tab>
class RungeKuttaMuntheKaas final : public StepKernel {
  static constexpr int S = static_cast<int>(Tab.b.size());

 public:
  [[gnu::flatten]] void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                              State& x1) const override;
  int stages() const override { return S; }
  int exponentials() const override { return S; }
  bool keeps_rotation() const override { return true; }
};

// Crouch–Grossman (Crouch & Grossman 1993; Owren & Marthinsen 1999): frozen
// vector fields composed by exponentials in stage order on the right:
//   Y_i = y·exp(h a_i1 F_1)···exp(h a_i,i−1 F_i−1),  y⁺ = y·exp(h b_1 F_1)···exp(h b_S F_S).
//   cg3: 3 stages, order 3; 3 evaluations, 6 exponentials per step.
// A product of two or more exponentials is formed as the product of their
// unit quaternions and applied by one matrix product (lie::right_multiply),
// because cg3's six R·exp(·) were a large part of its step
// (bench/FIELD_SPEEDUP.md, 'methods.hpp').
template <const auto& Tab>
class CrouchGrossman final : public StepKernel {
  static constexpr int S = static_cast<int>(Tab.b.size());

 public:
  [[gnu::flatten]] void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                              State& x1) const override;
  int stages() const override { return S; }
  int exponentials() const override { return S * (S - 1) / 2 + S; }
  bool keeps_rotation() const override { return true; }

 private:
  // y = x·exp(h w_0 F_0)···exp(h w_{N−1} F_{N−1}) on SO(3), x + Δ on the
  // rest, Δ = Σ_j h w_j F_j summed in j order first and added to x once (the
  // group sums' rounding, weighted_increment).  Adding the terms to x one by
  // one rounds at the size of x once per term; b = (13/51, −2/3, 24/17)
  // makes those roundings large against Δ, and where the increments repeat
  // from step to step (the ballistic phase of hybrid_flip: v̇ = −g e3) they
  // round the same way every step and add up over the T/h steps instead of
  // averaging out: the error curve turned upward as h → 0.
  template <std::size_t N, class Weight, class Motors>
  static void compose(const State& x, double h, Weight w, const std::array<Tangent, S>& F, State& y, Motors) {
    Vec3 dp, dv, dw;
    [[maybe_unused]] Vec4 dr;  // with motors only
    static_for<N>([&](auto j) {
      const double s = h * w(j);
      if constexpr (j == 0) {
        dp = s * F[j].p_dot;
        dv = s * F[j].v_dot;
        dw = s * F[j].w_dot;
        if constexpr (Motors::value) dr = s * F[j].rotor_speed_dot;
      } else {
        dp += s * F[j].p_dot;
        dv += s * F[j].v_dot;
        dw += s * F[j].w_dot;
        if constexpr (Motors::value) dr += s * F[j].rotor_speed_dot;
      }
    });
    y.p = x.p + dp;
    y.v = x.v + dv;
    y.w = x.w + dw;
    if constexpr (Motors::value) y.rotor_speed = x.rotor_speed + dr;
    if constexpr (N == 1) {
      y.R.noalias() = x.R * lie::exp((h * w(0)) * F[0].omega);
    } else {
      lie::Quat q = lie::quat_exp((h * w(0)) * F[0].omega);
      static_for<N - 1>([&](auto k) { q = q * lie::quat_exp((h * w(k + 1)) * F[k + 1].omega); });
      y.R = x.R;
      lie::right_multiply(y.R, q);
    }
  }
};

// Commutator-free Lie group method of order 4 (Celledoni, Marthinsen &
// Owren 2003), c = (0, ½, ½, 1):
//   Y2 = y·exp(½hF1),  Y3 = y·exp(½hF2),  Y4 = Y2·exp(h(F3 − ½F1)),
//   y⁺ = y·exp(h(¼F1 + ⅙F2 + ⅙F3 − 1/12 F4))·exp(h(−1/12 F1 + ⅙F2 + ⅙F3 + ¼F4)).
// On R^n the exponentials add up to RK4's tableau (the test checks it).
// Stage i starts from stage base[i] (−1: y) and moves by exp(h Σ_j a[i][j] F_j);
// the update applies the rows of `b` in turn, starting from y.
struct CommutatorFreeTableau4 {
  std::array<double, 4> c;
  std::array<int, 4> base;
  std::array<std::array<double, 4>, 4> a;
  std::array<std::array<double, 4>, 2> b;
  int order;
};
inline constexpr CommutatorFreeTableau4 kCommutatorFree4Tableau{
    {0.0, 0.5, 0.5, 1.0},
    {-1, -1, -1, 1},
    {{{0.0, 0.0, 0.0, 0.0}, {0.5, 0.0, 0.0, 0.0}, {0.0, 0.5, 0.0, 0.0}, {-0.5, 0.0, 1.0, 0.0}}},
    {{{0.25, 1.0 / 6.0, 1.0 / 6.0, -1.0 / 12.0}, {-1.0 / 12.0, 1.0 / 6.0, 1.0 / 6.0, 0.25}}},
    4};

//   cf4: order 4; 4 evaluations, 5 exponentials per step.
class CommutatorFree4 final : public StepKernel {
  static constexpr const CommutatorFreeTableau4& tab = kCommutatorFree4Tableau;

 public:
  [[gnu::flatten]] void step(const FieldContext& f, double t, double h, const State& x, const Tangent& f0,
                              State& x1) const override;
  int stages() const override { return 4; }
  int exponentials() const override { return 5; }
  bool keeps_rotation() const override { return true; }

 private:
  // Row 1..3: the stages' a[Row]; 4 and 5: the update's b[0] and b[1].
  template <int Row>
  static constexpr double weight(int j) {
    if constexpr (Row < 4)
      return tab.a[Row][j];
    else
      return tab.b[Row - 4][j];
  }
  // y·exp(h Σ_{j<N} w_j F_j) on SO(3), additive on the rest; zero weights
  // are skipped at compile time.
  template <int Row, int N, class Motors>
  static void increment(const std::array<Tangent, 4>& F, double h, GroupIncrement& d, Motors motors) {
    weighted_increment<N>(
        h, [](auto j) { return weight<Row>(j); }, [&](auto j) -> const Tangent& { return F[j]; }, d, motors);
  }
  template <int Row, int N, class Motors>
  static void advance(const State& x, const std::array<Tangent, 4>& F, double h, State& y, Motors motors) {
    GroupIncrement d;
    increment<Row, N>(F, h, d, motors);
    apply(x, d, y, motors);
  }
};

// The seed paper's Algorithm 4 update, verbatim in its order: forces from the
// current state, then Ω ← Ω + hΩ̇, then q ← normalise(q + h·½ q⊗(0, Ω_new))
// (docs/paper.md §2 sign), then v ← v + h v̇, then p ← p + h v_new.  Order 1 (a
// symplectic-Euler-like splitting); 1 evaluation per step, R kept on SO(3).
// The rotor speeds (motor lag, which the paper has not got) take an
// explicit Euler step, ω ← ω + h ω̇, like v.
//
// The quaternion update is computed on R without the round trip
// R → q → R: q + (h/2)·q⊗(0, Ω) = q⊗(1, hΩ/2), and |q⊗p| = |p| for a unit
// q, so normalise(·) = q⊗p̂ with p̂ = (1, hΩ/2)/|(1, hΩ/2)|, whose rotation is
// the Cayley map cay(hΩ/2); hence R⁺ = R·cay(hΩ/2) = R + R·(cay − I).  The
// same number in exact arithmetic, without the round trip's Shepperd
// conversion, two normalisations, quaternion product and matrix of q
// (bench/FIELD_SPEEDUP.md, 'methods.hpp').
class EulerPaper final : public StepKernel {
 public:
  [[gnu::flatten]] void step(const FieldContext& f, double, double h, const State& x, const Tangent& f0,
                              State& next) const override;
  int stages() const override { return 1; }
  int exponentials() const override { return 0; }
  bool keeps_rotation() const override { return true; }
};

// Each instance's step() is compiled once, in its family's file
// (kernels_flat.cpp, kernels_group.cpp); everyone else links to it.
extern template class ExplicitRungeKutta<kEulerTableau>;
extern template class ExplicitRungeKutta<kRK4Tableau>;
extern template class RungeKuttaMuntheKaas<kEulerTableau>;
extern template class RungeKuttaMuntheKaas<kRK4Tableau>;
extern template class CrouchGrossman<kCrouchGrossman3Tableau>;

}  // namespace quadbench
