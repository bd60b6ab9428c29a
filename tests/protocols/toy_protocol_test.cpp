// A protocol registered in a test — tests/protocols/toy_protocol.hpp, a real codec, driver
// and emulator — is known to everything that asks the protocol table: the `can:` parser (its
// keys, its errors, other protocols' keys), the bus budget, the backend's driver factory
// (ProtocolDescriptor::make_driver: here on a LoopbackBus instead of a socket) and the
// sim-node's emulator factory; and the built-in protocols' keys are refused in its section.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "ddmr/can/loopback_bus.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/sim/can_emulators.hpp"
#include "ddmr/sim/sim_node.hpp"
#include "ddmr/tools/cli.hpp"
#include "toy_protocol.hpp"

using namespace ddmr;

namespace {

// Registered once for the whole binary (the table is process-wide).
const bool kRegistered = [] {
    drivers::register_protocol(toy::kProtocol);
    sim::register_emulator(toy::kEmulator);
    return true;
}();

const std::string kToy =
    "can:\n  interface: vcan0\n  protocol: toy\n  virtual: true\n"
    "  toy:\n    wheels: {right: {node: 3}, left: {node: 4, direction: -1}}\n"
    "    feedback_rate_hz: 1000\n    heartbeat_rate_hz: 20\n    heartbeat_timeout_s: 0.2\n    feedback_timeout_s: "
    "0.02\n";

drivers::CanBackendConfig parse(const std::string& text) {
    const YAML::Node root = YAML::Load(text);
    settings::YamlMap m(root["can"], "t.yaml", "can");
    return drivers::parse_can_config(m);
}
std::string error_of(const std::string& text) {
    try {
        parse(text);
    } catch (const settings::ConfigError& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

TEST(ToyCodec, FramesByteForByte) {
    EXPECT_TRUE(kRegistered);
    const can::CanFrame t = toy::encode_torque(3, -1234);  // 0xFB2E
    EXPECT_EQ(t.id, 0x203u);
    ASSERT_EQ(t.dlc, 2);
    EXPECT_EQ(t.data[0], 0x2E);
    EXPECT_EQ(t.data[1], 0xFB);
    can::CanFrame f{};
    f.id = 0x304;
    f.dlc = 8;
    const std::uint8_t bytes[8] = {0x40, 0x42, 0x0F, 0x00,
                                   0x18, 0xFC, 0x03, 0x00};  // 1e6 µrad, -1000 mrad/s, enabled+fault
    for (int i = 0; i < 8; ++i) f.data[i] = bytes[i];
    toy::Feedback v;
    ASSERT_TRUE(toy::decode_feedback(f, v));
    EXPECT_EQ(v.angle_urad, 1'000'000);
    EXPECT_EQ(v.velocity_mrad_s, -1000);
    EXPECT_EQ(v.status, 3);
    f.dlc = 7;
    EXPECT_FALSE(toy::decode_feedback(f, v));
}

TEST(ToyRegistry, TheParserKnowsItsKeysAndItsErrors) {
    const drivers::CanBackendConfig c = parse(kToy);
    EXPECT_EQ(c.protocol, "toy");
    const toy::Settings& s = drivers::settings_of<toy::Settings>(c);
    EXPECT_EQ(s.node[0], 3);
    EXPECT_EQ(s.node[1], 4);
    EXPECT_EQ(s.direction[1], -1);
    EXPECT_DOUBLE_EQ(s.heartbeat_rate_hz, 20.0);
    // an unknown protocol lists every known one, the registered one included
    EXPECT_EQ(error_of("can:\n  interface: can0\n  protocol: canopen\n"),
              "t.yaml: can.protocol = 'canopen': must be one of odrive, cia402, toy");
    EXPECT_EQ(error_of(kToy + "    bogus: 1\n"), "t.yaml: can.toy.bogus: unknown key");
    EXPECT_EQ(error_of(kToy + "  wheels: {}\n"),
              "t.yaml: can.wheels: only used with protocol odrive (protocol is toy, whose keys are can.toy)");
    EXPECT_EQ(error_of(kToy + "  cia402: {}\n"),
              "t.yaml: can.cia402: only used with protocol cia402 (protocol is toy, whose keys are can.toy)");
    EXPECT_EQ(error_of("can:\n  interface: can0\n  protocol: cia402\n  toy: {}\n"),
              "t.yaml: can.toy: only used with protocol toy (protocol is cia402, whose keys are can.cia402)");
}

TEST(ToyRegistry, TheBusBudgetIsItsOwn) {
    drivers::CanBackendConfig c = parse(kToy);
    // tx 2 × 79 bit × 1000 Hz = 158,000; rx 2 × (135 × 1000 + 55 × 20) = 272,200 (worst-case stuffed frames)
    const drivers::BusBudget b = drivers::can_bus_budget(c, 1000.0);
    EXPECT_DOUBLE_EQ(b.tx_bits_per_s, 2.0 * can::worst_case_frame_bits(2) * 1000.0);
    EXPECT_DOUBLE_EQ(b.rx_bits_per_s,
                     2.0 * (can::worst_case_frame_bits(8) * 1000.0 + can::worst_case_frame_bits(1) * 20.0));
    EXPECT_DOUBLE_EQ(b.bits_per_s, b.tx_bits_per_s + b.rx_bits_per_s);
    EXPECT_NO_THROW(drivers::check_bus_budget(c, 1000.0));
    c.bitrate_bit_s = 250'000;
    EXPECT_THROW(drivers::check_bus_budget(c, 1000.0), drivers::CanBackendError);
    // its own validation runs in the budget (and in the factory) too
    drivers::settings_of<toy::Settings>(c).feedback_timeout_s = 0.0005;
    EXPECT_THROW((void)drivers::can_bus_budget(c, 1000.0), drivers::CanBackendError);
    // the factory goes as far as the (absent) link with it
    c = parse(kToy);
    c.interface = "ddmrnocan0";
    try {
        (void)drivers::make_can_wheel_drives(c, 1000.0);
        ADD_FAILURE() << "opened";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("ddmrnocan0"), std::string::npos) << e.what();
    }
}

TEST(ToyRegistry, DriverAndEmulatorFromTheTablesRunTheRobotAndSuperviseIt) {
    const drivers::CanBackendConfig c = parse(kToy);
    const drivers::ProtocolDescriptor& p = drivers::protocol_of(c);
    EXPECT_EQ(p.rx_ids(c), (std::vector<std::uint32_t>{0x303, 0x703, 0x304, 0x704}));
    EXPECT_EQ(p.bench_overrides(500.0), "can: {toy: {heartbeat_timeout_s: 1.0, feedback_timeout_s: 1.0}}\n");

    sim::SimRobot robot(sim::PlantConfig{}, sim::SensorConfig{});
    const std::unique_ptr<sim::DriveEmulator> emu = sim::make_drive_emulator(c);
    ASSERT_STREQ(emu->protocol(), "toy");
    EXPECT_TRUE(emu->is_feedback_frame(toy::encode_feedback(3, {})));
    EXPECT_FALSE(emu->is_feedback_frame(toy::encode_heartbeat(3, 0)));
    can::LoopbackBus bus;
    sim::FaultSwitches faults;
    faults.drive_error_at_s = 1.0;
    faults.drive_error_wheel = 1;
    sim::SimNode node(robot, *emu, bus.drives(), faults);
    sim::CoSimClock clock(node, 2000.0);
    const std::unique_ptr<hal::WheelDrives> drv = p.make_driver(c, bus.host(), clock);

    const hal::StartResult sr = drv->start();
    ASSERT_TRUE(sr.ok) << sr.message;
    hal::DriveFeedback fb{};
    hal::LinkStatus ls{};
    std::int64_t t = clock.now_ns();
    auto cycle = [&](double r, double l) {
        t = clock.wait_until(t + 1'000'000);
        ls = drv->read(t, fb);
        hal::TorqueCommand cmd;
        cmd.torque_nm[0] = r;
        cmd.torque_nm[1] = l;
        drv->write(t, cmd);
    };
    for (int k = 0; k < 500; ++k) cycle(2.0, 2.0);  // 0.5 s of forward torque
    for (int w = 0; w < 2; ++w) {
        EXPECT_TRUE(fb.wheel[w].valid) << w;
        EXPECT_FALSE(fb.wheel[w].fault) << w;
        EXPECT_GT(fb.wheel[w].velocity_rad_s, 0.1) << w;  // both wheels forward, the mirrored one too
        EXPECT_GE(fb.wheel[w].age_ns, 0) << w;
        EXPECT_LT(fb.wheel[w].age_ns, 2'000'000) << w;
    }
    EXPECT_NEAR(emu->status().commanded_torque_nm[0], 2.0, 1e-3);
    EXPECT_NEAR(emu->status().commanded_torque_nm[1], 2.0, 1e-3);
    EXPECT_EQ(ls.rx_ignored, 0u);

    // The left drive reports an error at 1 s: a latched drive_error, and 0 Nm to both wheels.
    for (int k = 0; k < 700; ++k) cycle(2.0, 2.0);
    EXPECT_TRUE(fb.wheel[1].fault);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::drive_error);
    EXPECT_EQ(fb.wheel[1].error, 0x42u);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);  // the sound wheel got 0 Nm too
    drv->stop();
}

