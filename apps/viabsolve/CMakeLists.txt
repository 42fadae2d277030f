add_executable(viabsolve main.cc progress_bar.cc)
viab_target_includes(viabsolve apps/viabsolve)
target_link_libraries(viabsolve PRIVATE viab_solver viab_models viab_plot viab_base CLI11::CLI11
                                        absl::strings absl::str_format viab_warnings)
# `mpirun -np N viabsolve ...` solves distributed when the MPI driver was built.
if(TARGET viab_solver_mpi)
  target_link_libraries(viabsolve PRIVATE viab_solver_mpi)
  target_compile_definitions(viabsolve PRIVATE VIAB_HAVE_MPI)
endif()
