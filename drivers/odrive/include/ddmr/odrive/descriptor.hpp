// ddmr/odrive/descriptor.hpp — ODrive CAN Simple as an entry of the protocol table
// (ddmr/drivers/protocol.hpp): its `can:` keys, their settings type, and the descriptor.
//
//   can:
//     protocol: odrive
//     start_timeout_s: 2.0        # (0, 60]
//     feedback_timeout_s: 0.02    # (0, 10], longer than one encoder period
//     wheels:                     # required
//       right: {node_id: 0, direction: 1, gear_ratio: 1.0, torque_constant_nm_per_a: 0.0,
//               motor_torque_limit_nm: 0.0}   # the axis' own limit (0 = not stated)
//       left:  {node_id: 1, direction: -1, gear_ratio: 1.0}
//     odrive: {firmware: "0.5", heartbeat_rate_hz: 10, encoder_rate_hz: 1000, torques_rate_hz: 0,
//              iq_rate_hz: 0, heartbeat_timeout_s: 0.35, max_rx_frames_per_read: 256,
//              clear_errors_on_start: true, estop_on_fault: true,
//              watchdog_enabled: false, watchdog_timeout_s: 0.1}
// (docs/can.md has the table.) Start-up only: allocates, throws.
#pragma once

#include "ddmr/drivers/protocol.hpp"
#include "ddmr/odrive/config.hpp"

namespace ddmr::odrive {

// Per wheel (index 0 = right, 1 = left), as in `can.wheels`.
struct OdriveCanWheel {
    int node_id = 0;                        // 0..63
    int direction = +1;                     // +1 / -1 (mirror-mounted motor)
    double gear_ratio = 1.0;                // [motor turns / wheel turn]
    double torque_constant_nm_per_a = 0.0;  // [Nm/A] motor (0 = unknown)
    // [Nm] at the motor: the most the axis applies as configured on it (the smaller of
    // motor.config.torque_lim and current_lim × torque constant; the driver does not read it);
    // × gear_ratio it bounds limits.torque_nm (0 = not stated: not compared).
    double motor_torque_limit_nm = 0.0;
};

// `can.odrive`. Rates are what the drives are configured to send.
struct OdriveCanSection {
    Firmware firmware = Firmware::v0_5;
    double heartbeat_rate_hz = 10.0;
    double encoder_rate_hz = 1000.0;
    double torques_rate_hz = 0.0;
    double iq_rate_hz = 0.0;
    double heartbeat_timeout_s = 0.35;
    int max_rx_frames_per_read = 256;
    bool clear_errors_on_start = true;
    bool estop_on_fault = true;
    // The drives' own watchdog as configured on them (axis.config.enable_watchdog /
    // watchdog_timeout [s]; CAN Simple cannot write it): the driver feeds it with a
    // Set_Input_Torque per axis every cycle, the simulated drives enforce it.
    bool watchdog_enabled = false;
    double watchdog_timeout_s = 0.1;  // (0, 60]
};

// The protocol's settings (CanBackendConfig::settings), in the YAML's units.
struct OdriveCanSettings {
    OdriveCanWheel wheel[2] = {{0, +1, 1.0, 0.0, 0.0}, {1, -1, 1.0, 0.0, 0.0}};
    double start_timeout_s = 2.0;      // [s] closed loop + first feedback
    double feedback_timeout_s = 0.02;  // [s] encoder estimates stop → fault
    OdriveCanSection odrive{};
};

// The OdriveConfig the driver gets (pure; validated: CanBackendError naming the interface).
OdriveConfig to_odrive_config(const drivers::CanBackendConfig& cfg);

// A CanBackendConfig for protocol odrive with these settings (tests, tools).
drivers::CanBackendConfig odrive_can_config(const OdriveCanSettings& s = {});

// The table entry.
extern const drivers::ProtocolDescriptor kProtocol;

}  // namespace ddmr::odrive
