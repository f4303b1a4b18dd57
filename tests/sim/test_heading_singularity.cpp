// GTC's heading singularity (docs/model.md §3.1, issue 14): the located state event
// `heading_singular`, the `fail` and `hold` policies, on the reproducer
// scenarios/helix_fast_start.toml (the S1 helix started at 16 m/s), for
// every registered integrator.
#include "methods/registry.hpp"
#include "control/controllers.hpp"
#include "integrators/integrator.hpp"
#include "lie/so3.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace test_heading_singularity {

using namespace quadbench;

namespace {

const std::string kFastStart = quadbench::testing::kScenarios + "helix_fast_start.toml";
const std::string kHold = "controller.heading_singularity=\"hold\"";

RunResult run(const Scenario& s, const std::string& integrator) {
  const ClosedLoop loop(s);
  return find_integrator(integrator).make()->run(loop, RunSettings::from(s.simulation));
}

Scenario fast_start(std::vector<std::string> overrides, const std::string& integrator) {
  overrides.push_back("simulation.integrator=\"" + integrator + "\"");
#ifdef QUADBENCH_SANITIZED_BUILD
  // The scenario's 30 s budget is for Release; a Debug + ASan/UBSan step
  // costs ~1,000× more (rk4 ran out of it there).
  overrides.push_back("simulation.max_wall_seconds=900.0");
#endif
  return load_scenario(kFastStart, overrides);
}

const EventRecord* find_event(const RunResult& r, const std::string& name) {
  for (const EventRecord& e : r.events)
    if (e.name == name) return &e;
  return nullptr;
}

// Angle of the rotation between two rotation matrices (rad), from
// ‖A − B‖_F = 2√2 sin(θ/2): accurate for small θ (acos of the trace is not).
double angle_between(const Mat3& A, const Mat3& B) {
  return 2.0 * std::asin(std::min(1.0, (A - B).norm() / (2.0 * std::sqrt(2.0))));
}

Mode mode_of(const Sample& s) { return s.mode; }

}  // namespace

TEST(HeadingSingularity, CheapEventFunctionsEqualTheFieldsBitForBit) {
  // The driver reads the heading margin from the position loop alone (no
  // attitude law, no field evaluation); that must be the margin the
  // controller computed.  States around the reproducer's path, both policies
  // and both heading modes.
  for (const std::string& policy : {std::string("fail"), std::string("hold")}) {
    const Scenario s = load_scenario(kFastStart, {"controller.heading_singularity=\"" + policy + "\""});
    const ClosedLoop loop(s);
    ASSERT_GE(loop.num_state_events(), 2);
    for (int k = 0; k < 40; ++k) {
      State x = loop.initial_state();
      x.p = Vec3(0.01 * k, -0.02 * k, 0.03 * k);
      x.v = Vec3(16.0 - 0.3 * k, 0.1 * k, -0.05 * k);
      x.R = lie::exp(Vec3(0.02 * k, -0.04 * k, 0.01 * k));
      x.w = Vec3(0.5, -0.2 * k, 0.1);
      Mode mode = loop.initial_mode(0.004 * k, x);
      if (policy == "hold" && k % 3 == 1) {
        mode.heading_hold = true;
        mode.held_heading = {0.0, 0.0, 1.0};
      }
      if (policy == "hold" && k % 3 == 2) {
        mode.heading_return = true;
        mode.return_start = 0.001 * k;
        mode.return_angle = 2.5;
      }
      std::vector<double> cheap(static_cast<std::size_t>(loop.num_state_events()));
      std::vector<double> full(cheap.size());
      long evals = 0;
      loop.state_event_functions(0.004 * k, x, mode, cheap.data(), &evals);
      EXPECT_EQ(evals, 0) << "the heading events need no field evaluation";
      loop.state_event_functions(0.004 * k, loop.evaluate(0.004 * k, x, mode), mode, full.data());
      for (std::size_t i = 0; i < cheap.size(); ++i)
        EXPECT_EQ(cheap[i], full[i]) << policy << " k=" << k << " " << loop.state_events()[i].name;
    }
  }
}

