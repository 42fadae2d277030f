# The open transport-aircraft physics library (Boeing 747 public data): atmosphere, frames,
# aerodynamics, propulsion, mass properties, trim and the reference-model gain schedule. Both
# the reduced 7-state solver model and the 6-DOF simulator build on it, so each piece of
# physics exists once. Knows nothing of the solver.
find_package(Eigen3 CONFIG REQUIRED)

# Eigen types cross these libraries' interfaces, and they are built with -march=native
# (viab_optimise) while their users may not be: fix Eigen's alignment so the object layout is
# the same in every translation unit (otherwise AVX-512 builds use 64-byte alignment and a
# user without it crashes on the first Eigen member). Its header is sim/aircraft/eigen.h (Eigen
# included in one place), which a target sees by linking viab_eigen, without the aircraft.
add_library(viab_eigen INTERFACE)
viab_target_includes(viab_eigen sim/aircraft/eigen.h)
target_link_libraries(viab_eigen INTERFACE Eigen3::Eigen)
target_compile_definitions(viab_eigen INTERFACE EIGEN_MAX_ALIGN_BYTES=16)

add_library(viab_aircraft STATIC
  aircraft/atmosphere.cc
  aircraft/frames.cc
  aircraft/aerodynamics.cc
  aircraft/propulsion.cc
  aircraft/loads.cc
  aircraft/rigid_body.cc
  aircraft/linear_model.cc
  aircraft/trim.cc
  aircraft/gain_schedule.cc)
viab_target_includes(viab_aircraft sim/aircraft)
target_link_libraries(viab_aircraft
  PUBLIC viab_eigen absl::status absl::statusor
  PRIVATE viab_base absl::strings absl::str_format viab_warnings viab_optimise)

# The paper's reduced 7-state model (eqs. 14-32), registered into the solver as
# "reduced_aircraft", and its sub-games (issue 25, route A).
add_library(viab_reduced_model STATIC reduced/reduced_model.cc reduced/sub_games.cc)
viab_target_includes(viab_reduced_model sim/reduced)
target_link_libraries(viab_reduced_model
  PUBLIC viab_aircraft viab_solver
  PRIVATE viab_base absl::strings viab_warnings viab_optimise)

add_executable(viab_plot_gains tools/plot_gains.cc)
target_link_libraries(viab_plot_gains PRIVATE viab_aircraft viab_plot absl::str_format viab_warnings)

# Self-contained building blocks for the 6-DOF simulator: Dryden turbulence and control-surface
# actuators. They use Eigen only (sim/aircraft/eigen.h, viab_eigen's), none of the aircraft.
add_library(viab_sim_blocks STATIC
  wind/dryden.cc
  actuators/actuator.cc)
viab_target_includes(viab_sim_blocks sim/wind sim/actuators)
target_link_libraries(viab_sim_blocks
  PUBLIC viab_eigen absl::status absl::statusor
  PRIVATE viab_base viab_warnings viab_optimise)

# The 6-DOF simulator plant (sim/sixdof) and the NDI controller (sim/control).
add_subdirectory(sixdof)
add_subdirectory(control)
# Sensor models and the INS/GPS/baro EKF (sim/sensors, sim/estimation).
add_subdirectory(sensors)
add_subdirectory(estimation)

# The viability controller (eq. 12 over Table 4's candidates) and the kernel oracle it asks
# (sim/viability); the closed-loop flight of section 6 that puts everything together
# (sim/flight).
add_subdirectory(viability)
add_subdirectory(flight)
