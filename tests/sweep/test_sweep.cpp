// Sweeps (docs/model.md §14): the counter-based generator, uniform SO(3), the strict
// sweep-file loader, metrics, and the CLI: sweep.csv identical at any thread
// count, a row reproduced alone by `quadbench run --set`, failing samples as
// rows with their reason.
#include "sweep/metrics.hpp"
#include "scenario/schema.hpp"
#include "io/format.hpp"
#include "random/counter.hpp"
#include "sweep/runner.hpp"
#include "sweep/samples.hpp"
#include "sweep/sweep_file.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

namespace quadbench::sweep::test_sweep {
namespace {

namespace fs = std::filesystem;
using quadbench::testing::run_quadbench;
using quadbench::testing::slurp;

const std::string kBase = quadbench::testing::kScenarios + "helix_recovery.toml";
const std::string kAttitudeBase = quadbench::testing::kScenarios + "attitude_regulation.toml";

fs::path temp_dir(const std::string& name) { return quadbench::testing::scratch_dir("sweep", name); }

fs::path write_file(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// A small sweep: a grid of two masses × random attitudes, 2 s of helix.
std::string small_sweep(const std::string& extra_vary = "") {
  return "[sweep]\nname = \"small\"\ndescription = \"test\"\nscenario = \"" + kBase +
         "\"\n"
         "set = [\"simulation.integrator=\\\"rk4\\\"\", \"simulation.dt=0.01\", \"simulation.t_final=2.0\"]\n"
         "samples = 12\nseed = 7\n\n"
         "[[vary]]\nkey = \"initial.attitude\"\ndistribution = \"uniform_so3\"\n\n"
         "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"grid\"\nvalues = [0.5, 0.55]\n\n"
         "[[vary]]\nkey = \"vehicle.inertia\"\ndistribution = \"uniform\"\nlow = 0.9\nhigh = 1.1\nrelative = true\n" +
         extra_vary +
         "\n[success]\nposition_error = 0.5\nattitude_error_deg = 30.0\n";
}

std::vector<std::vector<std::string>> read_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
    } else if (c == '\n') {
      row.push_back(field);
      field.clear();
      rows.push_back(row);
      row.clear();
    } else {
      field += c;
    }
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<std::size_t>(it - header.begin());
}

double to_double(const std::string& s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_EQ(r.ec, std::errc()) << s;
  return v;
}

// ------------------------------------------------------------ generator --

TEST(SweepRandom, SplitMixKnownValues) {
  // SplitMix64 from state 0: the reference sequence's first output.
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_NE(random_bits(1, 0, 0), random_bits(1, 0, 1));
  EXPECT_NE(random_bits(1, 0, 0), random_bits(1, 1, 0));
  EXPECT_NE(random_bits(1, 0, 0), random_bits(2, 0, 0));
}

TEST(SweepRandom, StreamsIndependentOfOrder) {
  // Sample i's numbers are a function of (seed, i, draw) only: computing
  // the samples in any order, or one alone, gives the same values.
  const std::vector<std::uint64_t> forward{0, 1, 2, 3, 4, 5, 6, 7};
  std::vector<std::uint64_t> shuffled{5, 2, 7, 0, 3, 6, 1, 4};
  std::vector<double> a(8), b(8);
  for (auto i : forward) a[i] = SampleStream(42, i).normal(16) + SampleStream(42, i).uniform(3);
  for (auto i : shuffled) b[i] = SampleStream(42, i).normal(16) + SampleStream(42, i).uniform(3);
  EXPECT_EQ(a, b);
  // And the whole sample (set strings) likewise.
  const fs::path d = temp_dir("order");
  const SweepSpec spec = parse_sweep(small_sweep(), (d / "s.toml").string());
  std::vector<std::string> sets_fwd, sets_rev(spec.samples);
  for (std::uint64_t i = 0; i < spec.samples; ++i) sets_fwd.push_back(join_set(draw_sample(spec, i).set));
  for (std::uint64_t i = spec.samples; i-- > 0;) sets_rev[i] = join_set(draw_sample(spec, i).set);
  EXPECT_EQ(sets_fwd, sets_rev);
  EXPECT_EQ(std::set<std::string>(sets_fwd.begin(), sets_fwd.end()).size(), sets_fwd.size());
}

TEST(SweepRandom, UniformAndNormalMoments) {
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0, umin = 1, umax = 0;
  for (int i = 0; i < n; ++i) {
    const SampleStream s(3, static_cast<std::uint64_t>(i));
    const double u = s.uniform(0);
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    su += u;
    const double z = s.normal(1);
    sn += z;
    sn2 += z * z;
  }
  EXPECT_GE(umin, 0.0);
  EXPECT_LT(umax, 1.0);
  EXPECT_NEAR(su / n, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(sn / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(sn2 / n, 1.0, 5 * std::sqrt(2.0 / n));
}

TEST(SweepRandom, UniformSo3AnglePassesKolmogorovSmirnov) {
  // The rotation angle θ of a Haar-uniform rotation has density
  // (1 − cos θ)/π on [0, π], CDF F(θ) = (θ − sin θ)/π (docs/model.md §14).
  const int n = 20000;
  std::vector<double> theta;
  theta.reserve(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = SampleStream(11, static_cast<std::uint64_t>(i)).uniform_so3(0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    theta.push_back(2.0 * std::acos(std::min(1.0, std::abs(q.w()))));
  }
  std::sort(theta.begin(), theta.end());
  double d = 0.0;
  for (int i = 0; i < n; ++i) {
    const double F = (theta[i] - std::sin(theta[i])) / std::numbers::pi;
    d = std::max({d, F - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - F});
  }
  // Critical value at α = 0.01: 1.628/√n.
  EXPECT_LT(d, 1.628 / std::sqrt(static_cast<double>(n))) << "KS statistic " << d;
  // A non-uniform sampler (uniform angle) fails the same test.
  double d_bad = 0.0;
  for (int i = 0; i < n; ++i) {
    const double th = std::numbers::pi * (i + 0.5) / n;
    const double F = (th - std::sin(th)) / std::numbers::pi;
    d_bad = std::max(d_bad, std::abs(F - (i + 0.5) / n));
  }
  EXPECT_GT(d_bad, 1.628 / std::sqrt(static_cast<double>(n)));
}

// ------------------------------------------------------------ statistics --

TEST(SweepStatistics, WilsonAndQuantiles) {
  const Interval w = wilson95(8, 10);
  EXPECT_NEAR(w.low, 0.4901625, 1e-6);
  EXPECT_NEAR(w.high, 0.9433178, 1e-6);
  const Interval all = wilson95(20, 20);
  EXPECT_EQ(all.high, 1.0);
  EXPECT_NEAR(all.low, 0.8388748, 1e-6);
  const std::vector<double> v{1, 2, 3, 4};
  EXPECT_EQ(quantile(v, 0.0), 1.0);
  EXPECT_EQ(quantile(v, 0.5), 2.5);
  EXPECT_EQ(quantile(v, 1.0), 4.0);
}

// ------------------------------------------------------------ validation --

struct BadSweep {
  std::string name, text, key, problem;
  int line;
};

class SweepValidation : public ::testing::TestWithParam<BadSweep> {};

TEST_P(SweepValidation, RefusedWithFileLineKey) {
  const BadSweep& b = GetParam();
  const fs::path d = temp_dir("bad_" + b.name);
  const fs::path file = write_file(d / "bad.toml", b.text);
  try {
    (void)load_sweep(file.string());
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), b.line) << e.what();
    EXPECT_EQ(e.key(), b.key) << e.what();
    EXPECT_NE(e.problem().find(b.problem), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ":" + std::to_string(b.line) + ":", 0), 0u) << e.what();
  }
  // The CLI: exit status 2, the same message, nothing written.
  const auto r = run_quadbench("sweep " + file.string() + " --out " + (d / "out").string() + " --quiet");
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_NE(r.text.find(file.string() + ":" + std::to_string(b.line)), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(d / "out" / "sweep.csv"));
}

std::string head(const std::string& extra_sweep_keys = "") {
  return "[sweep]\nname = \"bad\"\ndescription = \"x\"\nscenario = \"" + kBase + "\"\nsamples = 4\n" +
         extra_sweep_keys;  // lines 1-5 (+ extra)
}
const std::string kSuccess = "\n[success]\nposition_error = 0.1\n";

INSTANTIATE_TEST_SUITE_P(
    SweepFiles, SweepValidation,
    ::testing::Values(
        BadSweep{"unknown_top", head("sede = 3\n") + kSuccess, "sweep.sede", "unknown key", 6},
        BadSweep{"unknown_vary_key",
                 head() + "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"uniform\"\nlow = 0.4\nhigh = 0.6\nmean = 1\n" +
                     kSuccess,
                 "vary[0].mean", "unknown key", 11},
        BadSweep{"bad_distribution",
                 head() + "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"gaussian\"\n" + kSuccess,
                 "vary[0].distribution", "must be one of", 8},
        BadSweep{"missing_varied_key",
                 head() + "[[vary]]\nkey = \"vehicle.mas\"\ndistribution = \"uniform\"\nlow = 0.4\nhigh = 0.6\n" +
                     kSuccess,
                 "vary[0].key", "unknown key", 7},
        BadSweep{"empty_grid", head() + "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"grid\"\nvalues = []\n" + kSuccess,
                 "vary[0].values", "empty grid", 9},
        BadSweep{"empty_linspace",
                 head() + "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"grid\"\n"
                          "linspace = { start = 0.4, stop = 0.6, count = 0 }\n" + kSuccess,
                 "vary[0].linspace.count", "empty grid", 9},
        BadSweep{"bad_grid_value",
                 head() + "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"grid\"\nvalues = [0.5, -1.0]\n" + kSuccess,
                 "vary[0].key", "refused by the scenario schema", 7},
        BadSweep{"bad_uniform", head() + "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"uniform\"\nlow = 0.6\nhigh = 0.4\n" + kSuccess,
                 "vary[0].high", "must be > low", 10}),
    [](const auto& info) { return info.param.name; });

// ------------------------------------------------------------ the schema --

// The sweep reader takes its allowed keys, ranges and choices from the
// sweep schema (scenario/schema.cpp), whose choices are listed in the order
// of the enums the reader casts their index to.
TEST(SweepSchema, ChoicesAreTheEnumsInOrder) {
  const auto& dist = schema::sweep_key("vary.distribution").choices;
  const std::vector<std::pair<Distribution, std::string_view>> distributions = {
      {Distribution::uniform, "uniform"},         {Distribution::normal, "normal"},
      {Distribution::relative_normal, "relative_normal"}, {Distribution::uniform_so3, "uniform_so3"},
      {Distribution::uniform_s2, "uniform_s2"},   {Distribution::grid, "grid"},
      {Distribution::seed, "seed"}};
  ASSERT_EQ(dist.size(), distributions.size());
  for (const auto& [d, name] : distributions) EXPECT_EQ(dist.at(static_cast<std::size_t>(d)), name);
  const auto& recheck = schema::sweep_key("certify.recheck").choices;
  ASSERT_EQ(recheck.size(), 3u);
  EXPECT_EQ(recheck.at(static_cast<std::size_t>(Recheck::failures)), "failures");
  EXPECT_EQ(recheck.at(static_cast<std::size_t>(Recheck::borderline)), "borderline");
  EXPECT_EQ(recheck.at(static_cast<std::size_t>(Recheck::all)), "all");
  // SCHEMA.md's defaults of [certify] are struct Certification's.
  const Certification c;
  auto shown = [](const char* key) { return std::string(schema::sweep_key(key).default_text); };
  EXPECT_EQ(shown("certify.enabled"), c.enabled ? "`true`" : "`false`");
  EXPECT_EQ(shown("certify.integrator"), "`\"" + c.integrator + "\"`");
  EXPECT_EQ(shown("certify.rtol"), "`" + format_number(c.rtol) + "`");
  EXPECT_EQ(shown("certify.atol"), "`" + format_number(c.atol) + "`");
  EXPECT_EQ(shown("certify.recheck"), "`\"" + std::string(recheck.at(static_cast<std::size_t>(c.recheck))) + "\"`");
  EXPECT_EQ(shown("certify.margin"), "`" + format_number(c.margin) + "`");
  EXPECT_EQ(shown("certify.audit"), "`" + format_number(c.audit) + "`");
}

TEST(SweepSchema, AllowedListsComeFromTheTable) {
  EXPECT_EQ(schema::sweep_children(""), (std::vector<std::string>{"sweep", "vary", "success", "bins", "certify"}));
  const unsigned uniform = 1u << static_cast<unsigned>(Distribution::uniform);
  EXPECT_EQ(schema::sweep_children("vary", uniform),
            (std::vector<std::string>{"key", "distribution", "low", "high", "relative"}));
  const unsigned so3 = 1u << static_cast<unsigned>(Distribution::uniform_so3);
  EXPECT_EQ(schema::sweep_children("vary", so3), (std::vector<std::string>{"key", "distribution"}));
  const unsigned seed = 1u << static_cast<unsigned>(Distribution::seed);
  EXPECT_EQ(schema::sweep_children("vary", seed), (std::vector<std::string>{"key", "distribution"}));
  // A near miss gets the did-you-mean of the scenario loader.
  const fs::path d = temp_dir("did_you_mean");
  const fs::path file = write_file(d / "bad.toml", head() + "\n[success]\nposition_eror = 0.1\n");
  try {
    (void)load_sweep(file.string());
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "success.position_eror");
    EXPECT_EQ(e.problem(), "unknown key (did you mean \"position_error\"?)");
    EXPECT_EQ(e.line(), 8);
  }
}

