// Worst-case cyclic bus load of a CiA 402 configuration; see driver.hpp.
#include <algorithm>

#include "ddmr/cia402/driver.hpp"

namespace ddmr::cia402 {

double cia402_bus_load_bits_per_s(const Cia402Config& cfg, double loop_rate_hz) noexcept {
    Layout layout;
    if (!build_layout(cfg, layout) || !(loop_rate_hz > 0.0)) return 0.0;
    const bool cst = cfg.mode == OperationMode::cyclic_sync_torque;
    // Rate of each TPDO [1/s].
    double tpdo_rate_hz = loop_rate_hz;
    if (!cst) {
        if (cfg.tpdo_inhibit_100us > 0) {
            tpdo_rate_hz = 1e4 / cfg.tpdo_inhibit_100us;
        } else if (cfg.tpdo_event_timer_ms > 0) {
            tpdo_rate_hz = std::max(loop_rate_hz, 1e3 / cfg.tpdo_event_timer_ms);
        }
    }
    double bits_per_s = 0.0;
    for (int n = 0; n < layout.node_count; ++n) {
        const NodeLayout& nl = layout.node[n];
        for (int i = 0; i < nl.rpdo_count; ++i)
            bits_per_s += can::worst_case_frame_bits(nl.rpdo[i].dlc()) * loop_rate_hz;
        for (int i = 0; i < nl.tpdo_count; ++i)
            bits_per_s += can::worst_case_frame_bits(nl.tpdo[i].dlc()) * tpdo_rate_hz;
        if (cfg.heartbeat_producer_ms > 0)
            bits_per_s += can::worst_case_frame_bits(1) * (1e3 / cfg.heartbeat_producer_ms);
    }
    if (cfg.host_heartbeat_ms > 0) bits_per_s += can::worst_case_frame_bits(1) * (1e3 / cfg.host_heartbeat_ms);
    if (cst) bits_per_s += can::worst_case_frame_bits(0) * loop_rate_hz;
    return bits_per_s;
}

}  // namespace ddmr::cia402
