# The viability controller and the kernel oracle it asks: an in-process kernel file here; the
# kernel service's gRPC client implements the same interface (apps/viabsim).
add_library(viab_viability STATIC
  kernel_oracle.cc
  viability_controller.cc)
viab_target_includes(viab_viability sim/viability)
target_link_libraries(viab_viability
  PUBLIC viab_solver viab_aircraft
  PRIVATE viab_base absl::strings viab_warnings viab_optimise)
