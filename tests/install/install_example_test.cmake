# ctest script (issue 10 item 6): quadbench as a library.  Installs this
# build tree into a fresh prefix, then configures, builds and runs
# examples/custom_controller against that prefix only (find_package), and
# checks what it prints: both integrators completed the scenario with the
# example's own law, and agree on its errors.
# -D BUILD_DIR, EXAMPLE_DIR, SCENARIO, OUT, CXX, [LAUNCHER], [CXX_FLAGS]
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${OUT}/prefix
                OUTPUT_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install ${BUILD_DIR} failed: ${rc}")
endif()
foreach(f include/quadbench/sim/closed_loop.hpp include/quadbench/control/controller.hpp
          lib/cmake/quadbench/quadbenchConfig.cmake lib/cmake/quadbench/quadbenchConfigVersion.cmake bin/quadbench)
  if(NOT EXISTS ${OUT}/prefix/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
if(EXISTS ${OUT}/prefix/include/quadbench/app)
  message(FATAL_ERROR "the command line's headers (src/app) were installed")
endif()
if(EXISTS ${OUT}/prefix/include/quadbench/studies)
  message(FATAL_ERROR "the main job's study headers (src/studies) were installed")
endif()
set(configure ${CMAKE_COMMAND} -S ${EXAMPLE_DIR} -B ${OUT}/build -DCMAKE_BUILD_TYPE=Release
              -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${OUT}/prefix)
if(LAUNCHER)
  list(APPEND configure -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
if(CXX_FLAGS)
  list(APPEND configure "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}")
endif()
execute_process(COMMAND ${configure} RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the example against ${OUT}/prefix failed:\n${log}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${OUT}/build -j2 RESULT_VARIABLE rc OUTPUT_VARIABLE log
                ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the example failed:\n${log}")
endif()
execute_process(COMMAND ${OUT}/build/custom_controller ${SCENARIO} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
message(STATUS "custom_controller ${SCENARIO}:\n${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "custom_controller exited with ${rc}")
endif()
# "rk4      completed      10000        40001  6.0e-01  1.2e-03  5.678e+00"
set(number "[0-9.]+e[-+][0-9]+")
foreach(method rk4 rkmk45)
  if(NOT out MATCHES "\n${method} +completed +[0-9]+ +[0-9]+ +(${number}) +(${number}) +(${number})")
    message(FATAL_ERROR "no completed ${method} line with three errors")
  endif()
  set(final_${method} ${CMAKE_MATCH_2})
endforeach()
# The law leaves a visible final error (no feed-forward): the built-in
# GTC's falls below 1e-8 m on the helix (docs/model.md §3.1), so a smaller one would
# mean the custom law never ran.  The two integrators solve the same field:
# their positions agree far below that error.  (if(LESS) compares as
# floating point.)
if(NOT final_rk4 GREATER 1e-6 OR NOT final_rkmk45 GREATER 1e-6)
  message(FATAL_ERROR "final position errors ${final_rk4}, ${final_rkmk45} m: not the custom law's")
endif()
if(NOT out MATCHES "max \\|p\\(rk4\\) - p\\(rkmk45\\)\\| = (${number}) m over ([0-9]+) rows")
  message(FATAL_ERROR "no agreement line")
endif()
if(NOT CMAKE_MATCH_1 LESS 1e-6 OR CMAKE_MATCH_2 LESS 100)
  message(FATAL_ERROR "rk4 and rkmk45 disagree: ${CMAKE_MATCH_1} m over ${CMAKE_MATCH_2} rows")
endif()
# The same law selected by name from a scenario file (controller.type =
# "saturated_pd", registered by the example): the loader accepts exactly its
# declared keys, and the two integrators' rows equal those of the run above,
# where the law replaced helix.toml's GTC with the same gains.
execute_process(COMMAND ${OUT}/build/custom_controller ${EXAMPLE_DIR}/helix_saturated_pd.toml RESULT_VARIABLE rc
                OUTPUT_VARIABLE by_name ERROR_VARIABLE err)
message(STATUS "custom_controller helix_saturated_pd.toml:\n${by_name}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "custom_controller on the law's own scenario file exited with ${rc}")
endif()
foreach(method rk4 rkmk45)
  string(REGEX MATCH "\n${method} +completed[^\n]*" row_override "${out}")
  string(REGEX MATCH "\n${method} +completed[^\n]*" row_by_name "${by_name}")
  if(NOT row_by_name OR NOT row_by_name STREQUAL row_override)
    message(FATAL_ERROR "${method}: selected by name '${row_by_name}', in place of GTC '${row_override}'")
  endif()
endforeach()
# A key the law does not declare is refused with the file, line and key.
file(READ ${EXAMPLE_DIR}/helix_saturated_pd.toml text)
string(REPLACE "kOmega = 0.1" "kOmega = 0.1\nfeedforward = \"exact\"" text "${text}")
file(WRITE ${OUT}/undeclared_key.toml "${text}")
execute_process(COMMAND ${OUT}/build/custom_controller ${OUT}/undeclared_key.toml RESULT_VARIABLE rc
                OUTPUT_VARIABLE ignored ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "undeclared_key.toml:[0-9]+.*controller.feedforward.*not applicable to controller type \"saturated_pd\"")
  message(FATAL_ERROR "an undeclared key was not refused as expected (exit ${rc}):\n${err}")
endif()
# The law's own key (ControlLawInfo::own_keys) is range-checked like any
# other: max_horizontal_accel must be > 0.
file(READ ${EXAMPLE_DIR}/helix_saturated_pd.toml text)
string(REPLACE "max_horizontal_accel = 3.0" "max_horizontal_accel = -1.0" text "${text}")
file(WRITE ${OUT}/own_key_out_of_range.toml "${text}")
execute_process(COMMAND ${OUT}/build/custom_controller ${OUT}/own_key_out_of_range.toml RESULT_VARIABLE rc
                OUTPUT_VARIABLE ignored ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "own_key_out_of_range.toml:[0-9]+.*controller.max_horizontal_accel.*must be > 0")
  message(FATAL_ERROR "an out-of-range own key was not refused as expected (exit ${rc}):\n${err}")
endif()
