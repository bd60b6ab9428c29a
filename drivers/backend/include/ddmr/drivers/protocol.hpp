// ddmr/drivers/protocol.hpp — a wheel-drive protocol is one table entry: ProtocolDescriptor.
//
// Each protocol is a folder under drivers/ (drivers/odrive, drivers/cia402, ...) holding its
// codec, its driver (a hal::WheelDrives built on drivers/supervision) and one descriptor, and
// the table in drivers/backend/src/protocols.cpp lists the descriptors, one line each. Every
// place that used to branch on the protocol asks the table instead:
//   - the `can:` section parser (drivers::parse_can_config) reads the common keys, looks the
//     protocol up by `can.protocol` (an unknown name is a ConfigError naming the known ones)
//     and lets it parse its own keys into its own settings type (held in
//     CanBackendConfig::settings, a std::any: the table does not need to know the types);
//   - the backend factory (make_can_wheel_drives) gets the kernel receive filter (rx_ids), the
//     bus-load budget (bus_load) and the driver (make_driver) from it;
//   - is_feedback_frame says which frames are the drives' cyclic feedback (the protocol codec's
//     pure function; the emulator answers the sim-node's fault switches with the same one); the simulated drives themselves are in a second table on the sim side
//     (sim/can/src/emulators.cpp, keyed by the protocol's name), because an emulator advances
//     the plant and drivers/ must not depend on sim/ (the firmware side is built without the
//     physics).
// Adding a protocol: a folder drivers/<name>/ with its CMakeLists.txt (it adds its library to
// the DDMR_PROTOCOL_LIBRARIES global property), one line in drivers/backend/src/protocols.cpp,
// and — for `ddmr sim-node` — its emulator and one line in sim/can/src/emulators.cpp
// (docs/can.md, "Adding a protocol"). Tests add one at run time with register_protocol().
//
// Everything here is start-up work (allocates, throws); the drivers it makes are cycle-safe.
#pragma once

#include <any>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ddmr/can/bus.hpp"
#include "ddmr/drivers/preflight.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"

namespace ddmr::settings {
class YamlMap;
struct ConfigKey;
}  // namespace ddmr::settings

