add_executable(viabsim main.cc remote_kernel_oracle.cc)
target_link_libraries(viabsim PRIVATE viab_flight viab_client viab_reduced_model viab_solver
                                      CLI11::CLI11 absl::strings absl::str_format viab_warnings)
