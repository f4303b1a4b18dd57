# ctest script: scripts/fuzz.sh works in a checkout that has never been
# built (issue 27: it wrote build/fuzz.configure.log before build/ existed).
# The tracked tree is copied without build/, then `fuzz.sh --configure-only`
# must configure build/fuzz there.  Skipped (fuzz-skip:) without clang-14.
# -D SOURCE (the checkout), OUT (a scratch folder)
find_program(CLANGXX clang++-14)
if(NOT CLANGXX)
  message("fuzz-skip: clang++-14 not installed")
  return()
endif()
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/clone)
foreach(item CMakeLists.txt CMakePresets.json cmake src tests scenarios scripts bench examples)
  if(EXISTS ${SOURCE}/${item})
    file(COPY ${SOURCE}/${item} DESTINATION ${OUT}/clone PATTERN "build" EXCLUDE)
  endif()
endforeach()
if(EXISTS ${OUT}/clone/build)
  message(FATAL_ERROR "the copy has a build/ folder: the test would not test a fresh checkout")
endif()
execute_process(COMMAND bash scripts/fuzz.sh --configure-only WORKING_DIRECTORY ${OUT}/clone
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "scripts/fuzz.sh --configure-only failed in a fresh checkout (exit ${rc}):\n${out}\n${err}")
endif()
if(NOT EXISTS ${OUT}/clone/build/fuzz/CMakeCache.txt OR NOT EXISTS ${OUT}/clone/build/fuzz/configure.log)
  message(FATAL_ERROR "scripts/fuzz.sh did not configure build/fuzz:\n${out}\n${err}")
endif()
file(REMOVE_RECURSE ${OUT})
