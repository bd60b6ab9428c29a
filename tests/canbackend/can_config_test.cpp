// The `can:` YAML section: the shipped files load, and every error names the key and the rule.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/cia402/descriptor.hpp"
#include "ddmr/cia402/driver.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/odrive/descriptor.hpp"

using ddmr::drivers::CanBackendConfig;
using ddmr::settings::ConfigError;
using ddmr::settings::YamlMap;

namespace {

const ddmr::odrive::OdriveCanSettings& od(const CanBackendConfig& c) {
    return ddmr::drivers::settings_of<ddmr::odrive::OdriveCanSettings>(c);
}
const ddmr::cia402::Cia402Config& ci(const CanBackendConfig& c) {
    return ddmr::drivers::settings_of<ddmr::cia402::Cia402Config>(c);
}

CanBackendConfig parse(const std::string& text) {
    const YAML::Node root = YAML::Load(text);
    YamlMap m(root["can"], "test.yaml", "can");
    return ddmr::drivers::parse_can_config(m);
}

CanBackendConfig parse_file(const std::string& rel) {
    const std::string file = std::string(DDMR_SOURCE_DIR) + "/" + rel;
    const YAML::Node root = ddmr::settings::load_yaml_file(file);
    EXPECT_EQ(root["backend"].as<std::string>(), "can");
    YamlMap m(root["can"], file, "can");
    return ddmr::drivers::parse_can_config(m);
}

// A valid odrive section; `extra` lines are appended inside `can:` (2-space indent).
std::string odrive_yaml(const std::string& extra = "", const std::string& wheels = "") {
    return "can:\n"
           "  interface: vcan0\n"
           "  protocol: odrive\n"
           "  virtual: true\n" +
           extra +
           (wheels.empty() ? "  wheels:\n"
                             "    right: {node_id: 0, direction: 1, gear_ratio: 1.0}\n"
                             "    left: {node_id: 1, direction: -1, gear_ratio: 1.0}\n"
                           : wheels);
}

// start-up waits are not reached (the driver is only built)
class NoClock final : public ddmr::hal::Clock {
public:
    std::int64_t now_ns() noexcept override { return 0; }
    std::int64_t wait_until(std::int64_t t) noexcept override { return t; }
};

std::string error_of(const std::string& text) {
    try {
        parse(text);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

TEST(CanConfig, ShippedVcanFileLoads) {
    const CanBackendConfig c = parse_file("config/odrive-vcan.yaml");
    EXPECT_EQ(c.interface, "vcan0");
    EXPECT_EQ(c.protocol, "odrive");
    EXPECT_TRUE(c.is_virtual);
    EXPECT_EQ(c.bitrate_bit_s, 1'000'000u);
    EXPECT_EQ(od(c).wheel[0].node_id, 0);
    EXPECT_EQ(od(c).wheel[0].direction, 1);
    EXPECT_EQ(od(c).wheel[1].node_id, 1);
    EXPECT_EQ(od(c).wheel[1].direction, -1);
    EXPECT_DOUBLE_EQ(od(c).odrive.encoder_rate_hz, 1000.0);
    EXPECT_DOUBLE_EQ(od(c).odrive.heartbeat_rate_hz, 100.0);
    EXPECT_EQ(od(c).odrive.firmware, ddmr::odrive::Firmware::v0_5);
    // the simulated drives' watchdog, longer than the HIL stalls of User-Mode Linux (the file says why)
    EXPECT_TRUE(od(c).odrive.watchdog_enabled);
    EXPECT_DOUBLE_EQ(od(c).odrive.watchdog_timeout_s, 0.2);
}

TEST(CanConfig, OdriveWatchdogKeys) {
    CanBackendConfig c = parse(odrive_yaml());
    EXPECT_FALSE(od(c).odrive.watchdog_enabled);
    EXPECT_DOUBLE_EQ(od(c).odrive.watchdog_timeout_s, 0.1);
    EXPECT_EQ(error_of(odrive_yaml("  odrive: {watchdog_enabled: true, watchdog_timeout_s: 0}\n")),
              "test.yaml: can.odrive.watchdog_timeout_s = 0: must be in (0, 60]");
}

TEST(CanConfig, ShippedCan0FileLoads) {
    const CanBackendConfig c = parse_file("config/odrive-can0.yaml");
    EXPECT_EQ(c.interface, "can0");
    EXPECT_FALSE(c.is_virtual);
    EXPECT_EQ(c.bitrate_bit_s, 1'000'000u);
    EXPECT_EQ(c.restart_ms, 100u);
    EXPECT_DOUBLE_EQ(c.max_bus_load, 0.7);
}

TEST(CanConfig, DefaultsFillWhatIsNotGiven) {
    const CanBackendConfig c = parse(odrive_yaml());
    EXPECT_EQ(c.bitrate_bit_s, 1'000'000u);
    EXPECT_DOUBLE_EQ(c.max_bus_load, 0.7);
    EXPECT_DOUBLE_EQ(od(c).odrive.heartbeat_rate_hz, 10.0);
    EXPECT_TRUE(od(c).odrive.estop_on_fault);
}

TEST(CanConfig, UnknownKeyIsRejected) {
    EXPECT_EQ(error_of(odrive_yaml("  bogus: 1\n")), "test.yaml: can.bogus: unknown key");
}

TEST(CanConfig, UnknownKeyInAWheelIsRejected) {
    const std::string w = "  wheels:\n    right: {node_id: 0, gear: 2}\n    left: {node_id: 1}\n";
    EXPECT_EQ(error_of(odrive_yaml("", w)), "test.yaml: can.wheels.right.gear: unknown key");
}

TEST(CanConfig, UnknownKeyInTheOdriveSectionIsRejected) {
    EXPECT_EQ(error_of(odrive_yaml("  odrive: {encoder_rate_ms: 1}\n")),
              "test.yaml: can.odrive.encoder_rate_ms: unknown key");
}

TEST(CanConfig, BusLoadShareOutOfRange) {
    EXPECT_EQ(error_of(odrive_yaml("  max_bus_load: 1.5\n")), "test.yaml: can.max_bus_load = 1.5: must be in (0, 1]");
    EXPECT_EQ(error_of(odrive_yaml("  max_bus_load: 0\n")), "test.yaml: can.max_bus_load = 0: must be in (0, 1]");
}

TEST(CanConfig, StopTimeoutDefaultsTo500MsAndReachesTheDrivers) {
    EXPECT_DOUBLE_EQ(parse(odrive_yaml()).stop_timeout_s, 0.5);
    const CanBackendConfig c = parse(odrive_yaml("  stop_timeout_s: 1.5\n"));
    EXPECT_DOUBLE_EQ(c.stop_timeout_s, 1.5);
    EXPECT_EQ(ddmr::odrive::to_odrive_config(c).stop_timeout_ns, 1'500'000'000);
}

TEST(CanConfig, StopTimeoutOutOfRangeOrShorterThanAHeartbeat) {
    EXPECT_EQ(error_of(odrive_yaml("  stop_timeout_s: 0\n")), "test.yaml: can.stop_timeout_s = 0: must be in (0, 10]");
    EXPECT_EQ(error_of(odrive_yaml("  stop_timeout_s: 11\n")),
              "test.yaml: can.stop_timeout_s = 11: must be in (0, 10]");
    // 10 Hz heartbeats: a 50 ms stop could never see the idle heartbeat that confirms it.
    EXPECT_NE(error_of(odrive_yaml("  stop_timeout_s: 0.05\n"))
                  .find("stop timeout must be longer than one heartbeat period (a heartbeat confirms the stop)"),
              std::string::npos)
        << error_of(odrive_yaml("  stop_timeout_s: 0.05\n"));
}

TEST(CanConfig, MaxConsecutiveTxDropsDefaultsToFiveAndReachesBothDrivers) {
    EXPECT_EQ(parse(odrive_yaml()).max_consecutive_tx_drops, 5u);
    const CanBackendConfig c = parse(odrive_yaml("  max_consecutive_tx_drops: 12\n"));
    EXPECT_EQ(c.max_consecutive_tx_drops, 12u);
    EXPECT_EQ(ddmr::odrive::to_odrive_config(c).max_consecutive_tx_drops, 12u);
    EXPECT_EQ(ddmr::odrive::to_odrive_config(parse(odrive_yaml())).max_consecutive_tx_drops, 5u);
    const CanBackendConfig k = parse(
        "can:\n  interface: can0\n  protocol: cia402\n  max_consecutive_tx_drops: 3\n"
        "  cia402:\n    wheels: {right: {node: 3}, left: {node: 4}}\n    rated_torque_nm: 2.0\n    max_torque_nm: "
        "10.0\n");
    ddmr::can::FakeBus bus;
    NoClock clock;
    const auto drv = ddmr::cia402::kProtocol.make_driver(k, bus, clock);
    EXPECT_EQ(static_cast<ddmr::cia402::Cia402WheelDrives&>(*drv).config().max_consecutive_tx_drops, 3u);
    EXPECT_EQ(error_of(odrive_yaml("  max_consecutive_tx_drops: 0\n")),
              "test.yaml: can.max_consecutive_tx_drops = 0: must be an integer in [1, 1000]");
    EXPECT_EQ(error_of(odrive_yaml("  max_consecutive_tx_drops: 2.5\n")),
              "test.yaml: can.max_consecutive_tx_drops = '2.5': must be an integer in [1, 1000]");
}

// The drive torque limit each protocol states from its own settings (docs/safety.md, "Limits
// that must agree"): CiA 402 its clamp, ODrive the smaller stated axis limit × gear ratio.
TEST(CanConfig, EachProtocolStatesItsDriveTorqueLimit) {
    const CanBackendConfig k = parse(
        "can:\n  interface: can0\n  protocol: cia402\n"
        "  cia402:\n    wheels: {right: {node: 3}, left: {node: 4}}\n    rated_torque_nm: 2.0\n    max_torque_nm: "
        "15\n");
    const ddmr::drivers::DriveTorqueLimit lk = ddmr::cia402::kProtocol.drive_torque_limit(k);
    EXPECT_DOUBLE_EQ(lk.nm, 15.0);
    EXPECT_EQ(lk.source, "can.cia402.max_torque_nm = 15");

    const ddmr::drivers::DriveTorqueLimit none = ddmr::odrive::kProtocol.drive_torque_limit(parse(odrive_yaml()));
    EXPECT_EQ(none.nm, 0.0);  // not stated: nothing to compare
    const CanBackendConfig one =
        parse(odrive_yaml("",
                          "  wheels:\n"
                          "    right: {node_id: 0, gear_ratio: 8, motor_torque_limit_nm: 1.5}\n"
                          "    left: {node_id: 1, direction: -1, gear_ratio: 8}\n"));
    EXPECT_DOUBLE_EQ(od(one).wheel[0].motor_torque_limit_nm, 1.5);
    const ddmr::drivers::DriveTorqueLimit l1 = ddmr::odrive::kProtocol.drive_torque_limit(one);
    EXPECT_DOUBLE_EQ(l1.nm, 12.0);
    EXPECT_EQ(l1.source, "can.wheels.right.motor_torque_limit_nm = 1.5 × gear_ratio 8");
    const CanBackendConfig both =
        parse(odrive_yaml("",
                          "  wheels:\n"
                          "    right: {node_id: 0, gear_ratio: 8, motor_torque_limit_nm: 1.5}\n"
                          "    left: {node_id: 1, direction: -1, gear_ratio: 10, motor_torque_limit_nm: 1.0}\n"));
    const ddmr::drivers::DriveTorqueLimit l2 = ddmr::odrive::kProtocol.drive_torque_limit(both);
    EXPECT_DOUBLE_EQ(l2.nm, 10.0);
    EXPECT_EQ(l2.source, "can.wheels.left.motor_torque_limit_nm = 1 × gear_ratio 10");
    EXPECT_EQ(error_of(odrive_yaml("",
                                   "  wheels:\n    right: {node_id: 0, motor_torque_limit_nm: -1}\n"
                                   "    left: {node_id: 1}\n")),
              "test.yaml: can.wheels.right.motor_torque_limit_nm = -1: must be >= 0");
}

TEST(CanConfig, BitrateOutOfRange) {
    EXPECT_EQ(error_of(odrive_yaml("  bitrate_bit_s: 2000000\n")),
              "test.yaml: can.bitrate_bit_s = 2000000: must be an integer in [10000, 1000000]");
}

TEST(CanConfig, BadProtocol) {
    const std::string y = "can:\n  interface: can0\n  protocol: canopen\n";
    EXPECT_EQ(error_of(y), "test.yaml: can.protocol = 'canopen': must be one of odrive, cia402");
}

TEST(CanConfig, MissingProtocolAndInterface) {
    EXPECT_EQ(error_of("can:\n  interface: can0\n"),
              "test.yaml: can.protocol: missing (one of odrive, cia402 is required)");
    EXPECT_NE(error_of("can:\n  protocol: odrive\n").find("test.yaml: can.interface: missing"), std::string::npos);
}

TEST(CanConfig, InterfaceNameTooLong) {
    EXPECT_NE(error_of("can:\n  interface: a_name_far_too_long0\n  protocol: odrive\n")
                  .find("can.interface = 'a_name_far_too_long0': must be an interface name of 1 to 15 characters"),
              std::string::npos);
}

TEST(CanConfig, WheelValuesAreChecked) {
    EXPECT_EQ(error_of(odrive_yaml("", "  wheels:\n    right: {node_id: 64}\n    left: {node_id: 1}\n")),
              "test.yaml: can.wheels.right.node_id = 64: must be an integer in [0, 63]");
    EXPECT_EQ(error_of(odrive_yaml("", "  wheels:\n    right: {node_id: 0}\n    left: {node_id: 1, direction: 0}\n")),
              "test.yaml: can.wheels.left.direction = 0: must be 1 or -1");
    EXPECT_EQ(error_of(odrive_yaml("", "  wheels:\n    right: {node_id: 0, gear_ratio: -2}\n    left: {node_id: 1}\n")),
              "test.yaml: can.wheels.right.gear_ratio = -2: must be > 0");
    EXPECT_EQ(error_of(odrive_yaml("", "  wheels:\n    right: {node_id: 3}\n    left: {node_id: 3}\n")),
              "test.yaml: can.wheels.left.node_id = 3: must differ from wheels.right.node_id");
    EXPECT_EQ(error_of(odrive_yaml("", "  wheels:\n    right: {node_id: 0}\n")), "test.yaml: can.wheels.left: missing");
    EXPECT_EQ(error_of(odrive_yaml("", "  wheels:\n    right: {direction: 1}\n    left: {node_id: 1}\n")),
              "test.yaml: can.wheels.right.node_id: missing (an integer in [0, 63] is required)");
}

TEST(CanConfig, WheelsAreRequiredForOdrive) {
    EXPECT_EQ(error_of("can:\n  interface: can0\n  protocol: odrive\n"),
              "test.yaml: can.wheels: missing (wheels.right and wheels.left with node_id are required)");
}

TEST(CanConfig, BadFirmwareAndBadBoolean) {
    EXPECT_EQ(error_of(odrive_yaml("  odrive: {firmware: '0.4'}\n")),
              "test.yaml: can.odrive.firmware = '0.4': must be one of 0.5, 0.6");
    EXPECT_EQ(error_of("can:\n  interface: vcan0\n  protocol: odrive\n  virtual: yes\n"),
              "test.yaml: can.virtual = 'yes': must be true or false");
}

TEST(CanConfig, TimeoutsMustCoverTheDrivesPeriods) {
    EXPECT_NE(
        error_of(odrive_yaml("  odrive: {heartbeat_rate_hz: 10, heartbeat_timeout_s: 0.05}\n"))
            .find("test.yaml: can.odrive.heartbeat_timeout_s = 0.050000: must be longer than one heartbeat period"),
        std::string::npos);
    EXPECT_NE(error_of(odrive_yaml("  feedback_timeout_s: 0.01\n  odrive: {encoder_rate_hz: 50}\n"))
                  .find("test.yaml: can.feedback_timeout_s = 0.010000: must be longer than one encoder period"),
              std::string::npos);
    EXPECT_EQ(error_of(odrive_yaml("  start_timeout_s: 0\n")),
              "test.yaml: can.start_timeout_s = 0: must be in (0, 60]");
}

TEST(CanConfig, SectionsOfTheOtherProtocolAreRejected) {
    EXPECT_EQ(error_of(odrive_yaml("  cia402: {mode: profile_torque}\n")),
              "test.yaml: can.cia402: only used with protocol cia402 (protocol is odrive, whose keys are can.wheels, "
              "can.odrive, can.start_timeout_s, can.feedback_timeout_s)");
    EXPECT_EQ(error_of("can:\n  interface: can0\n  protocol: cia402\n  wheels: {}\n"),
              "test.yaml: can.wheels: only used with protocol odrive (protocol is cia402, whose keys are can.cia402)");
    EXPECT_EQ(error_of("can:\n  interface: can0\n  protocol: cia402\n  odrive: {}\n"),
              "test.yaml: can.odrive: only used with protocol odrive (protocol is cia402, whose keys are can.cia402)");
}

TEST(CanConfig, Cia402SectionGoesToTheCia402Parser) {
    const CanBackendConfig c = parse(
        "can:\n  interface: can0\n  protocol: cia402\n  bitrate_bit_s: 500000\n"
        "  cia402:\n    wheels: {right: {node: 3}, left: {node: 4, direction: -1}}\n"
        "    gear_ratio: 8.0\n    rated_torque_nm: 2.0\n    max_torque_nm: 10.0\n");
    EXPECT_EQ(c.protocol, "cia402");
    EXPECT_EQ(c.bitrate_bit_s, 500'000u);
    EXPECT_EQ(ci(c).wheel[0].node_id, 3);
    EXPECT_EQ(ci(c).wheel[1].node_id, 4);
    EXPECT_EQ(ci(c).wheel[1].direction, -1);
    EXPECT_DOUBLE_EQ(ci(c).gear_ratio, 8.0);
    EXPECT_DOUBLE_EQ(ci(c).rated_torque_nm, 2.0);
    // the settings are the protocol's own type: asking for another protocol's is an error
    EXPECT_THROW((void)od(c), ddmr::drivers::CanBackendError);
    // its own errors come through with the full key path
    EXPECT_EQ(error_of("can:\n  interface: can0\n  protocol: cia402\n"
                       "  cia402:\n    wheels: {right: {node: 3}, left: {node: 4}}\n    max_torque_nm: 10.0\n"
                       "    rated_torque_nm: 2.0\n    bogus_key: 1\n"),
              "test.yaml: can.cia402.bogus_key: unknown key");
    EXPECT_NE(error_of("can:\n  interface: can0\n  protocol: cia402\n").find("test.yaml: can.cia402.wheels: missing"),
              std::string::npos);
}

TEST(CanConfig, TheProtocolTableKnowsTheBuiltInProtocols) {
    EXPECT_EQ(ddmr::drivers::protocol_list(), "odrive, cia402");
    EXPECT_EQ(ddmr::drivers::find_protocol("odrive"), &ddmr::odrive::kProtocol);
    EXPECT_EQ(ddmr::drivers::find_protocol("cia402"), &ddmr::cia402::kProtocol);
    EXPECT_EQ(ddmr::drivers::find_protocol("canopen"), nullptr);
    CanBackendConfig c;
    c.protocol = "canopen";
    try {
        (void)ddmr::drivers::protocol_of(c);
        ADD_FAILURE() << "no error";
    } catch (const ddmr::drivers::CanBackendError& e) {
        EXPECT_STREQ(e.what(), "can0: unknown protocol 'canopen' (known: odrive, cia402)");
    }
}
