// parse_cia402_config: the shipped files, every key's validation, and the exact messages.
#include <gtest/gtest.h>

#include <string>

#include "ddmr/cia402/config_yaml.hpp"
#include "ddmr/cia402/driver.hpp"

namespace ddmr::cia402 {
namespace {

using settings::ConfigError;
using settings::load_yaml_file;
using settings::YamlMap;

Cia402Config parse_text(const std::string& text) {
    const YAML::Node root = YAML::Load(text);
    YamlMap m(root["cia402"], "t.yaml", "can.cia402");
    return parse_cia402_config(m);
}

std::string error_of(const std::string& text) {
    try {
        parse_text(text);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "(no error)";
}

const std::string kWheels =
    "  wheels:\n"
    "    right: {node: 1}\n"
    "    left: {node: 2, direction: -1}\n";
const std::string kMin = "cia402:\n" + kWheels + "  max_torque_nm: 10\n";

Cia402Config load_shipped(const std::string& name) {
    const std::string file = std::string(DDMR_SOURCE_DIR) + "/config/" + name;
    const YAML::Node root = load_yaml_file(file);
    EXPECT_EQ(root["backend"].as<std::string>(), "can");
    EXPECT_EQ(root["can"]["protocol"].as<std::string>(), "cia402");
    YamlMap m(root["can"]["cia402"], file, "can.cia402");
    return parse_cia402_config(m);
}

TEST(Cia402Yaml, MinimalSectionGivesTheDefaults) {
    const Cia402Config c = parse_text(kMin);
    EXPECT_EQ(c.mode, OperationMode::cyclic_sync_torque);
    EXPECT_EQ(c.wheel[0].node_id, 1);
    EXPECT_EQ(c.wheel[0].direction, 1);
    EXPECT_EQ(c.wheel[1].node_id, 2);
    EXPECT_EQ(c.wheel[1].direction, -1);
    EXPECT_EQ(c.addressing, Addressing::offset_0x800);
    EXPECT_EQ(c.shared_objects, 0);
    EXPECT_EQ(c.torque_unit, TorqueUnit::per_mille_rated);
    EXPECT_DOUBLE_EQ(c.rated_torque_nm, 0.0);
    EXPECT_DOUBLE_EQ(c.max_torque_nm, 10.0);
    EXPECT_EQ(c.heartbeat_producer_ms, 100);
    EXPECT_EQ(c.host_node_id, 127);
    EXPECT_EQ(c.host_heartbeat_ms, 100);
    EXPECT_EQ(c.drive_heartbeat_consumer_ms, 300);
    EXPECT_EQ(c.abort_connection, AbortConnection::quick_stop);
}

TEST(Cia402Yaml, HostHeartbeatKeys) {
    Cia402Config c = parse_text(kMin + "  host_node_id: 100\n  host_heartbeat_ms: 50\n  abort_connection: fault\n");
    EXPECT_EQ(c.host_node_id, 100);
    EXPECT_EQ(c.host_heartbeat_ms, 50);
    EXPECT_EQ(c.drive_heartbeat_consumer_ms, 150);  // default: 3 periods
    EXPECT_EQ(c.abort_connection, AbortConnection::fault);
    c = parse_text(kMin + "  host_heartbeat_ms: 0\n  abort_connection: keep\n");
    EXPECT_EQ(c.drive_heartbeat_consumer_ms, 0);
    EXPECT_EQ(c.abort_connection, AbortConnection::keep);
    EXPECT_EQ(parse_text(kMin + "  abort_connection: disable_voltage\n").abort_connection,
              AbortConnection::disable_voltage);
    EXPECT_EQ(error_of(kMin + "  host_node_id: 2\n"),
              "t.yaml: can.cia402.host_node_id = 2: is also wheels.left.node; the host's heartbeat (0x702) would "
              "collide with that drive's");
    EXPECT_EQ(error_of(kMin + "  host_node_id: 0\n"),
              "t.yaml: can.cia402.host_node_id = 0: must be an integer in [1, 127]");
    EXPECT_EQ(error_of(kMin + "  drive_heartbeat_consumer_ms: 100\n"),
              "t.yaml: can.cia402.drive_heartbeat_consumer_ms = 100: must be > host_heartbeat_ms = 100 (3 x is usual)");
    EXPECT_EQ(error_of(kMin + "  host_heartbeat_ms: 0\n  drive_heartbeat_consumer_ms: 300\n"),
              "t.yaml: can.cia402.drive_heartbeat_consumer_ms = 300: needs host_heartbeat_ms > 0 (or set it to 0)");
    EXPECT_EQ(error_of(kMin + "  abort_connection: none\n"),
              "t.yaml: can.cia402.abort_connection = 'none': must be one of quick_stop, fault, disable_voltage, keep");
}

TEST(Cia402Yaml, ShippedVcanFile) {
    const Cia402Config c = load_shipped("cia402-vcan.yaml");
    EXPECT_EQ(c.mode, OperationMode::cyclic_sync_torque);
    EXPECT_EQ(c.wheel[0].node_id, 1);
    EXPECT_EQ(c.wheel[1].node_id, 2);
    EXPECT_EQ(c.wheel[1].direction, -1);
    EXPECT_DOUBLE_EQ(c.rated_torque_nm, 50.0);
    // The figure stated in the file's comment.
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(c, 1000.0), 706950.0);  // + the host heartbeat 65 × 10
    EXPECT_LE(cia402_bus_load_bits_per_s(c, 1000.0), 0.75 * 1e6);
}

TEST(Cia402Yaml, ShippedZlacFile) {
    const Cia402Config c = load_shipped("cia402-zlac-can0.yaml");
    EXPECT_EQ(c.mode, OperationMode::profile_torque);
    EXPECT_EQ(c.addressing, Addressing::subindex);
    EXPECT_EQ(c.wheel[0].node_id, c.wheel[1].node_id);
    EXPECT_EQ(c.wheel[0].channel, 1);
    EXPECT_EQ(c.wheel[1].channel, 0);
    EXPECT_EQ(c.shared_objects, kSharedControlword | kSharedStatusword | kSharedModeOfOperation);
    EXPECT_EQ(c.torque_unit, TorqueUnit::current);
    EXPECT_EQ(c.velocity_unit, VelocityUnit::rpm_0_1);
    EXPECT_DOUBLE_EQ(c.actual_current_a_per_unit, 0.1);
    // The figures stated in the file's comment: 500 Hz fits 70 % of 500 kbit/s, 1 kHz does not.
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(c, 500.0), 251300.0);  // with the host heartbeat
    EXPECT_LE(cia402_bus_load_bits_per_s(c, 500.0), 0.7 * 500000);
    Cia402Config at_1khz = c;
    at_1khz.tpdo_inhibit_100us = 10;
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(at_1khz, 1000.0), 501300.0);
    EXPECT_GT(cia402_bus_load_bits_per_s(at_1khz, 1000.0), 500000.0);
}

