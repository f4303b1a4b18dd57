// The accuracy harness: metric functions on known cases, the order fitter
// on synthetic data, `compare` on helix, agreement with an independent
// computation from `run` outputs, and the quick main job end to end.
#include "analysis/compare.hpp"
#include "analysis/metrics.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace test_compare {

using namespace quadbench;
namespace fs = std::filesystem;

namespace {

using quadbench::testing::kScenarios;

int shell(const std::string& cmd, std::string* output = nullptr) {
  const quadbench::testing::CommandOutput o = quadbench::testing::run_command(cmd);
  if (output) *output = o.text;
  return o.status;
}
using quadbench::testing::slurp;

// A tiny CSV reader (header + numeric or text cells).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

Table read_csv(const fs::path& p) {
  Table t;
  std::istringstream in(slurp(p));
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream s(l);
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!l.empty() && l.back() == ',') cells.push_back("");
    return cells;
  };
  if (std::getline(in, line)) t.header = split(line);
  while (std::getline(in, line)) t.rows.push_back(split(line));
  return t;
}

Sample sample(double t, const Vec3& p, const Mat3& R) {
  Sample s;
  s.t = t;
  s.x.p = p;
  s.x.R = R;
  return s;
}

}  // namespace

TEST(Metrics, GeodesicAngleAndDriftOfKnownCases) {
  const Mat3 R = lie::exp(Vec3(0.0, 0.0, 0.3));
  std::vector<Sample> ref = {sample(0.0, Vec3::Zero(), Mat3::Identity()), sample(1.0, Vec3(1, 0, 0), Mat3::Identity())};
  std::vector<Sample> run = {sample(0.0, Vec3(0, 0, 0.5), Mat3::Identity()), sample(1.0, Vec3(1, 2, 0), R)};
  const ErrorMetrics m = compare_to_reference(run, ref);
  EXPECT_EQ(m.common_rows, 2);
  EXPECT_DOUBLE_EQ(m.pos_max, 2.0);
  EXPECT_DOUBLE_EQ(m.pos_final, 2.0);
  EXPECT_NEAR(m.att_max, 0.3, 1e-15);
  EXPECT_EQ(m.orth_max, lie::orthonormality_error(R));
  EXPECT_LT(m.orth_max, 1e-15);
  // Drift of a known matrix: diag(1.1, 1, 1) has |MᵀM − I|_F = 0.21, and its
  // unnormalised Shepperd quaternion has |q| = ½√(1 + 3.1) ≠ 1.
  Mat3 M = Mat3::Identity();
  M(0, 0) = 1.1;
  run[1].x.R = M;
  const ErrorMetrics d = compare_to_reference(run, ref);
  EXPECT_NEAR(d.orth_max, 0.21, 1e-15);
  EXPECT_NEAR(quaternion_norm_defect(M), std::abs(0.5 * std::sqrt(4.1) - 1.0), 1e-15);
  EXPECT_LT(quaternion_norm_defect(R), 1e-15);
  // Rows only in one run are skipped.
  run.push_back(sample(1.5, Vec3(100, 0, 0), Mat3::Identity()));
  EXPECT_EQ(compare_to_reference(run, ref).common_rows, 2);
}

TEST(Metrics, OrderFitterRecoversSlopeInTheAsymptoticRange) {
  std::vector<double> h, e;
  for (double hh : {0.08, 0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125}) {
    h.push_back(hh);
    // Order 4 above a floor of 1e-12 (the reference), pre-asymptotic above 1.
    e.push_back(std::max(3e3 * std::pow(hh, 4) * (1 + 0.01 * std::sin(hh * 1e3)), 1e-12));
  }
  e[0] = 50.0;  // a pre-asymptotic point above the ceiling
  const OrderFit fit = fit_observed_order(h, e, 1e-12);
  ASSERT_TRUE(fit.valid);
  EXPECT_NEAR(fit.order, 4.0, 0.02);
  EXPECT_EQ(fit.points, 6);
  EXPECT_DOUBLE_EQ(fit.h_max, 0.04);
  // Everything below 10× the uncertainty: no fit.
  EXPECT_FALSE(fit_observed_order({0.1, 0.05}, {1e-12, 1e-12}, 1e-12).valid);
  EXPECT_NEAR(least_squares_slope({0, 1, 2}, {1, 3, 5}), 2.0, 1e-15);
}

