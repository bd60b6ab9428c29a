// `can.cia402:` YAML section → Cia402Config; see ddmr/cia402/config_yaml.hpp
// and docs/cia402.md for every key.
#include "ddmr/cia402/config_yaml.hpp"

#include <algorithm>
#include <string>

namespace ddmr::cia402 {

using settings::ConfigError;
using settings::Range;
using settings::YamlMap;

namespace {

void parse_wheel(YamlMap& parent, const char* key, WheelChannel& w) {
    YamlMap m = parent.map(key);
    if (!parent.has(key)) m.fail("node", ": missing (each wheel needs node, and optionally channel and direction)");
    w.node_id = static_cast<std::uint8_t>(m.integer("node", w.node_id, 1, 127));
    w.channel = static_cast<std::uint8_t>(m.integer("channel", w.channel, 0, 1));
    const long long dir = m.integer("direction", w.direction, -1, 1);
    if (dir == 0) m.fail("direction", " = 0: must be 1 or -1 (-1 for a mirror-mounted motor)");
    w.direction = static_cast<int>(dir);
    m.finish();
}

std::uint32_t ms(YamlMap& m, const char* key, std::uint32_t def, long long lo, long long hi) {
    return static_cast<std::uint32_t>(m.integer(key, def, lo, hi));
}

}  // namespace

Cia402Config parse_cia402_config(YamlMap& m) {
    Cia402Config c;

    const std::string mode =
        m.choice("mode", "cyclic_synchronous_torque", {"cyclic_synchronous_torque", "profile_torque"});
    c.mode = mode == "profile_torque" ? OperationMode::profile_torque : OperationMode::cyclic_sync_torque;

    {
        YamlMap wheels = m.map("wheels");
        if (!m.has("wheels"))
            m.fail("wheels", ": missing (a mapping with right: and left:, each {node, channel, direction})");
        parse_wheel(wheels, "right", c.wheel[0]);
        parse_wheel(wheels, "left", c.wheel[1]);
        wheels.finish();
    }
    const std::string addressing = m.choice("addressing", "offset_0x800", {"offset_0x800", "subindex"});
    c.addressing = addressing == "subindex" ? Addressing::subindex : Addressing::offset_0x800;
    {
        YamlMap shared = m.map("shared_objects");
        std::uint16_t flags = 0;
        if (shared.boolean("controlword", false)) flags |= kSharedControlword;
        if (shared.boolean("statusword", false)) flags |= kSharedStatusword;
        if (shared.boolean("modes_of_operation", false)) flags |= kSharedModeOfOperation;
        if (shared.boolean("rated_torque", false)) flags |= kSharedRatedTorque;
        shared.finish();
        c.shared_objects = flags;
    }

    c.encoder_counts_per_rev = m.number("encoder_counts_per_rev", c.encoder_counts_per_rev, Range::positive());
    c.gear_ratio = m.number("gear_ratio", c.gear_ratio, Range::positive());
    const std::string vu = m.choice("velocity_unit", "counts_per_s", {"counts_per_s", "rpm_0_1", "custom"});
    c.velocity_unit = vu == "rpm_0_1"  ? VelocityUnit::rpm_0_1
                      : vu == "custom" ? VelocityUnit::custom
                                       : VelocityUnit::counts_per_s;
    if (c.velocity_unit == VelocityUnit::custom) {
        c.velocity_rev_s_per_unit = m.number_required("velocity_rev_s_per_unit", Range::positive());
    } else if (m.has("velocity_rev_s_per_unit")) {
        m.number("velocity_rev_s_per_unit", 0.0);
        m.fail("velocity_rev_s_per_unit", ": only used with velocity_unit: custom (velocity_unit is " + vu + ")");
    }

    const std::string tu = m.choice("torque_unit", "per_mille_rated", {"per_mille_rated", "current"});
    c.torque_unit = tu == "current" ? TorqueUnit::current : TorqueUnit::per_mille_rated;
    if (c.torque_unit == TorqueUnit::current) {
        c.torque_constant_nm_per_a = m.number_required("torque_constant_nm_per_a", Range::positive());
        c.target_current_a_per_unit =
            m.number("target_current_a_per_unit", c.target_current_a_per_unit, Range::positive());
        c.actual_current_a_per_unit =
            m.number("actual_current_a_per_unit", c.actual_current_a_per_unit, Range::positive());
        if (m.has("rated_torque_nm")) {
            m.number("rated_torque_nm", 0.0);
            m.fail("rated_torque_nm", ": only used with torque_unit: per_mille_rated (torque_unit is current)");
        }
    } else {
        c.rated_torque_nm = m.number("rated_torque_nm", c.rated_torque_nm, Range::non_negative());
        for (const char* k : {"torque_constant_nm_per_a", "target_current_a_per_unit", "actual_current_a_per_unit"}) {
            if (m.has(k)) {
                m.number(k, 0.0);
                m.fail(k, ": only used with torque_unit: current (torque_unit is per_mille_rated)");
            }
        }
    }
    c.max_torque_nm = m.number_required("max_torque_nm", Range::positive());
    c.torque_feedback = m.boolean("torque_feedback", c.torque_feedback);

    c.heartbeat_producer_ms =
        static_cast<std::uint16_t>(m.integer("heartbeat_producer_ms", c.heartbeat_producer_ms, 0, 65535));
    c.heartbeat_timeout_ms = ms(m, "heartbeat_timeout_ms", c.heartbeat_timeout_ms, 0, 600000);
    c.host_node_id = static_cast<std::uint8_t>(m.integer("host_node_id", c.host_node_id, 1, 127));
    c.host_heartbeat_ms = static_cast<std::uint16_t>(m.integer("host_heartbeat_ms", c.host_heartbeat_ms, 0, 65535));
    c.drive_heartbeat_consumer_ms = static_cast<std::uint16_t>(m.integer(
        "drive_heartbeat_consumer_ms", std::min(65535, 3 * c.host_heartbeat_ms), 0, 65535));  // default 3 periods
    const std::string ac =
        m.choice("abort_connection", "quick_stop", {"quick_stop", "fault", "disable_voltage", "keep"});
    c.abort_connection = ac == "fault"             ? AbortConnection::fault
                         : ac == "disable_voltage" ? AbortConnection::disable_voltage
                         : ac == "keep"            ? AbortConnection::keep
                                                   : AbortConnection::quick_stop;
    c.feedback_timeout_ms = ms(m, "feedback_timeout_ms", c.feedback_timeout_ms, 0, 600000);
    c.boot_timeout_ms = ms(m, "boot_timeout_ms", c.boot_timeout_ms, 1, 600000);
    c.sdo_timeout_ms = ms(m, "sdo_timeout_ms", c.sdo_timeout_ms, 1, 60000);
    c.sdo_retries = static_cast<std::uint8_t>(m.integer("sdo_retries", c.sdo_retries, 0, 10));
    c.state_timeout_ms = ms(m, "state_timeout_ms", c.state_timeout_ms, 1, 600000);
    c.state_poll_ms = ms(m, "state_poll_ms", c.state_poll_ms, 0, 10000);
    c.fault_reset_attempts =
        static_cast<std::uint8_t>(m.integer("fault_reset_attempts", c.fault_reset_attempts, 0, 10));
    c.tpdo_inhibit_100us = static_cast<std::uint16_t>(m.integer("tpdo_inhibit_100us", c.tpdo_inhibit_100us, 0, 65535));
    c.tpdo_event_timer_ms =
        static_cast<std::uint16_t>(m.integer("tpdo_event_timer_ms", c.tpdo_event_timer_ms, 0, 65535));

    const std::string sn = m.choice("startup_nmt", "reset_communication", {"reset_communication", "pre_operational"});
    c.startup_nmt = sn == "pre_operational" ? StartupNmt::pre_operational : StartupNmt::reset_communication;
    const std::string sc =
        m.choice("stop_command", "quick_stop", {"quick_stop", "disable_operation", "disable_voltage"});
    c.stop_command = sc == "disable_operation" ? StopCommand::disable_operation
                     : sc == "disable_voltage" ? StopCommand::disable_voltage
                                               : StopCommand::quick_stop;
    const std::string st = m.choice("stop_nmt", "pre_operational", {"pre_operational", "stopped", "none"});
    c.stop_nmt = st == "stopped" ? StopNmt::stopped : st == "none" ? StopNmt::none : StopNmt::pre_operational;
    c.stop_settle_ms = ms(m, "stop_settle_ms", c.stop_settle_ms, 0, 10000);
    c.disable_unused_tpdos = m.boolean("disable_unused_tpdos", c.disable_unused_tpdos);

    m.finish();

    char why[256];
    if (!validate_cia402_config(c, why, sizeof why)) throw ConfigError(m.file() + ": " + m.key_path(why));
    return c;
}

}  // namespace ddmr::cia402