TEST(HeadingSingularity, FailEndsEveryIntegratorAtTheSameNamedEvent) {
  // docs/model.md §3.1: past |b3d × b1c| = 0 Lee's law has no solution.  Every method
  // must stop at the located event with a named failure, keep its partial
  // trajectory, and agree on the time: the adaptive ones at rtol 1e-12
  // within 1e-9 s, the fixed-step ones (dt = 1e-3) within their accuracy.
  std::map<std::string, double> t_event;
  for (const IntegratorInfo& info : integrator_registry()) {
    SCOPED_TRACE(info.name);
    const Scenario s = fast_start({}, info.name);
    const RunResult r = run(s, info.name);
    ASSERT_FALSE(r.completed());
    EXPECT_NE(r.reason.find("heading_singular at t = "), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find("heading_singularity = \"fail\""), std::string::npos) << r.reason;
    const EventRecord* e = find_event(r, "heading_singular");
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->direction, -1);
    EXPECT_EQ(r.failure_time, e->t);
    ASSERT_FALSE(r.samples.empty());
    EXPECT_EQ(r.samples.back().t, e->t) << "the last row is the state at the event";
    for (const Sample& row : r.samples) ASSERT_TRUE(row.x.p.allFinite() && row.x.R.allFinite()) << row.t;
    EXPECT_LT(r.wall_seconds, s.simulation.max_wall_seconds);
    // At the event the margin is ε (to the location tolerance).
    const ClosedLoop loop(s);
    const Evaluation at = loop.evaluate(e->t, r.samples.back().x, mode_of(r.samples.back()));
    EXPECT_NEAR(at.control.heading_margin, s.controller.heading_margin, 1e-6);
    t_event[info.name] = e->t;
  }
  const double reference = t_event.at("cvode-bdf");
  for (const char* name : {"cvode-adams", "arkode-erk", "arkode-imex", "rkmk45", "dp45", "rkmk853", "dp853"})
    EXPECT_NEAR(t_event.at(name), reference, 1e-9) << name;
  // Fixed step h = 1e-3: the event time inherits the method's global error.
  const std::map<std::string, double> fixed_tolerance{
      {"euler", 2e-3}, {"euler-paper", 2e-3}, {"lie-euler", 2e-3}, {"cg3", 1e-5},
      {"rk4", 1e-6},   {"rk4-proj", 1e-6},    {"rkmk4", 1e-6},     {"cf4", 1e-6}};
  for (const auto& [name, tolerance] : fixed_tolerance) EXPECT_NEAR(t_event.at(name), reference, tolerance) << name;
}

TEST(HeadingSingularity, HoldCompletesEveryIntegratorWithRdContinuous) {
  // `hold`: every method completes, finite; the desired attitude is the same
  // rotation on both sides of every heading event (hold, release, end of the
  // return turn) and the feed-forward stays finite and bounded throughout.
  for (const IntegratorInfo& info : integrator_registry()) {
    SCOPED_TRACE(info.name);
    const Scenario s = fast_start({kHold}, info.name);
    const ClosedLoop loop(s);
    const RunResult r = run(s, info.name);
    ASSERT_TRUE(r.completed()) << r.reason;
    const EventRecord* in = find_event(r, "heading_singular");
    const EventRecord* out = find_event(r, "heading_release");
    const EventRecord* back = find_event(r, "heading_returned");
    ASSERT_NE(in, nullptr);
    ASSERT_NE(out, nullptr);
    ASSERT_NE(back, nullptr);
    EXPECT_EQ(in->direction, -1);
    EXPECT_EQ(out->direction, +1);
    EXPECT_LT(in->t, out->t);
    EXPECT_NEAR(back->t, out->t + s.controller.heading_return_seconds, 1e-9);
    int switches = 0;
    double max_omega_d = 0.0;
    for (std::size_t k = 0; k < r.samples.size(); ++k) {
      const Sample& row = r.samples[k];
      ASSERT_TRUE(row.x.p.allFinite() && row.x.v.allFinite() && row.x.R.allFinite() && row.x.w.allFinite())
          << row.t;
      const Evaluation e = loop.evaluate(row.t, row.x, row.mode);
      ASSERT_TRUE(e.control.desired.R.allFinite() && e.control.desired.omega.allFinite() &&
                  e.control.desired.omega_dot.allFinite())
          << row.t;
      max_omega_d = std::max(max_omega_d, e.control.desired.omega.norm());
      // A row at an event carries the mode after it; the row before, the
      // mode before it (every event writes a row).  Rd at the event state
      // must be the same rotation in both.
      if (k > 0 && !(r.samples[k - 1].mode == row.mode)) {
        const Evaluation before = loop.evaluate(row.t, row.x, r.samples[k - 1].mode);
        EXPECT_LT(angle_between(before.control.desired.R, e.control.desired.R), 1e-9) << row.t;
        EXPECT_LT((before.control.desired.R.col(2) - e.control.desired.R.col(2)).norm(), 1e-15) << row.t;
        ++switches;
      }
    }
    EXPECT_GE(switches, 3);
    // Lee's |Ωd| ~ |ḃ3d|/margin is ~100 rad/s at the 0.01 margin; held and
    // returning it stays of the order of |ḃ3d|.
    EXPECT_LT(max_omega_d, 200.0);
  }
}

