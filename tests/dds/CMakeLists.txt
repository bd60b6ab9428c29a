# The DDS interface's tests (dds/, docs/ros2.md): loopback only, each test case on a DDS
# domain of its own (ctest runs them in parallel). Label 'dds'. Only when the interface is built.
if(NOT DDMR_HAVE_DDS)
  return()
endif()

add_executable(dds_tests roundtrip_test.cpp refusal_test.cpp)
target_link_libraries(dds_tests PRIVATE ddmr_dds GTest::gtest_main)
gtest_discover_tests(dds_tests PROPERTIES LABELS dds TIMEOUT 60)

# `ddmr teleop / send-path / echo` end to end, and the dds.* keys.
add_executable(dds_tools_tests tools_test.cpp)
target_link_libraries(dds_tools_tests PRIVATE ddmr_dds ddmr_host GTest::gtest_main)
target_include_directories(dds_tools_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_tools_tests PRIVATE DDMR_EXE="$<TARGET_FILE:ddmr>" DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_tools_tests ddmr)
gtest_discover_tests(dds_tools_tests PROPERTIES LABELS dds TIMEOUT 120)

# DDS Security's files: `ddmr keys`, the validation's every refusal (files made in the test).
add_executable(dds_security_tests security_test.cpp)
target_link_libraries(dds_security_tests PRIVATE ddmr_dds_security ddmr_host GTest::gtest_main)
target_include_directories(dds_security_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_security_tests PRIVATE DDMR_EXE="$<TARGET_FILE:ddmr>")
add_dependencies(dds_security_tests ddmr)
gtest_discover_tests(dds_security_tests PROPERTIES LABELS dds TIMEOUT 60)

# DDS Security end to end: `ddmr run` secured, intruders (no certificate, another CA, no cmd_vel
# permission) do not move it, the keystore's planner does (child processes, about 14 s).
add_executable(dds_secure_run_tests secure_run_test.cpp)
target_link_libraries(dds_secure_run_tests PRIVATE GTest::gtest_main)
target_include_directories(dds_secure_run_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_secure_run_tests PRIVATE DDMR_EXE="$<TARGET_FILE:ddmr>" DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_secure_run_tests ddmr)
gtest_discover_tests(dds_secure_run_tests PROPERTIES LABELS dds TIMEOUT 60 RUN_SERIAL TRUE)

