// Where the tests find the source tree (scenario files, scripts) and the
// quadbench executable.  Force-included into every test file; the paths
// themselves are compiled into one translation unit (build_paths.cpp), so
// every other test file compiles to the same bytes in any checkout and a
// ccache shared between worktrees (CCACHE_BASEDIR) serves them all.
#pragma once

namespace quadbench::testing {
extern const char* const kSourceDir;      // the checkout's root
extern const char* const kQuadbenchPath;  // the quadbench executable of this build
}  // namespace quadbench::testing

#define QUADBENCH_SOURCE_DIR ::quadbench::testing::kSourceDir
#define QUADBENCH_BINARY ::quadbench::testing::kQuadbenchPath
