# Install rules and the Debian package (docs/deploy.md). Included at the end of the top
# CMakeLists.txt; the layout variables (GNUInstallDirs, DDMR_BIN_TO_SHARE) are set before
# tools/ so the executable knows its share folder relative to itself (host/paths.hpp).
#
#   cmake --install build --prefix /usr/local      bin/ddmr, share/ddmr/, share/doc/ddmr/, ...
#   (cd build && cpack)                            build/ddmr_<version>_<arch>.deb
#
#   <prefix>/bin/ddmr
#   <prefix>/share/ddmr/config/*.yaml             the shipped configurations (paper, vcan, can0 examples)
#   <prefix>/share/ddmr/plot_compare.py           `ddmr compare`'s figures (python3-matplotlib)
#   <prefix>/share/doc/ddmr/                      README.md, docs/, examples/ (the networkd files)
#   <prefix>/lib/systemd/system/ddmr@.service     the service (packaging/systemd/)
#   <prefix>/lib/sysusers.d/ddmr.conf, <prefix>/lib/tmpfiles.d/ddmr.conf
#   <prefix>/libexec/ddmr/prune-runs              the service's telemetry bound
# Nothing of tests/, bench/ or the UML HIL is installed.

install(TARGETS ddmr RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
file(GLOB _ddmr_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/*.yaml)
install(FILES ${_ddmr_configs} DESTINATION ${DDMR_INSTALL_SHAREDIR}/config)
install(FILES ${PROJECT_SOURCE_DIR}/study/plot_compare.py DESTINATION ${DDMR_INSTALL_SHAREDIR})

file(GLOB _ddmr_docs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md ${PROJECT_SOURCE_DIR}/docs/*.csv)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${_ddmr_docs} DESTINATION ${DDMR_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/figures DESTINATION ${DDMR_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/packaging/networkd/80-can0.network ${PROJECT_SOURCE_DIR}/packaging/networkd/80-can0.link
        DESTINATION ${DDMR_INSTALL_DOCDIR}/examples)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/debian/copyright DESTINATION ${DDMR_INSTALL_DOCDIR})
# Debian's changelog, compressed as policy wants it (gzip -9n: no name, no time stamp).
find_program(DDMR_GZIP gzip)
if(DDMR_GZIP)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/packaging/changelog.gz
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/packaging
    COMMAND ${DDMR_GZIP} -9nc ${PROJECT_SOURCE_DIR}/packaging/debian/changelog > ${CMAKE_BINARY_DIR}/packaging/changelog.gz
    DEPENDS ${PROJECT_SOURCE_DIR}/packaging/debian/changelog VERBATIM)
  add_custom_target(ddmr_changelog ALL DEPENDS ${CMAKE_BINARY_DIR}/packaging/changelog.gz)
  install(FILES ${CMAKE_BINARY_DIR}/packaging/changelog.gz DESTINATION ${DDMR_INSTALL_DOCDIR})
endif()

install(FILES ${PROJECT_SOURCE_DIR}/packaging/systemd/ddmr@.service DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/systemd/sysusers-ddmr.conf DESTINATION lib/sysusers.d RENAME ddmr.conf)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/systemd/tmpfiles-ddmr.conf DESTINATION lib/tmpfiles.d RENAME ddmr.conf)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/packaging/systemd/prune-runs DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/ddmr)

# The .deb: ddmr_<version>_<arch>.deb. Library dependencies from dpkg-shlibdeps (so only what
# the installed binary links: libc, libstdc++, yaml-cpp, libsocketcan); systemd for the
# sysusers/tmpfiles of the postinst; can-utils recommended (candump on the robot).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME ddmr)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "firmware core of a differential-drive robot (2TSM torque control)")
set(CPACK_PACKAGE_DESCRIPTION "Kinematic controller and second-order terminal sliding mode torque
controller of a differential-drive robot, on ODrive (CAN Simple) or CANopen
CiA 402 wheel drives over SocketCAN, or on a simulated robot. Ships the ddmr
executable, its configurations and the ddmr@.service systemd unit.")
set(CPACK_PACKAGE_CONTACT "ddmr-2tsm maintainers <maintainers@users.noreply.ddmr2tsm.example>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION electronics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "can-utils")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-matplotlib")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/packaging/debian/postinst ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_SOURCE_IGNORE_FILES "/build.*/" "/\\\\.git/" "/out/")
include(CPack)