// Every shipped sweep loads, to the values its file gives (the reader moved
// onto scenario/toml_reader.hpp without changing one).
TEST(SweepFiles, EveryShippedSweepLoadsToItsValues) {
  const fs::path dir = fs::path(QUADBENCH_SOURCE_DIR) / "scenarios" / "sweeps";
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    ++n;
    EXPECT_NO_THROW((void)load_sweep(entry.path().string())) << entry.path();
  }
  EXPECT_EQ(n, 4);

  const SweepSpec roa = load_sweep((dir / "region_of_attraction_gtc.toml").string());
  EXPECT_EQ(roa.samples, 10000u);
  EXPECT_EQ(roa.seed, 1u);
  ASSERT_EQ(roa.vary.size(), 1u);
  EXPECT_EQ(roa.vary[0].distribution, Distribution::uniform_so3);
  EXPECT_EQ(roa.success.position_error, 0.01);
  EXPECT_EQ(roa.success.attitude_error_deg, 1.0);
  ASSERT_TRUE(roa.bins.has_value());
  EXPECT_EQ(roa.bins->edges, (std::vector<double>{0, 30, 60, 90, 120, 150, 160, 170, 175, 180}));
  EXPECT_TRUE(roa.certify.enabled);
  EXPECT_EQ(roa.certify.recheck, Recheck::borderline);

  const SweepSpec noise = load_sweep((dir / "hysteresis_noise.toml").string());
  EXPECT_EQ(noise.samples, 8000u);
  EXPECT_EQ(noise.seed, 3u);
  ASSERT_EQ(noise.vary.size(), 3u);
  EXPECT_EQ(noise.vary[0].grid_shown, (std::vector<std::string>{"memoryless", "hysteresis"}));
  EXPECT_EQ(noise.vary[1].grid_toml, (std::vector<std::string>{"2", "5", "10", "20"}));
  EXPECT_EQ(noise.vary[2].distribution, Distribution::seed);
  EXPECT_EQ(noise.certify.margin, 3.0);
  EXPECT_EQ(noise.fixed_set.size(), 5u);

  const SweepSpec flip = load_sweep((dir / "hybrid_flip_robustness.toml").string());
  EXPECT_EQ(flip.samples, 81u);
  ASSERT_EQ(flip.vary.size(), 2u);
  EXPECT_TRUE(flip.vary[1].relative);
  EXPECT_EQ(flip.vary[1].grid_numbers.size(), 9u);
  EXPECT_EQ(flip.vary[1].grid_numbers.front(), 0.8);
  EXPECT_EQ(flip.vary[1].grid_numbers.back(), 1.2);
  EXPECT_EQ(flip.vary[1].base.rank, 1);
  EXPECT_EQ(flip.success.settle_by, 18.0);

  const SweepSpec unwinding = load_sweep((dir / "unwinding_qoatc.toml").string());
  EXPECT_EQ(unwinding.samples, 750u);
  EXPECT_EQ(unwinding.grid_cells(), 75u);
  EXPECT_EQ(unwinding.vary[1].grid_toml.back(), "360");
  EXPECT_EQ(unwinding.vary[2].distribution, Distribution::uniform_s2);
  EXPECT_EQ(unwinding.vary[2].first_draw, 32u);
}

