// Sampled-data control on the rotor-level vehicle, controller.rate with
// [vehicle.rotors] (docs/model.md §16): at each sample the law's request goes
// through the whole mixer, and the four rotor thrusts it chose are held
// until the next sample (zero-order hold of the rotor commands).
#include "test_support.hpp"
#include "sample_periods.hpp"

#include "analysis/summary.hpp"
#include "methods/registry.hpp"
#include "sim/closed_loop.hpp"
#include "sim/run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace quadbench::test_sampled_rotors {
namespace {

using testing::run_scenario;
using testing::ScenarioRun;

using testing::period_of;

std::vector<std::string> flip_at(double rate, const std::string& mixer, std::vector<std::string> more = {}) {
  more.push_back("controller.rate=" + std::to_string(rate));
  more.push_back("vehicle.rotors.mixer=\"" + mixer + "\"");
  return more;
}

bool same_rotor_columns(const Sample& a, const Sample& b) {
  return a.rotor_thrust == b.rotor_thrust && a.rotor_command == b.rotor_command && a.request == b.request &&
         a.thrust == b.thrust && a.torque == b.torque && a.mode.rotors == b.mode.rotors;
}

// Every row inside one period shows the same rotor1..4, rotor_cmd1..4, f and
// M (four rows a period); from one period to the next, once the flip has
// started, they change.  No rotor_saturation event is located between samples: each
// one listed is at a sample, where the mixer's piece changed — and the flip
// does saturate, under both mixers.
TEST(SampledRotors, RotorColumnsAreConstantBetweenSamples) {
  const double rate = 500.0;
  for (const std::string mixer : {"clip", "prioritized"}) {
    SCOPED_TRACE(mixer);
    const ScenarioRun r =
        run_scenario("crazyflie_flip", flip_at(rate, mixer, {"simulation.output_step=0.0005", "simulation.t_final=3"}));
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    const ClosedLoop loop(r.scenario);
    EXPECT_EQ(loop.num_state_events(), 0);
    long rotor_records = 0;
    for (const EventRecord& e : r.result.events) {
      bool at_sample = false;
      period_of(e.t, rate, at_sample);
      if (e.kind == EventRecord::Kind::state) {
        EXPECT_TRUE(at_sample) << e.name << " at t = " << e.t;
      }
      rotor_records += e.name == kRotorSaturationName;
    }
    EXPECT_GE(rotor_records, 2);
    long periods = 0, moving_periods = 0, changed = 0, compared = 0;
    const Sample* first_of_period = nullptr;
    long current = -1;
    for (const Sample& s : r.result.samples) {
      ASSERT_TRUE(s.rotors);
      bool at_sample = false;
      const long k = period_of(s.t, rate, at_sample);
      if (k != current) {
        // From the flip on (t ≥ 2 s; before it the vehicle hovers exactly).
        if (s.t > 2.0) {
          changed += !same_rotor_columns(*first_of_period, s);
          ++moving_periods;
        }
        ++periods;
        current = k;
        first_of_period = &s;
        continue;
      }
      ASSERT_TRUE(same_rotor_columns(*first_of_period, s)) << "t = " << s.t << " (period " << k << ")";
      ++compared;
    }
    EXPECT_GE(compared, 3 * (periods - 1));
    EXPECT_GT(moving_periods, 400);
    EXPECT_GT(changed, moving_periods * 9 / 10);
  }
}

// The mixer decides at the sample, every branch of it: with a row on every
// sample (output_step = 1/rate), the held thrusts are Mixer::mix of the
// request the law makes there — checked against the law run afresh at that
// state by the continuous closed loop, whose request the sampled one must
// reproduce — rotor_cmd is B⁻¹ of it, and the mode holds a piece of the
// mixer that holds there; the samples where that piece changes are the
// rotor_saturation records.
// The prioritized flip takes branches beyond clipping (yaw given up, the
// collective shifted), so the check covers them.
TEST(SampledRotors, TheHeldThrustsAreTheWholeMixersAtTheSample) {
  const double rate = 500.0;
  for (const std::string mixer : {"clip", "prioritized"}) {
    SCOPED_TRACE(mixer);
    const ScenarioRun r = run_scenario("crazyflie_flip", flip_at(rate, mixer, {"simulation.output_step=0.002"}));
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    const Scenario continuous_scenario = load_scenario(quadbench::testing::kScenarios + "crazyflie_flip.toml",
                                                       {"vehicle.rotors.mixer=\"" + mixer + "\""});
    const ClosedLoop continuous(continuous_scenario);
    const Mixer& m = *continuous.mixer();
    long checked = 0, saturated = 0, beyond_clipping = 0;
    const Sample* previous = nullptr;
    std::vector<long> piece_changes;  // sample indices k
    for (const Sample& s : r.result.samples) {
      bool at_sample = false;
      period_of(s.t, rate, at_sample);
      ASSERT_TRUE(at_sample) << s.t;
      if (s.t >= r.scenario.simulation.t_final) continue;  // the last row closes the last period
      // The law at (t_k, x(t_k)) as continuous control evaluates it.
      const Mode mode = continuous.initial_mode(s.t, s.x);
      const Vec4 request = ClosedLoop::rotor_request(continuous.evaluate(s.t, s.x, mode));
      EXPECT_LE((request - s.request).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, request.norm())) << s.t;
      const MixerOutput out = m.mix(s.request[0], s.request.tail<3>());
      EXPECT_EQ(s.rotor_thrust, out.thrust) << "t = " << s.t;
      EXPECT_EQ(s.rotor_command, m.allocation_inverse() * s.request) << "t = " << s.t;
      // The mode's piece describes the mixer at the request: all its margins
      // hold, and its formula gives mix()'s thrusts to within their slack.
      std::array<double, kMixerMargins> g{};
      m.margins(s.mode.rotors, s.request, g.data());
      for (int i = 0; i < m.margin_count(); ++i) EXPECT_GE(g[static_cast<std::size_t>(i)], 0.0) << "t = " << s.t;
      EXPECT_LE((m.thrust_in(s.mode.rotors, s.request) - out.thrust).cwiseAbs().maxCoeff(),
                1e-10 * (m.thrust_max() - m.thrust_min()))
          << "t = " << s.t;
      // A sample that changes the piece is listed as rotor_saturation there.
      if (previous != nullptr && !(previous->mode.rotors == s.mode.rotors)) piece_changes.push_back(std::lround(s.t * rate));
      previous = &s;
      const Vec4 wrench = m.wrench(out.thrust);
      EXPECT_EQ(s.thrust, wrench[0]);
      EXPECT_EQ(s.torque, Vec3(wrench.tail<3>()));
      ++checked;
      saturated += out.branch != MixerBranch::unsaturated;
      beyond_clipping += out.branch == MixerBranch::yaw_reduced || out.branch == MixerBranch::collective_shifted;
    }
    EXPECT_EQ(checked, 3000);  // 6 s at 500 Hz
    std::vector<long> records;
    for (const EventRecord& e : r.result.events) {
      const long k = std::lround(e.t * rate);
      if (e.name == kRotorSaturationName && (records.empty() || records.back() != k)) records.push_back(k);
    }
    EXPECT_EQ(records, piece_changes);
    EXPECT_GE(piece_changes.size(), 2u);
    EXPECT_GT(saturated, 10);
    if (mixer == "prioritized") {
      EXPECT_GT(beyond_clipping, 0);
    }
  }
}