TEST(Cia402Yaml, FullZlacStyleSectionParses) {
    const Cia402Config c = parse_text(
        "cia402:\n"
        "  mode: profile_torque\n"
        "  wheels: {right: {node: 4, channel: 1}, left: {node: 4, channel: 0, direction: -1}}\n"
        "  addressing: subindex\n"
        "  shared_objects: {controlword: true, statusword: true, modes_of_operation: true, rated_torque: true}\n"
        "  velocity_unit: custom\n"
        "  velocity_rev_s_per_unit: 0.001\n"
        "  torque_unit: current\n"
        "  torque_constant_nm_per_a: 0.8\n"
        "  target_current_a_per_unit: 0.001\n"
        "  actual_current_a_per_unit: 0.1\n"
        "  max_torque_nm: 12\n"
        "  torque_feedback: false\n"
        "  tpdo_inhibit_100us: 20\n"
        "  tpdo_event_timer_ms: 10\n"
        "  feedback_timeout_ms: 50\n"
        "  startup_nmt: pre_operational\n"
        "  stop_command: disable_voltage\n"
        "  stop_nmt: none\n"
        "  stop_settle_ms: 5\n"
        "  disable_unused_tpdos: false\n"
        "  sdo_retries: 0\n"
        "  state_poll_ms: 1\n");
    EXPECT_EQ(c.shared_objects, kSharedAll);
    EXPECT_EQ(c.velocity_unit, VelocityUnit::custom);
    EXPECT_DOUBLE_EQ(c.velocity_rev_s_per_unit, 0.001);
    EXPECT_DOUBLE_EQ(c.torque_constant_nm_per_a, 0.8);
    EXPECT_FALSE(c.torque_feedback);
    EXPECT_EQ(c.startup_nmt, StartupNmt::pre_operational);
    EXPECT_EQ(c.stop_command, StopCommand::disable_voltage);
    EXPECT_EQ(c.stop_nmt, StopNmt::none);
    EXPECT_EQ(c.stop_settle_ms, 5u);
    EXPECT_FALSE(c.disable_unused_tpdos);
    EXPECT_EQ(c.sdo_retries, 0);
}

