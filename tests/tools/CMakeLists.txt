add_executable(tools_tests config_test.cpp cli_test.cpp csv_test.cpp compare_test.cpp)
target_link_libraries(tools_tests PRIVATE ddmr_app GTest::gtest_main)
target_compile_definitions(tools_tests PRIVATE
  DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DDMR_EXE="$<TARGET_FILE:ddmr>")
add_dependencies(tools_tests ddmr)
gtest_discover_tests(tools_tests)
