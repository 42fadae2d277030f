# The 6-DOF simulator plant (quaternion rigid body, actuators, engine lag) on top of the
# aircraft physics library and the simulator building blocks.
add_library(viab_sixdof STATIC plant.cc)
viab_target_includes(viab_sixdof sim/sixdof)
target_link_libraries(viab_sixdof
  PUBLIC viab_aircraft viab_sim_blocks viab_eigen absl::status absl::statusor
  PRIVATE viab_base viab_warnings viab_optimise)
