// ddmr/cia402/descriptor.hpp — CANopen CiA 402 as an entry of the protocol table
// (ddmr/drivers/protocol.hpp). Its settings are the driver's own Cia402Config, parsed from
// `can.cia402` by cia402::parse_cia402_config (docs/cia402.md); wiring, mechanics and timeouts
// live there, so the odrive keys of `can:` (wheels, odrive, start_timeout_s,
// feedback_timeout_s) are errors with this protocol. Start-up only: allocates, throws.
#pragma once

#include "ddmr/cia402/config.hpp"
#include "ddmr/drivers/protocol.hpp"

namespace ddmr::cia402 {

// A CanBackendConfig for protocol cia402 with this configuration (tests, tools).
drivers::CanBackendConfig cia402_can_config(const Cia402Config& c = {});

// The table entry.
extern const drivers::ProtocolDescriptor kProtocol;

}  // namespace ddmr::cia402
