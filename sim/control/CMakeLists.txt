# The paper's NDI controller with pseudo-control hedging (eqs. 33-50). Knows the aircraft
# model (inversion, gain schedule) and the actuator model, not the plant.
add_library(viab_ndi STATIC ndi.cc autopilot.cc)
viab_target_includes(viab_ndi sim/control)  # but closed_loop.h, viab_ndi_closed_loop's
target_link_libraries(viab_ndi
  PUBLIC viab_aircraft viab_sim_blocks viab_eigen absl::status absl::statusor
  PRIVATE viab_base viab_warnings viab_optimise)

# Plant + controller with perfect measurements (step responses, tests, plots).
add_library(viab_ndi_closed_loop STATIC closed_loop.cc)
viab_target_includes(viab_ndi_closed_loop sim/control/closed_loop.h)
target_link_libraries(viab_ndi_closed_loop
  PUBLIC viab_ndi viab_sixdof
  PRIVATE viab_base viab_warnings viab_optimise)

add_executable(viab_plot_ndi_steps ../tools/plot_ndi_steps.cc)
target_link_libraries(viab_plot_ndi_steps
  PRIVATE viab_ndi_closed_loop viab_plot absl::str_format absl::strings viab_warnings)
