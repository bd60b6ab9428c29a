// ddmr/tools/keys_cli.hpp — `ddmr keys`: a DDS Security keystore for the robot (docs/ros2.md
// "Security"): the identity and permissions CAs, the enclaves /ddmr/firmware, /ddmr/operator,
// /ddmr/planner, /ddmr/viewer, the signed governance and permissions, in SROS2's layout. The
// options are parsed by the command line (tools/cli.hpp); run_keys() lives in the executable
// (tools/src/keys_main.cpp), the keys themselves in ddmr/dds/security.hpp (libcrypto).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace ddmr::tools {

struct KeysOptions {
    std::string dir;                         // the keystore folder (must not exist)
    std::string config_file;                 // --config: its dds.* keys (domain, namespace, topic names)
    std::optional<std::uint32_t> domain_id;  // --domain
    std::optional<std::string> ns;           // --namespace
    double days = 365.0;                     // --days: validity of the certificates and permissions
};

int run_keys(const KeysOptions& o);

}  // namespace ddmr::tools
