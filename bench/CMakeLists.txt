# Benchmarks (docs/benchmarks.md): timing is measured here, never asserted in a functional test.
#   ddmr_bench         `ddmr bench jitter` and `ddmr bench can` (src/bench.cpp) and the DDS traffic
#                      peer of `--dds-traffic` (src/dds_bench_peer.cpp; a stub without DDS), linked
#                      into the ddmr executable
#   ddmr_bench_micro   the cycle's stages in ns per call, allocation counter asserting zero
#                      (also `ddmr bench micro`); Google Benchmark from Debian's libbenchmark-dev
if(DDMR_HAVE_DDS)
  add_library(ddmr_bench STATIC src/bench.cpp src/dds_bench_peer.cpp)
  target_link_libraries(ddmr_bench PUBLIC ddmr_host PRIVATE ddmr_dds ddmr_can_backend)
else()
  add_library(ddmr_bench STATIC src/bench.cpp src/dds_bench_peer_stub.cpp)
  target_link_libraries(ddmr_bench PUBLIC ddmr_host PRIVATE ddmr_can_backend)
endif()
target_include_directories(ddmr_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(DDMR_COUNT_ALLOCATIONS)  # the jitter run reports the cycle thread's allocations
  target_link_libraries(ddmr_bench PRIVATE ddmr_alloc_counter)
  target_compile_definitions(ddmr_bench PRIVATE DDMR_WITH_ALLOC_COUNTER)
endif()

if(NOT DDMR_BUILD_BENCH)
  return()
endif()
add_executable(ddmr_bench_micro micro_bench.cpp)
target_link_libraries(ddmr_bench_micro PRIVATE ddmr_host ddmr_odrive_protocol ddmr_cia402 ddmr_alloc_counter
                      benchmark::benchmark)

# `ddmr bench micro` runs this binary, found relative to ddmr (build/tools/ddmr ->
# build/bench/ddmr_bench_micro): no path of the build tree is compiled in. It is not installed.
file(RELATIVE_PATH _bench_rel ${CMAKE_BINARY_DIR}/tools ${CMAKE_CURRENT_BINARY_DIR}/ddmr_bench_micro)
target_compile_definitions(ddmr_bench PRIVATE DDMR_BENCH_MICRO_EXE="${_bench_rel}")
set(DDMR_BENCH_MICRO_TARGET ddmr_bench_micro PARENT_SCOPE)  # tools/: ddmr depends on it

# Benchmarks are not timed tests: these entries only prove that each one builds and runs (one
# short run each); no figure is ever checked. RUN_SERIAL: nothing else loads the cores meanwhile.
if(DDMR_BUILD_TESTS)
  add_test(NAME bench-micro-runs
           COMMAND ddmr_bench_micro --benchmark_min_time=0.01)
  add_test(NAME bench-jitter-runs
           COMMAND ddmr bench jitter --seconds 1 --out ${CMAKE_BINARY_DIR}/bench-smoke)
  set_tests_properties(bench-micro-runs bench-jitter-runs PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 120)
  if(DDMR_HAVE_DDS)  # the DDS case: its peer process, the two loops, the command-to-torque matching (DDS domain 212)
    add_test(NAME bench-jitter-dds-runs
             COMMAND ddmr bench jitter --dds-traffic --rate 1000 --seconds 1 --slices 1 --dds-domain 212
                     --out ${CMAKE_BINARY_DIR}/bench-smoke-dds)
    set_tests_properties(bench-jitter-dds-runs PROPERTIES LABELS "bench;dds" RUN_SERIAL TRUE TIMEOUT 120)
  endif()
endif()
