add_executable(solver_bench solver_bench.cc)
target_link_libraries(solver_bench PRIVATE viab_solver benchmark::benchmark viab_warnings)

add_executable(sixdof_bench sixdof_bench.cc)
target_link_libraries(sixdof_bench PRIVATE viab_sixdof benchmark::benchmark viab_warnings)

add_executable(ekf_bench ekf_bench.cc)
target_link_libraries(ekf_bench PRIVATE viab_ekf benchmark::benchmark viab_warnings)

add_executable(flight_bench flight_bench.cc)
target_link_libraries(flight_bench PRIVATE viab_flight viab_reduced_model viab_base
                                           benchmark::benchmark viab_warnings)
target_compile_definitions(flight_bench PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

add_executable(server_bench server_bench.cc)
target_link_libraries(server_bench PRIVATE viab_server viab_client viab_solver viab_warnings)

add_executable(kernel_algorithms_bench kernel_algorithms_bench.cc)
target_link_libraries(kernel_algorithms_bench PRIVATE viab_reduced_model viab_base
                                                      benchmark::benchmark viab_warnings)
target_compile_definitions(kernel_algorithms_bench
                           PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

add_executable(verify_bench verify_bench.cc)
target_link_libraries(verify_bench PRIVATE viab_reduced_model viab_base benchmark::benchmark
                                           viab_warnings)
target_compile_definitions(verify_bench PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
