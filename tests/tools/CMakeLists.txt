add_executable(tools_tests config_test.cpp config_keys_test.cpp reference_config_test.cpp cli_test.cpp cli_parse_test.cpp csv_test.cpp live_script_test.cpp paths_test.cpp)
target_link_libraries(tools_tests PRIVATE ddmr_cli ddmr_host ddmr_can_config GTest::gtest_main)
target_include_directories(tools_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)  # run_shell.hpp
target_compile_definitions(tools_tests PRIVATE DDMR_HAVE_DDS=$<BOOL:${DDMR_HAVE_DDS}>
  DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DDMR_EXE="$<TARGET_FILE:ddmr>")
add_dependencies(tools_tests ddmr)
gtest_discover_tests(tools_tests)

# The study's claims: 16 full 40 s runs per test process. Label 'slow': the sanitizer stage of
# tools/ddmr-test leaves them out (Debug + ASan makes each process take minutes); the normal
# build runs them.
# UMBmark (host/calibrate.hpp): the formulas, the procedure on the simulated robot (4 squares, a
# few seconds), `ddmr calibrate`'s bad input.
add_executable(calibrate_tests calibrate_test.cpp)
target_link_libraries(calibrate_tests PRIVATE ddmr_host GTest::gtest_main)
target_include_directories(calibrate_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(calibrate_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DDMR_EXE="$<TARGET_FILE:ddmr>")
add_dependencies(calibrate_tests ddmr)
gtest_discover_tests(calibrate_tests)

add_executable(compare_tests compare_test.cpp)
target_link_libraries(compare_tests PRIVATE ddmr_study GTest::gtest_main)
target_compile_definitions(compare_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(compare_tests PROPERTIES LABELS slow)

# `ddmr check`'s command line and its bad-input exits (the preflight itself: tests/hil/check-run).
add_executable(check_cli_test check_cli_test.cpp)
target_link_libraries(check_cli_test PRIVATE ddmr_cli ddmr_host GTest::gtest_main)
target_include_directories(check_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(check_cli_test PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DDMR_EXE="$<TARGET_FILE:ddmr>")
add_dependencies(check_cli_test ddmr)
gtest_discover_tests(check_cli_test)

# docs/config.md is the key table's generated document: it must equal `ddmr config --list
# --markdown` (regenerate: build/tools/ddmr config --list --markdown > docs/config.md).
add_test(NAME config_doc COMMAND sh -c "\"$1\" config --list --markdown | diff -u \"$2\" -" config_doc
         $<TARGET_FILE:ddmr> ${PROJECT_SOURCE_DIR}/docs/config.md)
