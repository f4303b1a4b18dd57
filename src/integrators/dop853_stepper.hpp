// Dormand & Prince 8(5,3), Hairer's DOP853 (Hairer, Nørsett & Wanner,
// Solving ODEs I, 2nd ed., §II.5 and §II.10; the code dop853.f of
// E. Hairer and G. Wanner): 12 stages, the end-of-step
// evaluation f(t + h, y_{n+1}) made on acceptance and reused as the next
// step's first stage (12 evaluations per accepted step, 11 per rejected),
// and its 7th-order continuous extension contd8, which needs 3 more stages.
// The coefficients are dop853.f's, as transcribed in SciPy's
// dop853_coefficients.py
// (https://github.com/scipy/scipy/blob/main/scipy/integrate/_ivp/dop853_coefficients.py)
// and checked against dop853.f's PARAMETER lists; Σ a_ij = c_i,
// Σ b_i c_i^k = 1/(k+1) for k ≤ 7 and Σ er_i = Σ (b_i − bhh_i) = 0 hold to
// 1e-15.
//
// Group form (rkmk853): the increments live in the algebra, as in rkmk45
// (integrators/rk_increment.hpp):
//   U_i = h Σ_j a_ij K_j,  Y_i = y·exp(U_i),  F_i = f(t + c_i h, Y_i),
//   K_i = dexpinv_{−U_i}(Ω(F_i))  (exact, body-frame right action),
// and p, v, Ω add (K_i = F_i).  y⁺ = y·exp(U), U = h Σ b_i K_i.  RKMK in
// the chart u ↦ y·exp(u) is the classical method applied to the ODE of u,
// so it keeps order 8, and R stays on SO(3) to round-off.
// Flat form (dp853): the same tableau on the 18 numbers of pack(x) (22 with
// the rotor speeds of motor lag, docs/model.md §15).
//
// Error (dop853.f): err5 = h Σ er_i K_i and err3 = h Σ (b_i − bhh_i) K_i,
// each scaled per component by sk = atol + rtol·max(|y_n|, |y_{n+1}|) (for
// the algebra components |y| := 1), S5 = Σ (err5/sk)², S3 = Σ (err3/sk)²,
// err = S5 / sqrt(n·(S5 + 0.01·S3)): the 5th-order estimate, kept from
// being too optimistic at large steps by the 3rd-order one.
// Step control (dop853.f): fac = err^(1/8 − 0.2β) / err_old^β, limited to
// hnew/h ∈ [0.333, 6] with safety 0.9; after a rejection the step does not
// grow.  β = 0, dop853.f's default (its Lund stabilisation is there, off;
// dopri5.f uses 0.04).  First step: Hairer's estimate for order 8 (one
// extra evaluation, counted).
//
// Dense output (contd8), in the algebra for the group form (y_n → 0):
//   u(θ) = θ(r1 + θ'(r2 + θ(r3 + θ'(r4 + θ(r5 + θ'(r6 + θ r7)))))), θ' = 1 − θ,
//   r1 = U, r2 = hK_1 − U, r3 = U − hK_13 − r2, r4+k = h Σ_j d_kj K_j (k = 0..3),
// over the 13 stages and 3 more (c = 0.1, 0.2, 7/9) that are computed only
// when the step is interpolated (an output time inside it or an event
// located in it), once per step, and counted as dense_output_evals.
//
// The stepper is a template over the form (group or flat) and motor lag
// (docs/model.md §15); each motor case is instantiated in a file of its
// own, dop853.cpp without and dop853_motors.cpp with the rotor
// speeds, so that the 18-number path compiles in a file as large as it was
// before motors existed (and is inlined as it was).
#pragma once

#include "integrators/adaptive_rk.hpp"
#include "integrators/static_sums.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace quadbench::dop853 {

inline constexpr int kStages = 12;    // the step's own
inline constexpr int kFsal = 12;      // index of the stage at (t + h, y_{n+1})
inline constexpr int kExtended = 16;  // + the FSAL stage + contd8's three

