// The protocols' preflight entries (ddmr/drivers/preflight.hpp, `ddmr check`): the pure frame
// classifiers against hand-written frames from docs/can-protocols.md, and what each protocol's
// configuration makes the check expect.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/cia402/descriptor.hpp"
#include "ddmr/cia402/preflight.hpp"
#include "ddmr/odrive/descriptor.hpp"
#include "ddmr/odrive/preflight.hpp"

namespace {

using ddmr::can::CanFrame;
using ddmr::drivers::FrameKind;

// "021#0008000001000081" (candump's compact form) → a frame.
CanFrame frame(const std::string& s) {
    CanFrame f;
    const auto hash = s.find('#');
    f.id = static_cast<std::uint32_t>(std::stoul(s.substr(0, hash), nullptr, 16));
    const std::string d = s.substr(hash + 1);
    if (d == "R") {
        f.rtr = true;
        f.dlc = 8;
        return f;
    }
    f.dlc = static_cast<std::uint8_t>(d.size() / 2);
    for (std::size_t i = 0; i < f.dlc; ++i)
        f.data[i] = static_cast<std::uint8_t>(std::stoul(d.substr(2 * i, 2), nullptr, 16));
    return f;
}

// ---- ODrive CAN Simple (docs/can-protocols.md §1) ----

TEST(OdrivePreflight, HeartbeatWithTheWatchdogBitIsHostLossNotADriveError) {
    // The doc's example: 0.5, node 1, axis error 0x800 (WATCHDOG_TIMER_EXPIRED), idle, flags.
    const auto c = ddmr::odrive::classify_frame(frame("021#0008000001000081"), ddmr::odrive::Firmware::v0_5);
    EXPECT_EQ(c.kind, FrameKind::heartbeat);
    EXPECT_EQ(c.node, 1);
    EXPECT_EQ(c.state, 1u);  // idle
    EXPECT_TRUE(c.state_idle);
    EXPECT_EQ(c.error, 0x800u);
    EXPECT_TRUE(c.host_lost);
    EXPECT_FALSE(c.drive_error);
}

TEST(OdrivePreflight, OtherErrorBitsAreADriveError) {
    // node 0, MOTOR_FAILED 0x40, idle (0.5)
    const auto c = ddmr::odrive::classify_frame(frame("001#4000000001000000"), ddmr::odrive::Firmware::v0_5);
    EXPECT_EQ(c.kind, FrameKind::heartbeat);
    EXPECT_EQ(c.node, 0);
    EXPECT_TRUE(c.drive_error);
    EXPECT_FALSE(c.host_lost);
    // both: watchdog + estop requested 0x4000
    const auto b = ddmr::odrive::classify_frame(frame("001#0048000001000000"), ddmr::odrive::Firmware::v0_5);
    EXPECT_TRUE(b.drive_error);
    EXPECT_TRUE(b.host_lost);
}

TEST(OdrivePreflight, ClosedLoopIsNotIdle) {
    const auto c = ddmr::odrive::classify_frame(frame("021#0000000008000000"), ddmr::odrive::Firmware::v0_5);
    EXPECT_EQ(c.kind, FrameKind::heartbeat);
    EXPECT_EQ(c.state, 8u);
    EXPECT_FALSE(c.state_idle);
    EXPECT_EQ(c.error, 0u);
    EXPECT_FALSE(c.drive_error);
    EXPECT_FALSE(c.host_lost);
}

TEST(OdrivePreflight, Firmware06WatchdogBit) {
    // 0.6: WATCHDOG_TIMER_EXPIRED 0x01000000, idle, procedure result 3 (disarmed)
    const auto c = ddmr::odrive::classify_frame(frame("021#0000000101030000"), ddmr::odrive::Firmware::v0_6);
    EXPECT_EQ(c.kind, FrameKind::heartbeat);
    EXPECT_TRUE(c.host_lost);
    EXPECT_FALSE(c.drive_error);
    // the same bits read as 0.5 are not the watchdog
    const auto d = ddmr::odrive::classify_frame(frame("021#0000000101000000"), ddmr::odrive::Firmware::v0_5);
    EXPECT_FALSE(d.host_lost);
    EXPECT_TRUE(d.drive_error);
}

TEST(OdrivePreflight, FeedbackHostCommandsAndPolls) {
    const auto e = ddmr::odrive::classify_frame(frame("029#0000803F000020C0"), ddmr::odrive::Firmware::v0_5);
    EXPECT_EQ(e.kind, FrameKind::feedback);
    EXPECT_EQ(e.node, 1);
    // host → drive: Set_Input_Torque, Set_Axis_State, Clear_Errors; a remote poll
    for (const char* s : {"02E#0000C03F", "027#08000000", "038#", "029#R"})
        EXPECT_EQ(ddmr::odrive::classify_frame(frame(s), ddmr::odrive::Firmware::v0_5).kind, FrameKind::none) << s;
    // a heartbeat of the wrong length is nothing we trust
    EXPECT_EQ(ddmr::odrive::classify_frame(frame("021#00000000"), ddmr::odrive::Firmware::v0_5).kind, FrameKind::none);
    EXPECT_EQ(ddmr::odrive::frame_node(frame("02E#0000C03F")), 1);
    EXPECT_EQ(ddmr::odrive::frame_node(frame("7E1#00")), 63);
}

TEST(OdrivePreflight, ExpectFromTheConfiguration) {
    ddmr::odrive::OdriveCanSettings s;
    s.wheel[0].node_id = 3;
    s.wheel[1].node_id = 4;
    s.odrive.heartbeat_rate_hz = 50.0;
    s.odrive.watchdog_enabled = true;
    s.odrive.watchdog_timeout_s = 0.25;
    const auto cfg = ddmr::odrive::odrive_can_config(s);
    const auto* p = ddmr::odrive::kProtocol.preflight;
    ASSERT_NE(p, nullptr);
    const auto e = p->expect(cfg);
    EXPECT_EQ(e.node[0], 3);
    EXPECT_EQ(e.node[1], 4);
    EXPECT_DOUBLE_EQ(e.heartbeat_hz, 50.0);
    EXPECT_FALSE(e.heartbeat_set_at_start);
    EXPECT_TRUE(e.host_loss_configured);
    EXPECT_DOUBLE_EQ(e.host_loss_timeout_s, 0.25);
    EXPECT_EQ(e.host_node, -1);
    EXPECT_STREQ(p->state_name(8), "closed_loop_control");
    // The descriptor's classify reads the firmware from the configuration.
    s.odrive.firmware = ddmr::odrive::Firmware::v0_6;
    const auto cfg6 = ddmr::odrive::odrive_can_config(s);
    EXPECT_TRUE(p->classify(cfg6, frame("021#0000000101030000")).host_lost);
    EXPECT_FALSE(p->classify(cfg, frame("021#0000000101030000")).host_lost);
}

// ---- CANopen CiA 402 (docs/can-protocols.md §2) ----

TEST(Cia402Preflight, HeartbeatAndBootUp) {
    const auto h = ddmr::cia402::classify_frame(frame("701#05"));
    EXPECT_EQ(h.kind, FrameKind::heartbeat);
    EXPECT_EQ(h.node, 1);
    EXPECT_EQ(h.state, 0x05u);
    EXPECT_FALSE(h.state_idle);  // operational
    const auto p = ddmr::cia402::classify_frame(frame("702#7F"));
    EXPECT_EQ(p.kind, FrameKind::heartbeat);
    EXPECT_EQ(p.node, 2);
    EXPECT_TRUE(p.state_idle);  // pre-operational
    const auto b = ddmr::cia402::classify_frame(frame("702#00"));
    EXPECT_EQ(b.kind, FrameKind::boot_up);
    EXPECT_EQ(b.node, 2);
    // the host's own heartbeat (node 127) is classified as a node's: the check knows the host id
    EXPECT_EQ(ddmr::cia402::classify_frame(frame("77F#05")).node, 127);
}

TEST(Cia402Preflight, EmcyHeartbeatLostIsHostLoss) {
    const auto c = ddmr::cia402::classify_frame(frame("081#3081110000000000"));
    EXPECT_EQ(c.kind, FrameKind::emergency);
    EXPECT_EQ(c.node, 1);
    EXPECT_EQ(c.error, 0x8130u);
    EXPECT_TRUE(c.host_lost);
    EXPECT_FALSE(c.drive_error);
}

TEST(Cia402Preflight, EmcyOverCurrentIsADriveErrorAndZeroAReset) {
    const auto c = ddmr::cia402::classify_frame(frame("081#1023030000000000"));
    EXPECT_EQ(c.kind, FrameKind::emergency);
    EXPECT_EQ(c.error, 0x2310u);
    EXPECT_TRUE(c.drive_error);
    EXPECT_FALSE(c.host_lost);
    const auto r = ddmr::cia402::classify_frame(frame("082#0000000000000000"));
    EXPECT_EQ(r.kind, FrameKind::emergency);
    EXPECT_EQ(r.node, 2);
    EXPECT_FALSE(r.drive_error);
}

TEST(Cia402Preflight, HostFramesAreNone) {
    // NMT reset communication of node 2, SYNC, an SDO download to node 1, an RPDO
    for (const char* s : {"000#8202", "080#", "601#231610012C017F00", "201#0F00"})
        EXPECT_EQ(ddmr::cia402::classify_frame(frame(s)).kind, FrameKind::none) << s;
    EXPECT_EQ(ddmr::cia402::frame_node(frame("000#8202")), -1);
    EXPECT_EQ(ddmr::cia402::frame_node(frame("080#")), -1);
    EXPECT_EQ(ddmr::cia402::frame_node(frame("601#231610012C017F00")), 1);
    EXPECT_EQ(ddmr::cia402::frame_node(frame("201#0F00")), 1);
    // an SDO answer and a TPDO are the node's
    EXPECT_EQ(ddmr::cia402::classify_frame(frame("581#6016100100000000")).kind, FrameKind::other);
    EXPECT_EQ(ddmr::cia402::classify_frame(frame("181#3702")).node, 1);
}

TEST(Cia402Preflight, ExpectFromTheConfiguration) {
    ddmr::cia402::Cia402Config c;
    c.wheel[0].node_id = 5;
    c.wheel[1].node_id = 5;
    c.wheel[1].channel = 1;
    c.heartbeat_producer_ms = 50;
    c.host_heartbeat_ms = 100;
    c.drive_heartbeat_consumer_ms = 350;
    const auto cfg = ddmr::cia402::cia402_can_config(c);
    const auto* p = ddmr::cia402::kProtocol.preflight;
    ASSERT_NE(p, nullptr);
    const auto e = p->expect(cfg);
    EXPECT_EQ(e.node[0], 5);
    EXPECT_EQ(e.node[1], 5);
    EXPECT_DOUBLE_EQ(e.heartbeat_hz, 20.0);
    EXPECT_TRUE(e.heartbeat_set_at_start);
    EXPECT_TRUE(e.host_loss_configured);
    EXPECT_DOUBLE_EQ(e.host_loss_timeout_s, 0.35);
    EXPECT_EQ(e.host_node, 127);
    EXPECT_STREQ(p->state_name(0x7F), "pre-operational");
    c.host_heartbeat_ms = 0;
    EXPECT_FALSE(p->expect(ddmr::cia402::cia402_can_config(c)).host_loss_configured);
}

// `ddmr check --enable` enables each wheel in turn unless one controlword drives both.
TEST(Cia402Preflight, WheelsApartUnlessOneSharedControlword) {
    ddmr::cia402::Cia402Config c;  // nodes 1 and 2: apart
    const auto* p = ddmr::cia402::kProtocol.preflight;
    EXPECT_TRUE(p->expect(ddmr::cia402::cia402_can_config(c)).wheels_apart);
    c.wheel[0] = {1, 1, +1};  // one dual-channel node, own controlwords (0x6040 / 0x6840)
    c.wheel[1] = {1, 0, -1};
    EXPECT_TRUE(p->expect(ddmr::cia402::cia402_can_config(c)).wheels_apart);
    c.addressing = ddmr::cia402::Addressing::subindex;  // ZLAC8015D: one controlword for both
    c.shared_objects = ddmr::cia402::kSharedControlword | ddmr::cia402::kSharedStatusword;
    const auto e = p->expect(ddmr::cia402::cia402_can_config(c));
    EXPECT_FALSE(e.wheels_apart);
    EXPECT_NE(e.together_why.find("node 1 with one shared controlword"), std::string::npos) << e.together_why;
}

// The check's own witness of each wheel's state, from hand-written TPDOs of the default layout
// (one node per wheel: TPDO2 0x280+n = [statusword, torque actual]).
TEST(Cia402Preflight, WheelPoweredFromTheTpdoStatusword) {
    ddmr::cia402::Cia402Config c;
    const auto cfg = ddmr::cia402::cia402_can_config(c);
    const auto* p = ddmr::cia402::kProtocol.preflight;
    EXPECT_EQ(p->wheel_powered(cfg, frame("281#37020000"), 0), 1);           // 0x0237 operation enabled
    EXPECT_EQ(p->wheel_powered(cfg, frame("281#17020000"), 0), 1);           // 0x0217 quick stop active
    EXPECT_EQ(p->wheel_powered(cfg, frame("282#50020000"), 1), 0);           // 0x0250 switch on disabled
    EXPECT_EQ(p->wheel_powered(cfg, frame("282#33020000"), 1), 0);           // 0x0233 switched on: no torque
    EXPECT_EQ(p->wheel_powered(cfg, frame("282#37020000"), 0), -1);          // the other wheel's node
    EXPECT_EQ(p->wheel_powered(cfg, frame("181#0000000000000000"), 0), -1);  // TPDO1: position, velocity
    EXPECT_EQ(p->wheel_powered(cfg, frame("701#05"), 0), -1);                // a heartbeat says the NMT state only
}

TEST(OdrivePreflight, WheelPoweredFromTheAxisHeartbeat) {
    ddmr::odrive::OdriveCanSettings s;
    s.wheel[0].node_id = 0;
    s.wheel[1].node_id = 1;
    const auto cfg = ddmr::odrive::odrive_can_config(s);
    const auto* p = ddmr::odrive::kProtocol.preflight;
    EXPECT_EQ(p->wheel_powered(cfg, frame("001#0000000008000000"), 0), 1);   // closed loop
    EXPECT_EQ(p->wheel_powered(cfg, frame("021#0008000001000081"), 1), 0);   // idle (watchdog expired)
    EXPECT_EQ(p->wheel_powered(cfg, frame("021#0000000008000000"), 0), -1);  // the other axis
    EXPECT_EQ(p->wheel_powered(cfg, frame("009#0000000000000000"), 0), -1);  // encoder estimates
    EXPECT_TRUE(p->expect(cfg).wheels_apart);
}

}  // namespace

