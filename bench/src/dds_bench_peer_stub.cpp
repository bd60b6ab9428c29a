// `ddmr bench dds-peer` in a build without Cyclone DDS: never started (bench jitter refuses
// --dds-traffic there), it only says why.
#include <cstdio>

#include "ddmr/bench/bench.hpp"

namespace ddmr::bench {

int run_dds_bench_peer(const BenchDdsPeerOptions&) {
    std::fprintf(stderr, "ddmr bench dds-peer: this ddmr was built without the DDS interface\n");
    return 1;
}
}  // namespace ddmr::bench
