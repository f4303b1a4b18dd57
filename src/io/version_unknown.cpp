// build_version() for a binary that does not link quadbench::version
// (io/version.hpp): a weak definition, which the generated strong one
// replaces where it is linked.
#include "io/version.hpp"

namespace quadbench {

[[gnu::weak]] const char* build_version() { return "unknown"; }

}  // namespace quadbench
