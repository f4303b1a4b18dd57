// The integrator family (docs/model.md §5): one typed suite over every fixed-step
// method — exact solutions, tableaux, observed orders, manifold drift, work
// accounting — plus events (located vs naive) and agreement with CVODE.
#include "methods/registry.hpp"
#include "analysis/metrics.hpp"
#include "fixtures.hpp"
#include "integrators/fixed_step.hpp"
#include "integrators/integrator.hpp"
#include "integrators/methods.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

namespace test_integrators {

using namespace quadbench;

// The fixed-step methods of the registry with the facts the typed suite
// checks them against (a new registry line joins every check below).
// Outside the anonymous namespace: the parameterised suite's classes, which
// GoogleTest defines at this namespace, derive from TestWithParam<MethodSpec>.
struct MethodSpec {
  std::string name;
  std::string family;
  int order;
  bool on_group;  // R stays on SO(3) to round-off
  int stages;     // kVariableCount: an iteration decides
  int exponentials;
};

void PrintTo(const MethodSpec& m, std::ostream* os) { *os << m.name; }

namespace {

using quadbench::testing::shipped_scenario;

std::vector<MethodSpec> fixed_step_methods() {
  std::vector<MethodSpec> out;
  for (const IntegratorInfo& info : integrator_registry()) {
    if (!info.fixed_step) continue;
    out.push_back({info.name, info.family, info.order, info.make_kernel()->keeps_rotation(), info.stages,
                   info.exponentials});
  }
  return out;
}
const std::vector<MethodSpec> kMethods = fixed_step_methods();

RunResult run(const Scenario& s, const std::string& integrator, const std::vector<std::string>& = {}) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

// Max position error over the common output grid.
double max_position_error(const RunResult& a, const RunResult& ref) {
  EXPECT_EQ(a.samples.size(), ref.samples.size());
  double e = 0.0;
  for (std::size_t i = 0; i < std::min(a.samples.size(), ref.samples.size()); ++i) {
    EXPECT_EQ(a.samples[i].t, ref.samples[i].t);
    e = std::max(e, (a.samples[i].x.p - ref.samples[i].x.p).norm());
  }
  return e;
}

// Least-squares slope of log(error) against log(h).
double fitted_order(const std::vector<double>& hs, const std::vector<double>& errors) {
  const std::size_t n = hs.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = std::log(hs[i]), y = std::log(errors[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

const RunResult& helix_reference() {
  static const RunResult ref = [] {
    Scenario s = shipped_scenario("helix", {"simulation.rtol=1e-13", "simulation.atol=1e-13"});
    return run(s, "cvode-bdf");
  }();
  return ref;
}

// The reference's own uncertainty: BDF against Adams, both at 1e-13.
double helix_reference_uncertainty() {
  static const double u = [] {
    Scenario s = shipped_scenario("helix", {"simulation.rtol=1e-13", "simulation.atol=1e-13"});
    return max_position_error(run(s, "cvode-adams"), helix_reference());
  }();
  return u;
}

// Torque-free rotation of a spherical body: Ω is constant, R(t) = R0·exp(tΩ).
Scenario constant_rate_scenario() {
  Scenario s = quadbench::testing::attitude_regulation_scenario();
  s.vehicle.inertia = Mat3::Identity() * 0.01;
  s.controller.kq = 0.0;
  s.controller.kOmega = 0.0;
  s.initial.attitude = lie::exp(Vec3(0.3, -0.2, 1.0));
  s.initial.angular_velocity = Vec3(0.7, -1.1, 2.3);
  s.simulation.t_final = 5.0;
  s.simulation.output_step = 0.5;
  s.simulation.dt = 0.01;
  return s;
}

}  // namespace

class FixedStepMethod : public ::testing::TestWithParam<MethodSpec> {};

TEST_P(FixedStepMethod, ConstantBodyRateHasExactSolution) {
  const MethodSpec m = GetParam();
  const Scenario s = constant_rate_scenario();
  const RunResult r = run(s, m.name);
  ASSERT_TRUE(r.completed()) << r.reason;
  double worst_angle = 0.0, worst_orth = 0.0;
  for (const Sample& smp : r.samples) {
    const Mat3 exact = s.initial.attitude * lie::exp(smp.t * s.initial.angular_velocity);
    worst_angle = std::max(worst_angle, (smp.x.R - exact).norm());
    worst_orth = std::max(worst_orth, lie::orthonormality_error(smp.x.R));
    ASSERT_LT((smp.x.w - s.initial.angular_velocity).norm(), 1e-13);
  }
  const std::string& name = m.name;
  if (m.family == "group" && m.exponentials > 0) {
    // The exponential of a constant body rate is exact (lgvi's Cayley
    // update is not: it turns by asin(h|Ω|) per step, an O(h²) error).
    EXPECT_LT(worst_angle, 1e-12) << name;
  }
  if (m.on_group) {
    // Round-off only: each exponential (or Cayley factor) is orthogonal to
    // ~1 ulp, and with a constant rate every step multiplies by the same
    // factor, so its error adds up coherently: allow 2 eps per factor.
    const double factors = static_cast<double>(std::max(r.counters.exponentials, r.counters.steps));
    EXPECT_LT(worst_orth, std::max(1e-13, 2.0 * std::numeric_limits<double>::epsilon() * factors))
        << name << ": " << factors << " factors";
  }
  if (!m.on_group && m.order == 1) {
    EXPECT_GT(worst_orth, 1e-3) << name << " should drift visibly off SO(3)";
  }
}

TEST_P(FixedStepMethod, ObservedOrderOnHelixMatchesNominal) {
  // Helix: a time-dependent closed loop.  Steps halve in the asymptotic range;
  // the smallest errors stay far above the reference's uncertainty (~1e-11).
  const MethodSpec m = GetParam();
  const std::vector<double> hs = {0.02, 0.01, 0.005, 0.0025};
  std::vector<double> errors;
  for (double h : hs) {
    Scenario s = shipped_scenario("helix", {"simulation.dt=" + std::to_string(h)});
    const RunResult r = run(s, m.name);
    ASSERT_TRUE(r.completed()) << r.reason;
    errors.push_back(max_position_error(r, helix_reference()));
    ASSERT_GT(errors.back(), 10 * helix_reference_uncertainty())
        << "error too close to the reference uncertainty";
  }
  const double p = fitted_order(hs, errors);
  EXPECT_NEAR(p, m.order, 0.25) << m.name << " errors " << errors[0] << " " << errors[1] << " "
                                << errors[2] << " " << errors[3];
}

TEST_P(FixedStepMethod, WorkIsCountedPerStage) {
  const MethodSpec m = GetParam();
  Scenario s = shipped_scenario("helix", {"simulation.dt=0.01"});
  const RunResult r = run(s, m.name);
  ASSERT_TRUE(r.completed()) << r.reason;
  EXPECT_EQ(r.counters.steps, 1000);
  if (m.stages == kVariableCount) {
    // An iteration decides: at least one evaluation per step.
    EXPECT_GT(r.counters.rhs_evals, r.counters.steps);
  } else {
    // docs/model.md §12: s·N + 1 (the end-of-step evaluation is the next first stage).
    EXPECT_EQ(r.counters.rhs_evals, static_cast<long>(m.stages) * r.counters.steps + 1);
  }
  EXPECT_EQ(r.counters.field_evals_total, r.counters.rhs_evals);
  EXPECT_EQ(r.counters.exponentials, static_cast<long>(m.exponentials) * r.counters.steps);
  EXPECT_EQ(r.counters.event_iterations, 0);
}

TEST_P(FixedStepMethod, LocatesThrustSaturationEventsLikeCvode) {
  // gtc_flip clips thrust at f_min = 0: two state events.  Every method
  // locates them (the raw command is f_min at the located time to well below
  // what 1e-10 s of motion changes), and the accurate ones agree with CVODE.
  const MethodSpec m = GetParam();
  Scenario s = shipped_scenario("gtc_flip", {"simulation.dt=1e-4"});
  const RunResult r = run(s, m.name);
  ASSERT_TRUE(r.completed()) << r.reason;
  static const RunResult ref =
      run(shipped_scenario("gtc_flip", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}), "cvode-bdf");
  std::vector<double> times, ref_times;
  for (const auto& e : r.events)
    if (e.name == "thrust_min") times.push_back(e.t);
  for (const auto& e : ref.events)
    if (e.name == "thrust_min") ref_times.push_back(e.t);
  ASSERT_EQ(times.size(), 2u);
  ASSERT_EQ(ref_times.size(), 2u);
  const ClosedLoop loop(s);
  for (const auto& e : r.events) {
    if (e.name != "thrust_min") continue;
    const Sample* at = nullptr;
    for (const Sample& smp : r.samples)
      if (smp.t == e.t) at = &smp;
    ASSERT_NE(at, nullptr);
    // |ḟ| ≈ 20 N/s here, so 1e-10 s is 2e-9 N.
    EXPECT_LT(std::abs(loop.evaluate(at->t, at->x, at->mode).control.thrust), 2e-9) << m.name;
  }
  if (m.order >= 3) {
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(times[i], ref_times[i], 1e-10) << m.name;
  } else {
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(times[i], ref_times[i], 1e-4) << m.name;
  }
}

INSTANTIATE_TEST_SUITE_P(AllMethods, FixedStepMethod, ::testing::ValuesIn(kMethods),
                         [](const ::testing::TestParamInfo<MethodSpec>& info) {
                           std::string n = info.param.name;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(Integrators, TableauRowsSumToTheirNodes) {
  auto check = [](const auto& tab, const char* name) {
    for (std::size_t i = 0; i < tab.c.size(); ++i) {
      const double row = std::accumulate(tab.a[i].begin(), tab.a[i].end(), 0.0);
      EXPECT_NEAR(row, tab.c[i], 1e-15) << name << " row " << i;
    }
    EXPECT_NEAR(std::accumulate(tab.b.begin(), tab.b.end(), 0.0), 1.0, 1e-15) << name;
  };
  check(kEulerTableau, "euler");
  check(kRK4Tableau, "rk4");
  check(kCrouchGrossman3Tableau, "cg3");
  EXPECT_EQ(kRK4Tableau.c[3], 1.0);  // the c4 = 0 trap (STYLE)
}

// euler-paper computes Algorithm 4's quaternion update on R (R·cay(hΩ/2),
// methods.hpp); the paper's own arithmetic, q ← normalise(q + ½h q⊗(0, Ω)),
// through R → q → R, gives the same step to round-off (from states on SO(3)).
TEST(Integrators, EulerPaperStepIsAlgorithm4QuaternionUpdate) {
  const Scenario s = shipped_scenario("hybrid_flip");
  const ClosedLoop loop(s);
  const RunResult r = run(s, "rk4");
  ASSERT_TRUE(r.completed()) << r.reason;
  const auto kernel = make_step_kernel("euler-paper");
  ASSERT_NE(kernel, nullptr);
  int checked = 0;
  for (std::size_t k = 0; k < r.samples.size(); k += 50) {
    Sample smp = r.samples[k];
    // euler-paper's states are on SO(3); rk4's drift off it (~1e-14 here),
    // which the round trip through q would silently project away.
    smp.x.R = lie::project_to_so3(smp.x.R);
    Counters counters;
    const Mode mode = smp.mode;
    const FieldContext field(loop, mode, false, counters);
    const Tangent f0 = field(smp.t, smp.x);
    for (const double h : {1e-3, 1e-2, 0.1}) {
      State next;
      kernel->step(field, smp.t, h, smp.x, f0, next);
      const Vec3 w = smp.x.w + h * f0.w_dot;
      const Eigen::Quaterniond q = lie::quat_from_matrix(smp.x.R);
      const Eigen::Quaterniond omega(0.0, w.x(), w.y(), w.z());
      const Eigen::Quaterniond q_next =
          Eigen::Quaterniond(q.coeffs() + (0.5 * h) * (q * omega).coeffs()).normalized();
      const Vec3 v = smp.x.v + h * f0.v_dot;
      EXPECT_LT((next.R - q_next.toRotationMatrix()).norm(), 2e-15) << "t " << smp.t << " h " << h;
      EXPECT_EQ(next.w, w);
      EXPECT_EQ(next.v, v);
      EXPECT_EQ(next.p, smp.x.p + h * v);
      ++checked;
    }
  }
  EXPECT_GE(checked, 30);
}

TEST(Integrators, CommutatorFree4TableauAddsUpToRk4OnRn) {
  // cf4's exponentials commute on R^n: stage i's total weights (its own row
  // plus its base stage's) and the two update rows' sum must be RK4's
  // tableau — rows summing to the nodes, the order-4 weights.  The kernel
  // runs from this very table.
  const auto& cf = kCommutatorFree4Tableau;
  EXPECT_EQ(cf.order, kRK4Tableau.order);
  std::array<std::array<double, 4>, 4> total{};
  for (int i = 0; i < 4; ++i) {
    ASSERT_LT(cf.base[i], i) << "stage " << i << " starts from a later stage";
    for (int j = 0; j < 4; ++j) {
      if (j >= i) {
        EXPECT_EQ(cf.a[i][j], 0.0) << "stage " << i << " uses F" << j + 1 << " (explicit method)";
      }
      total[i][j] = cf.a[i][j] + (cf.base[i] < 0 ? 0.0 : total[cf.base[i]][j]);
      EXPECT_NEAR(total[i][j], kRK4Tableau.a[i][j], 1e-15) << "stage " << i << ", F" << j + 1;
    }
    EXPECT_NEAR(std::accumulate(total[i].begin(), total[i].end(), 0.0), cf.c[i], 1e-15) << "stage " << i;
    EXPECT_EQ(cf.c[i], kRK4Tableau.c[i]) << "node " << i;
  }
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(cf.b[0][j] + cf.b[1][j], kRK4Tableau.b[j], 1e-15) << "weight " << j + 1;
  // Both update rows are consistent on their own (each a half step's worth).
  for (const auto& row : cf.b) EXPECT_NEAR(std::accumulate(row.begin(), row.end(), 0.0), 0.5, 1e-15);
}

TEST(Integrators, GroupMethodsStayOnSO3AndBeatFlatRk4OnHelix) {
  // Every method that keeps R on SO(3) does so on helix; the order-4 group
  // methods are at least as accurate as the flat order-4 one at equal h.
  std::map<std::string, double> err;
  double flat4 = -1.0;
  for (const MethodSpec& m : kMethods) {
    Scenario s = shipped_scenario("helix", {"simulation.dt=0.005"});
    const RunResult r = run(s, m.name);
    ASSERT_TRUE(r.completed()) << m.name;
    err[m.name] = max_position_error(r, helix_reference());
    if (m.family == "flat" && !m.on_group && m.order == 4) flat4 = err[m.name];
    if (m.on_group) {
      double orth = 0.0;
      for (const Sample& smp : r.samples) orth = std::max(orth, lie::orthonormality_error(smp.x.R));
      EXPECT_LT(orth, 1e-12) << m.name;
    }
  }
  ASSERT_GT(flat4, 0.0) << "no flat order-4 method in the registry";
  int group4 = 0;
  for (const MethodSpec& m : kMethods) {
    if (m.family != "group" || m.order != 4) continue;
    ++group4;
    EXPECT_LE(err[m.name], flat4) << m.name;
  }
  EXPECT_GE(group4, 2);
}

TEST(Integrators, LocatedEventsKeepOrderNaiveSwitchingLosesIt) {
  // hybrid_flip with steps that do not divide the switch times 1, 4, 8 s.
  const RunResult ref =
      run(shipped_scenario("hybrid_flip", {"simulation.rtol=1e-13", "simulation.atol=1e-13"}), "cvode-bdf");
  const std::vector<double> hs = {0.006, 0.003, 0.0015};
  std::vector<double> located, naive;
  for (double h : hs) {
    const std::string dt = "simulation.dt=" + std::to_string(h);
    located.push_back(max_position_error(run(shipped_scenario("hybrid_flip", {dt}), "rk4"), ref));
    naive.push_back(max_position_error(
        run(shipped_scenario("hybrid_flip", {dt, "simulation.events=\"naive\""}), "rk4"), ref));
  }
  EXPECT_GE(fitted_order(hs, located), 3.5);
  EXPECT_NEAR(fitted_order(hs, naive), 1.0, 0.25);
  EXPECT_GT(naive.back(), 1000 * located.back());
}

TEST(Integrators, TimeEventsLandExactlyAndBallisticIdentityHoldsForEveryMethod) {
  for (const MethodSpec& m : kMethods) {
    const RunResult r = run(shipped_scenario("hybrid_flip", {"simulation.dt=0.007"}), m.name);
    ASSERT_TRUE(r.completed()) << m.name;
    const Sample *s4 = nullptr, *s8 = nullptr;
    for (const Sample& smp : r.samples) {
      if (smp.t == 4.0) s4 = &smp;
      if (smp.t == 8.0) s8 = &smp;
    }
    ASSERT_NE(s4, nullptr) << m.name;
    ASSERT_NE(s8, nullptr) << m.name;
    const double T = 4.0, g = 9.81;
    const Vec3 p = s4->x.p + T * s4->x.v - 0.5 * g * T * T * Vec3::UnitZ();
    const Vec3 v = s4->x.v - g * T * Vec3::UnitZ();
    // Exact for methods of order ≥ 2 (the flight is a quadratic in t); the
    // Euler variants miss p by at most ½ g T h (p from the old or new v).
    if (m.order >= 2) {
      EXPECT_LT((s8->x.p - p).norm() / p.norm(), 1e-8) << m.name;
    } else {
      EXPECT_LE((s8->x.p - p).norm(), 0.5 * g * T * 0.007 * (1 + 1e-9)) << m.name;
      EXPECT_GT((s8->x.p - p).norm(), 0.1 * 0.5 * g * T * 0.007) << m.name;
    }
    EXPECT_LT((s8->x.v - v).norm() / v.norm(), 1e-8) << m.name;
  }
}

TEST(Integrators, UnknownNameListsValidOnes) {
  try {
    find_integrator("rk5");
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    for (const IntegratorInfo& info : integrator_registry())
      EXPECT_NE(msg.find(" " + info.name), std::string::npos) << info.name;
  }
  // The registry is consistent: unique names, a kernel exactly for the
  // fixed-step methods, every entry constructible, the roles registered.
  std::set<std::string> names;
  for (const IntegratorInfo& info : integrator_registry()) {
    EXPECT_TRUE(names.insert(info.name).second) << info.name << " twice";
    EXPECT_EQ(static_cast<bool>(info.make_kernel), info.fixed_step) << info.name;
    EXPECT_NE(info.make(), nullptr) << info.name;
    EXPECT_GE(info.order, info.order_min) << info.name;
    EXPECT_GT(info.order_min, 0) << info.name;
  }
  EXPECT_GE(kMethods.size(), 8u);
  for (const char* role : {kScenarioDefaultIntegrator, kReferenceIntegrator, kCrossCheckIntegrator})
    EXPECT_TRUE(names.count(role)) << role;
}

TEST(Integrators, NaiveModeAppliesToCvodeToo) {
  const RunResult located = run(shipped_scenario("hybrid_flip"), "cvode-bdf");
  const RunResult naive = run(shipped_scenario("hybrid_flip", {"simulation.events=\"naive\""}), "cvode-bdf");
  ASSERT_TRUE(naive.completed()) << naive.reason;
  EXPECT_TRUE(naive.events.empty());
  EXPECT_EQ(located.events.size(), 3u);
  EXPECT_GT(max_position_error(naive, located), 1e-7);
}

TEST(Integrators, ArkodeErkLocatesEventsAndConvergesWithTolerance) {
  // Adaptive explicit RK (Dormand–Prince 5(4)) on the same driver as CVODE.
  static const RunResult ref =
      run(shipped_scenario("gtc_flip", {"simulation.rtol=1e-12", "simulation.atol=1e-12"}), "cvode-bdf");
  std::vector<double> errors;
  for (const char* tol : {"1e-6", "1e-8", "1e-10"}) {
    const RunResult r = run(shipped_scenario("gtc_flip", {std::string("simulation.rtol=") + tol,
                                                  std::string("simulation.atol=") + tol}),
                            "arkode-erk");
    ASSERT_TRUE(r.completed()) << r.reason;
    errors.push_back(compare_to_reference(r.samples, ref.samples).pos_max);  // rows matched by time
    if (std::string(tol) == "1e-10") {
      ASSERT_EQ(r.events.size(), ref.events.size());
      for (std::size_t i = 0; i < r.events.size(); ++i) {
        EXPECT_EQ(r.events[i].name, ref.events[i].name);
        // Located by the driver on ARKODE's cubic interpolant (docs/model.md §12):
        // 1.9e-10 s from CVODE at 1e-12, measured; the state itself is only
        // 1e-10-accurate here.
        EXPECT_NEAR(r.events[i].t, ref.events[i].t, 1e-9) << r.events[i].name;
      }
    }
  }
  EXPECT_LT(errors[1], errors[0]);
  EXPECT_LT(errors[2], errors[1]);
  EXPECT_LT(errors[2], 1e-6);
  // Projection is a CVODE BDF option only: refused, not ignored.
  Scenario s = shipped_scenario("helix", {"simulation.project=true"});
  const ClosedLoop loop(s);
  EXPECT_THROW(find_integrator("arkode-erk").make()->run(loop, RunSettings::from(s.simulation)),
               std::invalid_argument);
}

namespace {

// docs/model.md §12's cost rule with outputs inside the steps: helix at dt 0.04 with
// rows every 0.01 s (three interpolated rows per step).
TEST_P(FixedStepMethod, OutputsInsideStepsCostNoFieldEvaluation) {
  const MethodSpec m = GetParam();
  Scenario s = shipped_scenario("helix", {"simulation.dt=0.04", "simulation.output_step=0.01"});
  const RunResult r = run(s, m.name);
  ASSERT_TRUE(r.completed()) << r.reason;
  EXPECT_EQ(r.counters.steps, 250);
  if (m.stages == kVariableCount) {
    // An iteration decides the cost: the same as with rows at the step ends only.
    const RunResult at_steps = run(shipped_scenario("helix", {"simulation.dt=0.04", "simulation.output_step=0.04"}), m.name);
    EXPECT_EQ(r.counters.field_evals_total, at_steps.counters.field_evals_total) << m.name;
  } else {
    EXPECT_EQ(r.counters.field_evals_total, static_cast<long>(m.stages) * r.counters.steps + 1) << m.name;
  }
  EXPECT_EQ(r.counters.dense_output_evals, 0);
  EXPECT_EQ(r.samples.size(), 1001u);
  // Rows at step ends reuse the end-of-step evaluation; the three rows
  // inside each step pay one output evaluation each, counted apart.
  EXPECT_EQ(r.counters.output_evals, 750);
}

// The interpolant on helix at dt 0.04: the error on the output grid is
// within 2× of the error at the step points (docs/model.md §12), for the order-3+
// methods whose step error is not far below the interpolant's.
TEST_P(FixedStepMethod, InterpolatedRowsAreAsAccurateAsStepPoints) {
  const MethodSpec m = GetParam();
  if (m.order < 3) GTEST_SKIP() << "first-order methods: the interpolant is far more accurate than the steps";
  Scenario s = shipped_scenario("helix", {"simulation.dt=0.04", "simulation.output_step=0.01"});
  const RunResult r = run(s, m.name);
  ASSERT_TRUE(r.completed()) << r.reason;
  const RunResult& ref = helix_reference();
  ASSERT_EQ(r.samples.size(), ref.samples.size());
  double at_steps = 0.0, everywhere = 0.0;
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    const double err = (r.samples[i].x.p - ref.samples[i].x.p).norm();
    everywhere = std::max(everywhere, err);
    if (i % 4 == 0) at_steps = std::max(at_steps, err);
  }
  EXPECT_LE(everywhere, 2.0 * at_steps) << m.name;
}

}  // namespace

}  // namespace test_integrators
