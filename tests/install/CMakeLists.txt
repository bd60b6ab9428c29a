# The installed ddmr, the .deb and the service (docs/deploy.md). Shell scripts; each prints one
# line per check and fails on any.
#   install-run     cmake --install into a DESTDIR, the relocated tree run from an empty folder:
#                   shipped configs found in share/, the search order, refusals (exit 2)
#   deb-run         cpack's .deb: dpkg-deb -I / -c, unpacked with dpkg-deb -x and the paper scenario
#                   run from it; lintian (no error)
#   unit-verify     systemd-analyze verify of ddmr@.service (skipped when systemd-analyze is absent),
#                   sysusers / tmpfiles against a temporary root
#   prune-runs      the telemetry bound of the service
#   configure-without-gtest   a second build dir with tests, benchmarks and DDS OFF builds ddmr (slow)
# Labels: install; deb-run and configure-without-gtest also slow (the sanitizer stage of
# tools/ddmr-test leaves them out: it need not package an ASan binary).
set(_inst ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME install-run COMMAND ${_inst}/install-run ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
add_test(NAME deb-run COMMAND ${_inst}/deb-run ${CMAKE_BINARY_DIR})
add_test(NAME unit-verify COMMAND ${_inst}/unit-verify ${CMAKE_BINARY_DIR})
add_test(NAME prune-runs COMMAND ${_inst}/prune-runs-test ${PROJECT_SOURCE_DIR}/packaging/systemd/prune-runs)
set_tests_properties(install-run unit-verify prune-runs PROPERTIES LABELS install TIMEOUT 300)
set_tests_properties(deb-run PROPERTIES LABELS "install;slow" TIMEOUT 600)
set_tests_properties(unit-verify PROPERTIES SKIP_RETURN_CODE 77)
# The sanitizer build's ddmr carries its source file names in ASan's instrumentation, so
# install-run's "no source-tree path in the binary" cannot hold there; it is a check of the
# release binary, which the first stage of tools/ddmr-test runs.
if(DDMR_SANITIZE)
  set_tests_properties(install-run PROPERTIES DISABLED TRUE)
endif()
# install-run and unit-verify install the build tree; the .deb is built from it: the build must
# be whole (ctest runs after `cmake --build`), and the three must not install at once.
set_tests_properties(install-run deb-run unit-verify PROPERTIES RESOURCE_LOCK ddmr_install_tree)

# A plain configure without GoogleTest or Google Benchmark still builds ddmr: a second build
# folder with both OFF (what AUTO picks where they are missing) builds the ddmr target only,
# through ccache when the first build used it. The folder is the build folder's sibling
# (build-without-gtest): at the same depth, its relative paths are the build's; with
# CCACHE_NOHASHDIR (the script) its objects hit the cache from the second run on. The first run
# compiles everything once (16 min on 2 busy cores).
add_test(NAME configure-without-gtest
         COMMAND ${_inst}/configure-without-gtest ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}-without-gtest
                 "${CMAKE_CXX_COMPILER_LAUNCHER}")
set_tests_properties(configure-without-gtest PROPERTIES LABELS "install;slow" TIMEOUT 1800)
