// quadbench list [--json]: the scenarios and the integrators.  --json is
// the registry's export (integrators/registry.cpp) that scripts/qbplot.py
// and the tests read instead of spelling names; `quadbench reproduce`
// writes it to results/list.json.
#include "methods/registry.hpp"
#include "app/cli.hpp"
#include "integrators/integrator.hpp"
#include "scenario/experiment.hpp"
#include "scenario/loader.hpp"

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <string>

namespace quadbench::cli {

namespace {

// [expect] as scripts/report.py reads it (only the keys the file gives).
nlohmann::ordered_json expect_json(const Expectations& x) {
  nlohmann::ordered_json j;
  j["text"] = x.text;
  j["checks"] = nlohmann::ordered_json::array();
  for (const Expectation& e : x.checks) {
    nlohmann::ordered_json c = {{"quantity", e.quantity}, {"expected", e.expected}, {"metric", e.metric}};
    if (!e.unit.empty()) c["unit"] = e.unit;
    auto put = [&c](const char* key, const auto& v) {
      if (v) c[key] = *v;
    };
    put("t", e.t);
    put("window", e.window);
    put("point", e.point);
    put("z", e.z);
    put("value", e.value);
    put("tolerance", e.tolerance);
    put("below", e.below);
    put("at_most", e.at_most);
    put("at_least", e.at_least);
    j["checks"].push_back(c);
  }
  return j;
}

// [report] as scripts/figures.py and scripts/report.py read it.
nlohmann::ordered_json report_json(const ReportLayout& r) {
  nlohmann::ordered_json j = {{"order", r.order}, {"figures", nlohmann::ordered_json::array()}};
  for (const ReportFigure& f : r.figures) {
    nlohmann::ordered_json e = {{"kind", f.kind}};
    if (!f.paper.empty()) e["paper"] = f.paper;
    j["figures"].push_back(e);
  }
  if (!r.z_comparison.empty()) j["z_comparison"] = r.z_comparison;
  return j;
}

nlohmann::ordered_json list_json() {
  nlohmann::ordered_json j;
  j["scenarios"] = nlohmann::ordered_json::array();
  for (const auto& f : scenario_files()) {
    nlohmann::ordered_json s = {{"name", f.stem().string()}};
    try {
      const ScenarioExperiment se = load_scenario_experiment(f.string());
      s["valid"] = true;
      s["description"] = se.scenario.description.substr(0, se.scenario.description.find('\n'));
      if (se.experiment.expect) s["expect"] = expect_json(*se.experiment.expect);
      if (se.experiment.report) s["report"] = report_json(*se.experiment.report);
    } catch (const ConfigError& e) {
      s["valid"] = false;
      s["error"] = e.what();
    }
    j["scenarios"].push_back(s);
  }
  j["integrators"] = nlohmann::ordered_json::array();
  for (const IntegratorInfo& info : integrator_registry()) {
    nlohmann::ordered_json e = {{"name", info.name},
                                {"family", info.family},
                                {"order", info.order},
                                {"order_min", info.order_min},
                                {"embedded_order", info.embedded_order},
                                {"order_text", info.order_text()},
                                {"adaptive", !info.fixed_step},
                                {"exponentials", info.exponentials},
                                {"description", info.summary}};
    // null: an iteration or the solver decides (kVariableCount).
    e["stages"] = info.stages == kVariableCount ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(info.stages);
    j["integrators"].push_back(e);
  }
  return j;
}

}  // namespace

std::string list_json_text() { return json_text(list_json()); }

void add_list_command(CLI::App& app, int& status) {
  CLI::App* cmd = app.add_subcommand("list", "List scenarios and integrators");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "The same as JSON (the registry's facts, for scripts)");
  cmd->callback([&status, json] {
    if (*json) {
      std::cout << list_json_text();
      status = kExitOk;
      return;
    }
    std::cout << "Scenarios (" << scenarios_dir().string() << "):\n";
    for (const auto& f : scenario_files()) {
      try {
        const Scenario s = load_scenario(f.string());
        std::cout << "  " << f.stem().string() << "  -  "
                  << s.description.substr(0, s.description.find('\n')) << "\n";
      } catch (const ConfigError& e) {
        std::cout << "  " << f.stem().string() << "  (invalid: " << e.what() << ")\n";
      }
    }
    std::cout << "\nIntegrators:\n";
    for (const auto& info : integrator_registry()) {
      std::cout << "  " << info.name << "  [" << info.family << ", order " << info.order_text() << ", "
                << (info.fixed_step ? "fixed step --dt" : "adaptive --rtol/--atol") << "]  "
                << info.summary << "\n";
    }
    status = kExitOk;
  });
}

}  // namespace quadbench::cli
