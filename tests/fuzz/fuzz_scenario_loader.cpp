// libFuzzer target: arbitrary bytes as a scenario file (tests/fuzz/README.md).
// A ConfigError is the loader's clean refusal and is the expected outcome for
// almost every input; anything else that escapes (another exception type, a
// sanitizer report, an abort from a toml++ assertion) is a crash.
#include "fuzz_entry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    quadbench::fuzz::scenario_bytes(data, size);
  } catch (const quadbench::ConfigError&) {
    // clean refusal
  }
  return 0;
}
