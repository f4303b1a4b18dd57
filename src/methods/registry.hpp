// The registry (methods/registry.cpp): the one list of integrators, their
// facts and their factories, read by the CLI (`quadbench list [--json]`),
// compare, the sweeps, the tests, the benchmarks and, through `list --json`,
// the Python scripts.  No other file spells an integrator's name.  It sits
// above integrators/ and sundials/ (it constructs both), so neither of those
// folders includes the other.
#pragma once

#include "integrators/integrator.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace quadbench {

class StepKernel;  // integrators/fixed_step.hpp

struct IntegratorInfo {
  std::string name;
  std::string family;       // "flat", "quaternion", "group", "cvode", "arkode"
  int order = 0;            // nominal: what a fixed step shows; embedded pairs: the propagated order;
                            // variable-order methods: the highest
  int order_min = 0;        // variable-order methods: the lowest (otherwise = order)
  int embedded_order = 0;   // embedded pairs: the error estimate's order (0: none)
  int stages = 0;           // field evaluations per step, the first one included; kVariableCount
  int exponentials = 0;     // SO(3) exponentials per step
  bool fixed_step = false;  // uses --dt; otherwise adaptive (--rtol/--atol)
  std::string summary;      // one line for `quadbench list`
  std::function<std::unique_ptr<Integrator>()> make;
  std::function<std::unique_ptr<StepKernel>()> make_kernel;  // fixed-step methods; empty otherwise

  // "4", "5(4)", "1-5 (variable)".
  std::string order_text() const;
};

// Every registered integrator, in a fixed order.
const std::vector<IntegratorInfo>& integrator_registry();
// The entry for `name`; throws std::invalid_argument listing the valid names.
const IntegratorInfo& find_integrator(const std::string& name);

// The registry as a Markdown table (`quadbench list --markdown`): the table
// docs/integrators.md holds between its markers (a test keeps them equal).
std::string integrators_markdown();
// The markers around that table in docs/integrators.md.
inline constexpr const char* kIntegratorTableBegin = "<!-- begin: quadbench list --markdown -->";
inline constexpr const char* kIntegratorTableEnd = "<!-- end: quadbench list --markdown -->";

}  // namespace quadbench
