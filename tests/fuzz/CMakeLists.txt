# libFuzzer targets (clang only): configure a separate build with
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DDDMR_FUZZ=ON
# and run tools/fuzz-run (the README's test command does). Seed corpora: tests/fuzz/corpus/<target>/.
foreach(t odrive cia402 config waypoints)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
target_link_libraries(fuzz_odrive PRIVATE ddmr_sim_can ddmr_odrive ddmr_odrive_descriptor)
target_link_libraries(fuzz_cia402 PRIVATE ddmr_sim_can ddmr_cia402 ddmr_cia402_descriptor)
target_link_libraries(fuzz_config PRIVATE ddmr_host ddmr_can_config)
target_link_libraries(fuzz_waypoints PRIVATE ddmr_host)