// ------------------------------------------------------------ the CLI --

TEST(SweepCli, CsvIdenticalForOneTwoThreeThreads) {
  const fs::path d = temp_dir("threads");
  const fs::path file = write_file(d / "small.toml", small_sweep());
  std::string csv[3];
  for (int t = 1; t <= 3; ++t) {
    const fs::path out = d / ("t" + std::to_string(t));
    const auto r = run_quadbench("sweep " + file.string() + " --threads " + std::to_string(t) + " --out " +
                                 out.string() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.text;
    csv[t - 1] = slurp(out / "sweep.csv");
    const auto j = nlohmann::json::parse(slurp(out / "sweep.json"));
    EXPECT_EQ(j["samples"], 12);
    EXPECT_EQ(j["cells"].size(), 2u);
  }
  EXPECT_FALSE(csv[0].empty());
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_EQ(csv[0], csv[2]);
  const auto rows = read_csv(csv[0]);
  ASSERT_EQ(rows.size(), 13u);
  const std::vector<std::string> expected_tail(kMetricColumns.begin(), kMetricColumns.end());
  EXPECT_EQ(std::vector<std::string>(rows[0].end() - static_cast<long>(kMetricColumns.size()), rows[0].end()),
            expected_tail);
  EXPECT_EQ(rows[0][0], "index");
}

TEST(SweepCli, RowReproducedAloneByRunWithItsSet) {
  const fs::path d = temp_dir("rerun");
  const fs::path file = write_file(d / "small.toml", small_sweep());
  const auto r = run_quadbench("sweep " + file.string() + " --threads 2 --out " + (d / "out").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto rows = read_csv(slurp(d / "out" / "sweep.csv"));
  const auto j = nlohmann::json::parse(slurp(d / "out" / "sweep.json"));
  const auto& h = rows[0];
  for (std::size_t row : {std::size_t{3}, std::size_t{8}}) {
    std::string args = "run " + kBase;
    for (const auto& s : j["fixed_set"]) args += " --set '" + s.get<std::string>() + "'";
    std::string set = rows[row][column(h, "set")];
    for (std::size_t b = 0, e; b <= set.size(); b = e + 1) {
      e = std::min(set.find(';', b), set.size());
      args += " --set '" + set.substr(b, e - b) + "'";
    }
    // The fast run alone: its field evaluations are the row's field_evals.
    const fs::path out = d / ("run" + std::to_string(row));
    const auto rr = run_quadbench(args + " --out " + out.string());
    ASSERT_EQ(rr.status, 0) << rr.text;
    const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(summary["counters"]["field_evals_total"].get<long>(), std::stol(rows[row][column(h, "field_evals")]));
    // The run that gave the verdict: the verifier's when the row was
    // checked (its settings after the sample's), else the fast run.
    const auto& certify = j["certification"]["verifier"];
    const bool checked = rows[row][column(h, "checked")] == "1";
    nlohmann::json verdict = summary;
    if (checked) {
      const fs::path vout = d / ("verify" + std::to_string(row));
      const auto vr = run_quadbench(args + " --set 'simulation.integrator=\"" + certify["integrator"].get<std::string>() +
                                    "\"' --set simulation.rtol=" + format_number(certify["rtol"].get<double>()) +
                                    " --set simulation.atol=" + format_number(certify["atol"].get<double>()) +
                                    " --out " + vout.string());
      ASSERT_EQ(vr.status, 0) << vr.text;
      verdict = nlohmann::json::parse(slurp(vout / "summary.json"));
      EXPECT_EQ(verdict["counters"]["field_evals_total"].get<long>(),
                std::stol(rows[row][column(h, "verifier_field_evals")]));
    }
    // To the last digit: the same doubles.
    EXPECT_EQ(verdict["final_errors"]["position"].get<double>(), to_double(rows[row][column(h, "final_pos_err")]));
    EXPECT_EQ(verdict["final_errors"]["attitude"].get<double>(), to_double(rows[row][column(h, "final_att_err")]));
  }
}

TEST(SweepCli, FailingSamplesAreRowsWithReasons) {
  // Normal masses with a huge spread: some draws are negative (refused by
  // the scenario schema: "invalid"); a tiny step budget makes others fail
  // in the solver ("failed").  The sweep still writes every row.
  const fs::path d = temp_dir("failing");
  const std::string text =
      "[sweep]\nname = \"failing\"\ndescription = \"x\"\nscenario = \"" + kBase +
      "\"\nset = [\"simulation.integrator=\\\"rk4\\\"\", \"simulation.dt=0.01\", \"simulation.t_final=1.0\"]\n"
      "samples = 8\nseed = 3\n"
      "[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"normal\"\nmean = 0.5\nsd = 1.0\n"
      "[[vary]]\nkey = \"simulation.max_steps\"\ndistribution = \"grid\"\nvalues = [10, 100000]\n"
      "[success]\nposition_error = 10.0\n";
  const fs::path file = write_file(d / "failing.toml", text);
  const auto r = run_quadbench("sweep " + file.string() + " --threads 2 --out " + (d / "out").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto rows = read_csv(slurp(d / "out" / "sweep.csv"));
  ASSERT_EQ(rows.size(), 9u);
  const auto& h = rows[0];
  std::set<std::string> statuses;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const std::string& status = rows[i][column(h, "status")];
    statuses.insert(status);
    if (status != "completed") {
      EXPECT_EQ(rows[i][column(h, "success")], "0");
      EXPECT_FALSE(rows[i][column(h, "reason")].empty()) << "row " << i;
    }
    if (status == "invalid") {
      EXPECT_NE(rows[i][column(h, "reason")].find("vehicle.mass"), std::string::npos);
    }
  }
  EXPECT_TRUE(statuses.count("invalid")) << "seed 3 should draw a negative mass";
  EXPECT_TRUE(statuses.count("failed"));
  EXPECT_TRUE(statuses.count("completed"));
}

TEST(SweepMetrics, StreamingMetricsOfARun) {
  // Attitude regulation: no position error, rotation traversed > the
  // initial angle, error decays.
  const fs::path d = temp_dir("metrics");
  const std::string text = "[sweep]\nname = \"m\"\ndescription = \"x\"\nscenario = \"" + kAttitudeBase +
                           "\"\nset = [\"simulation.integrator=\\\"rk4\\\"\", \"simulation.dt=0.01\"]\n"
                           "[[vary]]\nkey = \"initial.attitude.angle_deg\"\ndistribution = \"grid\"\nvalues = [90.0]\n"
                           "[success]\nattitude_error_deg = 1.0\n";
  const SweepSpec spec = parse_sweep(text, (d / "m.toml").string());
  EXPECT_EQ(spec.samples, 1u);
  const SampleOutcome o = run_sample(spec, 0);
  EXPECT_EQ(o.metrics.status, "completed") << o.metrics.reason;
  EXPECT_TRUE(std::isnan(o.metrics.final_pos_err));
  EXPECT_NEAR(o.metrics.max_att_err, std::numbers::pi / 2, 0.2);
  EXPECT_GT(o.metrics.rotation_traversed, std::numbers::pi / 2 * 0.9);
  EXPECT_LT(o.metrics.final_att_err, o.metrics.max_att_err);
  EXPECT_GT(o.metrics.field_evals, 0);
}

TEST(SweepNominal, ControllerKeepsNominalMassWhilePlantVaries) {
  // hybrid_flip_geometric_tuned has no integral action: with the plant 20 %
  // heavier than the controller's model (controller.nominal.mass = 0.5 kg)
  // hover settles Δm·g/kx,z = 0.1·9.81/4 = 0.24525 m low (docs/model.md §14 (c)).
  // Without [controller.nominal] the controller follows the plant: no offset.
  const fs::path d = temp_dir("nominal");
  const std::string base = quadbench::testing::kScenarios + "hybrid_flip_geometric_tuned.toml";
  auto text = [&](const std::string& set) {
    return "[sweep]\nname = \"n\"\ndescription = \"x\"\nscenario = \"" + base + "\"\nset = [" + set +
           "]\n[[vary]]\nkey = \"vehicle.mass\"\ndistribution = \"grid\"\nvalues = [1.2]\nrelative = true\n"
           "[success]\nposition_error = 0.01\n";
  };
  const SweepSpec with = parse_sweep(text("\"controller.nominal.mass=0.5\""), (d / "a.toml").string());
  const SampleOutcome a = run_sample(with, 0);
  ASSERT_EQ(a.metrics.status, "completed") << a.metrics.reason;
  EXPECT_NEAR(a.metrics.final_pos_err, 0.1 * 9.81 / 4.0, 1e-6);
  EXPECT_FALSE(a.metrics.success);
  const SweepSpec without = parse_sweep(text(""), (d / "b.toml").string());
  const SampleOutcome b = run_sample(without, 0);
  EXPECT_LT(b.metrics.final_pos_err, 1e-3);
  EXPECT_TRUE(b.metrics.success) << b.metrics.reason;
}

TEST(SweepSerialisation, RoundTrip) {
  SampleOutcome o;
  o.draw.index = 17;
  o.draw.cell = 3;
  o.draw.set = {"a=1", "b=[1,2]"};
  o.draw.shown = {"1", "x"};
  o.metrics.status = "failed";
  o.metrics.final_att_err = 0.25;
  o.metrics.field_evals = 99;
  o.metrics.reason = "why, \"so\"";
  std::string buf;
  serialize(o, buf);
  serialize(o, buf);
  std::size_t pos = 0;
  for (int k = 0; k < 2; ++k) {
    const SampleOutcome p = deserialize(buf, pos);
    EXPECT_EQ(p.draw.index, 17u);
    EXPECT_EQ(p.draw.set, o.draw.set);
    EXPECT_EQ(p.metrics.reason, o.metrics.reason);
    EXPECT_EQ(p.metrics.final_att_err, 0.25);
    EXPECT_TRUE(std::isnan(p.metrics.final_pos_err));
  }
  EXPECT_EQ(pos, buf.size());
  std::size_t bad = 0;
  EXPECT_THROW(deserialize(buf.substr(0, 10), bad), std::runtime_error);
}

}  // namespace
}  // namespace quadbench::sweep::test_sweep