TEST(HeadingSingularity, HeldRdIsContinuousAndItsFeedForwardIsItsDerivative) {
  // Under `hold` Ωd, Ω̇d are the exact derivatives of the held (and the
  // returning) Rd: central
  // differences of Rd(t) and Ωd(t) along the closed-loop flow (cvode at 1e-12
  // gives the states) agree with them.
  const Scenario s = fast_start({kHold}, "cvode-bdf");
  const ClosedLoop loop(s);
  const RunResult r = run(s, "cvode-bdf");
  ASSERT_TRUE(r.completed()) << r.reason;
  int checked = 0;
  for (const Sample& row : r.samples) {
    if (!row.mode.heading_hold && !row.mode.heading_return) continue;
    const double h = 1e-6;
    const State xp = quadbench::testing::flow_step(loop, row.t, row.x, row.mode, h);
    const State xm = quadbench::testing::flow_step(loop, row.t, row.x, row.mode, -h);
    const Evaluation e0 = loop.evaluate(row.t, row.x, row.mode);
    const Evaluation ep = loop.evaluate(row.t + h, xp, row.mode);
    const Evaluation em = loop.evaluate(row.t - h, xm, row.mode);
    const Mat3& Rd = e0.control.desired.R;
    const Mat3 dRd = (ep.control.desired.R - em.control.desired.R) / (2 * h);
    const Vec3 omega_fd = lie::vee(Rd.transpose() * dRd);
    const Vec3 omega_dot_fd = (ep.control.desired.omega - em.control.desired.omega) / (2 * h);
    const double scale = 1.0 + e0.control.desired.omega.norm();
    EXPECT_LT((omega_fd - e0.control.desired.omega).norm(), 1e-5 * scale) << row.t;
    EXPECT_LT((omega_dot_fd - e0.control.desired.omega_dot).norm(),
              1e-4 * (1.0 + e0.control.desired.omega_dot.norm()))
        << row.t;
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(HeadingSingularity, ScenarioKeysAreValidated) {
  const Scenario defaults = load_scenario(quadbench::testing::kScenarios + "helix.toml");
  EXPECT_EQ(defaults.controller.heading_singularity, HeadingSingularity::fail);
  EXPECT_EQ(defaults.controller.heading_margin, kDefaultHeadingMargin);
  EXPECT_EQ(defaults.controller.heading_release_margin, kDefaultHeadingReleaseFactor * kDefaultHeadingMargin);
  const Scenario set = load_scenario(kFastStart, {kHold, "controller.heading_margin=0.05"});
  EXPECT_EQ(set.controller.heading_singularity, HeadingSingularity::hold);
  EXPECT_EQ(set.controller.heading_release_margin, 0.25);
  EXPECT_EQ(set.controller.heading_return_seconds, kDefaultHeadingReturnSeconds);
  auto error_of = [](const std::vector<std::string>& o) -> std::string {
    try {
      load_scenario(kFastStart, o);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of({"controller.heading_return_seconds=0"}).find("controller.heading_return_seconds"),
            std::string::npos);
  EXPECT_NE(error_of({"controller.heading_singularity=\"ignore\""}).find("controller.heading_singularity"),
            std::string::npos);
  EXPECT_NE(error_of({"controller.heading_margin=0"}).find("0 < heading_margin < 1"), std::string::npos);
  EXPECT_NE(error_of({"controller.heading_margin=0.5"}).find("heading_release_margin"), std::string::npos);
  EXPECT_NE(error_of({"controller.heading_release_margin=0.005"}).find("heading_margin (0.01) <"),
            std::string::npos);
  const std::string paper = quadbench::testing::kScenarios + "hybrid_flip.toml";
  try {
    load_scenario(paper, {kHold});
    ADD_FAILURE() << "hybrid_paper has no Lee construction: the key must be refused";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("not applicable"), std::string::npos) << e.what();
  }
}

TEST(HeadingSingularity, FailAtTheStartFailsAtTheStart) {
  // Starting inside the margin is past the event already.
  const Scenario s = load_scenario(kFastStart, {"controller.heading_margin=0.18"});
  const RunResult r = run(s, "rk4");
  ASSERT_FALSE(r.completed());
  EXPECT_EQ(r.failure_time, 0.0);
  EXPECT_NE(r.reason.find("heading_singular at t = 0 s (already past"), std::string::npos) << r.reason;
  ASSERT_EQ(r.samples.size(), 1u);
}

}  // namespace test_heading_singularity
