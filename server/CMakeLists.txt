# viabd, the kernel service: kernel store, job database (SQLite), solve workers, gRPC.
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
# Prometheus metrics and their HTTP endpoint (Debian: prometheus-cpp-dev).
find_package(prometheus-cpp CONFIG REQUIRED)
# The HTTP/JSON API and the web page (Debian: libcpp-httplib-dev; docs/server.md says why).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# The page's files, embedded into viabd (server/web_assets.h): a generated .cc with their bytes,
# rebuilt when one changes. The shipped examples come along for the page's job form.
set(VIAB_WEB_FILES index.html app.js app.css favicon.svg)
file(GLOB VIAB_WEB_EXAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*.json)
list(TRANSFORM VIAB_WEB_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/ OUTPUT_VARIABLE
     VIAB_WEB_PATHS)
# Commas, not semicolons, between the files: a list would split into separate arguments.
list(JOIN VIAB_WEB_FILES "," VIAB_WEB_FILES_ARG)
list(JOIN VIAB_WEB_EXAMPLES "," VIAB_WEB_EXAMPLES_ARG)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DFILES=${VIAB_WEB_FILES_ARG}
          -DEXAMPLES=${VIAB_WEB_EXAMPLES_ARG} -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${VIAB_WEB_PATHS} ${VIAB_WEB_EXAMPLES} ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding the web page (server/web)"
  VERBATIM)

add_library(viab_server
  kernel_store.cc
  job_store.cc
  solve_manager.cc
  solve_launcher.cc
  services.cc
  grpc_services.cc
  http_api.cc
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  sealed_file.cc
  server.cc
  log.cc
  metrics.cc)
viab_target_includes(viab_server server)
target_link_libraries(viab_server
  PUBLIC viab_solver viab_grpc_proto gRPC::grpc++ absl::status absl::statusor
  PRIVATE viab_base gRPC::grpc++_reflection PkgConfig::HTTPLIB SQLite::SQLite3 ZLIB::ZLIB prometheus-cpp::core
          prometheus-cpp::pull absl::strings viab_warnings
          viab_optimise)

add_executable(viabd main.cc)
# The models reach viabd through viab_models, linked by the binary: the server library
# serves whatever registry main() hands it.
target_link_libraries(viabd PRIVATE viab_server viab_models viab_base CLI11::CLI11 absl::strings
                                    viab_warnings)