// c_i (dop853.f: C2 … C16; c_13 = 1 is the FSAL stage at y_{n+1}).
inline constexpr std::array<double, kExtended> c = {0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01, 0.118350341907227396726757197510, 0.281649658092772603273242802490, 0.333333333333333333333333333333, 0.25, 0.307692307692307692307692307692, 0.651282051282051282051282051282, 0.6, 0.857142857142857142857142857142, 1.0, 1.0, 0.1, 0.2, 0.777777777777777777777777777778};
// a_ij, row i = stage i (0-based); row 12 is b (the FSAL stage sits at
// y_{n+1}); rows 13–15 are contd8's three extra stages (A141 … A1615).
inline constexpr double a[kExtended][kExtended] = {
    {},
    {5.26001519587677318785587544488e-2},
    {1.97250569845378994544595329183e-2, 5.91751709536136983633785987549e-2},
    {2.95875854768068491816892993775e-2, 0, 8.87627564304205475450678981324e-2},
    {2.41365134159266685502369798665e-1, 0, -8.84549479328286085344864962717e-1, 9.24834003261792003115737966543e-1},
    {3.7037037037037037037037037037e-2, 0, 0, 1.70828608729473871279604482173e-1, 1.25467687566822425016691814123e-1},
    {3.7109375e-2, 0, 0, 1.70252211019544039314978060272e-1, 6.02165389804559606850219397283e-2, -1.7578125e-2},
    {3.70920001185047927108779319836e-2, 0, 0, 1.70383925712239993810214054705e-1, 1.07262030446373284651809199168e-1, -1.53194377486244017527936158236e-2, 8.27378916381402288758473766002e-3},
    {6.24110958716075717114429577812e-1, 0, 0, -3.36089262944694129406857109825, -8.68219346841726006818189891453e-1, 2.75920996994467083049415600797e1, 2.01540675504778934086186788979e1, -4.34898841810699588477366255144e1},
    {4.77662536438264365890433908527e-1, 0, 0, -2.48811461997166764192642586468, -5.90290826836842996371446475743e-1, 2.12300514481811942347288949897e1, 1.52792336328824235832596922938e1, -3.32882109689848629194453265587e1, -2.03312017085086261358222928593e-2},
    {-9.3714243008598732571704021658e-1, 0, 0, 5.18637242884406370830023853209, 1.09143734899672957818500254654, -8.14978701074692612513997267357, -1.85200656599969598641566180701e1, 2.27394870993505042818970056734e1, 2.49360555267965238987089396762, -3.0467644718982195003823669022},
    {2.27331014751653820792359768449, 0, 0, -1.05344954667372501984066689879e1, -2.00087205822486249909675718444, -1.79589318631187989172765950534e1, 2.79488845294199600508499808837e1, -2.85899827713502369474065508674, -8.87285693353062954433549289258, 1.23605671757943030647266201528e1, 6.43392746015763530355970484046e-1},
    {5.42937341165687622380535766363e-2, 0, 0, 0, 0, 4.45031289275240888144113950566, 1.89151789931450038304281599044, -5.8012039600105847814672114227, 3.1116436695781989440891606237e-1, -1.52160949662516078556178806805e-1, 2.01365400804030348374776537501e-1, 4.47106157277725905176885569043e-2},
    {5.61675022830479523392909219681e-2, 0, 0, 0, 0, 0, 2.53500210216624811088794765333e-1, -2.46239037470802489917441475441e-1, -1.24191423263816360469010140626e-1, 1.5329179827876569731206322685e-1, 8.20105229563468988491666602057e-3, 7.56789766054569976138603589584e-3, -8.298e-3},
    {3.18346481635021405060768473261e-2, 0, 0, 0, 0, 2.83009096723667755288322961402e-2, 5.35419883074385676223797384372e-2, -5.49237485713909884646569340306e-2, 0, 0, -1.08347328697249322858509316994e-4, 3.82571090835658412954920192323e-4, -3.40465008687404560802977114492e-4, 1.41312443674632500278074618366e-1},
    {-4.28896301583791923408573538692e-1, 0, 0, 0, 0, -4.69762141536116384314449447206, 7.68342119606259904184240953878, 4.06898981839711007970213554331, 3.56727187455281109270669543021e-1, 0, 0, 0, -1.39902416515901462129418009734e-3, 2.9475147891527723389556272149, -9.15095847217987001081870187138}};
