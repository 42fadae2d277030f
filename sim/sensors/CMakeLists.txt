# Sensor models (IMU, air data, baro, GPS) for the 6-DOF simulator. Depends on the aircraft
# library only for the frames (air-data angles); knows nothing of the plant, which hands over a
# TruthSample (truth_sample.h).
add_library(viab_sensors STATIC sensors.cc)
viab_target_includes(viab_sensors sim/sensors)
target_link_libraries(viab_sensors
  PUBLIC viab_eigen viab_aircraft absl::status absl::statusor
  PRIVATE viab_base absl::strings viab_warnings viab_optimise)
