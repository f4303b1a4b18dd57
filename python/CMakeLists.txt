# quadbench._core: the Python module (docs/python.md), built with Debian's
# pybind11 for Debian's /usr/bin/python3 (whose numpy, pandas and pytest are
# the apt packages).  The module is also placed in python/quadbench/ of the
# source tree (gitignored), so that `PYTHONPATH=python /usr/bin/python3`
# imports the package straight after a build.
pybind11_add_module(quadbench_python MODULE src/module.cpp)
set_target_properties(quadbench_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/quadbench)
target_link_libraries(quadbench_python PRIVATE quadbench_core quadbench::version quadbench_warnings)
# Only this file knows the checkout (bare scenario names, like the CLI).
target_compile_definitions(quadbench_python PRIVATE QUADBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# cmake --install: the package into the system interpreter's dist-packages
# (PREFIX/lib/python3.11/dist-packages: with the default prefix /usr/local
# that is /usr/local/lib/python3.11/dist-packages, which Debian's python3 searches).
set(QUADBENCH_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the quadbench Python package (relative to the prefix)")
install(TARGETS quadbench_python LIBRARY DESTINATION ${QUADBENCH_PYTHON_INSTALL_DIR}/quadbench)
install(DIRECTORY quadbench/ DESTINATION ${QUADBENCH_PYTHON_INSTALL_DIR}/quadbench
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

# examples/custom_controller built in this tree too (its out-of-tree build
# is Install.CustomControllerExample's), for test_custom_controller.py:
# examples/python/custom_controller.py must print its numbers.
add_executable(quadbench_custom_controller_example ${PROJECT_SOURCE_DIR}/examples/custom_controller/main.cpp)
set_target_properties(quadbench_custom_controller_example PROPERTIES OUTPUT_NAME custom_controller)
target_link_libraries(quadbench_custom_controller_example PRIVATE quadbench_core quadbench_warnings)

if(QUADBENCH_BUILD_TESTS)
  add_test(NAME Python.pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(Python.pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR};QUADBENCH_CLI=$<TARGET_FILE:quadbench>;QUADBENCH_CUSTOM_CONTROLLER=$<TARGET_FILE:quadbench_custom_controller_example>;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 900)
endif()
