# The API: Protobuf messages and gRPC services of package viab.v1. The only contract between
# processes. viab_proto (messages only) is what the solver links; viab_grpc_proto adds the
# gRPC stubs of the services, for the server and its clients only, so the solver never links
# gRPC.
set(VIAB_PROTOS viab/v1/problem.proto)
set(VIAB_GRPC_PROTOS viab/v1/kernel_service.proto viab/v1/solve_service.proto
                     grpc/health/v1/health.proto)

set(generated)
foreach(proto ${VIAB_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  get_filename_component(dir ${proto} DIRECTORY)
  set(out_cc ${CMAKE_CURRENT_BINARY_DIR}/${dir}/${stem}.pb.cc)
  set(out_h ${CMAKE_CURRENT_BINARY_DIR}/${dir}/${stem}.pb.h)
  add_custom_command(
    OUTPUT ${out_cc} ${out_h}
    COMMAND protobuf::protoc --cpp_out=${CMAKE_CURRENT_BINARY_DIR} -I ${CMAKE_CURRENT_SOURCE_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} protobuf::protoc
    COMMENT "protoc ${proto}")
  list(APPEND generated ${out_cc})
endforeach()

add_library(viab_proto ${generated})
target_include_directories(viab_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(viab_proto PUBLIC protobuf::libprotobuf)

# gRPC services: messages (--cpp_out) and stubs (grpc_cpp_plugin) of each service file, generated
# into an include root of their own (grpc/), so that only what links viab_grpc_proto sees them.
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(gRPC CONFIG REQUIRED)

set(grpc_out ${CMAKE_CURRENT_BINARY_DIR}/grpc)
file(MAKE_DIRECTORY ${grpc_out})
set(grpc_generated)
foreach(proto ${VIAB_GRPC_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  get_filename_component(dir ${proto} DIRECTORY)
  set(base ${grpc_out}/${dir}/${stem})
  add_custom_command(
    OUTPUT ${base}.pb.cc ${base}.pb.h ${base}.grpc.pb.cc ${base}.grpc.pb.h
    COMMAND protobuf::protoc --cpp_out=${grpc_out} --grpc_out=${grpc_out}
            --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
            -I ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} protobuf::protoc
    COMMENT "protoc + grpc ${proto}")
  list(APPEND grpc_generated ${base}.pb.cc ${base}.grpc.pb.cc)
endforeach()

add_library(viab_grpc_proto ${grpc_generated})
target_include_directories(viab_grpc_proto PUBLIC ${grpc_out})
target_link_libraries(viab_grpc_proto PUBLIC viab_proto protobuf::libprotobuf gRPC::grpc++)
