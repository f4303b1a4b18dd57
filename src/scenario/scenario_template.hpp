// A scenario text parsed once, loaded with many override sets: a sweep's
// samples are its base scenario with each sample's --set strings, and the
// TOML parse of the text is the same for all of them.
#pragma once

#include "model/scenario.hpp"

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench {

class ScenarioTemplate {
 public:
  // Pre-scans and parses `text` (throws ConfigError as parse_scenario does).
  ScenarioTemplate(std::string_view text, std::string source_name);
  ~ScenarioTemplate();
  // parse_scenario(text, source_name, overrides), the same Scenario or the
  // same ConfigError, from a copy of the parsed document.  Safe to call
  // from several threads at once.
  Scenario with(const std::vector<std::string>& overrides) const;

 private:
  struct Document;
  std::unique_ptr<const Document> doc_;
  std::string source_name_;
};

}  // namespace quadbench
