// ddmr/cia402/config.hpp — what the CiA 402 wheel-drive driver needs to know, as plain data.
//
// Filled once at start-up (by cia402::parse_cia402_config from the `can.cia402:` YAML section,
// or by hand in tests) and handed to Cia402WheelDrives by value; the driver never reads YAML.
// Every default below is the CiA 301/402 standard behaviour (docs/can-protocols.md §2); anything a
// vendor does differently (ZLAC8015D: sub-index addressing, mA torque, 0.1 rpm velocity, no
// CST) is a field here, never an #ifdef.
//
// Two wiring shapes are supported:
//   - one node per wheel: wheel[0].node_id != wheel[1].node_id (channel normally 0);
//   - one dual-channel node driving both wheels: same node_id, channels 0 and 1.
// Per-channel object addressing (`addressing`):
//   - offset_0x800: channel k's object lives at base + k·0x800, sub-index 0
//     (CiA 402 multi-axis profile: 0x6040, 0x6840, ...);
//   - subindex: channel k's object lives at base, sub-index k+1 (ZLAC8015D: :01, :02).
// An object flagged in `shared_objects` exists once per node (base index, sub-index 0) in
// either style; e.g. a drive with one controlword/statusword for both motors.
//
// Units: every field carries its unit in its name; SI at the HAL boundary, the drive's units
// only here and in the driver's conversion.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ddmr::cia402 {

// Number of wheels (= channels) the driver handles, and the most nodes it talks to.
inline constexpr int kChannels = 2;
inline constexpr int kMaxNodes = 2;

// 0x6060 modes of operation values used by this driver.
enum class OperationMode : std::int8_t {
    profile_torque = 4,       // event-driven PDOs, no SYNC (ZLAC8015D)
    cyclic_sync_torque = 10,  // CST: SYNC produced by the driver every cycle, SYNC-driven PDOs
};

enum class Addressing : std::uint8_t {
    offset_0x800,  // channel k: index + k·0x800, sub 0
    subindex,      // channel k: index, sub k+1
};

// Objects that may be per node instead of per channel (bit flags for `shared_objects`).
enum SharedObject : std::uint16_t {
    kSharedControlword = 1u << 0,      // 0x6040
    kSharedStatusword = 1u << 1,       // 0x6041
    kSharedModeOfOperation = 1u << 2,  // 0x6060
    kSharedRatedTorque = 1u << 3,      // 0x6076
    kSharedAll = 0x000F,
};

enum class TorqueUnit : std::uint8_t {
    per_mille_rated,  // 0x6071 / 0x6077 in ‰ of rated torque (CiA 402 standard)
    current,          // drive current: target in target_current_a_per_unit, actual in actual_current_a_per_unit
};

enum class VelocityUnit : std::uint8_t {
    counts_per_s,  // encoder counts per second (CiA 402 default for 0x606C with no factor group)
    rpm_0_1,       // 0.1 rpm of the motor (ZLAC8015D)
    custom,        // velocity_rev_s_per_unit motor revolutions per second per unit
};

enum class StartupNmt : std::uint8_t {
    reset_communication,  // NMT 0x82, then wait for each node's boot-up message (0x700+n [00])
    pre_operational,      // NMT 0x80, then prove the node is there with SDO upload 0x1000:00
};

enum class StopCommand : std::uint8_t {
    quick_stop,         // controlword 0x0002
    disable_operation,  // controlword 0x0007
    disable_voltage,    // controlword 0x0000
};

enum class StopNmt : std::uint8_t {
    pre_operational,  // NMT 0x80 (SDO still possible afterwards)
    stopped,          // NMT 0x02
    none,             // leave the node operational
};

// What the drive does when it loses the host's heartbeat: the CiA 402 abort connection option
// code 0x6007 (INTEGER16) written at start-up. `keep` writes nothing (a drive without 0x6007,
// or one configured by its vendor tool); 0 (no action) is not offered: it would let a drive
// keep its last torque after the host died.
enum class AbortConnection : std::int8_t {
    keep = -1,            // 0x6007 not written
    fault = 1,            // fault signal: the drive goes to Fault (fault reaction)
    disable_voltage = 2,  // disable voltage command: Switch On Disabled, motor free
    quick_stop = 3,       // quick stop command: Quick Stop Active (braked to standstill)
};

struct WheelChannel {
    std::uint8_t node_id = 1;  // CANopen node 1..127
    std::uint8_t channel = 0;  // axis on that node: 0 or 1
    int direction = +1;        // +1: positive motor motion drives this wheel forward; -1: mirrored
};

struct Cia402Config {
    // --- wiring (index 0 = right wheel, 1 = left wheel) ---
    WheelChannel wheel[kChannels] = {{1, 0, +1}, {2, 0, +1}};
    Addressing addressing = Addressing::offset_0x800;
    std::uint16_t shared_objects = 0;  // SharedObject flags

    // --- mode ---
    OperationMode mode = OperationMode::cyclic_sync_torque;

