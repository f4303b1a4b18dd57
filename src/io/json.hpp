// JSON output: one rule for non-finite numbers, the struct macro, the
// version block.
//
// Non-finite numbers (the rule for every JSON file quadbench writes): NaN,
// +inf and −inf are the strings "nan", "inf" and "-inf" — the tokens the
// CSV files carry for the same values (io/csv.hpp), so a value reads the
// same in both; `null` means "does not apply / was not computed" (an
// observed order with too few points, an integrator's variable stage
// count), never a number.  nlohmann-json would write every non-finite
// double as null, losing both the distinction and the sign; json_text()
// applies the rule to the whole document at writing time, so struct
// serialisers and hand-built objects alike just store doubles.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace quadbench {

// NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE for nlohmann::ordered_json: members
// written in the order listed (the files' key order; nlohmann::json would
// sort them).  nlohmann-json 3.11.2 (Debian 12) defines its macro for
// nlohmann::json only (3.11.3 made it generic), so this is its expansion
// with ordered_json; to_json only (quadbench never reads these back).
// Use at namespace scope, in the type's namespace (found by ADL).
#define QUADBENCH_JSON_FIELDS(Type, ...)                                                   \
  inline void to_json(nlohmann::ordered_json& nlohmann_json_j, const Type& nlohmann_json_t) { \
    NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(NLOHMANN_JSON_TO, __VA_ARGS__))                \
  }

// The text of a JSON file: the non-finite rule applied, indented by
// `indent` (perf.json uses 1), with a final newline.
std::string json_text(const nlohmann::ordered_json& document, int indent = 2);

// atomic_write(path, json_text(document)).
void write_json(const std::string& path, const nlohmann::ordered_json& document);

// quadbench's `git describe`, the SUNDIALS version (passed in: io/ sits
// below sundials/, which exports sundials_version()), Eigen's, the compiler
// and the build type: the `versions` block of every result file.
nlohmann::ordered_json versions_json(const std::string& sundials_version);

}  // namespace quadbench

namespace nlohmann {
// std::optional as the value or null (nlohmann-json 3.11.2 has no
// serialiser for it).
template <typename T>
struct adl_serializer<std::optional<T>> {
  template <typename BasicJson>
  static void to_json(BasicJson& j, const std::optional<T>& v) {
    if (v)
      j = *v;
    else
      j = nullptr;
  }
};
}  // namespace nlohmann
