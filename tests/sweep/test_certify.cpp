// Certified sweeps (docs/model.md §14.1): a coarse fast integrator with
// certification on gives the verifier's verdicts; failure kinds; the audit
// draw is counter-based; the table is the same at any thread count; a bad
// [certify] table is refused with file, line and key.
#include "random/counter.hpp"
#include "sweep/runner.hpp"
#include "sweep/sweep_file.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <numeric>
#include <string>
#include <unistd.h>
#include <vector>

namespace quadbench::sweep::test_certify {
namespace {

namespace fs = std::filesystem;
using quadbench::testing::run_quadbench;
using quadbench::testing::slurp;

const std::string kBase = quadbench::testing::kScenarios + "helix_recovery.toml";
const std::string kCoarse = std::string(QUADBENCH_SOURCE_DIR) + "/tests/sweep/coarse_certify.toml";

fs::path temp_dir(const std::string& name) { return quadbench::testing::scratch_dir("certify", name); }

// The region-of-attraction study's samples (seed 1, one uniform_so3 entry:
// sample i draws what the shipped study's sample i draws) with the given
// fixed settings and [certify] lines.
std::string roa_sweep(const std::string& set, std::uint64_t samples, const std::string& certify) {
  return "[sweep]\nname = \"roa\"\ndescription = \"x\"\nscenario = \"" + kBase + "\"\nset = [" + set +
         "]\nsamples = " + std::to_string(samples) +
         "\nseed = 1\n[[vary]]\nkey = \"initial.attitude\"\ndistribution = \"uniform_so3\"\n"
         "[success]\nposition_error = 0.01\nattitude_error_deg = 1.0\n" + certify;
}
const std::string kRk4Coarse = "\"simulation.integrator=\\\"rk4\\\"\", \"simulation.dt=0.02\"";
const std::string kRk4Shipped = "\"simulation.integrator=\\\"rk4\\\"\", \"simulation.dt=0.01\"";

std::vector<SampleOutcome> run_all(const SweepSpec& spec, unsigned threads) {
  std::vector<std::uint64_t> indices(spec.samples);
  std::iota(indices.begin(), indices.end(), std::uint64_t{0});
  PoolOptions pool;
  pool.threads = threads;
  pool.progress = false;
  return run_samples(spec, indices, pool);
}

TEST(SweepCertify, CoarseStepCertifiedGivesTheVerifiersVerdicts) {
  // RK4 at dt = 0.02 s misclassifies some of these samples; certification
  // (default recheck "borderline", margin 10, no audit here) must give the
  // verdicts of a sweep run with the verifier alone, and verdict_changed
  // must mark exactly the rows where the fast integrator disagreed.
#ifdef QUADBENCH_SANITIZED_BUILD
  GTEST_SKIP() << "three 300-sample sweeps, one at rkmk45 1e-10: over the 900 s test timeout under ASan/UBSan "
                  "(timed out there on 2026-12-24); the Release suite runs it";
#endif
  constexpr std::uint64_t n = 300;
  const std::string path = (temp_dir("coarse") / "roa.toml").string();
  const SweepSpec certified = parse_sweep(roa_sweep(kRk4Coarse, n, "[certify]\naudit = 0.0\n"), path);
  const SweepSpec fast_only = parse_sweep(roa_sweep(kRk4Coarse, n, "[certify]\nenabled = false\n"), path);
  const SweepSpec verifier_only = parse_sweep(
      roa_sweep(kRk4Coarse + ", \"simulation.integrator=\\\"rkmk45\\\"\", \"simulation.rtol=1e-10\", "
                             "\"simulation.atol=1e-10\"",
                n, "[certify]\nenabled = false\n"),
      path);
  const auto c = run_all(certified, 2);
  const auto f = run_all(fast_only, 2);
  const auto v = run_all(verifier_only, 2);
  std::uint64_t disagreements = 0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(c[i].metrics.success, v[i].metrics.success) << "sample " << i << ": " << c[i].metrics.reason;
    const bool differs = f[i].metrics.success != v[i].metrics.success;
    disagreements += differs;
    EXPECT_EQ(c[i].cert.verdict_changed, differs) << "sample " << i;
    EXPECT_EQ(c[i].cert.fast_success, f[i].metrics.success) << "sample " << i;
    if (c[i].cert.checked) {
      EXPECT_EQ(c[i].metrics.final_pos_err, v[i].metrics.final_pos_err) << "sample " << i;
    }
  }
  // The test is only a test if the coarse step gets some verdicts wrong.
  EXPECT_GT(disagreements, 0u);
}

TEST(SweepCertify, FailureKinds) {
  const std::string path = (temp_dir("kinds") / "roa.toml").string();
  const SweepSpec spec = parse_sweep(roa_sweep(kRk4Shipped, 10000, ""), path);
  // Sample 380: RK4 at dt = 0.01 s ends 0.117 m off; integrated tightly it
  // converges (issue 27).  Only the fast integrator failed: numerical.
  const SampleOutcome numerical = run_sample(spec, 380);
  ASSERT_NE(numerical.draw.set.at(0).find("0.08286105383827058"), std::string::npos) << numerical.draw.set.at(0);
  EXPECT_FALSE(numerical.cert.fast_success);
  EXPECT_TRUE(numerical.cert.checked);
  EXPECT_TRUE(numerical.metrics.success) << numerical.metrics.reason;
  EXPECT_TRUE(numerical.cert.verdict_changed);
  EXPECT_EQ(numerical.cert.failure_kind, "numerical");
  // Sample 1941 meets the heading singularity under policy "fail": singular.
  const SampleOutcome singular = run_sample(spec, 1941);
  EXPECT_FALSE(singular.metrics.success);
  EXPECT_TRUE(singular.cert.checked);
  EXPECT_EQ(singular.metrics.terminal_event, "heading_singular") << singular.metrics.reason;
  EXPECT_EQ(singular.cert.failure_kind, "singular");
  // A step budget the verifier also exhausts: budget.
  const SweepSpec tight = parse_sweep(roa_sweep(kRk4Shipped + ", \"simulation.max_steps=50\"", 4, ""), path);
  const SampleOutcome budget = run_sample(tight, 0);
  EXPECT_FALSE(budget.metrics.success);
  EXPECT_EQ(budget.cert.failure_kind, "budget") << budget.metrics.reason;
  // Certification off: a failure is the fast integrator's, unchecked.
  const SweepSpec off = parse_sweep(roa_sweep(kRk4Shipped, 10000, "[certify]\nenabled = false\n"), path);
  const SampleOutcome unchecked = run_sample(off, 380);
  EXPECT_FALSE(unchecked.metrics.success);
  EXPECT_FALSE(unchecked.cert.checked);
  EXPECT_EQ(unchecked.cert.failure_kind, "unchecked");
}

TEST(SweepCertify, AuditIsACounterBasedDraw) {
  const std::string path = (temp_dir("audit") / "roa.toml").string();
  const SweepSpec spec = parse_sweep(roa_sweep(kRk4Shipped, 10000, "[certify]\naudit = 0.1\n"), path);
  std::uint64_t drawn = 0;
  for (std::uint64_t i = 0; i < 10000; ++i) {
    const bool d = audit_draws(spec, i);
    EXPECT_EQ(d, SampleStream(1, i).uniform(kAuditDraw) < 0.1);
    drawn += d;
  }
  // Binomial(10000, 0.1): mean 1000, sd 30.
  EXPECT_NEAR(static_cast<double>(drawn), 1000.0, 150.0);
  // A different seed draws a different subset; the same seed the same one.
  const SweepSpec other = parse_sweep(roa_sweep(kRk4Shipped, 10000, "[certify]\naudit = 0.1\n"), path, 10000, 2);
  std::uint64_t same = 0;
  for (std::uint64_t i = 0; i < 1000; ++i) same += audit_draws(spec, i) == audit_draws(other, i);
  EXPECT_LT(same, 1000u);
  // A successful, non-borderline sample is re-run exactly when drawn.
  SampleMetrics fine;
  fine.status = "completed";
  fine.success = true;
  fine.final_pos_err = 1e-9;
  fine.final_att_err = 1e-9;
  fine.min_heading_margin = 1.0;
  for (std::uint64_t i = 0; i < 200; ++i)
    EXPECT_EQ(recheck_reason(spec, fine, i, 0.01) == RecheckReason::audit, audit_draws(spec, i)) << i;
  // Borderline: a final error within the factor of its threshold, or a
  // heading margin within it of the event's.
  SampleMetrics near = fine;
  near.final_pos_err = 0.002;
  EXPECT_EQ(recheck_reason(spec, near, 0, 0.01), RecheckReason::borderline);
  near = fine;
  near.min_heading_margin = 0.05;
  EXPECT_EQ(recheck_reason(spec, near, 0, 0.01), RecheckReason::borderline);
  EXPECT_NE(recheck_reason(spec, near, 0, std::nan("")), RecheckReason::borderline);
}

TEST(SweepCertify, TableIdenticalAtOneAndTwoThreads) {
  const fs::path d = temp_dir("threads");
  std::string csv[2];
  for (int t = 1; t <= 2; ++t) {
    const fs::path out = d / ("t" + std::to_string(t));
    const auto r = run_quadbench("sweep " + kCoarse + " --threads " + std::to_string(t) + " --out " + out.string() +
                                 " --quiet");
    ASSERT_EQ(r.status, 0) << r.text;
    csv[t - 1] = slurp(out / "sweep.csv");
    const auto j = nlohmann::json::parse(slurp(out / "sweep.json"));
    EXPECT_GT(j["certification"]["checked"].get<int>(), 0);
    EXPECT_GT(j["certification"]["audited"].get<int>(), 0);
  }
  EXPECT_FALSE(csv[0].empty());
  EXPECT_EQ(csv[0], csv[1]);
}

struct BadCertify {
  std::string name, table, key, problem;
  int line;
};

class CertifyValidation : public ::testing::TestWithParam<BadCertify> {};

TEST_P(CertifyValidation, RefusedWithFileLineKey) {
  const BadCertify& b = GetParam();
  const fs::path d = temp_dir("bad_" + b.name);
  const fs::path file = d / "bad.toml";
  // roa_sweep's text has 13 lines; [certify] is line 14, its keys from 15.
  std::ofstream(file, std::ios::binary) << roa_sweep(kRk4Shipped, 4, "[certify]\n" + b.table);
  try {
    (void)load_sweep(file.string());
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), b.line) << e.what();
    EXPECT_EQ(e.key(), b.key) << e.what();
    EXPECT_NE(e.problem().find(b.problem), std::string::npos) << e.what();
  }
  const auto r = run_quadbench("sweep " + file.string() + " --out " + (d / "out").string() + " --quiet");
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_NE(r.text.find(file.string() + ":" + std::to_string(b.line)), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(d / "out" / "sweep.csv"));
}

