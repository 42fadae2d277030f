# Install rules and the Debian package, in one place (included last by the top-level
# CMakeLists.txt; the targets are defined in their own folders).
#
#   cmake --install BUILD [--prefix /usr/local] [--strip]     # DESTDIR=... for a staging tree
#   cpack -G DEB --config BUILD/CPackConfig.cmake              # viab_<version>_amd64.deb, /usr
#
# Layout (GNUInstallDirs, relative to the prefix):
#   bin/viabd viabctl viabsim viabsolve
#   share/viab/proto/viab/v1/*.proto       the API (protoc -I PREFIX/share/viab/proto ...)
#   share/viab/examples/*.json             problem specs
#   lib/systemd/system/viabd.service       ExecStart = PREFIX/bin/viabd (written at install time)
#   share/doc/viab/                        README.md, DEVELOPERS.md, docs/, copyright
# systemd looks for units in /usr/lib/systemd/system and /usr/local/lib/systemd/system, so
# the unit is found under either prefix. docs/deployment.md, "Install and the Debian package".
include(GNUInstallDirs)

set(VIAB_INSTALL_PROGRAMS viabd viabctl viabsim viabsolve)
install(TARGETS ${VIAB_INSTALL_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/proto/viab
        DESTINATION ${CMAKE_INSTALL_DATADIR}/viab/proto
        FILES_MATCHING PATTERN "*.proto")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/viab/examples
        FILES_MATCHING PATTERN "*.json")
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/DEVELOPERS.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
# Debian policy 12.5: every package has /usr/share/doc/PACKAGE/copyright.
install(FILES ${PROJECT_SOURCE_DIR}/deploy/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The unit of deploy/systemd names /usr/bin/viabd (the package's path). Its ExecStart is
# rewritten at install time, when the prefix is known (cmake --install --prefix and CPack set
# it then, not at configure time), and the file installed like any other (DESTDIR, manifest).
# The rewritten copy lies in a folder of its own per destination: two installs at once (the
# container test's and the package's, under ctest -j) must not share one.
install(CODE "
  file(READ \"${PROJECT_SOURCE_DIR}/deploy/systemd/viabd.service\" viab_unit)
  string(REGEX REPLACE \"ExecStart=[^ \\n]*/viabd\"
         \"ExecStart=\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/viabd\" viab_unit \"\${viab_unit}\")
  string(MD5 viab_dest \"\$ENV{DESTDIR}|\${CMAKE_INSTALL_PREFIX}\")
  set(viab_unit_file \"${PROJECT_BINARY_DIR}/install-staging/\${viab_dest}/viabd.service\")
  file(WRITE \"\${viab_unit_file}\" \"\${viab_unit}\")
  file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\" TYPE FILE
       PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ FILES \"\${viab_unit_file}\")
")

# The Debian package (Debian 12): the runtime libraries in Depends come from dpkg-shlibdeps
# (package dpkg-dev) on the installed binaries, so they are the versions these were linked
# against. tests/deploy/deb_test.sh installs it with apt into a fresh bookworm and runs viabd.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME viab)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "Viab")
set(CPACK_PACKAGE_CONTACT "Viab developers <viab@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "viability kernels of differential games as a service (viabd, viabctl, viabsolve, viabsim)")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
       "Viab computes viability kernels of differential games (Botkin/Turova grid scheme) and "
       "serves them over gRPC (viabd), with its client viabctl, the batch solver viabsolve and "
       "the 6-DOF aircraft simulator viabsim.")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # viab_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The Python client (client/python, lib/python3/dist-packages/viab) imports grpcio and
# protobuf: Recommends (apt installs them by default; the binaries do not need them). h5py and
# matplotlib only for its examples (plot_slice.py, local kernel files): Suggests.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-grpcio, python3-protobuf")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-h5py, python3-matplotlib")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
include(CPack)
