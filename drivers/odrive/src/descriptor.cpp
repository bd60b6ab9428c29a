// ODrive CAN Simple's entry of the protocol table; see ddmr/odrive/descriptor.hpp.
#include "ddmr/odrive/descriptor.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "ddmr/odrive/odrive_wheel_drives.hpp"
#include "ddmr/odrive/preflight.hpp"
#include "ddmr/settings/config_keys.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::odrive {

namespace {

using settings::Range;
using settings::YamlMap;

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void parse_wheel(YamlMap& w, OdriveCanWheel& out) {
    if (!w.has("node_id")) w.fail("node_id", ": missing (an integer in [0, 63] is required)");
    out.node_id = static_cast<int>(w.integer("node_id", out.node_id, 0, 63));
    const long long dir = w.integer("direction", out.direction, -1, 1);
    if (dir == 0) w.fail("direction", " = 0: must be 1 or -1");
    out.direction = static_cast<int>(dir);
    out.gear_ratio = w.number("gear_ratio", out.gear_ratio, Range::positive());
    out.torque_constant_nm_per_a =
        w.number("torque_constant_nm_per_a", out.torque_constant_nm_per_a, Range::non_negative());
    out.motor_torque_limit_nm = w.number("motor_torque_limit_nm", out.motor_torque_limit_nm, Range::non_negative());
    w.finish();
}

void parse(YamlMap& m, drivers::CanBackendConfig& c) {
    OdriveCanSettings& o = c.settings.emplace<OdriveCanSettings>();
    o.start_timeout_s = m.number("start_timeout_s", o.start_timeout_s, Range{0.0, 60.0, true, false});
    o.feedback_timeout_s = m.number("feedback_timeout_s", o.feedback_timeout_s, Range{0.0, 10.0, true, false});

    if (!m.has("wheels")) m.fail("wheels", ": missing (wheels.right and wheels.left with node_id are required)");
    YamlMap wheels = m.map("wheels");
    if (!wheels.has("right")) wheels.fail("right", ": missing");
    if (!wheels.has("left")) wheels.fail("left", ": missing");
    YamlMap right = wheels.map("right");
    parse_wheel(right, o.wheel[0]);
    YamlMap left = wheels.map("left");
    parse_wheel(left, o.wheel[1]);
    wheels.finish();
    if (o.wheel[0].node_id == o.wheel[1].node_id)
        wheels.fail("left.node_id",
                    " = " + std::to_string(o.wheel[1].node_id) + ": must differ from wheels.right.node_id");

    YamlMap od = m.map("odrive");
    OdriveCanSection& s = o.odrive;
    const std::string fw = od.choice("firmware", "0.5", {"0.5", "0.6"});
    s.firmware = fw == "0.5" ? Firmware::v0_5 : Firmware::v0_6;
    s.heartbeat_rate_hz = od.number("heartbeat_rate_hz", s.heartbeat_rate_hz, Range{0.0, 10000.0, true, false});
    s.encoder_rate_hz = od.number("encoder_rate_hz", s.encoder_rate_hz, Range{0.0, 10000.0, true, false});
    s.torques_rate_hz = od.number("torques_rate_hz", s.torques_rate_hz, Range::closed(0.0, 10000.0));
    s.iq_rate_hz = od.number("iq_rate_hz", s.iq_rate_hz, Range::closed(0.0, 10000.0));
    s.heartbeat_timeout_s = od.number("heartbeat_timeout_s", s.heartbeat_timeout_s, Range{0.0, 60.0, true, false});
    s.max_rx_frames_per_read =
        static_cast<int>(od.integer("max_rx_frames_per_read", s.max_rx_frames_per_read, 1, 1024));
    s.clear_errors_on_start = od.boolean("clear_errors_on_start", s.clear_errors_on_start);
    s.estop_on_fault = od.boolean("estop_on_fault", s.estop_on_fault);
    s.watchdog_enabled = od.boolean("watchdog_enabled", s.watchdog_enabled);
    s.watchdog_timeout_s = od.number("watchdog_timeout_s", s.watchdog_timeout_s, Range{0.0, 60.0, true, false});
    od.finish();
    if (s.heartbeat_timeout_s * s.heartbeat_rate_hz <= 1.0)
        od.fail("heartbeat_timeout_s", " = " + std::to_string(s.heartbeat_timeout_s) +
                                           ": must be longer than one heartbeat period (1 / heartbeat_rate_hz = " +
                                           std::to_string(1.0 / s.heartbeat_rate_hz) + " s)");
    if (o.feedback_timeout_s * s.encoder_rate_hz <= 1.0)
        m.fail("feedback_timeout_s", " = " + std::to_string(o.feedback_timeout_s) +
                                         ": must be longer than one encoder period (1 / odrive.encoder_rate_hz = " +
                                         std::to_string(1.0 / s.encoder_rate_hz) + " s)");
    try {
        (void)to_odrive_config(c);  // the driver's own cross-field rules
    } catch (const std::exception& e) {
        throw settings::ConfigError(m.file() + ": " + m.key_path("odrive") + ": " + e.what());
    }
}

void validate(const drivers::CanBackendConfig& c) { (void)to_odrive_config(c); }

std::vector<std::uint32_t> rx_ids(const drivers::CanBackendConfig& c) {
    const RxIds ids = odrive_rx_ids(to_odrive_config(c));
    return {ids.id, ids.id + ids.size()};
}

drivers::BusLoadBits bus_load(const drivers::CanBackendConfig& c, double loop_rate_hz) {
    const BusLoad l = odrive_bus_load(to_odrive_config(c), loop_rate_hz);
    return {l.total_bits_per_s(), l.tx_bits_per_s, l.rx_bits_per_s};
}

std::unique_ptr<hal::WheelDrives> make_driver(const drivers::CanBackendConfig& c, can::CanBus& bus, hal::Clock& clock) {
    return std::make_unique<OdriveWheelDrives>(to_odrive_config(c), bus, clock);
}

// One encoder estimate per cycle at the loop rate, as the shipped configurations have at 1 kHz.
std::string bench_overrides(double loop_rate_hz) {
    std::string s = "can: {feedback_timeout_s: 1.0, odrive: {heartbeat_timeout_s: 1.0, estop_on_fault: false";
    if (loop_rate_hz > 0.0) {
        char b[64];
        std::snprintf(b, sizeof b, ", encoder_rate_hz: %g", loop_rate_hz);
        s += b;
    }
    return s + "}}\n";
}

// The axes' own limit as the configuration states it (wheels.<side>.motor_torque_limit_nm, at
// the motor) times the gear ratio: the smaller of the wheels that state one.
drivers::DriveTorqueLimit drive_torque_limit(const drivers::CanBackendConfig& c) {
    const OdriveCanSettings& s = drivers::settings_of<OdriveCanSettings>(c);
    static const char* const side[2] = {"right", "left"};
    drivers::DriveTorqueLimit out;
    for (int i = 0; i < 2; ++i) {
        const OdriveCanWheel& w = s.wheel[i];
        if (!(w.motor_torque_limit_nm > 0.0)) continue;
        const double nm = w.motor_torque_limit_nm * w.gear_ratio;
        if (out.nm > 0.0 && nm >= out.nm) continue;
        char b[160];
        std::snprintf(b, sizeof b, "can.wheels.%s.motor_torque_limit_nm = %g × gear_ratio %g", side[i],
                      w.motor_torque_limit_nm, w.gear_ratio);
        out = {nm, b};
    }
    return out;
}

constexpr const char* kKeys[] = {"wheels", "odrive", "start_timeout_s", "feedback_timeout_s"};

}  // namespace

