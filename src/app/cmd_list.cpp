// quadbench list [--json | --markdown]: the scenarios, the integrators and
// the control laws.
// --json is the registry's export (methods/registry.cpp) that
// scripts/qbplot.py and the tests read instead of spelling names;
// `quadbench reproduce` writes it to results/list.json.  --markdown is the
// integrators table of docs/integrators.md.
#include "analysis/catalogue.hpp"
#include "app/cli.hpp"
#include "control/registry.hpp"
#include "integrators/integrator.hpp"
#include "io/json.hpp"
#include "methods/registry.hpp"
#include "scenario/experiment.hpp"
#include "scenario/loader.hpp"

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <string>

namespace quadbench::cli {


std::string list_json_text() { return json_text(list_json(scenario_files())); }

void add_list_command(CLI::App& app, int& status) {
  CLI::App* cmd = app.add_subcommand("list", "List scenarios and integrators");
  auto json = std::make_shared<bool>(false);
  auto markdown = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "The same as JSON (the registry's facts, for scripts)");
  cmd->add_flag("--markdown", *markdown, "The integrators as the Markdown table of docs/integrators.md");
  cmd->callback([&status, json, markdown] {
    if (*markdown) {
      std::cout << integrators_markdown();
      status = kExitOk;
      return;
    }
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
    std::cout << "\nControllers (controller.type):\n";
    for (const ControlLawInfo& law : controller_registry())
      std::cout << "  " << law.name << "  [" << (law.model == Model::full ? "full" : "attitude") << ", " << law.doc
                << "]  " << law.summary << "\n";
    status = kExitOk;
  });
}

}  // namespace quadbench::cli
