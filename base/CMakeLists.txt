# The base layer: small utilities every other layer shares (whole-file reads, durable atomic
# writes, the status macros, AXIS=VALUE parsing). Depends on Abseil and the standard library
# only, so any target may link it without pulling in anything else.
add_library(viab_base file.cc axis_value.cc echo.cc)
viab_target_includes(viab_base base)
target_link_libraries(viab_base
  PUBLIC absl::status absl::statusor absl::strings
  PRIVATE viab_warnings)