// ---- CiA 402: the configured host-loss reaction, read back over SDO ----

namespace {

struct StepClock final : ddmr::hal::Clock {
    std::int64_t t = 0;
    std::int64_t now_ns() noexcept override { return t; }
    std::int64_t wait_until(std::int64_t d) noexcept override {
        if (d > t) t = d;
        return t;
    }
};

// Answers an SDO upload of 0x6041 from node 1 with the frame in `user` (hand-written).
void answer(ddmr::can::FakeBus& bus, const CanFrame& sent, void* user) {
    const std::string& r = *static_cast<const std::string*>(user);
    if (!r.empty() && sent.id == 0x601 && sent.data[0] == 0x40) bus.inject(frame(r));
}

bool reaction(ddmr::cia402::AbortConnection ac, const std::string& reply, std::string& msg,
              CanFrame* request = nullptr) {
    ddmr::cia402::Cia402Config c;
    c.abort_connection = ac;
    const auto cfg = ddmr::cia402::cia402_can_config(c);
    ddmr::can::FakeBus bus;
    std::string r = reply;
    bus.set_responder(answer, &r);
    StepClock clock;
    char m[200] = {};
    const bool ok = ddmr::cia402::kProtocol.preflight->host_loss_reaction(cfg, bus, clock, 0, m, sizeof m);
    msg = m;
    if (request != nullptr && bus.sent_count() > 0) *request = bus.sent(0);
    return ok;
}

}  // namespace