// The 5th-order error estimator (ER1, ER6 … ER12) and the 3rd-order
// weights (BHH1 … BHH3: err3 = h Σ (b_i − bhh_i) K_i, bhh_i on stages 1, 9, 12).
inline constexpr std::array<double, kStages> er = {0.1312004499419488073250102996e-1, 0, 0, 0, 0, -0.1225156446376204440720569753e+1, -0.4957589496572501915214079952, 0.1664377182454986536961530415e+1, -0.3503288487499736816886487290, 0.3341791187130174790297318841, 0.8192320648511571246570742613e-1, -0.2235530786388629525884427845e-1};
inline constexpr std::array<double, kStages> bhh = {0.244094488188976377952755905512, 0, 0, 0, 0, 0, 0, 0, 0.733846688281611857341361741547, 0, 0, 0.220588235294117647058823529412e-1};
// contd8's d_ij (D41 … D716): rows 4–7 of the continuous extension.
inline constexpr double d[4][kExtended] = {
    {-0.84289382761090128651353491142e+1, 0, 0, 0, 0, 0.56671495351937776962531783590, -0.30689499459498916912797304727e+1, 0.23846676565120698287728149680e+1, 0.21170345824450282767155149946e+1, -0.87139158377797299206789907490, 0.22404374302607882758541771650e+1, 0.63157877876946881815570249290, -0.88990336451333310820698117400e-1, 0.18148505520854727256656404962e+2, -0.91946323924783554000451984436e+1, -0.44360363875948939664310572000e+1},
    {0.10427508642579134603413151009e+2, 0, 0, 0, 0, 0.24228349177525818288430175319e+3, 0.16520045171727028198505394887e+3, -0.37454675472269020279518312152e+3, -0.22113666853125306036270938578e+2, 0.77334326684722638389603898808e+1, -0.30674084731089398182061213626e+2, -0.93321305264302278729567221706e+1, 0.15697238121770843886131091075e+2, -0.31139403219565177677282850411e+2, -0.93529243588444783865713862664e+1, 0.35816841486394083752465898540e+2},
    {0.19985053242002433820987653617e+2, 0, 0, 0, 0, -0.38703730874935176555105901742e+3, -0.18917813819516756882830838328e+3, 0.52780815920542364900561016686e+3, -0.11573902539959630126141871134e+2, 0.68812326946963000169666922661e+1, -0.10006050966910838403183860980e+1, 0.77771377980534432092869265740, -0.27782057523535084065932004339e+1, -0.60196695231264120758267380846e+2, 0.84320405506677161018159903784e+2, 0.11992291136182789328035130030e+2},
    {-0.25693933462703749003312586129e+2, 0, 0, 0, 0, -0.15418974869023643374053993627e+3, -0.23152937917604549567536039109e+3, 0.35763911791061412378285349910e+3, 0.93405324183624310003907691704e+2, -0.37458323136451633156875139351e+2, 0.10409964950896230045147246184e+3, 0.29840293426660503123344363579e+2, -0.43533456590011143754432175058e+2, 0.96324553959188282948394950600e+2, -0.39177261675615439165231486172e+2, -0.14972683625798562581422125276e+3}};

constexpr double b(int j) { return a[kFsal][j]; }

// DOP853 on the adaptive stepper base (adaptive_rk.hpp), in the group
// (Group = true) or the flat form.
template <bool Group, bool Motors>
class Dop853Stepper final : public rk::AdaptiveRkStepper<Group, Motors, kExtended, Dop853Stepper<Group, Motors>> {
  using Base = rk::AdaptiveRkStepper<Group, Motors, kExtended, Dop853Stepper<Group, Motors>>;
  using typename Base::Increment;
  using Base::apply, Base::field_, Base::K_, Base::U_, Base::t0_, Base::t1_, Base::x0_, Base::x1_,
      Base::x_try_, Base::e1_, Base::h_last_, Base::dense_ready_, Base::atol_, Base::rtol_, Base::evaluate_end;

