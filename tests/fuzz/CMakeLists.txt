# libFuzzer targets (configured only with -DVIAB_FUZZ=ON and clang; tests/fuzz/run_short.sh).
add_executable(spec_fuzzer spec_fuzzer.cc)
target_link_libraries(spec_fuzzer PRIVATE viab_solver viab_warnings)
target_link_options(spec_fuzzer PRIVATE -fsanitize=fuzzer)
add_executable(kernel_fuzzer kernel_fuzzer.cc)
target_link_libraries(kernel_fuzzer PRIVATE viab_solver viab_warnings)
target_link_options(kernel_fuzzer PRIVATE -fsanitize=fuzzer)
