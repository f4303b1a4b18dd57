// The shipped scenarios and the integrator registry as `quadbench list
// --json` prints them, and how a scenario argument (a path or a bare name)
// is resolved: shared by the command line (src/app/) and the Python module
// (python/src/module.cpp).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace quadbench {

// ./scenarios when it is a directory, else `fallback` (the source tree's
// scenarios/).
std::filesystem::path scenarios_dir(const std::filesystem::path& fallback);

// Every *.toml directly in `dir`, sorted by name.
std::vector<std::filesystem::path> scenario_files(const std::filesystem::path& dir);

// A scenario argument is a path (it exists, has a '/' or ends in .toml), or
// a bare name looked up as NAME.toml in ./scenarios and then in `fallback`;
// otherwise it is returned unchanged (the loader reports the missing file).
std::string resolve_scenario(const std::string& arg, const std::filesystem::path& fallback);

// `quadbench list --json`: {scenarios: [...], integrators: [...]} for the
// given scenario files.
nlohmann::ordered_json list_json(const std::vector<std::filesystem::path>& scenario_files);

}  // namespace quadbench
