include(GoogleTest)

# The layer check first: its probe targets see only what they link, not the tests' helpers.
add_subdirectory(layers)

# The tests' shared helpers (tests/solver/test_specs.h, tests/sim/synthetic_flight.h,
# tests/server/server_process.h, ...) are included as "tests/<area>/<file>.h": every target
# below sees tests/ and, as any other target, the layers it links (cmake/ViabIncludes.cmake).
add_library(viab_test_support INTERFACE)
viab_target_includes(viab_test_support tests)
link_libraries(viab_test_support)

add_subdirectory(base)
add_subdirectory(solver)
add_subdirectory(plot)
add_subdirectory(cli)
add_subdirectory(sim)
add_subdirectory(server)
add_subdirectory(python)
add_subdirectory(web)
add_subdirectory(deploy)
add_subdirectory(docs)
