# Pictures of value functions and time series (cairo, PNG). Independent of the solver.
add_library(viab_plot plot.cc)
viab_target_includes(viab_plot plot)
target_link_libraries(viab_plot
  PUBLIC absl::status
  PRIVATE viab_base PkgConfig::CAIRO viab_warnings viab_optimise)
