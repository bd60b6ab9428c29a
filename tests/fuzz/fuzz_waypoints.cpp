// libFuzzer: the waypoint CSV parser. Invariant: points or an InputError naming the row.
#include <cmath>
#include <cstdlib>
#include <string>

#include "ddmr/host/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const auto pts = ddmr::host::parse_waypoints_csv(text, "fuzz.csv");
        if (pts.size() < 2 || pts.size() > ddmr::fw::kMaxWaypoints) std::abort();
        for (const auto& p : pts)
            if (!std::isfinite(p.x()) || !std::isfinite(p.y())) std::abort();
    } catch (const ddmr::host::InputError&) {}
    return 0;
}