namespace ddmr::drivers {

class CanBackendError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct CanBackendConfig {
    std::string interface = "can0";
    std::string protocol;                     // a ProtocolDescriptor::name (set by the parser / can_config_for)
    std::uint32_t bitrate_bit_s = 1'000'000;  // [bit/s] (configured on a real link; budget on any)
    bool is_virtual = false;                  // vcan/vxcan: no link configuration
    std::uint32_t restart_ms = 100;           // [ms] automatic restart after bus-off (0 = manual)
    double max_bus_load = 0.7;                // allowed share of the bitrate, (0, 1]
    double stop_timeout_s = 0.5;              // [s] stop(): retry refused frames, wait for the drives to confirm
    // Cycles in a row whose torque frames the bus refused before the driver trips (hal::DriveFault::
    // tx_lost, the supervisor's tx_dropped); 0 = never (only by hand: the YAML key is 1..1000).
    std::uint32_t max_consecutive_tx_drops = 5;
    // The wheels the driver's start() enables (bit 0 right, bit 1 left): 3 for every run, not a
    // YAML key. `ddmr check --enable` sets 1 and then 2 to enable each wheel in turn where the
    // protocol can (PreflightExpect::wheels_apart): the other wheel is held disabled, confirmed
    // disabled, and supervised as off (docs/safety.md "Preflight: ddmr check").
    std::uint8_t enable_mask = 0x3;
    // The protocol's own configuration (odrive::OdriveCanSettings, cia402::Cia402Config, ...),
    // filled by its ProtocolDescriptor::parse (or by hand in tests).
    std::any settings;
};

// The protocol's settings of `cfg` as T; CanBackendError when they are not a T (a config made
// for another protocol).
template <class T>
const T& settings_of(const CanBackendConfig& cfg) {
    const T* s = std::any_cast<T>(&cfg.settings);
    if (s == nullptr)
        throw CanBackendError(cfg.interface + ": the can: settings are not those of protocol " + cfg.protocol);
    return *s;
}
template <class T>
T& settings_of(CanBackendConfig& cfg) {
    return const_cast<T&>(settings_of<T>(static_cast<const CanBackendConfig&>(cfg)));
}

// Cyclic bus traffic of a configuration [bit/s], worst-case stuffed frames.
struct BusLoadBits {
    double total = 0.0;
    double tx = 0.0;  // host → drives (0 when the protocol reports only the total)
    double rx = 0.0;  // drives → host
};

// The most torque the drives will apply [Nm at the wheel], as the protocol's settings state it
// (the driver's own clamp, or the drives' limit the configuration declares), and where it comes
// from, e.g. "can.cia402.max_torque_nm = 15". nm <= 0: the settings do not say.
struct DriveTorqueLimit {
    double nm = 0.0;     // [Nm] at the wheel
    std::string source;  // the key(s) and value(s) it is made of
};

struct ProtocolDescriptor {
    const char* name;  // the can.protocol value
    // Keys of the `can:` mapping that belong to this protocol (besides the common interface,
    // protocol, bitrate_bit_s, virtual, restart_ms, max_bus_load, stop_timeout_s,
    // max_consecutive_tx_drops). Another protocol's key in a section is an error naming its owner
    // and these keys (where this protocol's settings go), e.g. "can.wheels: only used with
    // protocol odrive (protocol is cia402, whose keys are can.cia402)".
    std::span<const char* const> keys;
    // Parses this protocol's keys of the `can:` mapping into cfg.settings (settings::ConfigError
    // naming file and key; must read every key it owns, the caller calls finish()).
    void (*parse)(settings::YamlMap& can_section, CanBackendConfig& cfg);
    // Cross-field validation of cfg.settings (CanBackendError naming the interface).
    void (*validate)(const CanBackendConfig& cfg);
    // The identifiers the driver receives (the socket's kernel filters).
    std::vector<std::uint32_t> (*rx_ids)(const CanBackendConfig& cfg);
    // The cyclic traffic at the loop rate [Hz] (> 0).
    BusLoadBits (*bus_load)(const CanBackendConfig& cfg, double loop_rate_hz);
    // The driver on `bus`, `clock` for its start-up waits (both outlive it).
    std::unique_ptr<hal::WheelDrives> (*make_driver)(const CanBackendConfig& cfg, can::CanBus& bus, hal::Clock& clock);
    // True for the drives' cyclic position/velocity frames (the sim-node's fault switches drop
    // only these by default). Pure, noexcept: called per frame.
    bool (*is_feedback_frame)(const can::CanFrame& f) noexcept;
    // YAML overrides of the `can:` section that relax the driver's supervision to about 1 s and
    // keep a fault from e-stopping (a latency measurement, `ddmr bench can`, must survive host
    // stalls); at `loop_rate_hz` > 0 also the drives' cyclic rates that follow the loop (0 = as
    // configured). E.g. "can: {cia402: {heartbeat_timeout_ms: 1000, ...}}\n".
    std::string (*bench_overrides)(double loop_rate_hz);
    // The drives' torque limit by these settings (pure). The firmware's limits.torque_nm above
    // it is a start-up config error (host::validate_backend_config, docs/safety.md "Limits").
    DriveTorqueLimit (*drive_torque_limit)(const CanBackendConfig& cfg);
    // What `ddmr check` needs (ddmr/drivers/preflight.hpp); nullptr: no preflight for it.
    const PreflightProtocol* preflight;
    // The rows of the key table (ddmr/settings/config_keys.hpp) for this protocol's keys, full paths
    // ("can.wheels.right.node_id"): docs/config.md lists them, and parse() reads its keys against
    // them. nullptr: the protocol documents none (its keys are read unchecked).
    std::vector<settings::ConfigKey> (*config_keys)() = nullptr;
};

// A CanBackendConfig for protocol `p` with these settings (tests, tools; the other fields default).
template <class Settings>
CanBackendConfig can_config_for(const ProtocolDescriptor& p, Settings settings) {
    CanBackendConfig c;
    c.protocol = p.name;
    c.settings = std::move(settings);
    return c;
}

// The descriptor named `name`, nullptr if none.
const ProtocolDescriptor* find_protocol(const std::string& name) noexcept;
// The descriptor of cfg.protocol; CanBackendError naming the known ones if none.
const ProtocolDescriptor& protocol_of(const CanBackendConfig& cfg);
// The known names, table order (built-in first, then registered ones).
std::vector<std::string> protocol_names();
// "odrive, cia402"
std::string protocol_list();
// Adds a protocol at run time (tests; start-up only, not thread-safe). `d` must outlive every
// use; a name already known is a CanBackendError.
void register_protocol(const ProtocolDescriptor& d);

}  // namespace ddmr::drivers
