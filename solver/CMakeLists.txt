# The solver: grid scheme (9)-(11), feedback (12)/(13), the kernel file. Knows nothing of
# aircraft, gRPC or the server; models register into it.
add_library(viab_solver
  units.cc
  dynamics.cc
  grid.cc
  sets.cc
  problem.cc
  time_stepping.cc
  separation.cc
  reference_scheme.cc
  fast_scheme.cc
  bounds.cc
  discriminating_scheme.cc
  solver.cc
  acceleration.cc
  kinds.cc
  kernel.cc
  feedback.cc
  kernel_io.cc
  slice.cc
  models/examples.cc
  models/double_integrator.cc
  models/air3d.cc
  models/linear_chain.cc)
viab_target_includes(viab_solver solver)  # with solver/models; solver/mpi is viab_solver_mpi's
target_link_libraries(viab_solver
  PUBLIC viab_proto absl::status absl::statusor absl::strings absl::span
  PRIVATE viab_base OpenMP::OpenMP_CXX HDF5::HDF5 ZLIB::ZLIB viab_warnings viab_optimise)

# The 16-lane vector type only crosses functions inside fast_scheme.cc (anonymous namespace), so
# GCC's note that its ABI differs without AVX-512 (builds without -march=native, e.g. the fuzz
# build) concerns no interface.
set_source_files_properties(fast_scheme.cc PROPERTIES COMPILE_OPTIONS -Wno-psabi)

add_subdirectory(mpi)
