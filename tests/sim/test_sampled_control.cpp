// Sampled-data control, controller.rate (docs/model.md §16): the law runs at
// t_k = k / rate, its output is held in the mode in between (zero-order
// hold), its decisions are taken at the samples.
#include "fixtures.hpp"
#include "test_support.hpp"
#include "sample_periods.hpp"

#include "analysis/summary.hpp"
#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

namespace quadbench::test_sampled_control {
namespace {

using testing::run_scenario;
using testing::ScenarioRun;

using testing::period_of;

bool same_columns(const Sample& a, const Sample& b) {
  return a.thrust == b.thrust && a.torque == b.torque && a.xd == b.xd && a.vd == b.vd &&
         a.qd.coeffs() == b.qd.coeffs() && a.qe.coeffs() == b.qe.coeffs() && a.sign == b.sign &&
         a.mode.thrust_saturation == b.mode.thrust_saturation && a.mode.torque_saturation == b.mode.torque_saturation &&
         a.mode.thrust_fallback == b.mode.thrust_fallback && a.thrust_cut == b.thrust_cut;
}

// Every row inside one sample period shows the same control columns (f, M,
// xd, vd, qd, qe, h and the saturation flags), though the state moves and a
// [sensor] samples 10 times a period; from one period to the next they
// change.  No state event is located: the law's decisions are its samples'
// (recorded at their times).
TEST(SampledControl, ControlColumnsAreConstantBetweenSamples) {
  for (const char* name : {"helix", "attitude_step", "gtc_flip"}) {
    SCOPED_TRACE(name);
    const ScenarioRun r = run_scenario(name, {"controller.rate=50", "simulation.output_step=0.001",
                                              "sensor.attitude_noise_deg=0.5", "sensor.sample_rate=500",
                                              "sensor.seed=7"});
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    const ClosedLoop loop(r.scenario);
    EXPECT_EQ(loop.num_state_events(), 0);
    for (const EventRecord& e : r.result.events) {  // decisions are recorded where a sample took them
      bool at_sample = false;
      period_of(e.t, 50.0, at_sample);
      if (e.kind == EventRecord::Kind::state) {
        EXPECT_TRUE(at_sample) << e.name << " at t = " << e.t;
      }
    }
    long periods = 0, changed = 0, compared = 0;
    const Sample* first_of_period = nullptr;
    long current = -1;
    for (const Sample& s : r.result.samples) {
      bool at_sample = false;
      const long k = period_of(s.t, 50.0, at_sample);
      if (k != current) {
        if (first_of_period != nullptr && !same_columns(*first_of_period, s)) ++changed;
        ++periods;
        current = k;
        first_of_period = &s;
        continue;
      }
      ASSERT_TRUE(same_columns(*first_of_period, s)) << "t = " << s.t << " (period " << k << ")";
      ++compared;
    }
    EXPECT_GT(compared, 10 * periods);  // ~19 rows a period
    EXPECT_GT(changed, periods * 9 / 10);
  }
}

// The law's torque limit is applied at the samples: every held torque is
// within it, and the saturation flags are the samples' comparisons.
TEST(SampledControl, SaturationIsTakenAtSamples) {
  const ScenarioRun r = run_scenario("attitude_step", {"controller.rate=100"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  const Vec3 limit = *r.scenario.vehicle.saturation.torque_max;
  long saturated = 0;
  for (const Sample& s : r.result.samples) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(s.torque[i]), limit[i]) << "t = " << s.t;
      if (s.mode.torque_saturation[static_cast<std::size_t>(i)] != 0) {
        ++saturated;
        EXPECT_EQ(std::abs(s.torque[i]), limit[i]);
      }
    }
  }
  EXPECT_GT(saturated, 0);  // the step does saturate (docs/model.md §6)
}

// A decision a sample changes is recorded as the state event that switches it
// in continuous control, at the sample's time: the torque limits of
// attitude_step, hold's heading events on helix_fast_start.
TEST(SampledControl, DecisionsTakenAtSamplesAreRecorded) {
  for (const auto& [name, set, event] :
       {std::tuple<std::string, std::string, std::string>{"attitude_step", "controller.rate=100", "torque_"},
        {"helix_fast_start", "controller.heading_singularity=\"hold\"", "heading_singular"}}) {
    SCOPED_TRACE(name);
    const ScenarioRun r = run_scenario(name, {"controller.rate=100", set});
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    long found = 0;
    for (const EventRecord& e : r.result.events) {
      if (e.kind != EventRecord::Kind::state) continue;
      bool at_sample = false;
      period_of(e.t, 100.0, at_sample);
      EXPECT_TRUE(at_sample) << e.name << " at t = " << e.t;
      if (e.name.starts_with(event)) ++found;
    }
    EXPECT_GE(found, 1) << event;
  }
}

// The hysteresis jump of a sampled law happens at a sample (its time is a
// multiple of the period), recorded as the state event it is.
TEST(SampledControl, HysteresisJumpsAtSamples) {
  const ScenarioRun r = run_scenario("attitude_hysteresis", {"controller.rate=40"});
  ASSERT_TRUE(r.result.completed()) << r.result.reason;
  long jumps = 0;
  for (const EventRecord& e : r.result.events) {
    if (e.name != kHysteresisJumpName) continue;
    ++jumps;
    bool at_sample = false;
    period_of(e.t, 40.0, at_sample);
    EXPECT_TRUE(at_sample) << "jump at t = " << e.t;
  }
  EXPECT_GE(jumps, 1);
}

// The samples: rate·T of them (the start's included) when rate·T is an
// integer, floor(rate·T) + 1 otherwise; counted in summary.json, not listed
// among the events.  With no other time event, rkmk45 restarts once a
// sample, and rk4 at a step dividing the period takes T/dt steps, as
// without a rate: the samples cost it nothing.
TEST(SampledControl, SampleCountAndRestarts) {
  for (const auto& [rate, t_final, samples] :
       {std::tuple{50.0, 10.0, 500L}, std::tuple{30.0, 10.0, 300L}, std::tuple{30.0, 10.01, 301L}}) {
    SCOPED_TRACE(std::to_string(rate) + " Hz over " + std::to_string(t_final) + " s");
    const std::vector<std::string> set = {"controller.rate=" + std::to_string(rate),
                                          "simulation.t_final=" + std::to_string(t_final)};
    std::vector<std::string> adaptive = set;
    adaptive.insert(adaptive.end(), {"simulation.integrator=\"rkmk45\"", "simulation.rtol=1e-8", "simulation.atol=1e-8"});
    const ScenarioRun r = run_scenario("helix", adaptive);
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    EXPECT_EQ(r.result.control_samples, samples);
    EXPECT_EQ(r.result.restarts, samples);
    EXPECT_GE(r.result.counters.steps, samples);
    for (const EventRecord& e : r.result.events) EXPECT_NE(e.name, kControlSampleName);
    const auto j = summary_json(r.scenario, r.result);
    EXPECT_EQ(j["sampled_control"]["samples"].get<long>(), samples);
    EXPECT_EQ(j["sampled_control"]["restarts"].get<long>(), samples);
    EXPECT_EQ(j["sampled_control"]["rate_hz"].get<double>(), rate);
  }
  const ScenarioRun fixed = run_scenario("helix", {"controller.rate=50", "simulation.integrator=\"rk4\"",
                                                   "simulation.dt=0.002"});
  const ScenarioRun continuous = run_scenario("helix", {"simulation.integrator=\"rk4\"", "simulation.dt=0.002"});
  ASSERT_TRUE(fixed.result.completed());
  EXPECT_EQ(fixed.result.counters.steps, 5000);
  EXPECT_EQ(fixed.result.counters.steps, continuous.result.counters.steps);
  EXPECT_FALSE(summary_json(continuous.scenario, continuous.result).contains("sampled_control"));
  // A row a sample only where the output grid has one: 1001 rows, as without a rate.
  EXPECT_EQ(fixed.result.samples.size(), continuous.result.samples.size());
}

// The largest distance between the sampled and the continuous runs' positions
// over the output grid.
double distance_to_continuous(const RunResult& sampled, const RunResult& continuous) {
  EXPECT_EQ(sampled.samples.size(), continuous.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(sampled.samples.size(), continuous.samples.size()); ++i) {
    EXPECT_DOUBLE_EQ(sampled.samples[i].t, continuous.samples[i].t);
    worst = std::max(worst, (sampled.samples[i].x.p - continuous.samples[i].x.p).norm());
  }
  return worst;
}

// As rate → ∞ the zero-order hold's error against continuous control falls
// like 1/rate (the hold lags by half a period on average): the observed
// order, a least-squares slope of log error against log period over four
// rates, lies in [0.8, 1.2].
TEST(SampledControl, ConvergesToContinuousControlAtOrderOne) {
  const std::vector<std::string> base = {"simulation.t_final=4", "simulation.integrator=\"rkmk45\"",
                                         "simulation.rtol=1e-11", "simulation.atol=1e-11"};
  const ScenarioRun continuous = run_scenario("helix", base);
  ASSERT_TRUE(continuous.result.completed());
  std::vector<double> log_h, log_e;
  for (double rate : {100.0, 200.0, 400.0, 800.0}) {
    std::vector<std::string> set = base;
    set.push_back("controller.rate=" + std::to_string(rate));
    const ScenarioRun r = run_scenario("helix", set);
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    const double error = distance_to_continuous(r.result, continuous.result);
    log_h.push_back(std::log(1.0 / rate));
    log_e.push_back(std::log(error));
  }
  const double n = static_cast<double>(log_h.size());
  double mh = 0, me = 0;
  for (std::size_t i = 0; i < log_h.size(); ++i) {
    mh += log_h[i] / n;
    me += log_e[i] / n;
  }
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < log_h.size(); ++i) {
    sxy += (log_h[i] - mh) * (log_e[i] - me);
    sxx += (log_h[i] - mh) * (log_h[i] - mh);
  }
  const double order = sxy / sxx;
  EXPECT_GT(order, 0.8) << "observed order " << order;
  EXPECT_LT(order, 1.2) << "observed order " << order;
  EXPECT_LT(std::exp(log_e.back()), 1e-2);  // 800 Hz: close to continuous
}

