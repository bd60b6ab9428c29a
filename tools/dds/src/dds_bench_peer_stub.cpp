// `ddmr bench dds-peer` in a build without Cyclone DDS: never started (bench jitter refuses
// --dds-traffic there), it only says why.
#include <cstdio>

#include "ddmr/tools/bench.hpp"

namespace ddmr::tools {
int run_dds_bench_peer(const BenchDdsPeerOptions&) {
    std::fprintf(stderr, "ddmr bench dds-peer: this ddmr was built without the DDS interface\n");
    return 1;
}
}  // namespace ddmr::tools
