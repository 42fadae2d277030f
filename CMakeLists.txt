cmake_minimum_required(VERSION 3.25)
project(viab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Portable by default: every binary runs on any x86-64 CPU of level VIAB_MARCH (x86-64-v2:
# SSE4.2, POPCNT; Nehalem, 2008, and later), and the solver's hot loops are built for
# x86-64-v4 (AVX-512), v3 (AVX2) and that baseline, one picked at run time (cpu_dispatch.h). VIAB_NATIVE=ON builds
# for the build machine's CPU only (-march=native): the binaries may stop with SIGILL elsewhere.
option(VIAB_NATIVE "Build for the build machine's CPU only (-march=native), not portable" OFF)
set(VIAB_MARCH "x86-64-v2" CACHE STRING
    "x86-64 level of a portable build (-march=...; empty: the compiler's default)")
option(VIAB_BUILD_TESTS "Build the tests" ON)
option(VIAB_BUILD_BENCHMARKS "Build the benchmarks" ON)

# Every dependency comes from Debian 12 packages (scripts/install-deps.sh).
find_package(Protobuf REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# Each library's own include root (viab_target_includes): a target sees the headers of what it
# links and no others, so the layers of DEVELOPERS.md are the build's.
include(${PROJECT_SOURCE_DIR}/cmake/ViabIncludes.cmake)

# Warnings for our own targets only.
add_library(viab_warnings INTERFACE)
target_compile_options(viab_warnings INTERFACE -Wall -Wextra)
add_library(viab_optimise INTERFACE)
target_compile_options(viab_optimise INTERFACE -O3 $<$<BOOL:${VIAB_NATIVE}>:-march=native>)
# The portable baseline for every target, and the run-time dispatch of the solver's hot loops
# (GCC's target_clones; solver/CMakeLists.txt). Not in the fuzz build (ASan and ifunc
# resolvers do not mix).
set(VIAB_CPU_DISPATCH OFF)
if(NOT VIAB_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  if(VIAB_MARCH)
    add_compile_options(-march=${VIAB_MARCH})
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT VIAB_FUZZ)
    set(VIAB_CPU_DISPATCH ON)
  endif()
endif()
if(VIAB_NATIVE)
  message(STATUS "viab: VIAB_NATIVE=ON: -march=native, for this machine's CPU only")
else()
  message(STATUS "viab: portable build, baseline '${VIAB_MARCH}', "
                 "the solver's hot loops dispatched at run time: ${VIAB_CPU_DISPATCH}")
endif()

# Fuzzing (tests/fuzz, docs/fuzzing.md): a clang build of only the API messages, the solver and
# the libFuzzer targets, instrumented with ASan; nothing else is configured.
option(VIAB_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
if(VIAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VIAB_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  add_compile_options(-fsanitize=address,fuzzer-no-link -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address)
  add_subdirectory(base)
  add_subdirectory(proto)
  add_subdirectory(solver)
  add_subdirectory(tests/fuzz)
  return()
endif()

# base/ first: every layer after it may link it.
add_subdirectory(base)
add_subdirectory(proto)
add_subdirectory(solver)
add_subdirectory(sim)

# The models a program registers into its ModelRegistry (RegisterExampleModels,
# RegisterAircraftModels): the example games of solver/models and the reduced aircraft. The
# binaries that solve or serve (viabd, viabsolve, viabsim) link it; the libraries under them do
# not, so viab_server and viab_solver know no aircraft. A new model library joins here.
add_library(viab_models INTERFACE)
target_link_libraries(viab_models INTERFACE viab_solver viab_reduced_model)

add_subdirectory(plot)
add_subdirectory(apps/viabsolve)
add_subdirectory(apps/viabsim)
add_subdirectory(server)
add_subdirectory(client)

# cmake --install and the Debian package (cpack -G DEB): the binaries, the API's protos, the
# systemd unit and the docs.
include(${PROJECT_SOURCE_DIR}/cmake/ViabInstall.cmake)

if(VIAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()
if(VIAB_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
