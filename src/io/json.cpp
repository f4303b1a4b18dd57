#include "io/json.hpp"

#include "io/atomic_file.hpp"
#include "io/version.hpp"

#include <Eigen/Core>

#include <cmath>

namespace quadbench {
namespace {

// The rule of json.hpp, applied in place to the whole tree.
void spell_non_finite(nlohmann::ordered_json& j) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) j = std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  } else if (j.is_structured()) {
    for (auto& item : j) spell_non_finite(item);
  }
}

}  // namespace

std::string json_text(const nlohmann::ordered_json& document, int indent) {
  nlohmann::ordered_json copy = document;
  spell_non_finite(copy);
  return copy.dump(indent) + "\n";
}

void write_json(const std::string& path, const nlohmann::ordered_json& document) {
  atomic_write(path, json_text(document));
}

nlohmann::ordered_json versions_json(const std::string& sundials_version) {
  nlohmann::ordered_json v;
  v["quadbench"] = build_version();
  v["sundials"] = sundials_version;
  v["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
               std::to_string(EIGEN_MINOR_VERSION);
#if defined(__clang__)
  v["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  v["compiler"] = std::string("g++ ") + __VERSION__;
#else
  v["compiler"] = "unknown";
#endif
#ifdef NDEBUG
  v["build"] = "release";
#else
  v["build"] = "debug";
#endif
  return v;
}

}  // namespace quadbench
