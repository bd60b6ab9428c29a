#include "ddmr/tools/can_config.hpp"

#include <cmath>
#include <limits>

#if defined(DDMR_HAVE_CIA402_CONFIG_PARSER) && __has_include("ddmr/tools/cia402_config.hpp")
#include "ddmr/tools/cia402_config.hpp"
#define DDMR_CAN_CONFIG_CIA402 1
#else
#define DDMR_CAN_CONFIG_CIA402 0
#endif

namespace ddmr::tools {

namespace {

using drivers::CanBackendConfig;
using drivers::CanProtocol;
using drivers::CanWheelConfig;

std::string required_choice(YamlMap& m, const std::string& key, const std::vector<std::string>& allowed) {
    if (!m.has(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        m.fail(key, ": missing (one of " + list + " is required)");
    }
    return m.choice(key, allowed.front(), allowed);
}

void parse_wheel(YamlMap& w, CanWheelConfig& out) {
    if (!w.has("node_id")) w.fail("node_id", ": missing (an integer in [0, 63] is required)");
    out.node_id = static_cast<int>(w.integer("node_id", out.node_id, 0, 63));
    const long long dir = w.integer("direction", out.direction, -1, 1);
    if (dir == 0) w.fail("direction", " = 0: must be 1 or -1");
    out.direction = static_cast<int>(dir);
    out.gear_ratio = w.number("gear_ratio", out.gear_ratio, Range::positive());
    out.torque_constant_nm_per_a = w.number("torque_constant_nm_per_a", out.torque_constant_nm_per_a, Range::non_negative());
    w.finish();
}

void reject_if_present(YamlMap& m, const std::string& key, const std::string& why) {
    if (m.has(key)) m.fail(key, ": " + why);
}

}  // namespace

CanBackendConfig parse_can_config(YamlMap& m) {
    CanBackendConfig c;
    if (!m.has("interface")) m.fail("interface", ": missing (the CAN interface name, e.g. can0 or vcan0, is required)");
    c.interface = m.string("interface", c.interface);
    if (c.interface.empty() || c.interface.size() > 15)
        m.fail("interface", " = '" + c.interface + "': must be an interface name of 1 to 15 characters");
    const std::string proto = required_choice(m, "protocol", {"odrive", "cia402"});
    c.protocol = proto == "odrive" ? CanProtocol::odrive : CanProtocol::cia402;
    c.bitrate_bit_s = static_cast<std::uint32_t>(m.integer("bitrate_bit_s", c.bitrate_bit_s, 10'000, 1'000'000));
    c.is_virtual = m.boolean("virtual", c.is_virtual);
    c.restart_ms = static_cast<std::uint32_t>(m.integer("restart_ms", c.restart_ms, 0, 60'000));
    c.max_bus_load = m.number("max_bus_load", c.max_bus_load, Range{0.0, 1.0, true, false});

    if (c.protocol == CanProtocol::odrive) {
        reject_if_present(m, "cia402", "only used with protocol cia402 (protocol is odrive)");
        c.start_timeout_s = m.number("start_timeout_s", c.start_timeout_s, Range{0.0, 60.0, true, false});
        c.feedback_timeout_s = m.number("feedback_timeout_s", c.feedback_timeout_s, Range{0.0, 10.0, true, false});

        if (!m.has("wheels")) m.fail("wheels", ": missing (wheels.right and wheels.left with node_id are required)");
        YamlMap wheels = m.map("wheels");
        if (!wheels.has("right")) wheels.fail("right", ": missing");
        if (!wheels.has("left")) wheels.fail("left", ": missing");
        YamlMap right = wheels.map("right");
        parse_wheel(right, c.wheel[0]);
        YamlMap left = wheels.map("left");
        parse_wheel(left, c.wheel[1]);
        wheels.finish();
        if (c.wheel[0].node_id == c.wheel[1].node_id)
            wheels.fail("left.node_id", " = " + std::to_string(c.wheel[1].node_id) + ": must differ from wheels.right.node_id");

        YamlMap o = m.map("odrive");
        drivers::CanOdriveSection& s = c.odrive;
        const std::string fw = o.choice("firmware", "0.5", {"0.5", "0.6"});
        s.firmware = fw == "0.5" ? odrive::Firmware::v0_5 : odrive::Firmware::v0_6;
        s.heartbeat_rate_hz = o.number("heartbeat_rate_hz", s.heartbeat_rate_hz, Range{0.0, 10000.0, true, false});
        s.encoder_rate_hz = o.number("encoder_rate_hz", s.encoder_rate_hz, Range{0.0, 10000.0, true, false});
        s.torques_rate_hz = o.number("torques_rate_hz", s.torques_rate_hz, Range::closed(0.0, 10000.0));
        s.iq_rate_hz = o.number("iq_rate_hz", s.iq_rate_hz, Range::closed(0.0, 10000.0));
        s.heartbeat_timeout_s = o.number("heartbeat_timeout_s", s.heartbeat_timeout_s, Range{0.0, 60.0, true, false});
        s.max_rx_frames_per_read =
            static_cast<int>(o.integer("max_rx_frames_per_read", s.max_rx_frames_per_read, 1, 1024));
        s.clear_errors_on_start = o.boolean("clear_errors_on_start", s.clear_errors_on_start);
        s.estop_on_fault = o.boolean("estop_on_fault", s.estop_on_fault);
        o.finish();
        if (s.heartbeat_timeout_s * s.heartbeat_rate_hz <= 1.0)
            o.fail("heartbeat_timeout_s", " = " + std::to_string(s.heartbeat_timeout_s) +
                                              ": must be longer than one heartbeat period (1 / heartbeat_rate_hz = " +
                                              std::to_string(1.0 / s.heartbeat_rate_hz) + " s)");
        if (c.feedback_timeout_s * s.encoder_rate_hz <= 1.0)
            m.fail("feedback_timeout_s", " = " + std::to_string(c.feedback_timeout_s) +
                                             ": must be longer than one encoder period (1 / odrive.encoder_rate_hz = " +
                                             std::to_string(1.0 / s.encoder_rate_hz) + " s)");
        try {
            (void)drivers::to_odrive_config(c);  // the driver's own cross-field rules
        } catch (const std::exception& e) {
            throw ConfigError(m.file() + ": " + m.key_path("odrive") + ": " + e.what());
        }
    } else {
        const std::string why = "not used with protocol cia402 (set it in can.cia402)";
        for (const char* k : {"wheels", "odrive", "start_timeout_s", "feedback_timeout_s"}) reject_if_present(m, k, why);
#if DDMR_CAN_CONFIG_CIA402
        YamlMap sub = m.map("cia402");
        c.cia402 = parse_cia402_config(sub);
        sub.finish();
        // Mirror the values in effect into the generic per-wheel fields (reporting only).
        for (int i = 0; i < 2; ++i) {
            CanWheelConfig& w = c.wheel[i];
            w.node_id = c.cia402.wheel[i].node_id;
            w.direction = c.cia402.wheel[i].direction;
            w.gear_ratio = c.cia402.gear_ratio;
            w.encoder_counts_per_rev = c.cia402.encoder_counts_per_rev;
            w.torque_constant_nm_per_a = c.cia402.torque_constant_nm_per_a;
            w.rated_torque_nm = c.cia402.rated_torque_nm;
        }
        c.feedback_timeout_s = c.cia402.feedback_timeout_ms * 1e-3;
#else
        m.fail("protocol", " = 'cia402': the CiA 402 driver is not built into this executable");
#endif
    }
    m.finish();
    return c;
}

}  // namespace ddmr::tools
