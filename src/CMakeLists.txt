# Core library: everything but the command-line front end.
add_library(quadbench_core
  io/atomic_file.cpp
  io/output_dir.cpp
  io/json.cpp
  sim/trajectory_csv.cpp
  analysis/summary.cpp
  reference/profile.cpp
  control/controllers.cpp
  control/law.cpp
  control/registry.cpp
  sim/closed_loop.cpp
  sim/closed_loop_field.cpp
  sim/closed_loop_events.cpp
  sim/closed_loop_modes.cpp
  sim/trajectory.cpp
  sim/driver.cpp
  sim/interrupt.cpp
  sundials/cvode_integrator.cpp
  sundials/sundials_driver.cpp
  sundials/arkode_integrator.cpp
  methods/registry.cpp
  integrators/fixed_step.cpp
  integrators/kernels_flat.cpp
  integrators/kernels_group.cpp
  integrators/kernels_lgvi.cpp
  integrators/dormand_prince.cpp
  integrators/dop853.cpp
  analysis/metrics.cpp
  analysis/compare.cpp
  analysis/main_job.cpp
  analysis/catalogue.cpp
  scenario/experiment.cpp
  scenario/prescan.cpp
  scenario/toml_errors.cpp
  scenario/schema.cpp
  scenario/schema_markdown.cpp
  scenario/loader.cpp
  analysis/lyapunov.cpp
  sweep/sweep_file.cpp
  sweep/samples.cpp
  sweep/metrics.cpp
  sweep/runner.cpp
)
# The built-in control laws, one file each (control/registry.cpp lists
# them): a new law's file joins the build without an edit here.
file(GLOB QUADBENCH_CONTROL_LAWS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/control/laws/*.cpp)
target_sources(quadbench_core PRIVATE ${QUADBENCH_CONTROL_LAWS})
# Headers are included by their path under src/ ("sim/closed_loop.hpp"),
# from the source tree and, installed, from <prefix>/include/quadbench.
include(GNUInstallDirs)
target_include_directories(quadbench_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/quadbench>)
# The name it has for a consumer (docs/library.md).
set_target_properties(quadbench_core PROPERTIES EXPORT_NAME core)
add_library(quadbench::core ALIAS quadbench_core)
# The Python module (python/) links it into a shared object.
if(QUADBENCH_PYTHON_MODULE)
  set_target_properties(quadbench_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
# A static library's PRIVATE dependencies stay in its link interface (the
# consumer's config finds them again); the warning flags are this build's.
target_link_libraries(quadbench_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:quadbench_warnings> tomlplusplus::tomlplusplus
          SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
          SUNDIALS::sunnonlinsolfixedpoint)
# The version string changes with every commit: only the file that writes
# it is recompiled for it (not the whole library).
set_source_files_properties(io/json.cpp PROPERTIES
  COMPILE_DEFINITIONS "QUADBENCH_GIT_DESCRIBE=\"${QUADBENCH_GIT_DESCRIBE}\"")

add_executable(quadbench
  app/main.cpp
  app/cli_common.cpp
  app/cmd_run.cpp
  app/cmd_list.cpp
  app/cmd_compare.cpp
  app/cmd_reproduce.cpp
  app/hysteresis_study.cpp
  app/cmd_lyapunov.cpp
  app/cmd_sweep.cpp
  app/cmd_schema.cpp
  app/heading_study.cpp
  app/work_verdict_study.cpp
)
target_link_libraries(quadbench PRIVATE quadbench_core CLI11::CLI11 quadbench_warnings)
# The checkout's path reaches only the two files that read it, so the rest
# compile to the same bytes in any worktree (a shared ccache serves them).
set_source_files_properties(app/cli_common.cpp app/cmd_reproduce.cpp PROPERTIES
  COMPILE_DEFINITIONS "QUADBENCH_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

# quadbench_mpi: the sweep over MPI ranks (docs/model.md §14), built only when an MPI
# (Debian: libopenmpi-dev) is found.
if(QUADBENCH_BUILD_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
endif()
if(MPI_CXX_FOUND)
  add_executable(quadbench_mpi sweep/mpi_main.cpp)
  target_link_libraries(quadbench_mpi PRIVATE quadbench_core MPI::MPI_CXX CLI11::CLI11 quadbench_warnings)
endif()

# ---------------------------------------------------------------- install
# `cmake --install BUILD --prefix P` (docs/library.md):
# the core library, its headers under P/include/quadbench/<folder>/ (app/,
# the command line, is not part of the library), the quadbench executable
# and P/lib/cmake/quadbench/ for find_package(quadbench).
include(CMakePackageConfigHelpers)
install(TARGETS quadbench_core EXPORT quadbenchTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadbench
        FILES_MATCHING PATTERN "*.hpp" PATTERN "app" EXCLUDE)
install(TARGETS quadbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT quadbenchTargets NAMESPACE quadbench:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadbench)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/quadbenchConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/quadbenchConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadbench)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quadbenchConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quadbenchConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/quadbenchConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadbench)