TEST(Cia402Preflight, HostLossReactionIsTheStatuswordOverSdo) {
    using ddmr::cia402::AbortConnection;
    std::string msg;
    CanFrame req;
    // statusword 0x0217 quick stop active (docs/can-protocols.md), the default reaction quick stop
    EXPECT_TRUE(reaction(AbortConnection::quick_stop, "581#4B41600017020000", msg, &req)) << msg;
    EXPECT_NE(msg.find("quick stop active"), std::string::npos) << msg;
    EXPECT_EQ(req.id, 0x601u);  // upload request 0x6041:00 to node 1: 601#4041600000000000
    EXPECT_EQ(req.data[0], 0x40);
    EXPECT_EQ(req.data[1], 0x41);
    EXPECT_EQ(req.data[2], 0x60);
    EXPECT_EQ(req.data[3], 0x00);
    // still operation enabled 0x0237: no reaction
    EXPECT_FALSE(reaction(AbortConnection::quick_stop, "581#4B41600037020000", msg)) << msg;
    EXPECT_NE(msg.find("NOT the configured reaction"), std::string::npos) << msg;
    // fault 0x0218 is right for `fault`, wrong for `disable_voltage`
    EXPECT_TRUE(reaction(AbortConnection::fault, "581#4B41600018020000", msg)) << msg;
    EXPECT_FALSE(reaction(AbortConnection::disable_voltage, "581#4B41600018020000", msg)) << msg;
    // switch on disabled 0x0250 for `disable_voltage`
    EXPECT_TRUE(reaction(AbortConnection::disable_voltage, "581#4B41600050020000", msg)) << msg;
    // an SDO abort (object does not exist 0x06020000) is no answer
    EXPECT_FALSE(reaction(AbortConnection::quick_stop, "581#8041600000000206", msg)) << msg;
    EXPECT_NE(msg.find("not read"), std::string::npos) << msg;
}

TEST(Cia402Preflight, HostLossReactionWithoutAnAnswerIsBoundedAndFalse) {
    std::string msg;
    EXPECT_FALSE(reaction(ddmr::cia402::AbortConnection::quick_stop, "", msg)) << msg;  // nobody answers node 1
    EXPECT_NE(msg.find("no answer"), std::string::npos) << msg;
}
