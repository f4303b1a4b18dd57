// The build's version stamp: `git describe --always --dirty --tags` of the
// checkout when it was built, the "quadbench" entry of every result file's
// versions block (io/json.hpp).
#pragma once

namespace quadbench {

// The executables that write results (quadbench, quadbench_mpi, the Python
// module, the benchmark drivers) link quadbench::version, whose definition
// the build regenerates when the stamp changes (cmake/write_version.cmake);
// every other binary of quadbench_core, the test executables among them,
// reads "unknown" (io/version_unknown.cpp), so a commit relinks only the
// former.
const char* build_version();

}  // namespace quadbench
