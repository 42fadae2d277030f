# The layers the build enforces (label layers; cmake/ViabIncludes.cmake, DEVELOPERS.md). Each
# probe is a target that links one layer, as a library of that layer's users would; the test
# compiles single #include lines with exactly the probe's include directories and definitions:
# the headers of what it links compile (SEES), and a header of a layer it does not link fails as
# "No such file or directory" (BLIND). The probes are never built (EXCLUDE_FROM_ALL): the test
# runs the compiler on a temporary file and needs only the generated protobuf headers of a built
# tree, so it never touches the build graph. A new layer or edge: add or change a probe here.
set(layers_dirs "${PROJECT_SOURCE_DIR}")
foreach(proto viab_proto viab_grpc_proto)
  string(APPEND layers_dirs ":$<JOIN:$<TARGET_PROPERTY:${proto},INTERFACE_INCLUDE_DIRECTORIES>,:>")
endforeach()

# The compiler's own include directories (/usr/include, ...) stay out of the -I options, as in the
# build's command lines.
set(implicit_dirs "")
foreach(dir IN LISTS CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
  string(REGEX REPLACE "([][+.*()^$?|\\\\])" "\\\\\\1" dir "${dir}")
  list(APPEND implicit_dirs "^${dir}$")
endforeach()
list(JOIN implicit_dirs "|" implicit_dirs)

# viab_layer_probe(<name> LINKS <target>... SEES <header>... BLIND <header>...)
function(viab_layer_probe name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "LINKS;SEES;BLIND")
  set(probe viab_layer_probe_${name})
  add_library(${probe} OBJECT EXCLUDE_FROM_ALL probe.cc)
  target_link_libraries(${probe} PRIVATE ${arg_LINKS})
  # One option a line, quoted (GCC and clang response files); INCLUDE_DIRECTORIES and
  # COMPILE_DEFINITIONS of a target include those its links carry.
  set(inc "$<REMOVE_DUPLICATES:$<TARGET_PROPERTY:${probe},INCLUDE_DIRECTORIES>>")
  if(implicit_dirs)
    set(inc "$<FILTER:${inc},EXCLUDE,${implicit_dirs}>")
  endif()
  set(def "$<TARGET_PROPERTY:${probe},COMPILE_DEFINITIONS>")
  set(rsp ${CMAKE_CURRENT_BINARY_DIR}/${probe}.rsp)
  file(GENERATE OUTPUT ${rsp}
       CONTENT "$<$<BOOL:${inc}>:\"-I$<JOIN:${inc},\"\n\"-I>\"\n>$<$<BOOL:${def}>:\"-D$<JOIN:${def},\"\n\"-D>\"\n>")
  set(checks "")
  foreach(header IN LISTS arg_SEES)
    list(APPEND checks sees ${header})
  endforeach()
  foreach(header IN LISTS arg_BLIND)
    list(APPEND checks blind ${header})
  endforeach()
  add_test(NAME layers_${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.sh ${CMAKE_CXX_COMPILER} ${rsp}
                   "${layers_dirs}" ${checks})
  set_tests_properties(layers_${name} PROPERTIES LABELS layers TIMEOUT 60)
endfunction()

viab_layer_probe(base LINKS viab_base
  SEES base/file.h base/status_macros.h
  BLIND solver/grid.h plot/plot.h sim/aircraft/loads.h)
viab_layer_probe(plot LINKS viab_plot
  SEES plot/plot.h
  BLIND solver/grid.h base/file.h)
# The solver: no server, client, aircraft, plot, MPI or gRPC stubs; its messages only.
viab_layer_probe(solver LINKS viab_solver
  SEES solver/grid.h solver/kernel_io.h solver/models/examples.h viab/v1/problem.pb.h
  BLIND server/kernel_store.h client/viab_client.h sim/reduced/reduced_model.h
        sim/aircraft/loads.h plot/plot.h solver/mpi/mpi_solve.h viab/v1/kernel_service.grpc.pb.h)
if(TARGET viab_solver_mpi)
  viab_layer_probe(solver_mpi LINKS viab_solver_mpi
    SEES solver/mpi/mpi_solve.h solver/solver.h
    BLIND server/server.h sim/reduced/reduced_model.h)
endif()
# The aircraft physics knows nothing of the solver or the simulator built on it.
viab_layer_probe(aircraft LINKS viab_aircraft
  SEES sim/aircraft/loads.h sim/aircraft/eigen.h
  BLIND solver/dynamics.h sim/reduced/reduced_model.h sim/sixdof/plant.h sim/wind/dryden.h)
# Wind and actuators use Eigen (viab_eigen's sim/aircraft/eigen.h) and none of the aircraft.
viab_layer_probe(sim_blocks LINKS viab_sim_blocks
  SEES sim/wind/dryden.h sim/actuators/actuator.h sim/aircraft/eigen.h
  BLIND sim/aircraft/loads.h sim/sixdof/plant.h)
# The NDI controller without the plant: closed_loop.h is viab_ndi_closed_loop's.
viab_layer_probe(ndi LINKS viab_ndi
  SEES sim/control/ndi.h sim/actuators/actuator.h
  BLIND sim/control/closed_loop.h sim/sixdof/plant.h)
# The closed-loop flight: no gRPC, no client, no server, no aircraft model of the solver's; what
# it links PRIVATE (the plant, the plots) stays its own.
viab_layer_probe(flight LINKS viab_flight
  SEES sim/flight/flight.h sim/viability/kernel_oracle.h
  BLIND client/viab_client.h server/server.h viab/v1/kernel_service.grpc.pb.h
        sim/reduced/reduced_model.h sim/sixdof/plant.h plot/plot.h)
# The server library serves a registry it is handed: no aircraft, no model library.
viab_layer_probe(server LINKS viab_server
  SEES server/kernel_store.h solver/kernel.h viab/v1/kernel_service.grpc.pb.h
  BLIND sim/reduced/reduced_model.h sim/aircraft/loads.h client/viab_client.h plot/plot.h)
viab_layer_probe(client LINKS viab_client
  SEES client/viab_client.h viab/v1/problem.pb.h
  BLIND server/server.h solver/grid.h plot/plot.h)
# What the binaries register: the example games and the reduced aircraft.
viab_layer_probe(models LINKS viab_models
  SEES sim/reduced/reduced_model.h solver/models/examples.h
  BLIND server/server.h client/viab_client.h)
