# CiA 402 driver tests: codecs byte for byte, SDO client, layouts and bus load, the driver
# against scripted slaves on a FakeBus, the YAML section, and the zero-allocation cycle.
add_executable(cia402_tests
  protocol_test.cpp
  sdo_client_test.cpp
  layout_bus_load_test.cpp
  driver_test.cpp
  config_yaml_test.cpp)
target_link_libraries(cia402_tests PRIVATE ddmr_cia402 ddmr_cia402_config GTest::gtest_main)
target_compile_definitions(cia402_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(cia402_tests)

# Separate binary: the allocation counter interposes malloc for the whole process.
add_executable(cia402_alloc_tests zero_alloc_test.cpp)
target_link_libraries(cia402_alloc_tests PRIVATE ddmr_cia402 ddmr_alloc_counter GTest::gtest_main)
gtest_discover_tests(cia402_alloc_tests)
