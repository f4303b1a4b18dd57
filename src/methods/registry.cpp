// The registry: one line per integrator, the one place that spells its name
// (the three picked by role are spelled in model/integrator_roles.hpp)
// and states its facts (family, order, cost per step, fixed step or
// adaptive, a one-line description) and builds it.  `quadbench list
// [--json]`, the CLI, compare, the sweeps, the tests, the benchmarks and
// (through `list --json`) the Python scripts all read this list.  A
// fixed-step kernel states its own cost (stages(), exponentials(): what it
// counts), which the registry reads off one instance.
#include "methods/registry.hpp"

#include "sundials/cvode_integrator.hpp"
#include "integrators/dop853.hpp"
#include "integrators/dormand_prince.hpp"
#include "integrators/fixed_step.hpp"
#include "integrators/lgvi.hpp"
#include "integrators/methods.hpp"

#include <sstream>
#include <stdexcept>

namespace quadbench {
namespace {

using KernelFactory = std::unique_ptr<StepKernel> (*)();
using IntegratorFactory = std::unique_ptr<Integrator> (*)(const std::string& name);

struct Builder {
  std::vector<IntegratorInfo>& r;
  // A fixed-step method: its kernel, behind FixedStepIntegrator.
  void fixed(const char* name, const char* family, int order, const char* summary, KernelFactory kernel) {
    IntegratorInfo info;
    info.name = name;
    info.family = family;
    info.order = info.order_min = order;
    const std::unique_ptr<StepKernel> k = kernel();
    info.stages = k->stages();
    info.exponentials = k->exponentials();
    info.fixed_step = true;
    info.summary = summary;
    const std::string n = name;
    info.make = [n, kernel] { return std::make_unique<FixedStepIntegrator>(n, kernel()); };
    info.make_kernel = kernel;
    r.push_back(std::move(info));
  }
  // An adaptive method: its order (order_min < order: variable order;
  // embedded > 0: an embedded pair), cost per step (kVariableCount where the
  // solver decides) and its class.
  void adaptive(const char* name, const char* family, int order_min, int order, int embedded, int stages,
                int exponentials, const char* summary, IntegratorFactory make) {
    IntegratorInfo info;
    info.name = name;
    info.family = family;
    info.order_min = order_min;
    info.order = order;
    info.embedded_order = embedded;
    info.stages = stages;
    info.exponentials = exponentials;
    info.fixed_step = false;
    info.summary = summary;
    const std::string n = name;
    info.make = [n, make] { return make(n); };
    r.push_back(std::move(info));
  }
};

}  // namespace

const std::vector<IntegratorInfo>& integrator_registry() {
  static const std::vector<IntegratorInfo> registry = [] {
    std::vector<IntegratorInfo> r;
    Builder b{r};
    constexpr int kVar = kVariableCount;
    // clang-format off
    b.fixed("euler", "flat", 1, "explicit Euler on the 18 flat numbers; R drifts off SO(3)",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<ExplicitRungeKutta<kEulerTableau>>(); });
    b.fixed("euler-paper", "quaternion", 1, "the seed's Algorithm 4: Omega, then q (normalised), then v, then p",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<EulerPaper>(); });
    b.fixed("rk4", "flat", 4, "classical RK4 in the embedding; no projection",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<ExplicitRungeKutta<kRK4Tableau>>(); });
    b.fixed("rk4-proj", "flat", 4, "RK4 + projection of R onto SO(3) (polar factor) after each step",
            []() -> std::unique_ptr<StepKernel> {
              return std::make_unique<ProjectedKernel>(std::make_unique<ExplicitRungeKutta<kRK4Tableau>>()); });
    b.fixed("lie-euler", "group", 1, "R <- R exp(h Omega), Euler on the R^n parts",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<RungeKuttaMuntheKaas<kEulerTableau>>(); });
    b.fixed("rkmk4", "group", 4, "Runge-Kutta-Munthe-Kaas with the RK4 tableau and dexpinv",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<RungeKuttaMuntheKaas<kRK4Tableau>>(); });
    b.fixed("cg3", "group", 3, "Crouch-Grossman, 3 stages, exponentials composed on the right",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<CrouchGrossman<kCrouchGrossman3Tableau>>(); });
    b.fixed(kCrossCheckIntegrator /* cf4 */, "group", 4, "commutator-free order 4 (Celledoni, Marthinsen & Owren 2003)",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<CommutatorFree4>(); });
    b.fixed("lgvi", "group", 2,
            "Lie group variational integrator (Lee, Leok & McClamroch): Newton for F_k, velocity iterated under feedback",
            []() -> std::unique_ptr<StepKernel> { return std::make_unique<LieGroupVariational>(); });
    b.adaptive("rkmk45", "group", 5, 5, 4, 6, 7,
               "RKMK over Dormand-Prince 5(4): exact dexpinv, PI step control, dense output on SO(3)",
               [](const std::string& n) -> std::unique_ptr<Integrator> {
                 return std::make_unique<DormandPrinceIntegrator>(DormandPrinceIntegrator::Geometry::group, n); });
    b.adaptive("dp45", "flat", 5, 5, 4, 6, 0,
               "Dormand-Prince 5(4) on the 18 flat numbers: rkmk45's code in the embedding",
               [](const std::string& n) -> std::unique_ptr<Integrator> {
                 return std::make_unique<DormandPrinceIntegrator>(DormandPrinceIntegrator::Geometry::flat, n); });
    b.adaptive("rkmk853", "group", 8, 8, 5, 12, 12,
               "RKMK over Hairer's DOP853 8(5,3): exact dexpinv, its step control, 7th-order dense output on SO(3)",
               [](const std::string& n) -> std::unique_ptr<Integrator> {
                 return std::make_unique<Dop853Integrator>(Dop853Integrator::Geometry::group, n); });
    b.adaptive("dp853", "flat", 8, 8, 5, 12, 0,
               "DOP853 8(5,3) on the 18 flat numbers: rkmk853's code in the embedding",
               [](const std::string& n) -> std::unique_ptr<Integrator> {
                 return std::make_unique<Dop853Integrator>(Dop853Integrator::Geometry::flat, n); });
    b.adaptive(kScenarioDefaultIntegrator /* cvode-bdf */, "cvode", 1, 5, 0, kVar, 0,
               "SUNDIALS CVODE, BDF, Newton + dense LU; --project projects R onto SO(3)",
               [](const std::string& n) -> std::unique_ptr<Integrator> {
                 return std::make_unique<CvodeIntegrator>(CvodeIntegrator::Method::bdf, n); });
    b.adaptive(kReferenceIntegrator /* cvode-adams */, "cvode", 1, 12, 0, kVar, 0,
               "SUNDIALS CVODE, Adams-Moulton, fixed-point iteration; no projection",
               [](const std::string& n) -> std::unique_ptr<Integrator> {
                 return std::make_unique<CvodeIntegrator>(CvodeIntegrator::Method::adams, n); });
    b.adaptive("arkode-erk", "arkode", 5, 5, 4, 6, 0,
               "SUNDIALS ARKODE ERKStep, Dormand-Prince 5(4): adaptive explicit Runge-Kutta",
               [](const std::string& n) -> std::unique_ptr<Integrator> { return std::make_unique<ArkodeErkIntegrator>(n); });
    b.adaptive("arkode-imex", "arkode", 4, 4, 3, 6, 0,
               "SUNDIALS ARKODE ARKStep, ARK4(3)6L IMEX: the motor lag implicit, the rest explicit",
               [](const std::string& n) -> std::unique_ptr<Integrator> { return std::make_unique<ArkodeImexIntegrator>(n); });
    // clang-format on
    return r;
  }();
  return registry;
}

