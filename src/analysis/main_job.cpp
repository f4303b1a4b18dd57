#include "analysis/main_job.hpp"

#include "io/format.hpp"

namespace quadbench {

std::string overlay_directory(const std::string& scenario, const LyapunovOverlay& overlay) {
  return scenario + "__" + overlay.integrator.name + "_dt" + format_number(overlay.dt);
}

MainJobPlan main_job_plan(const std::vector<NamedExperiment>& scenarios, bool quick, int repeat) {
  MainJobPlan plan;
  for (const NamedExperiment& s : scenarios) {
    const Benchmark& b = s.experiment.benchmark;
    if (b.in_main_job && (!quick || b.quick)) plan.runs.push_back(s.scenario);

    if (const auto& c = b.compare; c && (!quick || !c->quick_dts.empty())) {
      ComparePlan p;
      p.scenario = s.scenario;
      for (const NamedIntegrator& n : c->integrators) p.spec.integrators.push_back(n.name);
      p.spec.dts = quick ? c->quick_dts : c->dts;
      p.spec.tols = quick ? c->quick_tols : c->tols;
      p.spec.events = c->events;
      p.spec.repeat = quick ? 1 : repeat;
      plan.compares.push_back(std::move(p));
    }

    if (const auto& l = b.lyapunov) {
      if (l->base && (!quick || l->quick)) plan.lyapunovs.push_back({s.scenario, l->set, s.scenario});
      for (const LyapunovOverlay& o : l->overlays) {
        if (quick && !o.quick) continue;
        plan.lyapunovs.push_back({s.scenario,
                                  {"simulation.integrator=\"" + o.integrator.name + "\"",
                                   "simulation.dt=" + format_number(o.dt)},
                                  overlay_directory(s.scenario, o)});
      }
    }
  }
  return plan;
}

}  // namespace quadbench
