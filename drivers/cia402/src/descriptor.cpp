// CANopen CiA 402's entry of the protocol table; see ddmr/cia402/descriptor.hpp.
#include "ddmr/cia402/descriptor.hpp"

#include <cmath>
#include <cstdio>

#include "ddmr/cia402/config_yaml.hpp"
#include "ddmr/cia402/driver.hpp"
#include "ddmr/cia402/preflight.hpp"
#include "ddmr/settings/config_keys.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::cia402 {

namespace {

void parse(settings::YamlMap& m, drivers::CanBackendConfig& c) {
    settings::YamlMap sub = m.map("cia402");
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

// The key table's rows of this protocol (ddmr/settings/config_keys.hpp; docs/cia402.md has more on each).
std::vector<settings::ConfigKey> config_keys() {
    using settings::bool_key;
    using settings::choice_key;
    using settings::int_key;
    using settings::num_key;
    using settings::Range;
    std::vector<settings::ConfigKey> t;
    const std::string c = "can.cia402.";
    t.push_back(choice_key(c + "mode", "cyclic_synchronous_torque", {"cyclic_synchronous_torque", "profile_torque"},
                           "operation mode (0x6060 = 10 or 4)"));
    for (const char* side : {"right", "left"}) {
        const std::string w = c + "wheels." + side;
        t.push_back(int_key(w + ".node", side[0] == 'r' ? "1" : "2", 1, 127, "",
                            std::string("the ") + side + " wheel's CANopen node-ID (the wheel's mapping is required)"));
        t.push_back(int_key(w + ".channel", "0", 0, 1, "", "the axis on that node"));
        t.push_back(int_key(w + ".direction", "1", -1, 1, "", "1 or -1 (a mirror-mounted motor); 0 is refused"));
    }
    t.push_back(choice_key(c + "addressing", "offset_0x800", {"offset_0x800", "subindex"},
                           "per-channel object addressing of a two-axis node"));
    for (const char* o : {"controlword", "statusword", "modes_of_operation", "rated_torque"})
        t.push_back(bool_key(c + "shared_objects." + o, "false",
                             std::string("0x") +
                                 (o[0] == 'c'   ? "6040"
                                  : o[0] == 's' ? "6041"
                                  : o[0] == 'm' ? "6060"
                                                : "6076") +
                                 " exists once per node, not per axis"));
    t.push_back(num_key(c + "encoder_counts_per_rev", "4096", Range::positive(), "counts/rev",
                        "counts per motor turn (0x6064)"));
    t.push_back(num_key(c + "gear_ratio", "1", Range::positive(), "", "motor turns per wheel turn"));
    t.push_back(
        choice_key(c + "velocity_unit", "counts_per_s", {"counts_per_s", "rpm_0_1", "custom"}, "unit of 0x606C"));
    t.push_back(num_key(c + "velocity_rev_s_per_unit", "(required with custom)", Range::positive(), "rev/s",
                        "motor rev/s per velocity unit (velocity_unit custom only)"));
    t.push_back(
        choice_key(c + "torque_unit", "per_mille_rated", {"per_mille_rated", "current"}, "unit of 0x6071 / 0x6077"));
    t.push_back(num_key(c + "rated_torque_nm", "0", Range::non_negative(), "Nm",
                        "motor rated torque (per_mille_rated only; 0 = read 0x6076)"));
    t.push_back(num_key(c + "torque_constant_nm_per_a", "(required with current)", Range::positive(), "Nm/A",
                        "motor Kt (torque_unit current only)"));
    t.push_back(
        num_key(c + "target_current_a_per_unit", "0.001", Range::positive(), "A", "unit of 0x6071 (current only)"));
    t.push_back(
        num_key(c + "actual_current_a_per_unit", "0.001", Range::positive(), "A", "unit of 0x6077 (current only)"));
    t.push_back(num_key(c + "max_torque_nm", "(required)", Range::positive(), "Nm",
                        "wheel torque clamp at the wheel; limits.torque_nm above it is refused"));
    t.push_back(bool_key(c + "torque_feedback", "true", "map 0x6077 into a TPDO"));
    t.push_back(int_key(c + "heartbeat_producer_ms", "100", 0, 65535, "ms", "written to 0x1017 (0 = off)"));
    t.push_back(int_key(c + "heartbeat_timeout_ms", "300", 0, 600000, "ms",
                        "drive heartbeat consumer timeout (> producer; 0 = off)"));
    t.push_back(int_key(c + "host_node_id", "127", 1, 127, "",
                        "the host's own node-ID (its heartbeat is 0x700 + this), no wheel's node"));
    t.push_back(int_key(c + "host_heartbeat_ms", "100", 0, 65535, "ms",
                        "period of the host's heartbeat (0 = none, and no consumer written)"));
    t.push_back(int_key(c + "drive_heartbeat_consumer_ms", "(3 × host_heartbeat_ms)", 0, 65535, "ms",
                        "the drives' consumer time of the host heartbeat (0x1016:01)"));
    t.push_back(choice_key(c + "abort_connection", "quick_stop", {"quick_stop", "fault", "disable_voltage", "keep"},
                           "0x6007 on host heartbeat loss (keep: not written)"));
    t.push_back(int_key(c + "feedback_timeout_ms", "0", 0, 600000, "ms", "no TPDO for this long faults (0 = off)"));
    t.push_back(int_key(c + "boot_timeout_ms", "2000", 1, 600000, "ms", "wait for boot-up / presence"));
    t.push_back(int_key(c + "sdo_timeout_ms", "100", 1, 60000, "ms", "per SDO attempt"));
    t.push_back(int_key(c + "sdo_retries", "2", 0, 10, "", "extra SDO attempts after a timeout"));
    t.push_back(int_key(c + "state_timeout_ms", "500", 1, 600000, "ms", "per CiA 402 state transition"));
    t.push_back(int_key(c + "state_poll_ms", "2", 0, 10000, "ms",
                        "statusword polling period while waiting (< state_timeout_ms)"));
    t.push_back(int_key(c + "fault_reset_attempts", "1", 0, 10, "", "fault resets before giving up"));
    t.push_back(int_key(c + "tpdo_inhibit_100us", "0", 0, 65535, "100 µs",
                        "0x1800+i:03, profile torque only (0 = not written)"));
    t.push_back(
        int_key(c + "tpdo_event_timer_ms", "0", 0, 65535, "ms", "0x1800+i:05, profile torque only (0 = not written)"));
    t.push_back(choice_key(c + "startup_nmt", "reset_communication", {"reset_communication", "pre_operational"},
                           "the NMT command of start-up step 1"));
    t.push_back(choice_key(c + "stop_command", "quick_stop", {"quick_stop", "disable_operation", "disable_voltage"},
                           "controlword of stop()"));
    t.push_back(choice_key(c + "stop_nmt", "pre_operational", {"pre_operational", "stopped", "none"},
                           "NMT command after stop()"));
    t.push_back(
        int_key(c + "stop_settle_ms", "10", 0, 10000, "ms", "between the stop controlword and the NMT command"));
    t.push_back(bool_key(c + "disable_unused_tpdos", "true", "clear the TPDOs the driver does not use"));
    for (settings::ConfigKey& k : t) k.only = "protocol cia402";
    return t;
}

}  // namespace

drivers::CanBackendConfig cia402_can_config(const Cia402Config& cfg) { return drivers::can_config_for(kProtocol, cfg); }

const drivers::ProtocolDescriptor kProtocol{
    "cia402",        kKeys,
    parse,           validate,
    rx_ids,          bus_load,
    make_driver,     is_feedback_frame,
    bench_overrides, drive_torque_limit,
    &kPreflight,     config_keys,
};

}  // namespace ddmr::cia402
