// The backends of the executive besides the simulated robot: CAN wheel drives (host/backends.hpp).
#include <cstdio>
#include <memory>
#include <string>

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/host/backends.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::host {

using namespace ddmr::settings;

namespace {
drivers::CanBackendConfig can_config_of(const AppConfig& cfg) {
    if (!cfg.can.IsDefined() || cfg.can.IsNull()) throw ConfigError(cfg.source + ": can: missing (backend is can)");
    YamlMap section(cfg.can, cfg.source, "can");
    return drivers::parse_can_config(section);
}

// The firmware's torque limit must not exceed what the drives will apply (the protocol's
// DriveTorqueLimit): the controller would count on torque it never gets (its anti-windup and
// saturation trip look at its own limit). Refused, not clamped: the configuration names one
// number for the limit and it is the one that acts (docs/safety.md, "Limits that must agree").
void check_torque_limits(const AppConfig& cfg, const drivers::CanBackendConfig& cc) {
    const drivers::DriveTorqueLimit d = drivers::protocol_of(cc).drive_torque_limit(cc);
    const double fw_nm = cfg.cycle.torque_limit_nm;
    if (!(d.nm > 0.0) || fw_nm <= d.nm * (1.0 + 1e-12)) return;
    char b[160];
    std::snprintf(b, sizeof b, "limits.torque_nm = %g Nm is above the drives' torque limit %g Nm at the wheel (", fw_nm,
                  d.nm);
    char fix[120];
    std::snprintf(fix, sizeof fix, "): lower limits.torque_nm to at most %g", d.nm);
    throw ConfigError(cfg.source + ": " + b + d.source + fix +
                      " (the controller would count on torque the drives never apply)");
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
    check_torque_limits(cfg, cc);
}

void install_backends(RunHooks& hooks) {
    hooks.make_can_backend = [](const AppConfig& cfg) -> std::unique_ptr<hal::WheelDrives> {
        return drivers::make_can_wheel_drives(can_config_of(cfg), cfg.rate_hz);
    };
}

}  // namespace ddmr::host
