// Replays every input under tests/fuzz/regressions/<target>/ (crashes found
// by the libFuzzer targets of tests/fuzz, and known toml++ traps) through the
// same entry point the fuzz target calls (tests/fuzz/fuzz_entry.hpp), in the
// normal gcc build: each must end in a clean refusal (ConfigError) or a
// valid scenario, never another exception or a crash.  Run under
// `QUADBENCH_SANITIZE=1 bash scripts/test.sh` this also checks them with
// ASan/UBSan.
#include "fuzz/fuzz_entry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

namespace test_fuzz_regressions {

namespace fs = std::filesystem;

namespace {

const fs::path kFuzzDir = fs::path(QUADBENCH_SOURCE_DIR) / "tests" / "fuzz";

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().filename().string().front() != '.') out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

using Entry = std::function<quadbench::Scenario(const std::uint8_t*, std::size_t)>;

// Returns how many inputs were refused cleanly (the rest parsed).
int replay(const std::vector<fs::path>& files, const Entry& entry) {
  int refused = 0;
  for (const fs::path& f : files) {
    const std::string bytes = read_bytes(f);
    try {
      const quadbench::Scenario sc = entry(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      // Accepted: then it must be a sound scenario (the fuzzers' second oracle).
      EXPECT_EQ(quadbench::fuzz::scenario_contract_violation(sc), "") << f;
    } catch (const quadbench::ConfigError& e) {
      ++refused;
      // A refusal is one line that names the source.
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << f << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << f << ": escaped as a non-ConfigError exception: " << e.what();
    } catch (...) {
      ADD_FAILURE() << f << ": escaped as a non-std exception";
    }
  }
  return refused;
}

std::string base_scenario() { return read_bytes(fs::path(QUADBENCH_SOURCE_DIR) / "scenarios" / "hybrid_flip.toml"); }

}  // namespace

TEST(FuzzRegressions, ScenarioLoaderInputsAreRefusedCleanly) {
  const auto files = files_in(kFuzzDir / "regressions" / "fuzz_scenario_loader");
  ASSERT_FALSE(files.empty()) << "no regression inputs under " << kFuzzDir;
  const int refused = replay(files, quadbench::fuzz::scenario_bytes);
  std::cout << "[ replayed ] " << files.size() << " scenario inputs, " << refused << " refused\n";
}

TEST(FuzzRegressions, SetOverrideInputsAreRefusedCleanly) {
  const auto files = files_in(kFuzzDir / "regressions" / "fuzz_set_override");
  ASSERT_FALSE(files.empty()) << "no regression inputs under " << kFuzzDir;
  const std::string base = base_scenario();
  const int refused = replay(files, [&](const std::uint8_t* d, std::size_t n) {
    return quadbench::fuzz::set_overrides(base, d, n);
  });
  std::cout << "[ replayed ] " << files.size() << " --set inputs, " << refused << " refused\n";
}

// The seeds go through the same entry points: every canonical scenario
// parses through scenario_bytes (so the fuzzer starts from valid files on
// the real path), and the valid --set seed lines apply to the base.
TEST(FuzzRegressions, SeedsTakeTheRealPath) {
  int n = 0;
  for (const fs::path& f : files_in(fs::path(QUADBENCH_SOURCE_DIR) / "scenarios")) {
    if (f.extension() != ".toml") continue;
    const std::string bytes = read_bytes(f);
    // A vehicle_file is resolved against the scenario's path, which the
    // bytes parsed as "<fuzz>" do not have (the rotor keys are seeded by
    // corpus_set/rotors.txt instead).
    if (bytes.find("\nvehicle_file = ") != std::string::npos) continue;
    try {
      const quadbench::Scenario sc =
          quadbench::fuzz::scenario_bytes(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      EXPECT_EQ(quadbench::fuzz::scenario_contract_violation(sc), "") << f;
    } catch (const std::exception& e) {
      ADD_FAILURE() << f << ": " << e.what();
    }
    ++n;
  }
  EXPECT_GE(n, 1);
  const std::string base = base_scenario();
  // Three --set arguments, NUL-separated as the fuzz target splits them.
  using namespace std::string_literals;
  const std::string ok = "vehicle.mass=0.6\0simulation.integrator=\"rk4\"\0controller.kx=[4,4,4]"s;
  const quadbench::Scenario sc =
      quadbench::fuzz::set_overrides(base, reinterpret_cast<const std::uint8_t*>(ok.data()), ok.size());
  EXPECT_EQ(sc.vehicle.mass, 0.6);
  EXPECT_EQ(sc.simulation.integrator, "rk4");
  const auto seeds = files_in(kFuzzDir / "corpus_set");
  EXPECT_FALSE(seeds.empty());
  replay(seeds, [&](const std::uint8_t* d, std::size_t size) { return quadbench::fuzz::set_overrides(base, d, size); });
}

}  // namespace test_fuzz_regressions