// summary.json's rotor totals count per held period: the time at a bound is
// a whole number of periods, the undelivered wrench the sum of period ·
// |B·T − [f; M]| over the samples, and neither depends on whether the rows
// fall on the samples (the default 0.01 s grid has a row every fifth sample).
TEST(SampledRotors, RotorTotalsCountPerHeldPeriod) {
  const double rate = 500.0, period = 1.0 / rate;
  for (const std::string mixer : {"clip", "prioritized"}) {
    SCOPED_TRACE(mixer);
    const ScenarioRun every = run_scenario("crazyflie_flip", flip_at(rate, mixer, {"simulation.output_step=0.002"}));
    const ScenarioRun grid = run_scenario("crazyflie_flip", flip_at(rate, mixer));
    ASSERT_TRUE(every.result.completed() && grid.result.completed());
    ASSERT_TRUE(every.result.rotors && grid.result.rotors);
    const ClosedLoop loop(every.scenario);
    const Mixer& m = *loop.mixer();
    std::array<long, 4> periods_at_bound{0, 0, 0, 0};
    double undelivered = 0.0;
    for (const Sample& s : every.result.samples) {
      if (s.t >= every.scenario.simulation.t_final) continue;
      const MixerOutput out = m.mix(s.request[0], s.request.tail<3>());
      // The bound docs/outputs.md counts: the piece's clamps, and the rotor
      // whose bound sets λ or δ with any rotor tied to it.
      const MixerPiece& piece = s.mode.rotors;
      const std::array<int, 4> bound = m.at_bound(piece);
      const double limit = piece.bound_side < 0 ? m.thrust_min() : m.thrust_max();
      for (std::size_t i = 0; i < 4; ++i) {
        const bool tied = piece.bound_rotor >= 0 && std::abs(out.thrust[static_cast<int>(i)] - limit) <=
                                                        1e-9 * (m.thrust_max() - m.thrust_min());
        periods_at_bound[i] += bound[i] != 0 || tied;
      }
      undelivered += period * (m.wrench(out.thrust) - s.request).norm();
    }
    long total_periods = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      total_periods += periods_at_bound[i];
      EXPECT_NEAR(every.result.rotors->saturated_seconds[i], periods_at_bound[i] * period, 1e-9) << "rotor " << i;
      EXPECT_NEAR(grid.result.rotors->saturated_seconds[i], periods_at_bound[i] * period, 1e-9) << "rotor " << i;
    }
    EXPECT_GT(total_periods, 10);
    EXPECT_NEAR(every.result.rotors->undelivered_wrench, undelivered, 1e-12 + 1e-9 * undelivered);
    EXPECT_NEAR(grid.result.rotors->undelivered_wrench, undelivered, 1e-12 + 1e-9 * undelivered);
    EXPECT_GT(undelivered, 0.0);
    const auto j = summary_json(grid.scenario, grid.result);
    EXPECT_EQ(j["rotors"]["quadrature"].get<std::string>(), "exact per held period (controller.rate)");
  }
}