TEST(Cia402Yaml, UnknownKeysAreRejectedAtEveryLevel) {
    EXPECT_EQ(error_of(kMin + "  sync_period_us: 1000\n"), "t.yaml: can.cia402.sync_period_us: unknown key");
    EXPECT_EQ(error_of("cia402:\n  wheels:\n    right: {node: 1, dir: 1}\n    left: {node: 2}\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels.right.dir: unknown key");
    EXPECT_EQ(error_of("cia402:\n" + kWheels + "  max_torque_nm: 1\n  shared_objects: {controlwrd: true}\n"),
              "t.yaml: can.cia402.shared_objects.controlwrd: unknown key");
    EXPECT_EQ(error_of("cia402:\n  wheels:\n    right: {node: 1}\n    left: {node: 2}\n    middle: {node: 3}\n"
                       "  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels.middle: unknown key");
}

TEST(Cia402Yaml, ChoicesListWhatIsAllowed) {
    EXPECT_EQ(error_of(kMin + "  mode: csp\n"),
              "t.yaml: can.cia402.mode = 'csp': must be one of cyclic_synchronous_torque, profile_torque");
    EXPECT_EQ(error_of(kMin + "  addressing: channel\n"),
              "t.yaml: can.cia402.addressing = 'channel': must be one of offset_0x800, subindex");
    EXPECT_EQ(error_of(kMin + "  torque_unit: amps\n"),
              "t.yaml: can.cia402.torque_unit = 'amps': must be one of per_mille_rated, current");
    EXPECT_EQ(error_of(kMin + "  stop_nmt: off\n"),
              "t.yaml: can.cia402.stop_nmt = 'off': must be one of pre_operational, stopped, none");
}

TEST(Cia402Yaml, RangesAndTypes) {
    EXPECT_EQ(error_of("cia402:\n  wheels: {right: {node: 0}, left: {node: 2}}\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels.right.node = 0: must be an integer in [1, 127]");
    EXPECT_EQ(error_of("cia402:\n  wheels: {right: {node: 1}, left: {node: 128}}\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels.left.node = 128: must be an integer in [1, 127]");
    EXPECT_EQ(error_of("cia402:\n  wheels: {right: {node: 1, channel: 2}, left: {node: 2}}\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels.right.channel = 2: must be an integer in [0, 1]");
    EXPECT_EQ(error_of("cia402:\n  wheels: {right: {node: 1, direction: 0}, left: {node: 2}}\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels.right.direction = 0: must be 1 or -1 (-1 for a mirror-mounted motor)");
    EXPECT_EQ(error_of(kMin + "  gear_ratio: fast\n"),
              "t.yaml: can.cia402.gear_ratio = 'fast': not a number (must be > 0)");
    EXPECT_EQ(error_of(kMin + "  encoder_counts_per_rev: -4096\n"),
              "t.yaml: can.cia402.encoder_counts_per_rev = -4096: must be > 0");
    EXPECT_EQ(error_of(kMin + "  heartbeat_producer_ms: 70000\n"),
              "t.yaml: can.cia402.heartbeat_producer_ms = 70000: must be an integer in [0, 65535]");
    EXPECT_EQ(error_of(kMin + "  sdo_timeout_ms: 0\n"),
              "t.yaml: can.cia402.sdo_timeout_ms = 0: must be an integer in [1, 60000]");
    EXPECT_EQ(error_of(kMin + "  torque_feedback: yes please\n"),
              "t.yaml: can.cia402.torque_feedback = 'yes please': must be true or false");
    EXPECT_EQ(error_of(kMin + "  rated_torque_nm: -1\n"), "t.yaml: can.cia402.rated_torque_nm = -1: must be >= 0");
}

TEST(Cia402Yaml, RequiredKeys) {
    EXPECT_EQ(error_of("cia402:\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels: missing (a mapping with right: and left:, each {node, channel, direction})");
    EXPECT_EQ(
        error_of("cia402:\n  wheels: {right: {node: 1}}\n  max_torque_nm: 1\n"),
        "t.yaml: can.cia402.wheels.left.node: missing (each wheel needs node, and optionally channel and direction)");
    EXPECT_EQ(error_of("cia402:\n" + kWheels), "t.yaml: can.cia402.max_torque_nm: missing (a number > 0 is required)");
    EXPECT_EQ(error_of(kMin + "  torque_unit: current\n"),
              "t.yaml: can.cia402.torque_constant_nm_per_a: missing (a number > 0 is required)");
    EXPECT_EQ(error_of(kMin + "  velocity_unit: custom\n"),
              "t.yaml: can.cia402.velocity_rev_s_per_unit: missing (a number > 0 is required)");
}

TEST(Cia402Yaml, KeysOfTheOtherUnitAreErrors) {
    EXPECT_EQ(
        error_of(kMin + "  torque_unit: current\n  torque_constant_nm_per_a: 1\n  rated_torque_nm: 2\n"),
        "t.yaml: can.cia402.rated_torque_nm: only used with torque_unit: per_mille_rated (torque_unit is current)");
    EXPECT_EQ(error_of(kMin + "  torque_constant_nm_per_a: 1\n"),
              "t.yaml: can.cia402.torque_constant_nm_per_a: only used with torque_unit: current (torque_unit is "
              "per_mille_rated)");
    EXPECT_EQ(error_of(kMin + "  velocity_rev_s_per_unit: 1\n"),
              "t.yaml: can.cia402.velocity_rev_s_per_unit: only used with velocity_unit: custom (velocity_unit is "
              "counts_per_s)");
}

TEST(Cia402Yaml, CrossFieldRules) {
    EXPECT_EQ(error_of(kMin + "  heartbeat_timeout_ms: 100\n"),
              "t.yaml: can.cia402.heartbeat_timeout_ms = 100: must be > heartbeat_producer_ms = 100");
    EXPECT_EQ(error_of(kMin + "  heartbeat_producer_ms: 0\n"),
              "t.yaml: can.cia402.heartbeat_timeout_ms = 300: needs heartbeat_producer_ms > 0 (or set it to 0)");
    EXPECT_EQ(error_of("cia402:\n  wheels: {right: {node: 3}, left: {node: 3}}\n  max_torque_nm: 1\n"),
              "t.yaml: can.cia402.wheels: right and left are both node 3 channel 0: a dual-channel node needs "
              "channels 0 and 1");
    EXPECT_EQ(error_of(kMin + "  tpdo_inhibit_100us: 10\n"),
              "t.yaml: can.cia402.tpdo_inhibit_100us / tpdo_event_timer_ms: only for mode profile_torque (CST TPDOs "
              "follow SYNC)");
    EXPECT_EQ(error_of(kMin + "  mode: profile_torque\n  feedback_timeout_ms: 50\n"),
              "t.yaml: can.cia402.feedback_timeout_ms = 50: in profile_torque the TPDOs are event-driven, so it needs "
              "tpdo_event_timer_ms in [1, feedback_timeout_ms)");
    EXPECT_EQ(error_of(kMin + "  state_timeout_ms: 2\n"),
              "t.yaml: can.cia402.state_poll_ms = 2: must be < state_timeout_ms = 2");
}

TEST(Cia402Yaml, SectionMustBeAMapping) {
    EXPECT_EQ(error_of("cia402: 5\n"), "t.yaml: can.cia402: must be a mapping of keys to values, got 5");
}

}  // namespace
}  // namespace ddmr::cia402
