// ddmr/cia402/preflight.hpp — CANopen CiA 402 for `ddmr check` (ddmr/drivers/preflight.hpp).
//
// Pure: a received frame classified by its COB-ID (docs/can-protocols.md §2): 0x700+n DLC 1
// heartbeat (state byte; 0x00 = boot-up), 0x080+n DLC 8 EMCY (error code 0x8130 "life guard
// error or heartbeat error" = the drive lost the host's heartbeat: host_lost; 0x0000 = error
// reset; anything else a drive error), TPDO1..4 0x180/0x280/0x380/0x480+n (feedback when
// is_feedback_frame), SDO server → client 0x580+n (other). A heartbeat state other than
// operational counts as idle (no torque: CiA 402 PDOs need operational).
#pragma once

#include "ddmr/cia402/protocol.hpp"
#include "ddmr/drivers/preflight.hpp"

namespace ddmr::cia402 {

drivers::FrameClass classify_frame(const can::CanFrame& f) noexcept;
// The node of a frame of a node-addressed COB-ID (EMCY, PDOs, SDO, heartbeat; 0x081..0x7FF
// except 0x100 TIME), either direction; -1 for NMT 0x000, SYNC 0x080, TIME and extended ids.
int frame_node(const can::CanFrame& f) noexcept;
// PreflightProtocol::wheel_powered: a TPDO of `wheel`'s node carrying its statusword (the
// configuration's layout): 1 in Operation Enabled / Quick Stop Active / Fault Reaction Active,
// else 0; -1 any other frame.
int wheel_powered(const drivers::CanBackendConfig& cfg, const can::CanFrame& f, int wheel) noexcept;

extern const drivers::PreflightProtocol kPreflight;

}  // namespace ddmr::cia402