// Every registered integrator runs the sampled rotor-level flip; rk4,
// rkmk45, cvode-bdf and lgvi agree with a tight rkmk45 run of it to 1e-5 m
// (the held field is one field for all of them).  At 1e-9: CVODE restarts at
// order 1 at each of the 3000 samples, and at 1e-8 its BDF ends 5.7e-5 m
// away (Adams 2.0e-5 m; continuous control, 2.3e-6 m).  rk4 at dt = 1e-4,
// which divides the period, checks the reference independently.
TEST(SampledRotors, EveryIntegratorRunsTheFlipAt500Hz) {
  const std::vector<std::string> base = flip_at(500.0, "prioritized", {"simulation.dt=1e-4"});
  std::vector<std::string> tight = base;
  tight.insert(tight.end(), {"simulation.integrator=\"rkmk45\"", "simulation.rtol=1e-12", "simulation.atol=1e-12"});
  const ScenarioRun reference = run_scenario("crazyflie_flip", tight);
  ASSERT_TRUE(reference.result.completed()) << reference.result.reason;
  const Vec3 p_ref = reference.result.samples.back().x.p;
  for (const IntegratorInfo& info : integrator_registry()) {
    SCOPED_TRACE(info.name);
    std::vector<std::string> set = base;
    set.insert(set.end(), {"simulation.integrator=\"" + info.name + "\"", "simulation.rtol=1e-9",
                           "simulation.atol=1e-9"});
    const ScenarioRun r = run_scenario("crazyflie_flip", set);
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    EXPECT_EQ(r.result.control_samples, 3000);
    const double error = (r.result.samples.back().x.p - p_ref).norm();
    if (info.name == "rk4" || info.name == "rkmk45" || info.name == "cvode-bdf" || info.name == "lgvi") {
      EXPECT_LT(error, 1e-5) << "final position error " << error;
    }
  }
}

// The largest distance between two runs' positions over the output grid.
double distance(const RunResult& a, const RunResult& b) {
  EXPECT_EQ(a.samples.size(), b.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.samples.size(), b.samples.size()); ++i) {
    EXPECT_DOUBLE_EQ(a.samples[i].t, b.samples[i].t);
    worst = std::max(worst, (a.samples[i].x.p - b.samples[i].x.p).norm());
  }
  return worst;
}

// Least-squares slope of log error against log period.
double fitted_order(const std::vector<double>& rates, const std::vector<double>& errors) {
  const double n = static_cast<double>(rates.size());
  double mh = 0, me = 0;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    mh += std::log(1.0 / rates[i]) / n;
    me += std::log(errors[i]) / n;
  }
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    const double h = std::log(1.0 / rates[i]) - mh;
    sxy += h * (std::log(errors[i]) - me);
    sxx += h * h;
  }
  return sxy / sxx;
}

// As rate → ∞ the held rotor commands converge to the continuous
// rotor-level run like 1/rate, where no rotor saturates: helix on rotors
// with room to spare (the Hummingbird's k_f on 1 m arms, ω up to 1e5 rad/s;
// the Hummingbird itself clamps rotor 1 at the start of helix), checked
// unsaturated in every run.
TEST(SampledRotors, ConvergesToContinuousRotorControlAtOrderOne) {
  const std::vector<std::string> base = testing::unclamped_rotors(
      {"simulation.t_final=4", "simulation.integrator=\"rkmk45\"", "simulation.rtol=1e-11", "simulation.atol=1e-11"});
  const ScenarioRun continuous = run_scenario("helix", base);
  ASSERT_TRUE(continuous.result.completed());
  ASSERT_TRUE(continuous.result.rotors);
  std::vector<double> rates = {100.0, 200.0, 400.0, 800.0}, errors;
  for (double rate : rates) {
    std::vector<std::string> set = base;
    set.push_back("controller.rate=" + std::to_string(rate));
    const ScenarioRun r = run_scenario("helix", set);
    ASSERT_TRUE(r.result.completed()) << r.result.reason;
    ASSERT_TRUE(r.result.rotors);
    for (double seconds : r.result.rotors->saturated_seconds) EXPECT_EQ(seconds, 0.0) << rate << " Hz";
    errors.push_back(distance(r.result, continuous.result));
  }
  const double order = fitted_order(rates, errors);
  EXPECT_GT(order, 0.8) << "observed order " << order;
  EXPECT_LT(order, 1.2) << "observed order " << order;
  EXPECT_LT(errors.back(), 1e-2);
}

}  // namespace
}  // namespace quadbench::test_sampled_rotors
