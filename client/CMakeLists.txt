# viab_client (a typed client of viabd, for viabctl, the simulator and other programs) and
# viabctl, the command-line client.
find_package(gRPC CONFIG REQUIRED)

add_library(viab_client viab_client.cc)
viab_target_includes(viab_client client)
target_link_libraries(viab_client
  PUBLIC viab_proto viab_grpc_proto absl::status absl::statusor
  PRIVATE viab_base gRPC::grpc++ absl::strings viab_warnings)

add_executable(viabctl viabctl.cc)
target_link_libraries(viabctl PRIVATE viab_client viab_plot viab_base CLI11::CLI11 absl::strings
                                      absl::str_format viab_warnings)
add_subdirectory(python)  # the Python client package `viab` (stubs generated from proto/)
