// libFuzzer: the configuration loader on arbitrary YAML text. Invariant: it either returns a
// configuration or throws ConfigError (a clear message); any other exception, crash or UB fails.
#include <cstdlib>
#include <string>

#include <yaml-cpp/yaml.h>

#include "ddmr/tools/app_config.hpp"
#include "ddmr/tools/can_config.hpp"
#include "ddmr/tools/yaml_reader.hpp"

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
        const ddmr::tools::AppConfig c = ddmr::tools::parse_app_config(root, "fuzz.yaml");
        if (c.can.IsDefined() && c.can.IsMap()) {
            ddmr::tools::YamlMap section(c.can, "fuzz.yaml", "can");
            (void)ddmr::tools::parse_can_config(section);
        }
    } catch (const ddmr::tools::ConfigError&) {
    }
    return 0;
}
