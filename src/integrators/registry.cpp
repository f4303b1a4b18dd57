#include "integrators/integrator.hpp"

#include "cvode/cvode_integrator.hpp"
#include "integrators/dormand_prince.hpp"
#include "integrators/fixed_step.hpp"

#include <sstream>
#include <stdexcept>

namespace quadbench {

const std::vector<IntegratorInfo>& integrator_registry() {
  static const std::vector<IntegratorInfo> registry = [] {
    std::vector<IntegratorInfo> r;
    auto fixed = [&r](const char* name, const char* family, const char* order, const char* summary) {
      const std::string n = name;
      r.push_back({n, family, order, true, summary,
                   [n] { return std::make_unique<FixedStepIntegrator>(n, make_step_kernel(n)); }});
    };
    fixed("euler", "flat", "1", "explicit Euler on the 18 flat numbers; R drifts off SO(3)");
    fixed("euler-paper", "quaternion", "1",
          "the seed's Algorithm 4: Omega, then q (normalised), then v, then p");
    fixed("rk4", "flat", "4", "classical RK4 in the embedding; no projection");
    fixed("rk4-proj", "flat", "4", "RK4 + projection of R onto SO(3) (polar factor) after each step");
    fixed("lie-euler", "group", "1", "R <- R exp(h Omega), Euler on the R^n parts");
    fixed("rkmk4", "group", "4", "Runge-Kutta-Munthe-Kaas with the RK4 tableau and dexpinv");
    fixed("cg3", "group", "3", "Crouch-Grossman, 3 stages, exponentials composed on the right");
    fixed("cf4", "group", "4", "commutator-free order 4 (Celledoni, Marthinsen & Owren 2003)");
    fixed("lgvi", "group", "2",
          "Lie group variational integrator (Lee, Leok & McClamroch): Newton for F_k, velocity iterated under feedback");
    r.push_back({"rkmk45", "group", "5(4) (adaptive)", false,
                 "RKMK over Dormand-Prince 5(4): exact dexpinv, PI step control, dense output on SO(3)",
                 [] { return std::make_unique<DormandPrinceIntegrator>(DormandPrinceIntegrator::Geometry::group); }});
    r.push_back({"dp45", "flat", "5(4) (adaptive)", false,
                 "Dormand-Prince 5(4) on the 18 flat numbers: rkmk45's code in the embedding",
                 [] { return std::make_unique<DormandPrinceIntegrator>(DormandPrinceIntegrator::Geometry::flat); }});
    r.push_back({"cvode-bdf", "cvode", "1-5 (variable)", false,
                 "SUNDIALS CVODE, BDF, Newton + dense LU; --project projects R onto SO(3)",
                 [] { return std::make_unique<CvodeIntegrator>(CvodeIntegrator::Method::bdf); }});
    r.push_back({"cvode-adams", "cvode", "1-12 (variable)", false,
                 "SUNDIALS CVODE, Adams-Moulton, fixed-point iteration; no projection",
                 [] { return std::make_unique<CvodeIntegrator>(CvodeIntegrator::Method::adams); }});
    r.push_back({"arkode-erk", "arkode", "5(4) (adaptive)", false,
                 "SUNDIALS ARKODE ERKStep, Dormand-Prince 5(4): adaptive explicit Runge-Kutta",
                 [] { return std::make_unique<ArkodeErkIntegrator>(); }});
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

}  // namespace quadbench
