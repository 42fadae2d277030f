add_test(NAME viabsolve_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viabsolve_cli_test.sh $<TARGET_FILE:viabsolve>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(viabsolve_cli PROPERTIES LABELS cli TIMEOUT 600)

add_test(NAME viabsim_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viabsim_cli_test.sh $<TARGET_FILE:viabsim>
                 $<TARGET_FILE:viabsolve> $<TARGET_FILE:viabd> ${PROJECT_SOURCE_DIR})
set_tests_properties(viabsim_cli PROPERTIES LABELS cli TIMEOUT 300)

# mpirun -np 2 viabsolve against one process; only where the MPI driver was built and a
# launcher exists.
if(TARGET viab_solver_mpi AND MPIEXEC_EXECUTABLE)
  add_test(NAME viabsolve_mpi
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viabsolve_mpi_test.sh $<TARGET_FILE:viabsolve>
                   ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR})
  set_tests_properties(viabsolve_mpi PROPERTIES LABELS "mpi;cli" TIMEOUT 300)
endif()

# bench/scale.sh at one tiny grid (the script itself, not its figures: those are in
# docs/performance.md).
add_test(NAME bench_scale_smoke
         COMMAND ${PROJECT_SOURCE_DIR}/bench/scale.sh --tiny --viabsolve $<TARGET_FILE:viabsolve>
                 --out ${CMAKE_CURRENT_BINARY_DIR}/bench-scale-smoke)
set_tests_properties(bench_scale_smoke PROPERTIES LABELS bench-smoke TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "\\| tiny \\| fast \\| 1 x [0-9]+ \\| 36,864 \\|")