TEST(ToyRegistry, SilentDrivesAreAFeedbackLossThroughTheSharedSupervision) {
    const drivers::CanBackendConfig c = parse(kToy);
    sim::SimRobot robot(sim::PlantConfig{}, sim::SensorConfig{});
    const std::unique_ptr<sim::DriveEmulator> emu = sim::make_drive_emulator(c);
    can::LoopbackBus bus;
    sim::FaultSwitches faults;
    faults.stop_answering_at_s = 0.3;
    sim::SimNode node(robot, *emu, bus.drives(), faults);
    sim::CoSimClock clock(node, 2000.0);
    const std::unique_ptr<hal::WheelDrives> drv = drivers::protocol_of(c).make_driver(c, bus.host(), clock);
    ASSERT_TRUE(drv->start().ok);
    hal::DriveFeedback fb{};
    std::int64_t t = clock.now_ns();
    double tripped_s = -1.0;
    hal::DriveFault first_kind = hal::DriveFault::none;
    for (int k = 0; k < 600; ++k) {
        t = clock.wait_until(t + 1'000'000);
        (void)drv->read(t, fb);
        if (tripped_s < 0.0 && fb.wheel[0].fault) {
            tripped_s = static_cast<double>(t) * 1e-9;
            first_kind = fb.wheel[0].fault_kind;
        }
        drv->write(t, hal::TorqueCommand{});
    }
    EXPECT_EQ(first_kind, hal::DriveFault::feedback_lost);  // 20 ms, before the 200 ms heartbeat timeout
    EXPECT_NEAR(tripped_s, 0.3 + 0.02, 0.003);
    // later the heartbeat timeout latches too, and the protocol's table ranks it first
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::heartbeat_lost);
    EXPECT_TRUE(fb.wheel[1].fault);
}

