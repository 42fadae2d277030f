add_executable(viabsim main.cc remote_kernel_oracle.cc)
viab_target_includes(viabsim apps/viabsim)
target_link_libraries(viabsim PRIVATE viab_base viab_flight viab_client viab_models CLI11::CLI11
                                      absl::strings absl::str_format viab_warnings)
