// ddmr/cia402/config_yaml.hpp — the `can.cia402:` YAML section → cia402::Cia402Config.
//
// Start-up only (allocates, throws settings::ConfigError). The protocol table entry (descriptor.cpp) hands
// this function the `cia402` sub-mapping of `can:`; every key is checked for type and range,
// cross-field rules are checked with cia402::validate_cia402_config, and finish() rejects any
// key that is not listed in docs/cia402.md. Messages name the file and the full key path, e.g.
//   config/cia402-vcan.yaml: can.cia402.mode = 'csp': must be one of cyclic_synchronous_torque, profile_torque
// Library: ddmr_cia402_config (defined in drivers/cia402/CMakeLists.txt).
#pragma once

#include "ddmr/cia402/config.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::cia402 {

// Reads every key of `m` (the can.cia402 mapping; an empty/absent mapping gives the defaults,
// which then still must pass validation) and calls m.finish().
Cia402Config parse_cia402_config(settings::YamlMap& m);

}  // namespace ddmr::cia402
