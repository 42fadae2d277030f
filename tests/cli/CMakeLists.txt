add_test(NAME viabsolve_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viabsolve_cli_test.sh $<TARGET_FILE:viabsolve>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(viabsolve_cli PROPERTIES LABELS cli TIMEOUT 600)

add_test(NAME viabsim_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viabsim_cli_test.sh $<TARGET_FILE:viabsim>
                 $<TARGET_FILE:viabsolve> $<TARGET_FILE:viabd> ${PROJECT_SOURCE_DIR})
set_tests_properties(viabsim_cli PROPERTIES LABELS cli TIMEOUT 300)
