// The SUNDIALS version quadbench was built against ("6.4.1"), for the
// `versions` block of result files (io/json.hpp takes it as an argument:
// io/ is below sundials/).
#pragma once

#include <string>

namespace quadbench {

std::string sundials_version();

}  // namespace quadbench
