# viabd, the kernel service: kernel store, job database (SQLite), solve workers, gRPC.
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
# Prometheus metrics and their HTTP endpoint (Debian: prometheus-cpp-dev).
find_package(prometheus-cpp CONFIG REQUIRED)

add_library(viab_server
  kernel_store.cc
  job_store.cc
  solve_manager.cc
  solve_launcher.cc
  services.cc
  grpc_services.cc
  sealed_file.cc
  server.cc
  log.cc
  metrics.cc)
viab_target_includes(viab_server server)
target_link_libraries(viab_server
  PUBLIC viab_solver viab_grpc_proto gRPC::grpc++ absl::status absl::statusor
  PRIVATE viab_base gRPC::grpc++_reflection SQLite::SQLite3 ZLIB::ZLIB prometheus-cpp::core
          prometheus-cpp::pull absl::strings viab_warnings
          viab_optimise)

add_executable(viabd main.cc)
# The models reach viabd through viab_models, linked by the binary: the server library
# serves whatever registry main() hands it.
target_link_libraries(viabd PRIVATE viab_server viab_models viab_base CLI11::CLI11 absl::strings
                                    viab_warnings)