# `ddmr run` with dds.enabled in-process: the simulated robot in real time driven over DDS (a few
# seconds each), the e-stop, no allocation on the cycle's thread (host/dds_producer.hpp).
add_executable(dds_live_run_tests live_run_test.cpp)
target_link_libraries(dds_live_run_tests PRIVATE ddmr_dds ddmr_host ddmr_alloc_counter GTest::gtest_main)
target_include_directories(dds_live_run_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_live_run_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(dds_live_run_tests PROPERTIES LABELS dds TIMEOUT 60 RUN_SERIAL TRUE)

# The diagnostics' figures (bus counters, the executive's overruns, the cycle thread's allocations)
# read by a Cyclone reader from a run on a backend of the test's own (4 s).
add_executable(dds_diagnostics_tests diagnostics_test.cpp)
target_link_libraries(dds_diagnostics_tests PRIVATE ddmr_dds ddmr_host ddmr_alloc_counter GTest::gtest_main)
target_include_directories(dds_diagnostics_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_diagnostics_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(dds_diagnostics_tests PROPERTIES LABELS dds TIMEOUT 60 RUN_SERIAL TRUE)

# A timed nav_msgs/Path over DDS tracked end to end by the simulated robot in real time (~12 s
# each): the true pose against the path, the end at rest; a second path replacing the first.
add_executable(dds_path_track_tests path_track_test.cpp)
target_link_libraries(dds_path_track_tests PRIVATE ddmr_dds ddmr_host GTest::gtest_main)
target_include_directories(dds_path_track_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_path_track_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(dds_path_track_tests PROPERTIES LABELS dds TIMEOUT 60 RUN_SERIAL TRUE)

# The capture (tcpdump on lo, this test's domain's ports) of a driven `ddmr run`: the command
# payloads in clear text without security. Root only (CAP_NET_RAW): else exit 77, shown skipped.
add_executable(dds_capture_test capture_test.cpp)
target_link_libraries(dds_capture_test PRIVATE GTest::gtest)
target_include_directories(dds_capture_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_capture_test PRIVATE DDMR_EXE="$<TARGET_FILE:ddmr>" DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_capture_test ddmr)
add_test(NAME dds_capture COMMAND dds_capture_test)
set_tests_properties(dds_capture PROPERTIES LABELS dds TIMEOUT 60 SKIP_RETURN_CODE 77)

# A refused-peer flood against a secured `ddmr run`: nothing reaches the cycle, the audit counts.
add_executable(dds_flood_test flood_test.cpp)
target_link_libraries(dds_flood_test PRIVATE GTest::gtest_main)
target_include_directories(dds_flood_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dds_flood_test PRIVATE DDMR_EXE="$<TARGET_FILE:ddmr>" DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_flood_test ddmr)
gtest_discover_tests(dds_flood_test PROPERTIES LABELS dds TIMEOUT 90 RUN_SERIAL TRUE)

# Interoperability with eProsima Fast DDS (Debian libfastrtps-dev, fastddsgen): its C++ types
# generated by fastddsgen from the same IDL files, into fastdds/ (the generated files include
# each other by name, so they find their own builtin_interfaces.h, never Cyclone's).
find_package(fastrtps QUIET CONFIG)
find_package(fastcdr QUIET CONFIG)
find_program(FASTDDSGEN fastddsgen)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND OR NOT FASTDDSGEN)
  message(WARNING "Fast DDS (libfastrtps-dev) or fastddsgen not found: the interoperability test is not built")
  return()
endif()
set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
set(_idl_names builtin_interfaces std_msgs geometry_msgs nav_msgs)
set(_gen_sources "")
set(_idl_files "")
foreach(n ${_idl_names})
  list(APPEND _gen_sources ${_gen_dir}/${n}.cxx ${_gen_dir}/${n}PubSubTypes.cxx)
  list(APPEND _idl_files ${DDMR_DDS_IDL_DIR}/${n}.idl)
endforeach()
add_custom_command(
  OUTPUT ${_gen_sources}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen_dir}
  COMMAND ${FASTDDSGEN} -replace -d ${_gen_dir} -I ${DDMR_DDS_IDL_DIR} ${_idl_files}
  DEPENDS ${_idl_files}
  COMMENT "fastddsgen: the Fast DDS types of dds/idl"
  VERBATIM)
set_source_files_properties(${_gen_sources} PROPERTIES COMPILE_OPTIONS "-w")  # generated code
add_executable(dds_fastdds_interop_test fastdds_peer_test.cpp ${_gen_sources})
target_include_directories(dds_fastdds_interop_test PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(dds_fastdds_interop_test PRIVATE ddmr_dds fastrtps fastcdr GTest::gtest_main)
# The peer also drives `ddmr run` (the executable, config/live-dds.yaml).
target_compile_definitions(dds_fastdds_interop_test PRIVATE DDMR_EXE="$<TARGET_FILE:ddmr>" DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_fastdds_interop_test ddmr)
# Under AddressSanitizer: Debian's libfastrtps 2.9.1 deletes its own RTPSReader through a base of
# another size (new-delete-type-mismatch inside the library, at ~DataReaderImpl). That check is off
# for this test alone; leaks and every other check stay on, and the Cyclone-side tests keep all.
gtest_discover_tests(dds_fastdds_interop_test PROPERTIES LABELS dds TIMEOUT 60
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:new_delete_type_mismatch=0")
