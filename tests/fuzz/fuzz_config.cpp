// libFuzzer: the configuration loader on arbitrary YAML text. Invariant: it either returns a
// configuration or throws ConfigError (a clear message); any other exception, crash or UB fails.
#include <cstdlib>
#include <string>

#include <yaml-cpp/yaml.h>

#include "ddmr/drivers/can_config.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size > 4096) return 0;  // yaml-cpp recursion depth: keep documents small
    const std::string text(reinterpret_cast<const char*>(data), size);
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::Exception&) {
        return 0;  // not YAML: load_yaml_file turns this into a ConfigError naming the line
    }
    try {
        const ddmr::host::AppConfig c = ddmr::host::parse_app_config(root, "fuzz.yaml");
        if (c.can.IsDefined() && c.can.IsMap()) {
            ddmr::settings::YamlMap section(c.can, "fuzz.yaml", "can");
            (void)ddmr::drivers::parse_can_config(section);
        }
    } catch (const ddmr::settings::ConfigError&) {}
    return 0;
}