TEST(Compare, HelixWithTwoFixedStepMethodsAndCvode) {
  const Scenario s = load_scenario(kScenarios + "helix.toml");
  CompareSpec spec;
  spec.integrators = {"rk4", "cf4", "cvode-bdf"};
  spec.dts = {0.02, 0.01, 0.005};
  spec.tols = {1e-6, 1e-8};
  const CompareResult r = run_comparison(s, spec);
  ASSERT_TRUE(r.reference.available) << r.reference.reason;
  EXPECT_GT(r.reference.uncertainty_pos, 0.0);
  EXPECT_LT(r.reference.uncertainty_pos, 1e-8);
  ASSERT_EQ(r.rows.size(), 3u + 3u + 2u);
  std::map<std::string, std::vector<const CompareRow*>> by;
  for (const auto& row : r.rows) by[row.integrator].push_back(&row);
  for (const char* m : {"rk4", "cf4"}) {
    ASSERT_EQ(by[m].size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      const CompareRow& row = *by[m][i];
      EXPECT_TRUE(row.completed);
      EXPECT_EQ(row.counters.rhs_evals, 4 * row.counters.steps + 1) << m;  // docs/model.md §12: s·N + 1
      EXPECT_EQ(row.counters.steps, std::lround(10.0 / row.dt)) << m;
      if (i > 0) {
        EXPECT_LT(row.errors.pos_max, by[m][i - 1]->errors.pos_max / 10) << m;
      }
    }
  }
  EXPECT_LT(by["cvode-bdf"][1]->errors.pos_max, by["cvode-bdf"][0]->errors.pos_max);
  // The CSV has the documented columns and one line per run.
  const std::string csv = compare_csv(r);
  EXPECT_EQ(csv.rfind("scenario,integrator,dt,rtol,atol,events,err_pos_max,err_pos_final,err_att_max,"
                      "err_vel_max,err_rate_max,orth_max,qnorm_max,wall_s,field_evals_total,rhs_evals,steps,status",
                      0),
            0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
  const auto j = compare_json(r, spec);
  EXPECT_NEAR(j["observed_orders"]["rk4"]["observed_order"].get<double>(), 4.0, 0.25);
  EXPECT_NEAR(j["observed_orders"]["cf4"]["observed_order"].get<double>(), 4.0, 0.25);
}

TEST(Compare, FailedRunIsARowNotACrash) {
  const Scenario s = load_scenario(kScenarios + "helix.toml", {"simulation.max_steps=300"});
  CompareSpec spec;
  spec.integrators = {"euler"};
  spec.dts = {0.001};
  const CompareResult r = run_comparison(s, spec);
  // The reference (Adams at 1e-12) needs more than 300 steps: no reference,
  // and the reason says why; the run itself is a failed row.
  EXPECT_FALSE(r.reference.available);
  EXPECT_NE(r.reference.reason.find("step budget"), std::string::npos) << r.reference.reason;
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_FALSE(r.rows[0].completed);
  EXPECT_NE(compare_csv(r).find("failed"), std::string::npos);
}

TEST(Compare, ErrorsAgreeWithAnIndependentComputationFromRunOutputs) {
  const fs::path dir = fs::temp_directory_path() / "quadbench_compare_independent";
  fs::remove_all(dir);
  const std::string q = QUADBENCH_BINARY;
  ASSERT_EQ(shell(q + " compare " + kScenarios + "gtc_flip.toml --integrators rk4,cvode-adams --dt 0.002 --tol 1e-8 --out " + (dir / "cmp").string()), 0);
  ASSERT_EQ(shell(q + " run " + kScenarios + "gtc_flip.toml --integrator rk4 --dt 0.002 --out " + (dir / "rk4").string()), 0);
  ASSERT_EQ(shell(q + " run " + kScenarios + "gtc_flip.toml --integrator cvode-adams --rtol 1e-12 --atol 1e-12 --out " + (dir / "ref").string()), 0);
  const Table run = read_csv(dir / "rk4" / "trajectory.csv");
  const Table ref = read_csv(dir / "ref" / "trajectory.csv");
  std::map<std::string, std::size_t> ref_rows;
  for (std::size_t i = 0; i < ref.rows.size(); ++i) ref_rows[ref.rows[i][0]] = i;
  double worst = 0.0;
  for (const auto& row : run.rows) {
    const auto it = ref_rows.find(row[0]);
    if (it == ref_rows.end()) continue;
    const auto& r = ref.rows[it->second];
    double d2 = 0.0;
    for (int c = 1; c <= 3; ++c) d2 += std::pow(std::stod(row[c]) - std::stod(r[c]), 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  const Table cmp = read_csv(dir / "cmp" / "compare.csv");
  const int ci = cmp.col("integrator"), ce = cmp.col("err_pos_max");
  bool found = false;
  for (const auto& row : cmp.rows) {
    if (row[ci] != "rk4") continue;
    found = true;
    // Same reference method and tolerance, same output grid: the same number
    // up to the text round trip.
    EXPECT_NEAR(std::stod(row[ce]), worst, 1e-12 * std::max(1.0, worst)) << worst;
  }
  EXPECT_TRUE(found);
}

TEST(Compare, CsvIsByteIdenticalOnRerunExceptWallTime) {
  const Scenario s = load_scenario(kScenarios + "attitude_flip.toml");
  CompareSpec spec;
  spec.integrators = {"cg3", "cvode-bdf"};
  spec.dts = {0.01};
  spec.tols = {1e-8};
  auto strip_wall = [](const std::string& csv) {
    std::istringstream in(csv);
    std::string line, out;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::string cell;
      std::istringstream l(line);
      while (std::getline(l, cell, ',')) cells.push_back(cell);
      cells[13] = "";  // wall_s
      for (const auto& c : cells) out += c + ",";
      out += "\n";
    }
    return out;
  };
  EXPECT_EQ(strip_wall(compare_csv(run_comparison(s, spec))), strip_wall(compare_csv(run_comparison(s, spec))));
}

TEST(Reproduce, QuickRunWritesAReportWhoseFigureLinksResolve) {
#ifdef QUADBENCH_SANITIZED_BUILD
  GTEST_SKIP() << "reproduce --quick takes over 15 min under ASan/UBSan (a step costs ~1,000x its Release "
                  "time); the Release suite runs it";
#endif
  // Per process: the worktrees of a shared machine run this test at once.
  const fs::path out = fs::temp_directory_path() / ("quadbench_reproduce_quick_" + std::to_string(::getpid()));
  fs::remove_all(out);
  std::string log;
  const int rc = shell(std::string(QUADBENCH_BINARY) + " reproduce --quick --out " + out.string(), &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("elapsed"), std::string::npos) << "progress is shown";
  const std::string report = slurp(out / "REPORT.md");
  ASSERT_FALSE(report.empty());
  const std::regex link(R"(!\[[^\]]*\]\(([^)]+)\))");
  int links = 0;
  for (auto it = std::sregex_iterator(report.begin(), report.end(), link); it != std::sregex_iterator(); ++it) {
    ++links;
    EXPECT_TRUE(fs::exists(out / (*it)[1].str())) << (*it)[1].str();
  }
  EXPECT_GT(links, 5);
  EXPECT_TRUE(fs::exists(out / "compare" / "helix" / "compare.csv"));
  EXPECT_TRUE(fs::exists(out / "compare" / "hybrid_flip" / "compare.json"));
  // The shipped sweeps (docs/model.md §14) and the thread-scaling measurement.
  EXPECT_NE(report.find("## Sweeps"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "sweeps" / "region_of_attraction_gtc" / "sweep.csv"));
  EXPECT_TRUE(fs::exists(out / "sweeps" / "unwinding_qoatc" / "sweep.json"));
  EXPECT_TRUE(fs::exists(out / "sweeps" / "hybrid_flip_robustness" / "sweep.csv"));
  // The rotor-level studies (docs/model.md §15–§16).
  EXPECT_NE(report.find("## Mixer"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "mixer" / "mixer.json"));
  EXPECT_NE(report.find("## Stiffness"), std::string::npos);
  EXPECT_NE(report.find("## Controller rate"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "stiffness" / "stiffness.json"));
  EXPECT_TRUE(fs::exists(out / "rate" / "rate.json"));
  const std::string scaling = slurp(out / "sweeps" / "scaling.json");
  EXPECT_NE(scaling.find("\"identical_outcomes\": true"), std::string::npos) << scaling;
}

}  // namespace test_compare
