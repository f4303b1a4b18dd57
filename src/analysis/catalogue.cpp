#include "analysis/catalogue.hpp"

#include "integrators/integrator.hpp"
#include "methods/registry.hpp"
#include "scenario/experiment.hpp"
#include "scenario/loader.hpp"

#include <algorithm>

namespace fs = std::filesystem;

namespace quadbench {

fs::path scenarios_dir(const fs::path& fallback) {
  if (fs::is_directory("scenarios")) return "scenarios";
  return fallback;
}

std::vector<fs::path> scenario_files(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string resolve_scenario(const std::string& arg, const fs::path& fallback) {
  if (fs::exists(arg) || arg.find('/') != std::string::npos || arg.ends_with(".toml")) return arg;
  for (const fs::path& dir : {fs::path("scenarios"), fallback}) {
    const fs::path candidate = dir / (arg + ".toml");
    if (fs::exists(candidate)) return candidate.string();
  }
  return arg;  // the loader reports the missing file
}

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

}  // namespace

nlohmann::ordered_json list_json(const std::vector<fs::path>& files) {
  nlohmann::ordered_json j;
  j["scenarios"] = nlohmann::ordered_json::array();
  for (const auto& f : files) {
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


}  // namespace quadbench
