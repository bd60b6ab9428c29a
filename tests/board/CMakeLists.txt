# The core on the emulated Cortex-M7 against the host (boards/mps2-an500/, docs/benchmarks.md).
# Registered when DDMR_M7_ELF names the board image (tools/ddmr-test builds it into build-m7/ and
# sets it); needs qemu-system-arm.
set(DDMR_M7_ELF "" CACHE FILEPATH "the mps2-an500 image (boards/mps2-an500) the test m7_vs_host runs in QEMU")
if(DDMR_M7_ELF)
  find_program(DDMR_QEMU_ARM qemu-system-arm REQUIRED)
  add_executable(m7_compare m7_compare.cpp)
  target_link_libraries(m7_compare PRIVATE ddmr_app)
  add_test(NAME m7_vs_host
           COMMAND m7_compare --qemu ${DDMR_QEMU_ARM} --elf ${DDMR_M7_ELF} --config ${PROJECT_SOURCE_DIR}/config/paper.yaml)
  set_tests_properties(m7_vs_host PROPERTIES LABELS m7 TIMEOUT 900)
endif()
