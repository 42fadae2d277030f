# The base layer's utilities (files, status macros, AXIS=VALUE).
add_executable(base_test base_test.cc)
target_link_libraries(base_test PRIVATE viab_base GTest::gtest_main GTest::gmock viab_warnings)
gtest_discover_tests(base_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS base)
