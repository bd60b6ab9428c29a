// ddmr/tools/can_config.hpp — the `can:` YAML section → drivers::CanBackendConfig.
//
// Start-up only (allocates, throws tools::ConfigError naming the file and the full key path).
// Every key is checked for type and range; unknown keys are rejected (YamlMap::finish() on the
// section and on every sub-mapping). Keys (see docs/can.md for the full table):
//
//   can:
//     interface: vcan0            # required, 1..15 characters
//     protocol: odrive            # required: odrive | cia402
//     bitrate_bit_s: 1000000      # [bit/s] 10000..1000000
//     virtual: true               # vcan/vxcan: no link configuration (default false)
//     restart_ms: 100             # [ms] 0..60000, automatic restart after bus-off
//     max_bus_load: 0.7           # share of the bitrate the cyclic traffic may use, (0, 1]
//     # odrive only:
//     start_timeout_s: 2.0        # (0, 60]
//     feedback_timeout_s: 0.02    # (0, 10]
//     wheels:                     # required for odrive
//       right: {node_id: 0, direction: 1, gear_ratio: 1.0, torque_constant_nm_per_a: 0.0}
//       left:  {node_id: 1, direction: -1, gear_ratio: 1.0}
//     odrive: {firmware: "0.5", heartbeat_rate_hz: 100, encoder_rate_hz: 1000, ...}
//     # cia402 only:
//     cia402: {...}               # parsed by tools::parse_cia402_config (docs/cia402.md)
//
// Keys of the other protocol are errors (one place per fact: CiA 402 keeps wiring, mechanics and
// timeouts in its own section). Cross-field rules (distinct node ids, timeouts vs. rates) are
// checked here too, with odrive::validate_odrive_config / cia402::validate_cia402_config.
// The bus budget is NOT checked here (it needs the loop rate): make_can_wheel_drives does it.
#pragma once

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/tools/yaml_reader.hpp"

namespace ddmr::tools {

ddmr::drivers::CanBackendConfig parse_can_config(YamlMap& can_section);

}  // namespace ddmr::tools
