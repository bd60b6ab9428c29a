// ddmr/sim/can_emulators.hpp — the simulated CAN drives of each protocol, made from the same
// `can:` configuration the firmware uses (node ids, directions, gear ratios, rates, object
// addressing), so the firmware and the simulated drives agree by construction.
//
// Start-up only (allocates, throws std::invalid_argument with a clear message).
#pragma once

#include <memory>

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/sim/drive_emulator.hpp"

namespace ddmr::sim {

// Two ODrive axes (CAN Simple): axis states, heartbeat and encoder estimates at the configured
// rates, torque only in closed-loop control with torque control mode.
std::unique_ptr<DriveEmulator> make_odrive_emulator(const drivers::CanBackendConfig& cfg);
// CANopen CiA 402 drives (one node per wheel or one dual-channel node): NMT, SDO server, PDO
// mapping, heartbeat, CiA 402 state machine, SYNC-driven (CST) or event-driven (profile torque) TPDOs.
std::unique_ptr<DriveEmulator> make_cia402_emulator(const drivers::CanBackendConfig& cfg);

// Dispatch on cfg.protocol.
std::unique_ptr<DriveEmulator> make_drive_emulator(const drivers::CanBackendConfig& cfg);

}  // namespace ddmr::sim
