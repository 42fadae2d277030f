# The closed-loop flight (plant + sensors + EKF + NDI + viability feedback + wind) and its
# trajectory output and plots.
add_library(viab_flight STATIC flight.cc flight_plots.cc)
viab_target_includes(viab_flight sim/flight)
# PUBLIC: what flight.h's types are made of; PRIVATE: the pieces flight.cc assembles, and the
# plots (sim/flight -> plot).
target_link_libraries(viab_flight
  PUBLIC viab_viability viab_ndi viab_sensors viab_aircraft absl::status absl::statusor
  PRIVATE viab_ndi_closed_loop viab_sixdof viab_ekf viab_sim_blocks viab_plot viab_base
          absl::strings absl::str_format viab_warnings viab_optimise)
