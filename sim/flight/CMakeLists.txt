# The closed-loop flight (plant + sensors + EKF + NDI + viability feedback + wind) and its
# trajectory output and plots.
add_library(viab_flight STATIC flight.cc flight_plots.cc)
target_include_directories(viab_flight PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(viab_flight
  PUBLIC viab_viability viab_ndi viab_ndi_closed_loop viab_sixdof viab_sensors viab_ekf
         viab_sim_blocks
  PRIVATE viab_plot viab_base absl::strings absl::str_format viab_warnings viab_optimise)
