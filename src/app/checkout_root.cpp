// The checkout's root, the one path compiled into the command line
// (declared in app/cli.hpp, which says why it is alone here).  This file
// does not include cli.hpp: a path needs no CLI11; `extern` gives the
// constant the external linkage the declaration there promises.
namespace quadbench::cli {
extern const char* const kCheckoutRoot;
const char* const kCheckoutRoot = QUADBENCH_SOURCE_DIR_VALUE;
}  // namespace quadbench::cli