// Every registered integrator runs a sampled law; rk4, rkmk45, cvode-bdf and
// lgvi agree with a tight rkmk45 run of the same sampled law (the sampled
// field is one field for all of them).
TEST(SampledControl, EveryIntegratorRunsWithARate) {
  const std::vector<std::string> base = {"controller.rate=100", "simulation.t_final=3", "simulation.dt=0.001"};
  std::vector<std::string> tight = base;
  tight.insert(tight.end(), {"simulation.integrator=\"rkmk45\"", "simulation.rtol=1e-12", "simulation.atol=1e-12"});
  const ScenarioRun reference = run_scenario("helix", tight);
  ASSERT_TRUE(reference.result.completed());
  const Vec3 p_ref = reference.result.samples.back().x.p;
  for (const IntegratorInfo& info : integrator_registry()) {
    SCOPED_TRACE(info.name);
    std::vector<std::string> set = base;
    set.insert(set.end(), {"simulation.integrator=\"" + info.name + "\"", "simulation.rtol=1e-8",
                           "simulation.atol=1e-8"});
    const ScenarioRun r = run_scenario("helix", set);
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    EXPECT_EQ(r.result.control_samples, 300);
    const double error = (r.result.samples.back().x.p - p_ref).norm();
    if (info.name == "rk4" || info.name == "rkmk45" || info.name == "cvode-bdf" || info.name == "lgvi") {
      EXPECT_LT(error, 1e-5) << "final position error " << error;
    }
  }
}

// controller.heading_singularity = "fail" under a rate: the run ends at the
// first sample inside the heading margin, as the located event would have
// ended it between samples.
TEST(SampledControl, HeadingFailEndsTheRunAtASample) {
  const ScenarioRun r = run_scenario("helix_fast_start", {"controller.rate=200"});
  ASSERT_FALSE(r.result.completed());
  EXPECT_EQ(r.result.cause, FailureCause::terminal_event);
  EXPECT_EQ(r.result.terminal_event, "heading_singular");
  bool at_sample = false;
  period_of(r.result.failure_time, 200.0, at_sample);
  EXPECT_TRUE(at_sample) << r.result.failure_time;
  const ScenarioRun located = run_scenario("helix_fast_start");
  ASSERT_EQ(located.result.terminal_event, "heading_singular");
  EXPECT_NEAR(r.result.failure_time, located.result.failure_time, 0.05);
}

}  // namespace
}  // namespace quadbench::test_sampled_control