 public:
  static constexpr int kOrder = 8;
  // dop853.f's defaults: SAFE, FAC1, FAC2, BETA; EXPO1 = 1/8 − 0.2·BETA.
  static constexpr rk::StepControl kControl = {1.0 / 8.0 - 0.2 * 0.0, 0.0, 0.9, 0.333, 6.0};

  explicit Dop853Stepper(double fixed_step) : Base(fixed_step) {}

  // Stages 2–12 and y⁺ = y ⊕ h Σ b_i K_i; the end evaluation waits for
  // acceptance (on_accept).
  double trial(double h, double t_end) {
    static_for<kStages - 1>([&](auto s) {
      constexpr int i = s + 1;
      stage<i>(h, i == kStages - 1 ? t_end : t0_ + c[i] * h);
    });
    weighted_sum<kFsal, TableRow<a, kFsal>>(h, K_, U_);
    x_try_ = apply(x0_, U_);
    if (!all_finite(x_try_)) return HUGE_VAL;
    return this->at_fixed_step() ? 0.0 : error_norm(h);
  }
  // Accepted: the end evaluation, the next step's first stage.
  void on_accept(double t_end) { evaluate_end(t_end, x_try_); }

  void interpolate(double t, State& x) override {
    if (!Stepper::inside_step(t, t0_, x0_, t1_, x1_, x)) return;
    if (!dense_ready_) prepare_dense();
    const double th = (t - t0_) / (t1_ - t0_);
    const double th1 = 1.0 - th;
    const Increment u =
        th * (U_ + th1 * (r_[0] + th * (r_[1] + th1 * (r_[2] + th * (r_[3] + th1 * (r_[4] + th * r_[5]))))));
    x = apply(x0_, u);
  }

 private:
  // Each stage sum is one expression over its row's nonzero entries
  // (static_sums.hpp), as in the fixed-step kernels and dormand_prince.cpp;
  // the 3rd-order error weights b_i − bhh_i as a weight type of their own.
  struct Error3 {
    constexpr double operator()(int j) const { return b(j) - bhh[j]; }
  };
  // Stage i at time t: K_i from the field at y ⊕ h Σ a_ij K_j.
  template <int i>
  void stage(double h, double t) {
    Increment U;
    weighted_sum<i, TableRow<a, i>>(h, K_, U);
    const State Y = apply(x0_, U);
    K_[i] = Base::C::rate(Y, (*field_)(t, Y), U);
  }

  // dop853.f's error: the 5th-order estimate weighted by the 3rd-order one.
  double error_norm(double h) const {
    Increment e5, e3;
    weighted_sum<kStages, TableEntries<er>>(1.0, K_, e5);
    weighted_sum<kStages, Error3>(1.0, K_, e3);
    Increment scale;
    Base::C::error_scales(x0_, x_try_, atol_, rtol_, scale);
    constexpr int n = Base::C::kDim;
    double s5 = 0.0, s3 = 0.0;
    for (int k = 0; k < n; ++k) {
      s5 += (e5(k) / scale(k)) * (e5(k) / scale(k));
      s3 += (e3(k) / scale(k)) * (e3(k) / scale(k));
    }
    double deno = s5 + 0.01 * s3;
    if (deno <= 0.0) deno = 1.0;
    return std::abs(h) * s5 * std::sqrt(1.0 / (n * deno));
  }

  // contd8's coefficients for the last step: the FSAL stage's rate and the
  // three extra stages (counted as dense-output evaluations), once per step.
  void prepare_dense() {
    const double h = h_last_;
    K_[kFsal] = Base::C::rate(x1_, e1_->tangent, U_);
    {
      const FieldContext::DenseOutputScope scope(*field_);
      static_for<kExtended - kFsal - 1>([&](auto s) {
        constexpr int i = kFsal + 1 + s;
        stage<i>(h, t0_ + c[i] * h);
      });
    }
    r_[0] = h * K_[0] - U_;
    r_[1] = U_ - h * K_[kFsal] - r_[0];
    static_for<4>([&](auto k) { weighted_sum<kExtended, TableRow<d, k>>(h, K_, r_[2 + k]); });
    dense_ready_ = true;
  }

  std::array<Increment, 6> r_;  // r2 … r7 of the interpolant above
};

}  // namespace quadbench::dop853