INSTANTIATE_TEST_SUITE_P(
    CertifyTables, CertifyValidation,
    ::testing::Values(BadCertify{"unknown_key", "tolerance = 1e-9\n", "certify.tolerance", "unknown key", 15},
                      BadCertify{"zero_rtol", "rtol = 0.0\n", "certify.rtol", "must be > 0", 15},
                      BadCertify{"negative_atol", "atol = -1e-9\n", "certify.atol", "must be > 0", 15},
                      BadCertify{"audit_above_one", "audit = 1.5\n", "certify.audit", "must satisfy 0 <= audit <= 1", 15},
                      BadCertify{"audit_negative", "recheck = \"all\"\naudit = -0.1\n", "certify.audit", "must satisfy 0 <= audit <= 1", 16},
                      BadCertify{"unknown_integrator", "integrator = \"rk5\"\n", "certify.integrator",
                                 "unknown integrator", 15},
                      BadCertify{"fixed_step_verifier", "integrator = \"rk4\"\n", "certify.integrator",
                                 "fixed step", 15},
                      BadCertify{"unknown_recheck", "recheck = \"some\"\n", "certify.recheck", "must be one of", 15},
                      BadCertify{"margin_below_one", "margin = 0.5\n", "certify.margin", "must be >= 1", 15},
                      BadCertify{"enabled_not_bool", "enabled = 1\n", "certify.enabled", "true or false", 15}),
    [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace quadbench::sweep::test_certify
