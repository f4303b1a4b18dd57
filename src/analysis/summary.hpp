// summary.json: what one run did (docs/outputs.md).
#pragma once

#include "io/json.hpp"
#include "model/scenario.hpp"
#include "sim/run.hpp"

#include <cstddef>

namespace quadbench {

NLOHMANN_JSON_SERIALIZE_ENUM(EventHandling, {{EventHandling::located, "located"}, {EventHandling::naive, "naive"}})

// The settings and counters blocks, in the files' key order.
QUADBENCH_JSON_FIELDS(RunSettings, t0, t_final, output_step, rtol, atol, dt, events, project, max_steps,
                      max_wall_seconds)
QUADBENCH_JSON_FIELDS(Counters, steps, field_evals_total, rhs_evals, event_field_evals, dense_output_evals,
                      output_evals, rejected_steps, exponentials, event_iterations, event_evals, newton_iterations,
                      error_test_failures, nonlinear_conv_failures, jacobian_evals, rhs_evals_jacobian, projections,
                      thrust_singular, heading_hold)

// summary.json content.  `last` and `rows`: the trajectory's last row and
// row count when the rows were streamed (result.samples is then empty).
nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result);
nlohmann::ordered_json summary_json(const Scenario& scenario, const RunResult& result, const Sample* last,
                                    std::size_t rows);

// io/json.hpp's versions block with this build's SUNDIALS.
nlohmann::ordered_json run_versions_json();

}  // namespace quadbench
