# viabd in a podman container (label deploy); skipped (77) without podman.
add_test(NAME deploy_container
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_container PROPERTIES LABELS deploy TIMEOUT 120 SKIP_RETURN_CODE 77)

# The deployment files refer to each other and to the server correctly (python3-yaml).
add_test(NAME deploy_manifests
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/manifests_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_manifests PROPERTIES LABELS deploy TIMEOUT 60)

# The binaries run on CPUs without AVX-512 and AVX2 (qemu-user's Nehalem and Haswell models),
# with bit-identical kernels; skipped (77) without qemu or for a VIAB_NATIVE=ON build.
# isa_probe shows that qemu enforces the models (an AVX2 / AVX-512 instruction must SIGILL).
add_executable(isa_probe isa_probe.c)
add_test(NAME deploy_qemu
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/qemu_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_qemu PROPERTIES LABELS deploy TIMEOUT 120 SKIP_RETURN_CODE 77)

# The .deb (cpack) installs with apt into a fresh Debian 12 (debootstrap, podman) and viabd
# serves from it; skipped (77) without podman, debootstrap, root or Debian's mirror. The first
# run bootstraps the base system into BUILD/deploy-cache; later runs reuse it.
add_test(NAME deploy_deb
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_deb PROPERTIES LABELS deploy TIMEOUT 900 SKIP_RETURN_CODE 77)
