// The backends built into this executable besides the simulated robot: CAN wheel drives.
#include <memory>

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/tools/can_config.hpp"
#include "ddmr/tools/cli.hpp"
#include "ddmr/tools/yaml_reader.hpp"

namespace ddmr::tools {

namespace {
drivers::CanBackendConfig can_config_of(const AppConfig& cfg) {
    if (!cfg.can.IsDefined() || cfg.can.IsNull())
        throw ConfigError(cfg.source + ": can: missing (backend is can)");
    YamlMap section(cfg.can, cfg.source, "can");
    return parse_can_config(section);
}
}  // namespace

void validate_backend_config(const AppConfig& cfg) {
    if (cfg.backend != "can") return;
    const drivers::CanBackendConfig cc = can_config_of(cfg);
    try {
        drivers::check_bus_budget(cc, cfg.rate_hz);
    } catch (const drivers::CanBackendError& e) {
        throw ConfigError(cfg.source + ": " + e.what());
    }
}

void install_backends(RunHooks& hooks) {
    hooks.make_can_backend = [](const AppConfig& cfg) -> std::unique_ptr<hal::WheelDrives> {
        return drivers::make_can_wheel_drives(can_config_of(cfg), cfg.rate_hz);
    };
}

}  // namespace ddmr::tools