const IntegratorInfo& find_integrator(const std::string& name) {
  for (const auto& info : integrator_registry()) {
    if (info.name == name) return info;
  }
  std::ostringstream msg;
  msg << "unknown integrator '" << name << "'; valid names:";
  for (const auto& info : integrator_registry()) msg << ' ' << info.name;
  throw std::invalid_argument(msg.str());
}

std::string IntegratorInfo::order_text() const {
  if (order_min < order) return std::to_string(order_min) + "-" + std::to_string(order) + " (variable)";
  if (embedded_order > 0) return std::to_string(order) + "(" + std::to_string(embedded_order) + ")";
  return std::to_string(order);
}

std::unique_ptr<StepKernel> make_step_kernel(const std::string& name) {
  for (const auto& info : integrator_registry())
    if (info.name == name && info.make_kernel) return info.make_kernel();
  return nullptr;
}

std::string integrators_markdown() {
  std::string md = "| name | family | order | field evaluations per step | SO(3) exponentials per step | step | summary |\n"
                   "|---|---|---|---|---|---|---|\n";
  auto count = [](int n) { return n == kVariableCount ? std::string("variable") : std::to_string(n); };
  for (const IntegratorInfo& info : integrator_registry()) {
    md += "| `" + info.name + "` | " + info.family + " | " + info.order_text() + " | " + count(info.stages) + " | " +
          count(info.exponentials) + " | " + (info.fixed_step ? "fixed (`--dt`)" : "adaptive (`--rtol`/`--atol`)") +
          " | " + info.summary + " |\n";
  }
  return md;
}

}  // namespace quadbench