    // --- mechanics and units ---
    double encoder_counts_per_rev = 4096.0;  // [counts / motor revolution] of 0x6064
    double gear_ratio = 1.0;                 // [motor revolutions / wheel revolution]
    VelocityUnit velocity_unit = VelocityUnit::counts_per_s;
    double velocity_rev_s_per_unit = 1.0;  // [motor rev/s per unit] when velocity_unit == custom
    TorqueUnit torque_unit = TorqueUnit::per_mille_rated;
    double rated_torque_nm = 0.0;              // [Nm] motor rated torque; 0 = read 0x6076 (mNm) over SDO
    double torque_constant_nm_per_a = 0.0;     // [Nm/A] motor torque constant (torque_unit == current)
    double target_current_a_per_unit = 0.001;  // [A per unit] of 0x6071 in current mode (mA: 0.001)
    double actual_current_a_per_unit = 0.001;  // [A per unit] of 0x6077 in current mode (ZLAC: 0.1)
    double max_torque_nm = 1.0;                // [Nm] at the wheel: commands are clamped to ±this
    bool torque_feedback = true;               // map 0x6077 torque actual into a TPDO

    // --- timing and supervision ---
    std::uint16_t heartbeat_producer_ms = 100;  // [ms] written to 0x1017; 0 = heartbeat off
    std::uint32_t heartbeat_timeout_ms = 300;   // [ms] no heartbeat for this long → fault (0 = off)
    // The host as heartbeat producer (0x700 + host_node_id, state operational 0x05), sent at start-up
    // and from write() every host_heartbeat_ms; each drive consumes it (0x1016:01 =
    // host_node_id << 16 | drive_heartbeat_consumer_ms) and on its loss does `abort_connection`
    // (0x6007). host_heartbeat_ms = 0: no host heartbeat, no consumer written (the drives then
    // keep their last torque when the host dies; docs/safety.md).
    std::uint8_t host_node_id = 127;                  // 1..127, no drive's node id
    std::uint16_t host_heartbeat_ms = 100;            // [ms] host heartbeat period; 0 = off
    std::uint16_t drive_heartbeat_consumer_ms = 300;  // [ms] the drives' consumer time, > host_heartbeat_ms
    AbortConnection abort_connection = AbortConnection::quick_stop;
    std::uint32_t feedback_timeout_ms =
        0;  // [ms] no TPDO for this long (from the first read() after start()) → fault (0 = off)
    std::uint32_t boot_timeout_ms = 2000;   // [ms] wait for boot-up (or presence) per start()
    std::uint32_t sdo_timeout_ms = 100;     // [ms] per SDO attempt
    std::uint8_t sdo_retries = 2;           // extra attempts after an SDO timeout (not after an abort)
    std::uint32_t state_timeout_ms = 500;   // [ms] per CiA 402 state transition (and per fault reset)
    std::uint32_t state_poll_ms = 2;        // [ms] between statusword reads while waiting for a state
    std::uint8_t fault_reset_attempts = 1;  // fault resets tried before start() gives up
    // Event-driven TPDOs (profile torque only): inhibit time 0x1800+i:03 [100 µs] and event timer
    // 0x1800+i:05 [ms]; 0 = do not write that object (drive default).
    std::uint16_t tpdo_inhibit_100us = 0;
    std::uint16_t tpdo_event_timer_ms = 0;

    StartupNmt startup_nmt = StartupNmt::reset_communication;
    StopCommand stop_command = StopCommand::quick_stop;
    StopNmt stop_nmt = StopNmt::pre_operational;
    std::uint32_t stop_settle_ms = 10;           // [ms] between the stop controlword and the NMT command
    std::uint32_t stop_timeout_ms = 500;         // [ms] stop(): retry refused frames and wait for the statusword
                                                 // (from can.stop_timeout_s)
    std::uint32_t max_consecutive_tx_drops = 5;  // cycles in a row with a frame refused by the bus → fault
                                                 // (from can.max_consecutive_tx_drops; 0 = never)
    bool disable_unused_tpdos = true;            // clear the TPDOs this driver does not use (bus load)
    // The wheels start() enables (bit 0 right, bit 1 left; 1..3): 3 for every run, not a YAML key
    // (from CanBackendConfig::enable_mask). `ddmr check --enable` enables one wheel at a time
    // where each wheel has its own controlword; the other is held in Switch On Disabled
    // (Cia402WheelDrives). Two wheels behind one shared controlword cannot be enabled apart:
    // validate refuses a mask other than 3 for them (wheels_enable_together).
    std::uint8_t enable_mask = 0x3;
};

// Both wheels are channels of one node whose controlword (or statusword) is shared
// (ZLAC8015D-style): the drive enables and disables them only together (and one statusword
// cannot tell an off wheel from an enabled one).
constexpr bool wheels_enable_together(const Cia402Config& c) noexcept {
    return c.wheel[0].node_id == c.wheel[1].node_id &&
           (c.shared_objects & (kSharedControlword | kSharedStatusword)) != 0;
}

// Cross-field validation (ranges, wiring consistency, units that need a constant). Returns true
// when the configuration is usable; otherwise writes a one-line reason into msg (NUL-terminated,
// truncated to cap). Pure, no allocation; used by the YAML parser and by start().
bool validate_cia402_config(const Cia402Config& cfg, char* msg, std::size_t cap) noexcept;

}  // namespace ddmr::cia402
