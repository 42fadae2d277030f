# The Python client (package `viab`, docs/server.md "Python client"): the hand-written API
# (viab/*.py, copied) and the gRPC stubs generated from proto/ at build time by protoc and
# grpc_python_plugin (protobuf-compiler-grpc), assembled into one importable package at
# <build>/client/python/viab. Nothing generated is committed.
#
# The imports: protoc names a generated module by its .proto path, and both it and
# grpc_python_plugin import the other files absolutely by that path ("from viab.v1 import
# problem_pb2"). Our files live in viab/v1/, so generated into this package's root they land in
# viab/v1/ and those imports resolve inside the package as they are. The standard health.proto
# (proto/grpc/health/v1/) would land in a top-level grpc/ that shadows grpcio itself, so it is
# staged as viab/_health/v1/health.proto and compiled from there: viab._health.v1.health_pb2
# (its proto package, and so the wire name grpc.health.v1.Health, is unchanged). No generated
# line is rewritten.
option(VIAB_PYTHON_CLIENT "Generate the Python client package (client/python)" ON)
if(NOT VIAB_PYTHON_CLIENT)
  return()
endif()

find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
# The interpreter with Debian's python3-grpcio / python3-protobuf (a pyenv python3 on PATH may
# lack them); the tests and the example run with it.
set(VIAB_PYTHON3 /usr/bin/python3 CACHE FILEPATH "Python 3 with grpcio and protobuf")

set(proto_src ${PROJECT_SOURCE_DIR}/proto)
set(out ${CMAKE_CURRENT_BINARY_DIR})
set(pkg ${out}/viab)
set(stage ${out}/proto_stage)
# Where the package lands; the build tree's copy is the root a test puts on PYTHONPATH.
set(VIAB_PYTHON_PACKAGE_ROOT ${out} CACHE INTERNAL "PYTHONPATH entry holding the viab package")

set(messages viab/v1/problem.proto viab/v1/kernel_service.proto viab/v1/solve_service.proto)
set(services viab/v1/kernel_service.proto viab/v1/solve_service.proto)
set(hand_written __init__.py client.py py.typed)

set(outputs ${pkg}/v1/__init__.py ${pkg}/_health/__init__.py ${pkg}/_health/v1/__init__.py
            ${pkg}/_health/v1/health_pb2.py ${pkg}/_health/v1/health_pb2.pyi
            ${pkg}/_health/v1/health_pb2_grpc.py)
set(proto_deps ${proto_src}/grpc/health/v1/health.proto)
foreach(p ${messages})
  string(REGEX REPLACE "\\.proto$" "" stem ${p})
  list(APPEND outputs ${out}/${stem}_pb2.py ${out}/${stem}_pb2.pyi)
  list(APPEND proto_deps ${proto_src}/${p})
endforeach()
foreach(p ${services})
  string(REGEX REPLACE "\\.proto$" "" stem ${p})
  list(APPEND outputs ${out}/${stem}_pb2_grpc.py)
endforeach()
set(copies)
set(sources)
foreach(f ${hand_written})
  list(APPEND outputs ${pkg}/${f})
  list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/viab/${f})
  list(APPEND copies COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/viab/${f}
                             ${pkg}/${f})
endforeach()

add_custom_command(
  OUTPUT ${outputs}
  # A fresh package each time, so that a file gone from the sources is gone here too.
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${pkg} ${stage}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${pkg}/v1 ${pkg}/_health/v1
                                             ${stage}/viab/_health/v1
  COMMAND ${CMAKE_COMMAND} -E copy ${proto_src}/grpc/health/v1/health.proto
                                   ${stage}/viab/_health/v1/health.proto
  COMMAND protobuf::protoc -I ${proto_src} -I ${stage} --python_out=${out} --pyi_out=${out}
          ${messages} viab/_health/v1/health.proto
  COMMAND protobuf::protoc -I ${proto_src} -I ${stage} --grpc_out=${out}
          --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN} ${services} viab/_health/v1/health.proto
  COMMAND ${CMAKE_COMMAND} -E touch ${pkg}/v1/__init__.py ${pkg}/_health/__init__.py
                                    ${pkg}/_health/v1/__init__.py
  ${copies}
  DEPENDS ${proto_deps} ${sources} protobuf::protoc ${GRPC_PYTHON_PLUGIN}
  COMMENT "protoc + grpc_python_plugin: the Python client package (viab)"
  VERBATIM)
add_custom_target(viab_python ALL DEPENDS ${outputs})

include(GNUInstallDirs)
# Installed beside the system's Python modules (Debian: /usr/lib/python3/dist-packages with
# the prefix /usr, as a .deb has); another prefix needs PYTHONPATH.
set(VIAB_PYTHON_INSTALL_DIR lib/python3/dist-packages
    CACHE STRING "Where `cmake --install` puts the viab Python package (relative to the prefix)")
install(DIRECTORY ${pkg} DESTINATION ${VIAB_PYTHON_INSTALL_DIR} COMPONENT python
        PATTERN __pycache__ EXCLUDE)
install(PROGRAMS ${CMAKE_CURRENT_SOURCE_DIR}/examples/plot_slice.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/viab/examples/python COMPONENT python)
