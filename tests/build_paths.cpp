// The only test translation unit compiled with this checkout's paths
// (tests/CMakeLists.txt passes them as QB_SOURCE_DIR_VALUE and
// QB_BINARY_VALUE).
#include "build_paths.hpp"

namespace quadbench::testing {
const char* const kSourceDir = QB_SOURCE_DIR_VALUE;
const char* const kQuadbenchPath = QB_BINARY_VALUE;
}  // namespace quadbench::testing
