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
  cpu_dispatch.cc
  bounds.cc
  discriminating_scheme.cc
  solver.cc
  acceleration.cc
  kinds.cc
  kernel.cc
  composite.cc
  feedback.cc
  rollout.cc
  verify.cc
  kernel_io.cc
  slice.cc
  models/examples.cc
  models/double_integrator.cc
  models/air3d.cc
  models/linear_chain.cc
  models/lag_integrator.cc
  models/coupled_integrators.cc)
viab_target_includes(viab_solver solver)  # with solver/models; solver/mpi is viab_solver_mpi's
target_link_libraries(viab_solver
  PUBLIC viab_proto absl::status absl::statusor absl::strings absl::span
  PRIVATE viab_base OpenMP::OpenMP_CXX HDF5::HDF5 ZLIB::ZLIB viab_warnings viab_optimise)

# The 16-lane vector type only crosses functions inside fast_scheme.cc (anonymous namespace), so
# GCC's note that its ABI differs without AVX-512 (builds without -march=native, e.g. the fuzz
# build) concerns no interface.
set_source_files_properties(fast_scheme.cc PROPERTIES COMPILE_OPTIONS -Wno-psabi)
# A portable build (VIAB_CPU_DISPATCH, top-level CMakeLists.txt): the hot loops of these sources
# are cloned per instruction set and picked at load time (solver/cpu_dispatch.h). No clone may
# fuse a multiply and an add that another does not (x86-64-v4 and v3 have FMA, the baseline
# does not), so the kernels are bit-identical on every CPU.
if(VIAB_CPU_DISPATCH)
  target_compile_definitions(viab_solver PRIVATE VIAB_CPU_DISPATCH)
  set_source_files_properties(fast_scheme.cc PROPERTIES COMPILE_OPTIONS "-Wno-psabi;-ffp-contract=off")
  set_source_files_properties(discriminating_scheme.cc kernel.cc
                              PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
endif()

add_subdirectory(mpi)
