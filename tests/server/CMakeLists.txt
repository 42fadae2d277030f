# viabd end to end on loopback (label server): a real server process started by the test.
find_package(gRPC CONFIG REQUIRED)
add_executable(server_test server_test.cc)
target_link_libraries(server_test PRIVATE viab_client viab_solver viab_grpc_proto gRPC::grpc++
                                          GTest::gtest_main viab_warnings)
target_compile_definitions(server_test PRIVATE VIABD_PATH="$<TARGET_FILE:viabd>"
                                               VIAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(server_test viabd)
add_test(NAME server_api COMMAND server_test --gtest_filter=ServerApi.*)
add_test(NAME server_lifecycle COMMAND server_test --gtest_filter=ServerLifecycle.*:ServerTls.*)
add_test(NAME server_node_client
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node_client_test.sh $<TARGET_FILE:viabd>
                 $<TARGET_FILE:viabctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(server_api server_lifecycle server_node_client
                     PROPERTIES LABELS server TIMEOUT 120)
set_tests_properties(server_node_client PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME server_viabctl
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viabctl_test.sh $<TARGET_FILE:viabd>
                 $<TARGET_FILE:viabctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(server_viabctl PROPERTIES LABELS server TIMEOUT 120)

# The solve manager's restart rules, in-process.
add_executable(solve_manager_test solve_manager_test.cc)
target_link_libraries(solve_manager_test PRIVATE viab_server GTest::gtest_main viab_warnings)
target_compile_definitions(solve_manager_test PRIVATE VIABD_PATH="$<TARGET_FILE:viabd>"
                                                      VIAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME server_solve_manager COMMAND solve_manager_test)
set_tests_properties(server_solve_manager PROPERTIES LABELS server TIMEOUT 120)

# Faults against a real viabd: kill -9 during a kernel write, corrupt and truncated files,
# restart under query load; disk full on a 2 MiB tmpfs (skipped, 77, where mount is refused).
add_executable(fault_test fault_test.cc)
target_link_libraries(fault_test PRIVATE viab_client viab_solver viab_grpc_proto gRPC::grpc++
                                         GTest::gtest_main viab_warnings)
target_compile_definitions(fault_test PRIVATE VIABD_PATH="$<TARGET_FILE:viabd>"
                                              VIAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(fault_test viabd)
add_test(NAME server_fault_kill_during_write
         COMMAND fault_test --gtest_filter=Faults.KillNineDuringKernelWrite*)
add_test(NAME server_fault_corrupt_kernel
         COMMAND fault_test --gtest_filter=Faults.CorruptAndTruncated*)
add_test(NAME server_fault_restart_under_load COMMAND fault_test --gtest_filter=Faults.Restart*)
add_test(NAME server_fault_download_damaged
         COMMAND fault_test --gtest_filter=Faults.DownloadOfAKernelDamaged*)
add_test(NAME server_fault_corrupt_job_database
         COMMAND fault_test --gtest_filter=Faults.CorruptJobDatabase*)
add_test(NAME server_fault_disk_full
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/disk_full_test.sh $<TARGET_FILE:viabd>
                 $<TARGET_FILE:viabctl> ${PROJECT_SOURCE_DIR})
# Metrics endpoint and structured logs.
add_test(NAME server_observability
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/observability_test.sh $<TARGET_FILE:viabd>
                 $<TARGET_FILE:viabctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(server_fault_kill_during_write server_fault_corrupt_kernel
                     server_fault_restart_under_load server_fault_download_damaged
                     server_fault_corrupt_job_database
                     server_fault_disk_full server_observability
                     PROPERTIES LABELS server TIMEOUT 120)
set_tests_properties(server_fault_disk_full PROPERTIES SKIP_RETURN_CODE 77)

# The launcher's progress-line parser and flag checks (no MPI needed).
add_executable(solve_launcher_test solve_launcher_test.cc)
target_link_libraries(solve_launcher_test PRIVATE viab_server GTest::gtest_main viab_warnings)
add_test(NAME server_solve_launcher COMMAND solve_launcher_test)
set_tests_properties(server_solve_launcher PROPERTIES LABELS server TIMEOUT 60)

# viabd --launcher=mpirun: jobs solved by mpirun -n 2 viabsolve (same kernel as one process),
# cancel / SIGTERM / kill -9 leave no process behind, resume, failures; only where the MPI
# driver was built and a launcher exists (as tests/cli's viabsolve_mpi).
if(TARGET viab_solver_mpi AND MPIEXEC_EXECUTABLE)
  add_test(NAME server_launcher_mpi
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/launcher_mpi_test.sh $<TARGET_FILE:viabd>
                   $<TARGET_FILE:viabctl> $<TARGET_FILE:viabsolve> ${MPIEXEC_EXECUTABLE}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(server_launcher_mpi PROPERTIES LABELS "server;mpi" TIMEOUT 180)
endif()

# The server's pieces on their own: kernel store, job store (SQLite file), metrics and its
# HTTP listener on loopback.
add_executable(store_test store_test.cc)
target_link_libraries(store_test PRIVATE viab_server GTest::gtest_main viab_warnings)
target_compile_definitions(store_test PRIVATE VIABD_PATH="$<TARGET_FILE:viabd>"
                                              VIAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(store_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)

# viab_client on its own: options, error mapping, deadlines, Download and stream ends (a real
# viabd on loopback).
add_executable(client_test client_test.cc)
target_link_libraries(client_test PRIVATE viab_client viab_solver GTest::gtest_main viab_warnings)
target_compile_definitions(client_test PRIVATE VIABD_PATH="$<TARGET_FILE:viabd>"
                                               VIAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(client_test viabd)
gtest_discover_tests(client_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)

# Issue 26's defects found from outside (a hostile client against a real viabd on loopback):
# unbounded look-ahead, absurd parameters, long specs, unbounded names and ListJobs, unknown
# enums, CFL at submit, negative policy levels, unsendable answers in the metrics, echoed input,
# memory budgets, an empty jobs.db, the bearer scheme's case, metrics beyond loopback.
add_executable(hostile_test hostile_test.cc)
target_link_libraries(hostile_test PRIVATE viab_solver viab_grpc_proto gRPC::grpc++
                                           GTest::gtest_main viab_warnings)
target_compile_definitions(hostile_test PRIVATE VIABD_PATH="$<TARGET_FILE:viabd>"
                                                VIAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(hostile_test viabd)
add_test(NAME server_hostile COMMAND hostile_test)
set_tests_properties(server_hostile PROPERTIES LABELS server TIMEOUT 300)