OdriveConfig to_odrive_config(const drivers::CanBackendConfig& c) {
    const OdriveCanSettings& s = drivers::settings_of<OdriveCanSettings>(c);
    OdriveConfig o;
    for (int i = 0; i < 2; ++i) {
        const OdriveCanWheel& w = s.wheel[i];
        if (w.node_id < 0 || w.node_id > kMaxNodeId)
            throw drivers::CanBackendError(c.interface + ": odrive node id " + std::to_string(w.node_id) +
                                           " out of range 0..63");
        o.axis[i].node_id = static_cast<std::uint8_t>(w.node_id);
        o.axis[i].direction = w.direction;
        o.axis[i].gear_ratio = w.gear_ratio;
        o.axis[i].torque_constant_nm_per_a = w.torque_constant_nm_per_a;
    }
    o.firmware = s.odrive.firmware;
    o.heartbeat_rate_hz = s.odrive.heartbeat_rate_hz;
    o.encoder_rate_hz = s.odrive.encoder_rate_hz;
    o.torques_rate_hz = s.odrive.torques_rate_hz;
    o.iq_rate_hz = s.odrive.iq_rate_hz;
    o.start_timeout_ns = to_ns(s.start_timeout_s);
    o.heartbeat_timeout_ns = to_ns(s.odrive.heartbeat_timeout_s);
    o.feedback_timeout_ns = to_ns(s.feedback_timeout_s);
    o.stop_timeout_ns = to_ns(c.stop_timeout_s);
    o.max_rx_frames_per_read = s.odrive.max_rx_frames_per_read;
    o.max_consecutive_tx_drops = c.max_consecutive_tx_drops;
    o.clear_errors_on_start = s.odrive.clear_errors_on_start;
    o.estop_on_fault = s.odrive.estop_on_fault;
    o.enable_mask = c.enable_mask;
    char msg[200];
    if (!validate_odrive_config(o, msg, sizeof msg)) throw drivers::CanBackendError(c.interface + ": " + msg);
    return o;
}

