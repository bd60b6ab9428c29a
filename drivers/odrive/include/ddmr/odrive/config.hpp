// ddmr/odrive/config.hpp — what OdriveWheelDrives needs to know, as plain data, and the bus
// load it causes.
//
// Filled once at start-up (by the CAN backend from the `can:` YAML section, or by hand in
// tests). Index 0 = right wheel, 1 = left wheel (hal::kRight, hal::kLeft).
//
// The cyclic rates are what the DRIVES are configured to send (ODrive 0.5:
// axis.config.can_heartbeat_rate_ms / can.encoder_rate_ms, defaults 100 ms / 10 ms; 0.6:
// *_msg_rate_ms). The driver cannot set them over CAN Simple; it needs them for the bus-load
// budget and to judge whether a timeout is plausible.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ddmr/odrive/protocol.hpp"

namespace ddmr::odrive {

struct OdriveAxisConfig {
    std::uint8_t node_id = 0;               // CAN Simple node id 0..63
    int direction = +1;                     // +1: positive motor turns drive this wheel forward; -1: mirrored
    double gear_ratio = 1.0;                // [motor turns / wheel turn], > 0
    double torque_constant_nm_per_a = 0.0;  // [Nm/A] motor; > 0: torque feedback from Get_Iq when no Get_Torques
};

struct OdriveConfig {
    OdriveAxisConfig axis[2] = {{0, +1, 1.0, 0.0}, {1, -1, 1.0, 0.0}};
    Firmware firmware = Firmware::v0_5;

    // Drive → host cyclic messages [Hz] (0 = not sent).
    double heartbeat_rate_hz = 10.0;  // > 0 (the heartbeat is supervised)
    double encoder_rate_hz = 1000.0;  // > 0 (the encoder estimates are the feedback)
    double torques_rate_hz = 0.0;     // Get_Torques (0.6)
    double iq_rate_hz = 0.0;          // Get_Iq

    // Start-up and supervision [ns].
    std::int64_t start_timeout_ns = 2'000'000'000;    // wait for closed loop + first encoder estimate, per start()
    std::int64_t start_poll_ns = 1'000'000;           // between bus polls while waiting
    std::int64_t heartbeat_timeout_ns = 350'000'000;  // no heartbeat for this long while running → fault
    std::int64_t feedback_timeout_ns = 20'000'000;    // no encoder estimate for this long while running → fault
    std::int64_t stop_timeout_ns = 500'000'000;       // stop(): retry refused frames and wait for idle, at most

    int max_rx_frames_per_read = 256;  // frames drained per read() at most (bounded work: 8 recvmmsg)
    // Cycles in a row with a Set_Input_Torque refused by the bus before Fault::tx_lost latches
    // (can.max_consecutive_tx_drops; 0 = never).
    std::uint32_t max_consecutive_tx_drops = 5;
    bool clear_errors_on_start = true;  // send Clear_Errors before requesting closed loop
    bool estop_on_fault = true;         // send Estop (0x02) to every axis when a fault latches
    // The wheels start() brings to closed-loop torque control (bit 0 right, bit 1 left; 1..3).
    // 3 (both) for every run; `ddmr check --enable` enables one wheel at a time (docs/safety.md
    // "Preflight: ddmr check"): the other axis is sent idle, confirmed idle by its heartbeat, then
    // sent nothing at all, and supervised as off (OdriveWheelDrives).
    std::uint8_t enable_mask = 0x3;
};

// Cross-field validation (enable_mask 1..3, node ids 0..63 and distinct, direction ±1, gear ratio > 0, rates
// finite and ≥ 0 with heartbeat and encoder > 0, timeouts (stop included) > 0, heartbeat timeout longer than one
// heartbeat period, feedback timeout longer than one encoder period, 1 ≤ max_rx ≤ 1024).
// True when usable; otherwise a one-line reason in msg (NUL-terminated, truncated to cap).
// Pure, no allocation.
bool validate_odrive_config(const OdriveConfig& cfg, char* msg, std::size_t cap) noexcept;

// Bits per second on the bus, worst case (bit stuffing, interframe space: can::worst_case_frame_bits),
// split by direction. Host → drive: one Set_Input_Torque (DLC 4) per axis per cycle. Drive → host:
// encoder estimates, heartbeat, torques, Iq (DLC 8 each) per axis at their configured rates.
// Start-up and stop frames are not cyclic and not counted.
struct BusLoad {
    double tx_bits_per_s = 0.0;  // host → drives
    double rx_bits_per_s = 0.0;  // drives → host
    constexpr double total_bits_per_s() const noexcept { return tx_bits_per_s + rx_bits_per_s; }
    // Share of a bus of `bitrate_bit_s` (0.46 = 46 %).
    constexpr double share(double bitrate_bit_s) const noexcept { return total_bits_per_s() / bitrate_bit_s; }
};
BusLoad odrive_bus_load(const OdriveConfig& cfg, double loop_rate_hz) noexcept;
inline double odrive_bus_load_bits_per_s(const OdriveConfig& cfg, double loop_rate_hz) noexcept {
    return odrive_bus_load(cfg, loop_rate_hz).total_bits_per_s();
}

// The identifiers the driver receives (for the socket's kernel filters): per axis heartbeat,
// Get_Error, encoder estimates, Get_Iq, bus voltage/current, Get_Torques.
inline constexpr std::size_t kRxIdsPerAxis = 6;
struct RxIds {
    std::uint32_t id[2 * kRxIdsPerAxis];
    static constexpr std::size_t size() noexcept { return 2 * kRxIdsPerAxis; }
};
RxIds odrive_rx_ids(const OdriveConfig& cfg) noexcept;

}  // namespace ddmr::odrive
