// Sweep files (docs/model.md §14; format in scenarios/SCHEMA.md, "Sweep files"):
// a base scenario, fixed --set overrides, [[vary]] entries and [success]
// thresholds.  The loader is strict like the scenario loader: every unknown
// key, bad distribution, varied key the scenario schema does not have and
// empty grid is a ConfigError naming file:line:column and the key.
#pragma once

#include "model/scenario.hpp"
#include "scenario/loader.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace quadbench {
class ScenarioTemplate;  // scenario/scenario_template.hpp
}

namespace quadbench::sweep {

// seed: an integer drawn per sample (for an integer key such as
// sensor.seed: independent noise per sample without a grid of seeds).
enum class Distribution { uniform, normal, relative_normal, uniform_so3, uniform_s2, grid, seed };
// Their names, as sweep files write them, are the choices of the sweep
// schema's vary.distribution (scenario/schema.cpp), in this order.

// A numeric value of the base scenario (a number, an array of numbers or an
// array of arrays), for the relative distributions: scaled element-wise.
struct BaseValue {
  int rank = 0;                 // 0 number, 1 array, 2 array of arrays
  std::size_t cols = 0;         // rank 2: row length
  std::vector<double> numbers;  // row-major
};

struct VaryEntry {
  std::string key;  // dotted scenario key (the --set key)
  Distribution distribution = Distribution::uniform;
  int line = 0, column = 0;   // of `key` in the sweep file, for messages
  double low = 0.0, high = 0.0;  // uniform
  double mean = 0.0, sd = 0.0;   // normal; relative_normal uses sd only
  bool relative = false;         // uniform/grid: the value multiplies the base value
  // grid: each value as TOML text (for --set) and as shown in sweep.csv.
  std::vector<std::string> grid_toml;
  std::vector<std::string> grid_shown;
  std::vector<double> grid_numbers;  // relative grids: the factors
  BaseValue base;                    // relative entries
  std::uint64_t first_draw = 0;      // this entry's block of draw numbers

  bool is_grid() const { return distribution == Distribution::grid; }
  bool is_relative() const { return relative || distribution == Distribution::relative_normal; }
};

// [success]: a sample succeeds when its run completed and every threshold
// given holds (docs/model.md §14).  Absent thresholds are not checked.
struct SuccessCriteria {
  std::optional<double> position_error;      // m, |p − xd| at the final time
  std::optional<double> attitude_error_deg;  // deg, geodesic angle to Rd at the final time
  std::optional<double> settle_by;           // s, settle_time <= settle_by
  std::optional<double> min_altitude;        // m, min pz >= min_altitude
};

// [certify] (docs/model.md §14.1): which samples the verifier re-runs and
// with what.  A re-run sample takes the verifier's verdict, so no verdict a
// sweep publishes rests on the fast integrator alone.
// Named by the sweep schema's certify.recheck choices, in this order.
enum class Recheck { failures, borderline, all };

struct Certification {
  bool enabled = true;
  std::string integrator = "rkmk45";  // the verifier
  double rtol = 1e-10, atol = 1e-10;
  Recheck recheck = Recheck::borderline;
  // Borderline: a success metric within a factor `margin` of its threshold,
  // or a declared singular margin (|b3d × b1c|) that came within `margin`
  // times its event's threshold.
  double margin = 10.0;
  // The fraction of the samples not otherwise re-run that the verifier
  // re-runs anyway, drawn at (seed, index, kAuditDraw): the false-success bound.
  double audit = 0.02;
  // The verifier's --set strings, applied after the fixed and the sample's.
  std::vector<std::string> verifier_set() const;
};

// The audit's draw number, reserved: [[vary]] entry i owns draws
// 16·i … 16·i + 15 (sweep_file.cpp), far below this.
inline constexpr std::uint64_t kAuditDraw = ~std::uint64_t{0};

// Optional [bins]: success rates of sweep.json binned over one column.
struct Bins {
  std::string column;
  std::vector<double> edges;  // increasing, >= 2
};

struct SweepSpec {
  std::string file;            // the sweep file as given
  std::string name, description;
  std::string scenario_path;   // base scenario, resolved against the sweep file's folder
  std::string scenario_text;   // its bytes, read once
  // The text parsed once; each sample applies its overrides to a copy.
  std::shared_ptr<const ScenarioTemplate> scenario_template;
  std::vector<std::string> fixed_set;
  std::vector<VaryEntry> vary;
  std::uint64_t samples = 0;   // total samples
  std::uint64_t seed = 0;
  SuccessCriteria success;
  std::optional<Bins> bins;
  Certification certify;
  Scenario base;               // base + fixed_set, validated

  // Product of the grid sizes (1 without grid entries).
  std::uint64_t grid_cells() const;
  bool has_random() const;
};

// Loads and validates a sweep file, including one trial load of the base
// scenario per grid value and per random entry (so a varied key the schema
// does not have is refused here, naming the sweep file's line).  `samples`
// and `seed` replace the file's values when given.  Throws ConfigError.
SweepSpec load_sweep(const std::string& path, std::optional<std::uint64_t> samples = std::nullopt,
                     std::optional<std::uint64_t> seed = std::nullopt);

// Same, from text in memory (tests); the base scenario path is resolved
// against the folder of `source_name`.
SweepSpec parse_sweep(const std::string& text, const std::string& source_name,
                      std::optional<std::uint64_t> samples = std::nullopt,
                      std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace quadbench::sweep