// The key table's rows of this protocol (ddmr/settings/config_keys.hpp; docs/config.md, docs/can.md).
static std::vector<settings::ConfigKey> config_keys() {
    using settings::bool_key;
    using settings::choice_key;
    using settings::int_key;
    using settings::num_key;
    std::vector<settings::ConfigKey> t;
    const Range timeout{0.0, 60.0, true, false};
    const Range rate{0.0, 10000.0, true, false};
    t.push_back(
        num_key("can.start_timeout_s", "2", timeout, "s", "start(): closed loop and the first feedback within this"));
    t.push_back(num_key("can.feedback_timeout_s", "0.02", Range{0.0, 10.0, true, false}, "s",
                        "no encoder estimate for this long faults (longer than one encoder period)"));
    for (const char* side : {"right", "left"}) {
        const std::string w = std::string("can.wheels.") + side;
        t.push_back(int_key(w + ".node_id", "(required)", 0, 63, "",
                            std::string("the ") + side + " axis' CAN node id (distinct)"));
        t.push_back(int_key(w + ".direction", side[0] == 'r' ? "1" : "-1", -1, 1, "",
                            "1 or -1 (a mirror-mounted motor); 0 is refused"));
        t.push_back(num_key(w + ".gear_ratio", "1", Range::positive(), "", "motor turns per wheel turn"));
        t.push_back(num_key(w + ".torque_constant_nm_per_a", "0", Range::non_negative(), "Nm/A",
                            "motor torque constant (0 = unknown)"));
        t.push_back(num_key(w + ".motor_torque_limit_nm", "0", Range::non_negative(), "Nm",
                            "the axis' own torque limit at the motor as configured on it; × gear_ratio, "
                            "limits.torque_nm may not exceed it (0 = not stated)"));
    }
    t.push_back(choice_key("can.odrive.firmware", "0.5", {"0.5", "0.6"},
                           "the drives' firmware: heartbeat layout, Clear_Errors payload"));
    t.push_back(num_key("can.odrive.heartbeat_rate_hz", "10", rate, "Hz", "heartbeat rate the drives send"));
    t.push_back(num_key("can.odrive.encoder_rate_hz", "1000", rate, "Hz", "encoder estimate rate the drives send"));
    t.push_back(num_key("can.odrive.torques_rate_hz", "0", Range::closed(0.0, 10000.0), "Hz",
                        "cyclic Get_Torques, if enabled on the drives (0 = off)"));
    t.push_back(num_key("can.odrive.iq_rate_hz", "0", Range::closed(0.0, 10000.0), "Hz",
                        "cyclic Get_Iq, if enabled on the drives (0 = off)"));
    t.push_back(num_key("can.odrive.heartbeat_timeout_s", "0.35", timeout, "s",
                        "no heartbeat for this long faults (longer than one heartbeat period)"));
    t.push_back(
        int_key("can.odrive.max_rx_frames_per_read", "256", 1, 1024, "frames", "bound on the frames one read() takes"));
    t.push_back(bool_key("can.odrive.clear_errors_on_start", "true", "Clear_Errors before closed loop"));
    t.push_back(bool_key("can.odrive.estop_on_fault", "true", "a fault sends Estop to both axes"));
    t.push_back(bool_key("can.odrive.watchdog_enabled", "false",
                         "the drives' own watchdog as configured on them (the simulated drives enforce it)"));
    t.push_back(num_key("can.odrive.watchdog_timeout_s", "0.1", timeout, "s",
                        "the drives' watchdog timeout as configured on them"));
    for (settings::ConfigKey& k : t) k.only = "protocol odrive";
    return t;
}

drivers::CanBackendConfig odrive_can_config(const OdriveCanSettings& s) {
    return drivers::can_config_for(kProtocol, s);
}

const drivers::ProtocolDescriptor kProtocol{
    "odrive",        kKeys,
    parse,           validate,
    rx_ids,          bus_load,
    make_driver,     is_feedback_frame,
    bench_overrides, drive_torque_limit,
    &kPreflight,     config_keys,
};

}  // namespace ddmr::odrive
