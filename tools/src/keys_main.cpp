// `ddmr keys` (ddmr/tools/keys_cli.hpp, docs/ros2.md "Security").
#include <cstdio>
#include <ctime>

#include "ddmr/dds/security.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/tools/keys_cli.hpp"

namespace ddmr::tools {

using namespace ddmr::settings;
using namespace ddmr::host;

int run_keys(const KeysOptions& o) {
    dds::Settings s;
    try {
        if (!o.config_file.empty()) s = load_app_config(o.config_file).dds;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "ddmr keys: %s\n", e.what());
        return 2;
    }
    if (o.domain_id) s.domain_id = *o.domain_id;
    if (o.ns) s.ns = *o.ns;
    const dds::KeystoreSpec spec = dds::default_keystore(o.dir, s, std::time(nullptr), o.days);
    try {
        dds::create_keystore(spec);
    } catch (const dds::KeysError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    std::printf("ddmr keys: keystore %s (domain %u%s%s), valid %.0f days:\n", o.dir.c_str(), spec.domain_id,
                s.ns.empty() ? "" : ", namespace ", s.ns.c_str(), o.days);
    for (const dds::EnclaveGrant& g : spec.enclaves) {
        std::printf("  %-16s publishes", g.enclave.c_str());
        if (g.publish.empty()) std::printf(" nothing");
        for (const std::string& t : g.publish) std::printf(" %s", t.c_str());
        std::printf("\n");
    }
    std::printf("the CAs' private keys are in %s/private: keep them off the robot\n", o.dir.c_str());
    return 0;
}

}  // namespace ddmr::tools
