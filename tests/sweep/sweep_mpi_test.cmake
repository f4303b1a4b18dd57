# ctest script (docs/model.md §14, issue 12): a 2-rank quadbench_mpi sweep writes the
# same sweep.csv as the threaded `quadbench sweep`, certification included
# (tests/sweep/coarse_certify.toml re-runs failures, borderline samples and
# an audit on each rank).
# -D QUADBENCH, QUADBENCH_MPI, MPIEXEC, SWEEP, OUT
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${QUADBENCH} sweep ${SWEEP} --samples 24 --threads 2 --quiet --out ${OUT}/threads
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "quadbench sweep failed: ${rc}")
endif()
execute_process(COMMAND ${MPIEXEC} -n 2 --oversubscribe ${QUADBENCH_MPI} ${SWEEP} --samples 24 --quiet
                        --out ${OUT}/mpi
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mpirun quadbench_mpi failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/threads/sweep.csv ${OUT}/mpi/sweep.csv
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sweep.csv differs between 2 threads and 2 MPI ranks")
endif()
