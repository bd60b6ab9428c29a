#include "ddmr/odrive/config.hpp"

#include <cmath>
#include <cstdio>
#include <initializer_list>

namespace ddmr::odrive {

namespace {
bool bad(char* msg, std::size_t cap, const char* text) noexcept {
    if (cap > 0) std::snprintf(msg, cap, "%s", text);
    return false;
}
}  // namespace

bool validate_odrive_config(const OdriveConfig& c, char* msg, std::size_t cap) noexcept {
    static const char* const wheel_name[2] = {"right", "left"};
    if (c.enable_mask < 1 || c.enable_mask > 3) {
        char b[96];
        std::snprintf(b, sizeof b, "odrive: enable mask %u must be 1 (right), 2 (left) or 3 (both)", c.enable_mask);
        return bad(msg, cap, b);
    }
    for (int i = 0; i < 2; ++i) {
        const OdriveAxisConfig& a = c.axis[i];
        char b[160];
        if (a.node_id > kMaxNodeId) {
            std::snprintf(b, sizeof b, "odrive: %s wheel node id %u out of range 0..63", wheel_name[i], a.node_id);
            return bad(msg, cap, b);
        }
        if (a.direction != 1 && a.direction != -1) {
            std::snprintf(b, sizeof b, "odrive: %s wheel direction %d must be +1 or -1", wheel_name[i], a.direction);
            return bad(msg, cap, b);
        }
        if (!std::isfinite(a.gear_ratio) || a.gear_ratio <= 0.0) {
            std::snprintf(b, sizeof b, "odrive: %s wheel gear ratio %g must be > 0", wheel_name[i], a.gear_ratio);
            return bad(msg, cap, b);
        }
        if (!std::isfinite(a.torque_constant_nm_per_a) || a.torque_constant_nm_per_a < 0.0) {
            std::snprintf(b, sizeof b, "odrive: %s wheel torque constant %g must be >= 0", wheel_name[i],
                          a.torque_constant_nm_per_a);
            return bad(msg, cap, b);
        }
    }
    if (c.axis[0].node_id == c.axis[1].node_id) return bad(msg, cap, "odrive: both wheels have the same node id");
    auto rate_ok = [](double r) { return std::isfinite(r) && r >= 0.0 && r <= 100000.0; };
    if (!rate_ok(c.heartbeat_rate_hz) || c.heartbeat_rate_hz <= 0.0)
        return bad(msg, cap, "odrive: heartbeat rate must be > 0 Hz (the heartbeat is supervised)");
    if (!rate_ok(c.encoder_rate_hz) || c.encoder_rate_hz <= 0.0)
        return bad(msg, cap, "odrive: encoder estimate rate must be > 0 Hz (it is the feedback)");
    if (!rate_ok(c.torques_rate_hz) || !rate_ok(c.iq_rate_hz))
        return bad(msg, cap, "odrive: torques / iq rates must be in [0, 100000] Hz");
    if (c.start_timeout_ns <= 0 || c.start_poll_ns <= 0 || c.heartbeat_timeout_ns <= 0 || c.feedback_timeout_ns <= 0 ||
        c.stop_timeout_ns <= 0)
        return bad(msg, cap, "odrive: timeouts and the start poll period must be > 0");
    if (static_cast<double>(c.stop_timeout_ns) <= 1e9 / c.heartbeat_rate_hz)
        return bad(msg, cap,
                   "odrive: stop timeout must be longer than one heartbeat period (a heartbeat confirms the stop)");
    if (static_cast<double>(c.heartbeat_timeout_ns) <= 1e9 / c.heartbeat_rate_hz)
        return bad(msg, cap, "odrive: heartbeat timeout must be longer than one heartbeat period");
    if (static_cast<double>(c.feedback_timeout_ns) <= 1e9 / c.encoder_rate_hz)
        return bad(msg, cap, "odrive: feedback timeout must be longer than one encoder estimate period");
    if (c.max_rx_frames_per_read < 1 || c.max_rx_frames_per_read > 1024)
        return bad(msg, cap, "odrive: max_rx_frames_per_read must be in [1, 1024]");
    if (cap > 0) msg[0] = '\0';
    return true;
}

BusLoad odrive_bus_load(const OdriveConfig& c, double loop_rate_hz) noexcept {
    constexpr double torque_bits = can::worst_case_frame_bits(kDlcSetInputTorque);
    constexpr double eight_bits = can::worst_case_frame_bits(8);
    BusLoad l;
    for (int i = 0; i < 2; ++i) {
        l.tx_bits_per_s += torque_bits * loop_rate_hz;
        l.rx_bits_per_s += eight_bits * (c.encoder_rate_hz + c.heartbeat_rate_hz + c.torques_rate_hz + c.iq_rate_hz);
    }
    return l;
}

RxIds odrive_rx_ids(const OdriveConfig& c) noexcept {
    RxIds r{};
    std::size_t k = 0;
    for (int i = 0; i < 2; ++i) {
        const std::uint8_t n = c.axis[i].node_id;
        for (Cmd cmd : {Cmd::heartbeat, Cmd::get_error, Cmd::get_encoder_estimates, Cmd::get_iq,
                        Cmd::get_bus_voltage_current, Cmd::get_torques})
            r.id[k++] = make_id(n, cmd);
    }
    return r;
}

}  // namespace ddmr::odrive
