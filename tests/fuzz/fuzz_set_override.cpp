// libFuzzer target: the --set dotted.key=value override parser.  The input
// is split at NUL bytes into --set arguments, applied to
// scenarios/hybrid_flip.toml (a valid base, so that overrides reach the
// validator too).  ConfigError is a clean refusal; an accepted scenario must
// satisfy the contract (fuzz_entry.hpp); anything else is a crash.
#include "fuzz_entry.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace {

std::string read_base() {
  const char* path = QUADBENCH_SOURCE_DIR "/scenarios/hybrid_flip.toml";
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in || ss.str().empty()) {
    std::fprintf(stderr, "fuzz_set_override: cannot read %s\n", path);
    std::abort();
  }
  return ss.str();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string base = read_base();
  try {
    quadbench::fuzz::require_contract(quadbench::fuzz::set_overrides(base, data, size));
  } catch (const quadbench::ConfigError&) {
    // clean refusal
  }
  return 0;
}
