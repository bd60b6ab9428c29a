// CANopen CiA 402's entry of the protocol table; see ddmr/cia402/descriptor.hpp.
#include "ddmr/cia402/descriptor.hpp"

#include <cmath>
#include <cstdio>

#include "ddmr/cia402/driver.hpp"
#include "ddmr/cia402/config_yaml.hpp"
#include "ddmr/cia402/preflight.hpp"
#include "ddmr/tools/yaml_reader.hpp"

namespace ddmr::cia402 {

namespace {

void parse(tools::YamlMap& m, drivers::CanBackendConfig& c) {
    tools::YamlMap sub = m.map("cia402");
    c.settings = parse_cia402_config(sub);
    sub.finish();
}

void validate(const drivers::CanBackendConfig& c) {
    char msg[256];
    if (!validate_cia402_config(drivers::settings_of<Cia402Config>(c), msg, sizeof msg))
        throw drivers::CanBackendError(c.interface + ": " + msg);
}

// CANopen: boot-up/heartbeat 0x700+n, EMCY 0x080+n, TPDO1..4 0x180/0x280/0x380/0x480+n, SDO
// server→client 0x580+n, for every node of the configuration.
std::vector<std::uint32_t> rx_ids(const drivers::CanBackendConfig& c) {
    std::vector<std::uint32_t> ids;
    for (const WheelChannel& w : drivers::settings_of<Cia402Config>(c).wheel) {
        const std::uint32_t n = w.node_id;
        bool dup = false;
        for (std::uint32_t id : ids) dup = dup || id == 0x700 + n;
        if (dup) continue;
        for (std::uint32_t base : {0x700u, 0x080u, 0x180u, 0x280u, 0x380u, 0x480u, 0x580u}) ids.push_back(base + n);
    }
    return ids;
}

drivers::BusLoadBits bus_load(const drivers::CanBackendConfig& c, double loop_rate_hz) {
    return {cia402_bus_load_bits_per_s(drivers::settings_of<Cia402Config>(c), loop_rate_hz), 0.0, 0.0};
}

std::unique_ptr<hal::WheelDrives> make_driver(const drivers::CanBackendConfig& c, can::CanBus& bus, hal::Clock& clock) {
    Cia402Config cfg = drivers::settings_of<Cia402Config>(c);
    cfg.stop_timeout_ms = static_cast<std::uint32_t>(std::lround(c.stop_timeout_s * 1000.0));
    cfg.max_consecutive_tx_drops = c.max_consecutive_tx_drops;
    cfg.enable_mask = c.enable_mask;
    return std::make_unique<Cia402WheelDrives>(cfg, bus, clock);
}

std::string bench_overrides(double /*loop_rate_hz: the TPDOs follow SYNC or their event timer*/) {
    return "can: {cia402: {heartbeat_timeout_ms: 1000, feedback_timeout_ms: 0, sdo_timeout_ms: 500}}\n";
}

// The driver clamps every command to ±max_torque_nm at the wheel (torque_to_raw).
drivers::DriveTorqueLimit drive_torque_limit(const drivers::CanBackendConfig& c) {
    const double nm = drivers::settings_of<Cia402Config>(c).max_torque_nm;
    char b[96];
    std::snprintf(b, sizeof b, "can.cia402.max_torque_nm = %g", nm);
    return {nm, b};
}

constexpr const char* kKeys[] = {"cia402"};

}  // namespace

drivers::CanBackendConfig cia402_can_config(const Cia402Config& cfg) { return drivers::can_config_for(kProtocol, cfg); }

const drivers::ProtocolDescriptor kProtocol{
    "cia402", kKeys, parse, validate, rx_ids, bus_load, make_driver, is_feedback_frame, bench_overrides,
    drive_torque_limit, &kPreflight,
};

}  // namespace ddmr::cia402