TEST(ToyRegistry, ANameIsRegisteredOnce) {
    EXPECT_THROW(drivers::register_protocol(toy::kProtocol), drivers::CanBackendError);
    EXPECT_THROW(sim::register_emulator(toy::kEmulator), std::invalid_argument);
}

TEST(ToyRegistry, EveryProtocolOfTheTableHasSimulatedDrives) {
    // The drivers' table and the sim side's are keyed by the same names: a protocol without an
    // emulator could not run behind `ddmr sim-node` or in the HIL stage.
    const std::vector<std::string> protocols = drivers::protocol_names();
    const std::vector<std::string> emulators = sim::emulator_names();
    EXPECT_EQ(protocols, emulators);
    for (const char* builtin : {"odrive", "cia402", "toy"})
        EXPECT_NE(std::find(protocols.begin(), protocols.end(), builtin), protocols.end()) << builtin;
}

TEST(ToyRegistry, TheCommandLineTakesItsNameFromTheTable) {
    tools::CommandLine cl;
    const tools::CliOutcome ok =
        tools::parse_command_line({"sim-node", "--protocol", "toy"}, {"config", "plot.py"}, cl);
    EXPECT_EQ(ok.exit_code, -1) << ok.text;
    EXPECT_EQ(cl.sim_node.protocol, std::optional<std::string>("toy"));
    tools::CommandLine bad;
    const tools::CliOutcome refused =
        tools::parse_command_line({"sim-node", "--protocol", "canopen"}, {"config", "plot.py"}, bad);
    EXPECT_EQ(refused.exit_code, 2);
    EXPECT_NE(refused.text.find("'canopen' is not one of odrive, cia402, toy"), std::string::npos) << refused.text;
}
