// ddmr/odrive/preflight.hpp — ODrive CAN Simple for `ddmr check` (ddmr/drivers/preflight.hpp).
//
// Pure: a received frame classified by its identifier (node_id << 5 | cmd) and, for the
// heartbeat (cmd 0x01: [0..3] axis error, [4] axis state), its payload (docs/can-protocols.md
// §1). The watchdog bit (WATCHDOG_TIMER_EXPIRED: 0.5 0x00000800, 0.6 0x01000000) is the drive's
// reaction to the host's silence (host_lost); any other error bit is a drive error.
#pragma once

#include "ddmr/drivers/preflight.hpp"
#include "ddmr/odrive/protocol.hpp"

namespace ddmr::odrive {

drivers::FrameClass classify_frame(const can::CanFrame& f, Firmware fw) noexcept;
// Any 11-bit data or remote frame: id >> 5; -1 for an extended id.
int frame_node(const can::CanFrame& f) noexcept;
// PreflightProtocol::wheel_powered: `wheel`'s axis heartbeat: 0 idle, 1 any other state; -1 other frames.
int wheel_powered(const drivers::CanBackendConfig& cfg, const can::CanFrame& f, int wheel) noexcept;

// The table's preflight entry (ProtocolDescriptor::preflight).
extern const drivers::PreflightProtocol kPreflight;

}  // namespace ddmr::odrive
