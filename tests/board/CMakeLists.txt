# The core on a microcontroller (boards/mps2-an500/, docs/benchmarks.md "The core on a Cortex-M7").

# The scenario header as the board build makes it (this build's ddmr, config/paper.yaml), and the
# test that a run from its values alone is the host run bit for bit.
set(board_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${board_gen})
add_custom_command(OUTPUT ${board_gen}/ddmr_scenario.hpp
  COMMAND ddmr config --emit-header ${board_gen}/ddmr_scenario.hpp --config ${PROJECT_SOURCE_DIR}/config/paper.yaml
  DEPENDS ddmr ${PROJECT_SOURCE_DIR}/config/paper.yaml
  VERBATIM)
add_executable(board_header_tests board_header_test.cpp ${board_gen}/ddmr_scenario.hpp)
target_include_directories(board_header_tests PRIVATE ${board_gen})
target_link_libraries(board_header_tests PRIVATE ddmr_host GTest::gtest_main)
target_compile_definitions(board_header_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(board_header_tests)

# The image in QEMU against the host. Registered when DDMR_M7_ELF names the board image
# (tools/ddmr-test builds it into build-m7/ and sets it); needs qemu-system-arm.
set(DDMR_M7_ELF "" CACHE FILEPATH "the mps2-an500 image (boards/mps2-an500) the test m7_vs_host runs in QEMU")
if(DDMR_M7_ELF)
  find_program(DDMR_QEMU_ARM qemu-system-arm REQUIRED)
  add_executable(m7_compare m7_compare.cpp)
  target_link_libraries(m7_compare PRIVATE ddmr_host)
  add_test(NAME m7_vs_host
           COMMAND m7_compare --qemu ${DDMR_QEMU_ARM} --elf ${DDMR_M7_ELF} --config ${PROJECT_SOURCE_DIR}/config/paper.yaml)
  set_tests_properties(m7_vs_host PROPERTIES LABELS m7 TIMEOUT 900)
endif()
