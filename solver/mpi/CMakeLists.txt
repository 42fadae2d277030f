# The MPI driver (optional): built only when an MPI implementation is found (Debian:
# libopenmpi-dev, openmpi-bin). Without it everything else builds and viabsolve runs in one
# process.
option(VIAB_MPI "Build the MPI driver (viab_solver_mpi) when MPI is found" ON)
if(NOT VIAB_MPI)
  return()
endif()
# GLOBAL: viabsolve and the tests link MPI through this library from other directories.
find_package(MPI COMPONENTS CXX GLOBAL)
if(NOT MPI_CXX_FOUND)
  message(STATUS "MPI not found: viabsolve is built without the MPI driver")
  return()
endif()
add_library(viab_solver_mpi mpi_solve.cc)
viab_target_includes(viab_solver_mpi solver/mpi)
target_link_libraries(viab_solver_mpi PUBLIC viab_solver PRIVATE MPI::MPI_CXX viab_warnings
                                                                viab_optimise)
