// libFuzzer target: arbitrary bytes as a scenario file (tests/fuzz/README.md).
// A ConfigError is the loader's clean refusal and is the expected outcome for
// almost every input; an accepted scenario must satisfy the contract
// (fuzz_entry.hpp).  Anything else (another exception type, a sanitizer
// report, an abort from a toml++ assertion, a contract violation) is a crash.
#include "fuzz_entry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    quadbench::fuzz::require_contract(quadbench::fuzz::scenario_bytes(data, size));
  } catch (const quadbench::ConfigError&) {
    // clean refusal
  }
  return 0;
}
