# Error-state EKF (INS/GPS/baro) on the sensor models' measurements.
add_library(viab_ekf STATIC ekf.cc wind_estimator.cc)
viab_target_includes(viab_ekf sim/estimation)
target_link_libraries(viab_ekf
  PUBLIC viab_sensors viab_eigen absl::status absl::statusor
  PRIVATE viab_base viab_aircraft absl::strings viab_warnings viab_optimise)
