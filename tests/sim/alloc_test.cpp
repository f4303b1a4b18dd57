// No heap allocation in the hot path (issue 6, item 4): ClosedLoop::evaluate
// for every scenario file, and one step of every fixed-step kernel, at states
// along each scenario's run (every segment, so every mode is visited).
//
// This executable replaces the global operator new/delete with counting
// versions, and interposes the C allocator (malloc, calloc, realloc,
// aligned_alloc, posix_memalign, memalign; glibc's __libc_* entry points do
// the work), so that Eigen's aligned_malloc and anything else that bypasses
// operator new is caught too.  It is its own executable (bench/CMakeLists.txt)
// and is not built under QUADBENCH_SANITIZE: ASan replaces the same
// functions.  Counting is armed only around the calls under test.
#include "methods/registry.hpp"
#include "control/controller.hpp"
#include "integrators/fixed_step.hpp"
#include "integrators/integrator.hpp"
#include "scenario/loader.hpp"
#include "sim/closed_loop.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
#include <string>
#include <vector>

// ------------------------------------------------------------- counting --

namespace {
// Keeps a value the optimiser must not drop.
volatile double benchmark_sink = 0.0;
std::atomic<bool> g_armed{false};
std::atomic<long> g_new_calls{0};
std::atomic<long> g_malloc_calls{0};

inline void count_new() {
  if (g_armed.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1, std::memory_order_relaxed);
}
inline void count_malloc() {
  if (g_armed.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  count_malloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  count_malloc();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  count_malloc();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  count_malloc();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  count_malloc();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  count_malloc();
  void* p = __libc_memalign(alignment, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}  // extern "C"

namespace {
void* allocate(std::size_t n) {
  count_new();
  void* p = __libc_malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* allocate_aligned(std::size_t n, std::align_val_t a) {
  count_new();
  void* p = __libc_memalign(static_cast<std::size_t>(a), n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return allocate_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocate_aligned(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return allocate_aligned(n, a);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return allocate_aligned(n, a);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { __libc_free(p); }

namespace {

struct Allocations {
  long new_calls = 0;
  long malloc_calls = 0;
  long total() const { return new_calls + malloc_calls; }
};

// Runs f() with counting armed; returns what it allocated.
template <class F>
Allocations count_allocations(F&& f) {
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_armed = true;
  f();
  g_armed = false;
  return {g_new_calls.load(), g_malloc_calls.load()};
}

}  // namespace

// ---------------------------------------------------------------- tests --

using namespace quadbench;

namespace {

const std::string kScenarioDir = std::string(QUADBENCH_SOURCE_DIR) + "/scenarios";

std::vector<std::string> scenario_files() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(kScenarioDir))
    if (e.path().extension() == ".toml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::string stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

struct Case {
  Scenario scenario;
  std::unique_ptr<ClosedLoop> loop;
  std::vector<Sample> states;  // along an rk4 run: ~24 spread rows + every event row
};

// The states a test visits: rows of an rk4 run at the scenario's dt
// (evenly spread, plus the rows recorded at events, where the mode has just
// changed), each with its mode.
const Case& case_for(const std::string& path) {
  static std::vector<std::pair<std::string, std::unique_ptr<Case>>> cache;
  for (auto& [p, c] : cache)
    if (p == path) return *c;
  auto c = std::make_unique<Case>();
  c->scenario = load_scenario(path);
  c->loop = std::make_unique<ClosedLoop>(c->scenario);
  const RunResult r = find_integrator("rk4").make()->run(*c->loop, RunSettings::from(c->scenario.simulation));
  const std::size_t n = r.samples.size();
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, n / 24)) c->states.push_back(r.samples[i]);
  for (const EventRecord& ev : r.events)
    for (const Sample& s : r.samples)
      if (s.t == ev.t) c->states.push_back(s);
  c->states.push_back(r.samples.back());
  cache.emplace_back(path, std::move(c));
  return *cache.back().second;
}

}  // namespace

TEST(AllocationCounter, SeesOperatorNewEigenAndMalloc) {
  // The counter itself: each kind of allocation is caught.
  const Allocations a = count_allocations([] {
    auto* p = new double[4];
    delete[] p;
  });
  EXPECT_EQ(a.new_calls, 1);
  const Allocations b = count_allocations([] {
    Eigen::VectorXd v(64);
    v.setZero();
    EXPECT_EQ(v.sum(), 0.0);
  });
  EXPECT_GE(b.total(), 1) << "Eigen's aligned_malloc must be counted";
  const Allocations c = count_allocations([] { free(malloc(16)); });
  EXPECT_EQ(c.malloc_calls, 1);
  const Allocations d = count_allocations([] {
    std::vector<int> v(10);
    EXPECT_EQ(v.size(), 10u);
  });
  EXPECT_GE(d.total(), 1);
}

class EveryScenario : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryScenario, FieldEvaluationDoesNotAllocate) {
  const Case& c = case_for(GetParam());
  ASSERT_FALSE(c.states.empty());
  for (const Sample& s : c.states) {
    Evaluation e;
    const Allocations a = count_allocations([&] { e = c.loop->evaluate(s.t, s.x, s.mode); });
    EXPECT_EQ(a.total(), 0) << stem(GetParam()) << " at t = " << s.t << " (segment " << s.mode.segment
                            << "): " << a.new_calls << " operator new, " << a.malloc_calls << " malloc";
    EXPECT_TRUE(e.tangent.w_dot.allFinite());
  }
}

TEST_P(EveryScenario, StateEventFunctionsDoNotAllocate) {
  // The fixed-step driver reads them after every step.
  const Case& c = case_for(GetParam());
  std::vector<double> g(static_cast<std::size_t>(std::max(1, c.loop->num_state_events())));
  for (const Sample& s : c.states) {
    const Allocations a =
        count_allocations([&] { c.loop->state_event_functions(s.t, s.x, s.mode, g.data()); });
    EXPECT_EQ(a.total(), 0) << stem(GetParam()) << " at t = " << s.t;
  }
}

TEST_P(EveryScenario, OneStepOfEveryFixedStepKernelDoesNotAllocate) {
  const Case& c = case_for(GetParam());
  const double h = c.scenario.simulation.dt;
  int kernels = 0;
  for (const IntegratorInfo& info : integrator_registry()) {
    if (!info.fixed_step) continue;
    const auto kernel = make_step_kernel(info.name);
    ASSERT_NE(kernel, nullptr) << info.name;
    ++kernels;
    for (const Sample& s : c.states) {
      Counters counters;
      const Mode mode = s.mode;
      const FieldContext field(*c.loop, mode, false, counters);
      const Evaluation e0 = field.evaluate(s.t, s.x);
      counters.rhs_evals = 0;
      State next;
      Evaluation end;
      std::string reason;
      bool ok = kernel->full_step(field, s.t, s.t + h, s.x, e0, next, end, reason);
      ASSERT_TRUE(ok) << info.name << " on " << stem(GetParam()) << ": " << reason;
      counters.rhs_evals = 0;
      // A whole step as the driver takes it: stages 2..s, then the end one.
      const Allocations a = count_allocations([&] {
        ok = kernel->full_step(field, s.t, s.t + h, s.x, e0, next, end, reason);
        benchmark_sink = end.thrust;
      });
      ASSERT_TRUE(ok) << info.name << " on " << stem(GetParam()) << ": " << reason;
      EXPECT_EQ(a.total(), 0) << info.name << " on " << stem(GetParam()) << " at t = " << s.t << ": "
                              << a.new_calls << " operator new, " << a.malloc_calls << " malloc";
      if (kernel->stages() == kVariableCount) {
        EXPECT_GE(counters.rhs_evals, 1) << info.name;  // one per sweep of its iteration
      } else {
        EXPECT_EQ(counters.rhs_evals, kernel->stages()) << info.name;
      }
      EXPECT_TRUE(next.R.allFinite()) << info.name;
      // The end evaluation made whole where a row is written at the step's
      // end (ClosedLoop::complete_outputs).
      ASSERT_FALSE(end.has_outputs) << info.name;
      const Allocations completion = count_allocations([&] {
        c.loop->complete_outputs(s.t + h, next, mode, end);
        benchmark_sink = end.control.qe.w();
      });
      EXPECT_EQ(completion.total(), 0) << info.name << " on " << stem(GetParam()) << ": completing the outputs";
      EXPECT_TRUE(end.has_outputs);
    }
  }
  EXPECT_GE(kernels, 8);
}

namespace {
// Rows go nowhere: what is left allocates per run, not per step.
class NullSink final : public SampleSink {
 public:
  void write(const Sample&) override {}
  bool wants_derived_columns() const override { return false; }
};
}  // namespace

// The adaptive methods of the registry run inside the driver, with no kernel
// to call alone: a whole run of helix over 10 s allocates exactly what one
// over 5 s allocates (setup and result only), so a step, its rejections,
// the dense output and the output rows allocate nothing.  Helix fires no
// event, so no restart is measured.  The same with motor lag (22 states,
// docs/model.md §15): helix's rotors made so large that they never clamp.
TEST(Alloc, AdaptiveRunsAllocateNothingPerStep) {
  for (const bool motors : {false, true}) {
    SCOPED_TRACE(motors ? "with motor lag" : "without rotors");
    const Scenario s = load_scenario(kScenarioDir + "/helix.toml",
                                     motors ? std::vector<std::string>{"vehicle.rotors.arm_length=1.0",
                                                                       "vehicle.rotors.thrust_coefficient=5.57e-6",
                                                                       "vehicle.rotors.torque_coefficient=1.36e-6",
                                                                       "vehicle.rotors.speed_max=1e5",
                                                                       "vehicle.rotors.time_constant=0.05"}
                                            : std::vector<std::string>{});
    const ClosedLoop loop(s);
    ASSERT_EQ(loop.has_motors(), motors);
    int adaptive = 0;
    for (const IntegratorInfo& info : integrator_registry()) {
      // quadbench's own adaptive codes (SUNDIALS' families are its library's).
      if (info.fixed_step || (info.family != "group" && info.family != "flat")) continue;
      ++adaptive;
      const std::unique_ptr<Integrator> integrator = info.make();
      auto allocations_over = [&](double t_final, long& steps) {
        NullSink sink;
        RunSettings settings = RunSettings::from(s.simulation);
        settings.t_final = t_final;
        settings.rtol = settings.atol = 1e-9;
        settings.sink = &sink;
        RunResult r;
        const Allocations a = count_allocations([&] { r = integrator->run(loop, settings); });
        EXPECT_TRUE(r.completed()) << info.name << ": " << r.reason;
        EXPECT_TRUE(r.events.empty()) << info.name;
        steps = r.counters.steps;
        return a.total();
      };
      long steps_short = 0, steps_long = 0;
      const long short_run = allocations_over(5.0, steps_short);
      const long long_run = allocations_over(10.0, steps_long);
      EXPECT_GT(steps_long, steps_short + 100) << info.name;
      EXPECT_EQ(long_run, short_run) << info.name << ": " << steps_long - steps_short << " more steps allocated "
                                     << long_run - short_run << " more times";
    }
    EXPECT_GE(adaptive, 4);  // rkmk45, dp45, rkmk853, dp853
  }
}

INSTANTIATE_TEST_SUITE_P(Alloc, EveryScenario, ::testing::ValuesIn(scenario_files()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return stem(info.param); });

// The controller extension point (control/controller.hpp) adds no
// allocation to the hot path: GTC itself, called through the interface,
// evaluated by ClosedLoop along helix's states.
class GtcThroughTheInterface final : public Controller {
 public:
  ControlOutput compute(const ControllerInput& in) const override {
    return control_gtc(in.params, in.vehicle, in.position, in.x, in.applied, nullptr);
  }
};

TEST(CustomController, FieldEvaluationDoesNotAllocate) {
  const Case& c = case_for(std::string(QUADBENCH_SOURCE_DIR) + "/scenarios/helix.toml");
  const ClosedLoop loop(c.scenario, std::make_shared<GtcThroughTheInterface>());
  ASSERT_FALSE(c.states.empty());
  for (const Sample& s : c.states) {
    Evaluation e;
    const Allocations a = count_allocations([&] { e = loop.evaluate(s.t, s.x, s.mode); });
    EXPECT_EQ(a.total(), 0) << "at t = " << s.t;
    EXPECT_TRUE(e.tangent.w_dot.allFinite());
  }
}
