# Tests of the aircraft physics library (sim/aircraft).
function(viab_sim_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE viab_aircraft GTest::gtest_main viab_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)
endfunction()

viab_sim_test(atmosphere_test)
viab_sim_test(frames_test)
viab_sim_test(mass_properties_test)
viab_sim_test(aerodynamics_test)
viab_sim_test(propulsion_test)
viab_sim_test(trim_test)
viab_sim_test(modes_test)
viab_sim_test(gain_schedule_test)

add_executable(reduced_model_test reduced_model_test.cc)
# tests/sim/aircraft_test_kernel.h (a solved aircraft kernel) includes sim/viability's oracle.
target_link_libraries(reduced_model_test PRIVATE viab_reduced_model viab_viability GTest::gtest_main
                                                 viab_warnings)
target_compile_definitions(reduced_model_test PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(reduced_model_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)

# The reduced aircraft's sub-games (issue 25, route A) against the 7-state model.
add_executable(sub_games_test sub_games_test.cc)
target_link_libraries(sub_games_test PRIVATE viab_reduced_model viab_viability viab_base GTest::gtest_main
                                             viab_warnings)
target_compile_definitions(sub_games_test PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(sub_games_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)

# Tests of the simulator building blocks (sim/wind, sim/actuators).
foreach(name dryden_test actuator_test)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE viab_sim_blocks GTest::gtest_main viab_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)
endforeach()

# Tests of the 6-DOF plant (sim/sixdof) and the NDI controller (sim/control).
add_executable(sixdof_plant_test sixdof_plant_test.cc)
target_link_libraries(sixdof_plant_test PRIVATE viab_sixdof GTest::gtest_main viab_warnings)
gtest_discover_tests(sixdof_plant_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)

# Tests of the sensor models (sim/sensors) and the EKF (sim/estimation); synthetic_flight.h is
# their shared truth trajectory.
add_executable(sensors_test sensors_test.cc)
target_link_libraries(sensors_test PRIVATE viab_sensors GTest::gtest_main viab_warnings)
gtest_discover_tests(sensors_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)
add_executable(ekf_test ekf_test.cc)
target_link_libraries(ekf_test PRIVATE viab_ekf viab_aircraft GTest::gtest_main viab_warnings)
gtest_discover_tests(ekf_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)
add_executable(ndi_test ndi_test.cc)
target_link_libraries(ndi_test PRIVATE viab_ndi_closed_loop GTest::gtest_main viab_warnings)
gtest_discover_tests(ndi_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)

# The viability controller against a kernel solved in the test.
add_executable(viability_controller_test viability_controller_test.cc)
target_link_libraries(viability_controller_test PRIVATE viab_viability viab_reduced_model
  GTest::gtest_main viab_warnings)
target_compile_definitions(viability_controller_test PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(viability_controller_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)

# The closed-loop flight against a kernel solved in the test.
add_executable(flight_test flight_test.cc)
target_link_libraries(flight_test PRIVATE viab_flight viab_reduced_model GTest::gtest_main
                                          viab_warnings)
target_compile_definitions(flight_test PRIVATE VIAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(flight_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)
