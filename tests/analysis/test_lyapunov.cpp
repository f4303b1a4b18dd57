// Lyapunov functions (docs/model.md §8): the QOATC energy balance, GTC's decrease on
// the helix, the V̇ > 0 window of the paper's hybrid, the analytic
// derivatives against finite differences along the flow, and the CLI.
#include "methods/registry.hpp"
#include "analysis/lyapunov.hpp"
#include "integrators/integrator.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace test_lyapunov {

using namespace quadbench;
namespace fs = std::filesystem;

namespace {

using quadbench::testing::kScenarios;

struct Analysed {
  Scenario scenario;
  RunResult result;
  LyapunovAnalysis analysis;
};

Analysed analyse(const std::string& name, const std::vector<std::string>& overrides = {}) {
  Analysed a;
  a.scenario = load_scenario(kScenarios + name + ".toml", overrides);
  const ClosedLoop loop(a.scenario);
  a.result = find_integrator(a.scenario.simulation.integrator).make()->run(
      loop, RunSettings::from(a.scenario.simulation));
  a.analysis = analyse_lyapunov(loop, a.result);
  return a;
}

// Composite Simpson on a uniform grid with an even number of intervals
// (every `stride`-th row, so the same rows give the h and 2h estimates).
double simpson(const std::vector<double>& t, const std::vector<double>& f, std::size_t stride) {
  const std::size_t n = (t.size() - 1) / stride;  // intervals
  EXPECT_EQ(n % 2, 0u);
  EXPECT_EQ(n * stride, t.size() - 1);
  const double h = (t.back() - t.front()) / static_cast<double>(n);
  double s = f.front() + f.back();
  for (std::size_t k = 1; k < n; ++k) s += (k % 2 ? 4.0 : 2.0) * f[k * stride];
  return s * h / 3.0;
}

using quadbench::testing::run_quadbench;
using quadbench::testing::slurp;
using CliOutput = quadbench::testing::CommandOutput;
inline CliOutput run_cli(const std::string& args) { return run_quadbench(args); }
State rk4_step(const ClosedLoop& loop, double t, const State& x, const Mode& mode, double h) {
  return quadbench::testing::flow_step(loop, t, x, mode, h);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadbench_lyapunov_" + name);
  fs::remove_all(d);
  return d;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

TEST(Lyapunov, AttitudeRegulationEnergyBalanceAndMonotoneDecrease) {
  // docs/model.md §3.2 / §6 S3b: V̇q = −kΩ|Ω|² exactly, so Vq(0) − Vq(T) = ∫ kΩ|Ω|² dt.
  // A fine output grid (1 ms) makes composite Simpson's error negligible.
  const Analysed a = analyse("attitude_regulation", {"simulation.output_step=0.001"});
  ASSERT_TRUE(a.result.completed()) << a.result.reason;
  const FunctionAnalysis* vq = a.analysis.find(LyapunovFunction::V_q);
  ASSERT_NE(vq, nullptr);
  ASSERT_EQ(a.analysis.functions.size(), 1u);  // attitude only: no position functions
  const double kO = a.scenario.controller.kOmega;
  const auto& rows = a.result.samples;
  ASSERT_EQ(rows.size(), 30001u);
  std::vector<double> dissipation(rows.size());
  double worst_pointwise = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    dissipation[i] = kO * rows[i].x.w.squaredNorm();
    const double rel = std::abs(vq->Vdot[i] + dissipation[i]) / dissipation[i];
    worst_pointwise = std::max(worst_pointwise, rel);
    ASSERT_LT(rel, 1e-9) << "t = " << rows[i].t << " Vdot " << vq->Vdot[i] << " vs " << -dissipation[i];
    ASSERT_LE(vq->Vdot[i], 0.0) << rows[i].t;
    if (i > 0) {
      ASSERT_LE(vq->V[i], vq->V[i - 1]) << "V_q increased at t = " << rows[i].t;
    }
  }
  const double integral = simpson(a.analysis.t, dissipation, 1);
  const double coarse = simpson(a.analysis.t, dissipation, 2);
  const double drop = vq->V.front() - vq->V.back();
  // Simpson's error is ~ (coarse − fine)/15: keep it far below the 1e-8 asked.
  EXPECT_LT(std::abs(coarse - integral) / 15.0, 1e-11 * integral);
  const double residual = std::abs(drop - integral) / integral;
  EXPECT_LT(residual, 1e-8) << "Vq(0) - Vq(T) = " << drop << ", integral = " << integral;
  EXPECT_NEAR(vq->V.front(), 4.68e-2, 0.005e-2);
  EXPECT_LT(vq->V.back(), 1e-10);
  ASSERT_TRUE(vq->overall_rate.has_value());
  EXPECT_GT(*vq->overall_rate, 0.0);
  EXPECT_TRUE(vq->positive_intervals.empty());
  std::printf("[ measured ] attitude_regulation: |Vq(0)-Vq(T) - int kO|W|^2| / int = %.3e "
              "(Simpson error estimate %.3e); max |Vdot_q + kO|W|^2| / kO|W|^2 = %.3e; rate %.6g 1/s\n",
              residual, std::abs(coarse - integral) / 15.0 / integral, worst_pointwise, *vq->overall_rate);
}

TEST(Lyapunov, HelixGtcFunctionDecreasesWithPositiveRateAndMatchesFiniteDifference) {
  const Analysed a = analyse("helix", {"simulation.output_step=0.001"});
  ASSERT_TRUE(a.result.completed()) << a.result.reason;
  ASSERT_EQ(a.analysis.functions.size(), 4u);
  ASSERT_TRUE(a.analysis.cross_terms.has_value());
  const CrossTerms& ct = *a.analysis.cross_terms;
  EXPECT_TRUE(ct.a.holds);
  EXPECT_TRUE(ct.b.holds);
  EXPECT_GT(ct.c1, 0.0);
  EXPECT_GT(ct.c2, 0.0);
  EXPECT_TRUE(a.analysis.warnings.empty());
  const FunctionAnalysis* v = a.analysis.find(LyapunovFunction::V_gtc);
  ASSERT_NE(v, nullptr);
  for (std::size_t i = 1; i < a.analysis.t.size(); ++i) {
    if (a.analysis.t[i] < 1.0) continue;
    ASSERT_LT(v->Vdot[i], 0.0) << a.analysis.t[i];
    ASSERT_LT(v->V[i], v->V[i - 1]) << a.analysis.t[i];
  }
  ASSERT_TRUE(v->overall_rate.has_value());
  EXPECT_GT(*v->overall_rate, 0.0);
  ASSERT_EQ(v->rate_intervals.size(), 1u);  // no events on the helix
  ASSERT_TRUE(v->rate_intervals[0].rate.has_value());
  EXPECT_GT(*v->rate_intervals[0].rate, 0.0);
  ASSERT_TRUE(v->fd_max_relative_mismatch.has_value());
  EXPECT_GT(v->fd_rows_compared, 9000);
  EXPECT_LT(*v->fd_max_relative_mismatch, 1e-4) << "at t = " << v->fd_worst_t;
  // The attitude part decreases too (exact feed-forward: J ėΩ = −kR eR − kΩ eΩ).
  const FunctionAnalysis* w = a.analysis.find(LyapunovFunction::W_gtc);
  ASSERT_NE(w, nullptr);
  ASSERT_TRUE(w->fd_max_relative_mismatch.has_value());
  EXPECT_LT(*w->fd_max_relative_mismatch, 1e-4);
  for (std::size_t i = 0; i < a.analysis.t.size(); ++i) ASSERT_LE(w->Vdot[i], 0.0) << a.analysis.t[i];
  std::printf("[ measured ] helix: V_gtc rate %.6g 1/s, FD mismatch %.3e (at t = %.3f), c1 = %.6g, c2 = %.6g\n",
              *v->overall_rate, *v->fd_max_relative_mismatch, v->fd_worst_t, ct.c1, ct.c2);
}

TEST(Lyapunov, HybridFlipCutoffWindowHasPositivePositionDerivative) {
  const Analysed a = analyse("hybrid_flip");
  ASSERT_TRUE(a.result.completed()) << a.result.reason;
  ASSERT_NE(a.analysis.find(LyapunovFunction::V_q), nullptr);
  ASSERT_EQ(a.analysis.find(LyapunovFunction::V_gtc), nullptr);
  for (LyapunovFunction f : {LyapunovFunction::V1, LyapunovFunction::V2}) {
    const FunctionAnalysis* fa = a.analysis.find(f);
    ASSERT_NE(fa, nullptr);
    bool found = false;
    std::ostringstream listing;
    for (const PositiveInterval& p : fa->positive_intervals) {
      listing << '(' << p.start << ", " << p.end << ") ";
      if (p.start == 4.0 && p.end == 8.0) found = true;
    }
    const std::string listed = listing.str();
    EXPECT_TRUE(found) << lyapunov_name(f) << ": " << listed;
    std::printf("[ measured ] hybrid_flip %s: V-dot > 0 on %s\n", lyapunov_name(f), listed.c_str());
  }
  // The same in lyapunov.json.
  const nlohmann::ordered_json j = lyapunov_json(a.scenario, a.result, a.analysis);
  bool in_json = false;
  for (const auto& p : j["lyapunov"]["V1"]["positive_derivative"]["intervals"])
    if (p["start"] == 4.0 && p["end"] == 8.0) in_json = true;
  EXPECT_TRUE(in_json);
}

TEST(Lyapunov, AnalyticDerivativesMatchFiniteDifferencesAlongTheFlow) {
  struct Case {
    std::string scenario;
    std::vector<std::string> overrides;
    std::vector<double> times;
  };
  const std::vector<Case> cases = {
      {"helix", {}, {0.3, 1.7, 4.2}},
      {"helix", {"controller.feedforward=\"none\""}, {0.3, 1.7, 4.2}},
      {"hybrid_flip", {}, {0.5, 2.0, 5.0, 9.0}},
      {"gtc_flip", {}, {1.0, 2.5}},                      // 2.5: inside the attitude override
      {"hybrid_flip_geometric_tuned", {}, {2.0, 6.0}},
      {"attitude_circular", {}, {2.0}},
  };
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rvec = [&](double scale) -> Vec3 {
    const double a = u(rng), b = u(rng), c = u(rng);
    return Vec3(a, b, c) * scale;
  };
  double worst = 0.0;
  int compared = 0;
  for (const Case& c : cases) {
    const Scenario s = load_scenario(kScenarios + c.scenario + ".toml", c.overrides);
    const ClosedLoop loop(s);
    const LyapunovModel model(loop, EventHandling::located, 0.3, 0.02);
    ASSERT_FALSE(model.functions().empty());
    for (double t : c.times) {
      for (int k = 0; k < 2; ++k) {
        State x;
        x.p = Vec3(0.4 * t, 0.4 * std::sin(3.14159 * t), 0.6 * std::cos(3.14159 * t)) + rvec(0.3);
        x.v = rvec(0.8);
        x.R = lie::exp(rvec(1.2));
        x.w = rvec(1.0);
        const Mode mode = loop.initial_mode(t, x);
        // Five-point difference along the flow: truncation ~h⁴, round-off ~1e-16/h.
        const double h = 1e-4;
        const State xp1 = rk4_step(loop, t, x, mode, h), xm1 = rk4_step(loop, t, x, mode, -h);
        const State xp2 = rk4_step(loop, t, x, mode, 2 * h), xm2 = rk4_step(loop, t, x, mode, -2 * h);
        const LyapunovValues v0 = model.evaluate(t, x, mode);
        const LyapunovValues p1 = model.evaluate(t + h, xp1, mode), m1 = model.evaluate(t - h, xm1, mode);
        const LyapunovValues p2 = model.evaluate(t + 2 * h, xp2, mode),
                             m2 = model.evaluate(t - 2 * h, xm2, mode);
        for (LyapunovFunction f : model.functions()) {
          const double fd = (m2[f] - 8 * m1[f] + 8 * p1[f] - p2[f]) / (12 * h);
          const double exact = v0.dot(f);
          ASSERT_TRUE(std::isfinite(exact)) << c.scenario << " " << lyapunov_name(f);
          const double scale = std::max({std::abs(exact), std::abs(v0[f]), 1e-3});
          worst = std::max(worst, std::abs(exact - fd) / scale);
          ++compared;
          EXPECT_LT(std::abs(exact - fd), 1e-7 * scale)
              << c.scenario << (c.overrides.empty() ? "" : " " + c.overrides[0]) << " t = " << t << " "
              << lyapunov_name(f) << ": analytic " << exact << ", finite difference " << fd;
        }
      }
    }
  }
  EXPECT_GT(compared, 60);
  std::printf("[ measured ] %d derivatives along the flow: max |analytic - FD| / scale = %.3e\n", compared, worst);
}

TEST(Lyapunov, FeedforwardNoneIsDifferentiatedWithTheTrueRdMotion) {
  // Without feed-forward the law uses Ωd = 0, but Rd still moves: the
  // analysis must differentiate with the exact Ωd (otherwise the helix's
  // W_gtc derivative would be wrong by the whole reference rotation).
  const Analysed a = analyse("helix", {"controller.feedforward=\"none\"", "simulation.output_step=0.001",
                                       "simulation.t_final=3.0"});
  ASSERT_TRUE(a.result.completed()) << a.result.reason;
  for (const FunctionAnalysis& f : a.analysis.functions) {
    ASSERT_TRUE(f.fd_max_relative_mismatch.has_value());
    EXPECT_LT(*f.fd_max_relative_mismatch, 1e-4) << lyapunov_name(f.function) << " at " << f.fd_worst_t;
  }
}

TEST(Lyapunov, UserCrossTermsViolatingLeeConditionsWarn) {
  Scenario s = load_scenario(kScenarios + "helix.toml", {"controller.c1=100", "controller.c2=0.01"});
  const CrossTerms ct = lee_cross_terms(s.controller, s.vehicle, 0.1);
  EXPECT_TRUE(ct.c1_from_scenario);
  EXPECT_FALSE(ct.a.holds);
  EXPECT_TRUE(ct.b.holds);
  ASSERT_EQ(ct.warnings.size(), 1u);
  EXPECT_NE(ct.warnings[0].find("controller.c1"), std::string::npos);
  // Defaults are strictly inside both bounds.
  s.controller.c1.reset();
  s.controller.c2.reset();
  const CrossTerms d = lee_cross_terms(s.controller, s.vehicle, 0.1);
  EXPECT_TRUE(d.a.holds && d.b.holds);
  EXPECT_TRUE(d.warnings.empty());
  EXPECT_DOUBLE_EQ(d.c1, 0.5 * d.c1_bound);
  EXPECT_DOUBLE_EQ(d.c2, 0.5 * d.c2_bound);
}

TEST(Lyapunov, CliWritesTrajectoryValuesAndReport) {
  const fs::path out = fresh_dir("helix");
  const CliOutput o = run_cli("lyapunov helix --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.text;
  const std::string traj = slurp(out / "trajectory.csv");
  const std::string values = slurp(out / "lyapunov.csv");
  EXPECT_EQ(traj.rfind("t,px,py,pz,", 0), 0u);
  EXPECT_EQ(first_line(values), "t,V1,Vdot1,V2,Vdot2,V_gtc,Vdot_gtc,W_gtc,Vdot_W_gtc");
  // Same time grid: same row count, same first column.
  std::istringstream ta(traj), tb(values);
  std::string la, lb;
  std::size_t rows = 0;
  std::getline(ta, la);
  std::getline(tb, lb);
  while (std::getline(ta, la)) {
    ASSERT_TRUE(static_cast<bool>(std::getline(tb, lb))) << rows;
    ASSERT_EQ(la.substr(0, la.find(',')), lb.substr(0, lb.find(','))) << rows;
    ++rows;
  }
  EXPECT_FALSE(static_cast<bool>(std::getline(tb, lb)));
  EXPECT_EQ(rows, 1001u);
  const auto j = nlohmann::json::parse(slurp(out / "lyapunov.json"));
  EXPECT_EQ(j["status"], "completed");
  EXPECT_EQ(j["rows"], 1001);
  EXPECT_EQ(j["functions"].size(), 4u);
  EXPECT_GT(j["lyapunov"]["V_gtc"]["rate"]["overall"].get<double>(), 0.0);
  EXPECT_GT(j["gtc_cross_terms"]["c1"].get<double>(), 0.0);
  EXPECT_TRUE(j["gtc_cross_terms"]["condition_a"]["holds"].get<bool>());
  EXPECT_TRUE(j["warnings"].empty());
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();

  // A user c1 outside Lee's bound: warned about, in the report and on the console.
  const fs::path warned = fresh_dir("warned");
  const CliOutput w = run_cli("lyapunov helix --set controller.c1=50 --out " + warned.string());
  ASSERT_EQ(w.status, 0) << w.text;
  EXPECT_NE(w.text.find("warning"), std::string::npos) << w.text;
  const auto jw = nlohmann::json::parse(slurp(warned / "lyapunov.json"));
  ASSERT_EQ(jw["warnings"].size(), 1u);
  EXPECT_NE(jw["warnings"][0].get<std::string>().find("c1"), std::string::npos);

  // Bad input: exit 2, nothing written.
  const fs::path bad = fresh_dir("bad");
  const CliOutput b = run_cli("lyapunov helix --set controller.kR=-1 --out " + bad.string());
  EXPECT_EQ(b.status, 2) << b.text;
  EXPECT_FALSE(fs::exists(bad));

  // A failed run: exit 3, what was computed is written and marked incomplete.
  const fs::path failed = fresh_dir("failed");
  const CliOutput f = run_cli("lyapunov helix --rtol 1e-6 --atol 1e-6 --set simulation.max_steps=50 --out " + failed.string());
  EXPECT_EQ(f.status, 3) << f.text;
  const auto jf = nlohmann::json::parse(slurp(failed / "lyapunov.json"));
  EXPECT_EQ(jf["complete"], false);
  EXPECT_GT(jf["rows"].get<long>(), 1);
  EXPECT_EQ(first_line(slurp(failed / "lyapunov.csv")), "t,V1,Vdot1,V2,Vdot2,V_gtc,Vdot_gtc,W_gtc,Vdot_W_gtc");
}

}  // namespace test_lyapunov
