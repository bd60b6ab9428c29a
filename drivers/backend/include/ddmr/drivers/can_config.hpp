// ddmr/drivers/can_config.hpp — the `can:` YAML section → drivers::CanBackendConfig.
//
// Start-up only (allocates, throws settings::ConfigError naming the file and the full key path).
// Every key is checked for type and range; unknown keys are rejected (YamlMap::finish() on the
// section and on every sub-mapping). The common keys (see docs/can.md for the full table):
//
//   can:
//     interface: vcan0            # required, 1..15 characters
//     protocol: odrive            # required: a name of the protocol table (odrive | cia402)
//     bitrate_bit_s: 1000000      # [bit/s] 10000..1000000
//     virtual: true               # vcan/vxcan: no link configuration (default false)
//     restart_ms: 100             # [ms] 0..60000, automatic restart after bus-off
//     max_bus_load: 0.7           # share of the bitrate the cyclic traffic may use, (0, 1]
//     ...                         # the protocol's own keys, parsed by its ProtocolDescriptor::parse
//                                 # (ddmr/odrive/descriptor.hpp, ddmr/cia402/descriptor.hpp)
//
// An unknown protocol is an error listing the known ones; keys of another protocol are errors
// naming their owner (one place per fact: CiA 402 keeps wiring, mechanics and timeouts in its
// own section). Cross-field rules are the protocol's (validate_odrive_config /
// validate_cia402_config). The bus budget is NOT checked here (it needs the loop rate):
// make_can_wheel_drives / check_bus_budget do it.
#pragma once

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::settings {
class KeyTable;
}

namespace ddmr::drivers {

// Checks the keys against the key table (can_key_table(), or the one `can_section` already has).
CanBackendConfig parse_can_config(settings::YamlMap& can_section);

// The `can:` section's rows of the key table (settings/config_keys.hpp): the common keys and every
// registered protocol's (ProtocolDescriptor::config_keys).
settings::KeyTable can_key_table();

}  // namespace ddmr::drivers
