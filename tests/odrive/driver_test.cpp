// OdriveWheelDrives on the FakeBus, frame by frame: start-up (with a scripted responder and its
// failure branches), the cycle (conversion, bad frames, faults, timeouts), stop and e-stop.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/odrive/odrive_wheel_drives.hpp"
#include "frames.hpp"
#include "scripted_odrive.hpp"

using namespace ddmr;
using namespace ddmr::odrive;
using test::AxisBehaviour;
using test::raw;
using test::same_frame;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::int64_t kMs = 1'000'000;

// Hand-written frames the driver must send (node 0 = right, node 1 = left).
const can::CanFrame kClear0 = raw(0x018, {});
const can::CanFrame kClear1 = raw(0x038, {});
const can::CanFrame kMode0 = raw(0x00B, {0x01, 0, 0, 0, 0x01, 0, 0, 0});
const can::CanFrame kMode1 = raw(0x02B, {0x01, 0, 0, 0, 0x01, 0, 0, 0});
const can::CanFrame kZero0 = raw(0x00E, {0, 0, 0, 0});
const can::CanFrame kZero1 = raw(0x02E, {0, 0, 0, 0});
const can::CanFrame kClosed0 = raw(0x007, {0x08, 0, 0, 0});
const can::CanFrame kClosed1 = raw(0x027, {0x08, 0, 0, 0});
const can::CanFrame kIdle0 = raw(0x007, {0x01, 0, 0, 0});
const can::CanFrame kIdle1 = raw(0x027, {0x01, 0, 0, 0});
const can::CanFrame kEstop0 = raw(0x002, {});
const can::CanFrame kEstop1 = raw(0x022, {});

can::CanFrame heartbeat(std::uint8_t node, std::uint8_t state, std::uint32_t error = 0, std::int64_t ts = 0) {
    return raw(static_cast<std::uint32_t>(node) << 5 | 0x01,
               {static_cast<std::uint8_t>(error), static_cast<std::uint8_t>(error >> 8),
                static_cast<std::uint8_t>(error >> 16), static_cast<std::uint8_t>(error >> 24), state, 0, 0, 0},
               ts);
}

// Encoder estimate frames with bytes spelled out: {pos, vel} as IEEE-754 singles.
// 5.0 turns = 00 00 A0 40; 2.0 turns/s = 00 00 00 40.
can::CanFrame encoder_5_2(std::uint8_t node, std::int64_t ts = 0) {
    return raw(static_cast<std::uint32_t>(node) << 5 | 0x09, {0x00, 0x00, 0xA0, 0x40, 0x00, 0x00, 0x00, 0x40}, ts);
}
can::CanFrame encoder_zero(std::uint8_t node, std::int64_t ts = 0) {
    return raw(static_cast<std::uint32_t>(node) << 5 | 0x09, {0, 0, 0, 0, 0, 0, 0, 0}, ts);
}

struct Rig {
    can::FakeBus bus;
    test::FakeClock clock;
    test::ScriptedOdrive drives;
    OdriveConfig cfg;
    Rig() {
        cfg.axis[0] = {0, +1, 1.0, 0.0};
        cfg.axis[1] = {1, -1, 1.0, 0.0};
        cfg.heartbeat_rate_hz = 100.0;
        cfg.heartbeat_timeout_ns = 50 * kMs;
        cfg.feedback_timeout_ns = 20 * kMs;
        cfg.start_timeout_ns = 500 * kMs;
        bus.set_responder(&test::ScriptedOdrive::respond, &drives);
    }
    // Keep both axes alive for this cycle (heartbeat closed loop + encoder estimate).
    void feed(std::int64_t now) {
        bus.inject(heartbeat(0, 8, 0, now));
        bus.inject(heartbeat(1, 8, 0, now));
        bus.inject(encoder_zero(0, now));
        bus.inject(encoder_zero(1, now));
    }
};

std::string msg(const hal::StartResult& r) { return r.message; }

}  // namespace

// ---------------- start-up ----------------

TEST(OdriveStart, SendsClearModeZeroTorqueAndClosedLoopPerAxisInOrder) {
    Rig r;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    ASSERT_TRUE(res.ok) << res.message;
    ASSERT_EQ(r.bus.sent_count(), 8u);
    const can::CanFrame want[8] = {kClear0, kMode0, kZero0, kClosed0, kClear1, kMode1, kZero1, kClosed1};
    for (int i = 0; i < 8; ++i) EXPECT_TRUE(same_frame(r.bus.sent(i), want[i])) << "frame " << i;
    EXPECT_TRUE(d.running());
    EXPECT_NE(msg(res).find("closed-loop"), std::string::npos);
}

TEST(OdriveStart, Firmware06ClearErrorsCarriesTheIdentifyByte) {
    Rig r;
    r.cfg.firmware = Firmware::v0_6;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    EXPECT_TRUE(same_frame(r.bus.sent(0), raw(0x018, {0x00})));
}

TEST(OdriveStart, WithoutClearErrorsStartsWithTheControllerMode) {
    Rig r;
    r.cfg.clear_errors_on_start = false;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    ASSERT_EQ(r.bus.sent_count(), 6u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kMode0));
}

TEST(OdriveStart, NoHeartbeatTimesOutNamingTheAxisAndIdlesEverything) {
    Rig r;
    r.drives.behaviour[1] = AxisBehaviour::silent;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const std::int64_t t0 = r.clock.now;
    const hal::StartResult res = d.start();
    EXPECT_FALSE(res.ok);
    EXPECT_NE(msg(res).find("left wheel (node 1): no heartbeat within 0.500 s"), std::string::npos) << res.message;
    EXPECT_EQ(msg(res).find("right wheel"), std::string::npos) << res.message;
    // bounded: gave up at the deadline, not later
    EXPECT_GE(r.clock.now - t0, 500 * kMs);
    EXPECT_LE(r.clock.now - t0, 500 * kMs + r.cfg.start_poll_ns);
    // after the 8 start-up frames: torque 0 to both, then idle to both
    ASSERT_EQ(r.bus.sent_count(), 12u);
    EXPECT_TRUE(same_frame(r.bus.sent(8), kZero0));
    EXPECT_TRUE(same_frame(r.bus.sent(9), kZero1));
    EXPECT_TRUE(same_frame(r.bus.sent(10), kIdle0));
    EXPECT_TRUE(same_frame(r.bus.sent(11), kIdle1));
    EXPECT_FALSE(d.running());
}

TEST(OdriveStart, HeartbeatWithAxisErrorFailsNamingTheCodeAndState) {
    Rig r;
    r.drives.behaviour[0] = AxisBehaviour::error;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    EXPECT_FALSE(res.ok);
    EXPECT_NE(msg(res).find("right wheel (node 0): axis error 0x00000040 in state 1 (idle)"), std::string::npos)
        << res.message;
}

TEST(OdriveStart, AxisThatStaysIdleFails) {
    Rig r;
    r.drives.behaviour[1] = AxisBehaviour::stays_idle;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    EXPECT_FALSE(res.ok);
    EXPECT_NE(msg(res).find("left wheel (node 1): stayed in state 1 (idle)"), std::string::npos) << res.message;
}

TEST(OdriveStart, ClosedLoopWithoutEncoderEstimatesFails) {
    Rig r;
    r.drives.behaviour[0] = AxisBehaviour::no_encoder;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    EXPECT_FALSE(res.ok);
    EXPECT_NE(msg(res).find("right wheel (node 0): no encoder estimates"), std::string::npos) << res.message;
}

TEST(OdriveStart, BothAxesFailingAreBothNamed) {
    Rig r;
    r.drives.behaviour[0] = AxisBehaviour::silent;
    r.drives.behaviour[1] = AxisBehaviour::error;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    EXPECT_FALSE(res.ok);
    EXPECT_NE(msg(res).find("right wheel (node 0): no heartbeat"), std::string::npos) << res.message;
    EXPECT_NE(msg(res).find("left wheel (node 1): axis error 0x00000040"), std::string::npos) << res.message;
}

TEST(OdriveStart, StaleClosedLoopHeartbeatQueuedBeforeStartDoesNotCount) {
    Rig r;
    r.drives.behaviour[0] = AxisBehaviour::silent;
    r.drives.behaviour[1] = AxisBehaviour::silent;
    r.bus.inject(heartbeat(0, 8));
    r.bus.inject(encoder_zero(0));
    r.bus.inject(heartbeat(1, 8));
    r.bus.inject(encoder_zero(1));
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    EXPECT_FALSE(d.start().ok);
}

TEST(OdriveStart, QueueFullDuringStartupIsRetriedWithinTheTimeout) {
    Rig r;
    r.bus.fail_next_sends(3);
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    EXPECT_TRUE(d.start().ok);
    EXPECT_EQ(r.bus.sent_count(), 8u);
}

TEST(OdriveStart, InvalidConfigurationIsRefusedAtConstruction) {
    Rig r;
    r.cfg.axis[1].node_id = 0;
    try {
        OdriveWheelDrives d(r.cfg, r.bus, r.clock);
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("same node id"), std::string::npos) << e.what();
    }
    r.cfg.axis[1] = {64, 1, 1.0, 0.0};
    EXPECT_THROW(OdriveWheelDrives(r.cfg, r.bus, r.clock), std::invalid_argument);
    r.cfg.axis[1] = {1, 0, 1.0, 0.0};
    EXPECT_THROW(OdriveWheelDrives(r.cfg, r.bus, r.clock), std::invalid_argument);
    r.cfg.axis[1] = {1, 1, 0.0, 0.0};
    EXPECT_THROW(OdriveWheelDrives(r.cfg, r.bus, r.clock), std::invalid_argument);
}

// ---------------- the enable mask (`ddmr check --enable`: one wheel at a time) ----------------

TEST(OdriveMask, RightAloneTheLeftIsOnlySentIdleAndConfirmedIdleBeforeTheRightIsEnabled) {
    Rig r;
    r.cfg.enable_mask = 1;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    ASSERT_TRUE(res.ok) << res.message;
    ASSERT_EQ(r.bus.sent_count(), 5u);
    // the held-off axis first (its idle heartbeat answers before anything else is sent)
    const can::CanFrame want[5] = {kIdle1, kClear0, kMode0, kZero0, kClosed0};
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(same_frame(r.bus.sent(i), want[i])) << "frame " << i;
    EXPECT_NE(msg(res).find("left (node 1) held idle (confirmed)"), std::string::npos) << res.message;
    EXPECT_TRUE(d.enabled(0));
    EXPECT_FALSE(d.enabled(1));
}

TEST(OdriveMask, LeftAloneTheRightIsOnlySentIdle) {
    Rig r;
    r.cfg.enable_mask = 2;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    ASSERT_EQ(r.bus.sent_count(), 5u);
    const can::CanFrame want[5] = {kIdle0, kClear1, kMode1, kZero1, kClosed1};
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(same_frame(r.bus.sent(i), want[i])) << "frame " << i;
}

TEST(OdriveMask, AHeldOffAxisThatIsNotIdleFailsTheStart) {
    Rig r;
    r.cfg.enable_mask = 1;
    r.drives.goes_idle[1] = false;  // answers the idle request with closed loop
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    const hal::StartResult res = d.start();
    EXPECT_FALSE(res.ok);
    EXPECT_NE(msg(res).find("left wheel (node 1, held off): not confirmed idle: state 8"), std::string::npos)
        << res.message;
    EXPECT_NE(msg(res).find("right wheel (node 0): not asked for closed loop"), std::string::npos) << res.message;
    // the right axis was never asked for closed loop beside a left one that may still be in it
    for (std::size_t i = 0; i < r.bus.sent_count(); ++i)
        EXPECT_FALSE(same_frame(r.bus.sent(i), kClosed0)) << "frame " << i;
    EXPECT_FALSE(d.running());
}

TEST(OdriveMask, TheCycleSendsTorqueToTheEnabledAxisOnlyAndTheOffAxisIdleWithWatchdogDoesNotTrip) {
    Rig r;
    r.cfg.enable_mask = 1;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    r.bus.clear_sent();
    const std::int64_t now = r.clock.now + 1 * kMs;
    r.bus.inject(heartbeat(0, 8, 0, now));
    r.bus.inject(heartbeat(1, 1, 0x00000800, now));  // left: idle, its watchdog expired (nothing is sent to it)
    r.bus.inject(encoder_zero(0, now));
    r.bus.inject(encoder_zero(1, now));
    hal::DriveFeedback fb;
    d.read(now, fb);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_FALSE(fb.wheel[1].fault);
    EXPECT_EQ(fb.wheel[1].error, 0x800u);
    EXPECT_EQ(d.fault(1), Fault::none);
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.0;
    cmd.torque_nm[1] = 1.0;
    d.write(now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 1u);  // 1.0 Nm = 00 00 80 3F, right only
    EXPECT_TRUE(same_frame(r.bus.sent(0), raw(0x00E, {0x00, 0x00, 0x80, 0x3F})));
}

TEST(OdriveMask, TheOffAxisLeavingIdleTripsAndZeroesTheEnabledOne) {
    Rig r;
    r.cfg.enable_mask = 1;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    r.bus.clear_sent();
    const std::int64_t now = r.clock.now + 1 * kMs;
    r.bus.inject(heartbeat(0, 8, 0, now));
    r.bus.inject(heartbeat(1, 8, 0, now));  // the held-off left axis in closed loop
    r.bus.inject(encoder_zero(0, now));
    r.bus.inject(encoder_zero(1, now));
    hal::DriveFeedback fb;
    d.read(now, fb);
    EXPECT_TRUE(fb.wheel[1].fault);
    EXPECT_EQ(d.fault(1), Fault::off_not_idle);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::state_lost);
    EXPECT_FALSE(fb.wheel[0].fault);
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.0;
    d.write(now, cmd);
    ASSERT_GE(r.bus.sent_count(), 1u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kZero0));
}

TEST(OdriveMask, TheOffAxisWithAnotherErrorTrips) {
    Rig r;
    r.cfg.enable_mask = 2;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    const std::int64_t now = r.clock.now + 1 * kMs;
    r.bus.inject(heartbeat(0, 1, 0x00000040, now));  // right (off): idle with an error other than the watchdog's
    r.bus.inject(heartbeat(1, 8, 0, now));
    r.bus.inject(encoder_zero(0, now));
    r.bus.inject(encoder_zero(1, now));
    hal::DriveFeedback fb;
    d.read(now, fb);
    EXPECT_EQ(d.fault(0), Fault::axis_error);
    EXPECT_FALSE(fb.wheel[1].fault);
}

TEST(OdriveMask, AMaskOutside1To3IsRefused) {
    Rig r;
    r.cfg.enable_mask = 0;
    EXPECT_THROW(OdriveWheelDrives(r.cfg, r.bus, r.clock), std::invalid_argument);
    r.cfg.enable_mask = 4;
    EXPECT_THROW(OdriveWheelDrives(r.cfg, r.bus, r.clock), std::invalid_argument);
}

// ---------------- the cycle ----------------

namespace {
// A started driver with the start-up frames cleared.
struct Running : Rig {
    std::optional<OdriveWheelDrives> drv;
    OdriveWheelDrives& d;
    explicit Running(double gear = 1.0, Firmware fw = Firmware::v0_5, double kt_right = 0.0)
        : d(make(gear, fw, kt_right)) {
        const auto res = d.start();
        EXPECT_TRUE(res.ok) << res.message;
        bus.clear_sent();
    }
    OdriveWheelDrives& make(double gear, Firmware fw, double kt_right) {
        cfg.axis[0].gear_ratio = gear;
        cfg.axis[1].gear_ratio = gear;
        cfg.axis[0].torque_constant_nm_per_a = kt_right;
        cfg.firmware = fw;
        return drv.emplace(cfg, bus, clock);
    }
};
}  // namespace

TEST(OdriveCycle, EncoderEstimatesBecomeWheelRadiansWithDirectionAndGear) {
    Running r(10.0);
    const std::int64_t now = r.clock.now + 1 * kMs;
    r.bus.inject(encoder_5_2(0, now - 300'000));
    r.bus.inject(encoder_5_2(1, now - 300'000));
    hal::DriveFeedback fb;
    const hal::LinkStatus ls = r.d.read(now, fb);
    EXPECT_EQ(ls.rx_frames, 2u);
    EXPECT_EQ(ls.rx_ignored, 0u);
    // 5 motor turns / gear 10 = 0.5 wheel turn = π rad; the left wheel is mirrored.
    EXPECT_NEAR(fb.wheel[hal::kRight].angle_rad, kPi, 1e-6);
    EXPECT_NEAR(fb.wheel[hal::kLeft].angle_rad, -kPi, 1e-6);
    EXPECT_NEAR(fb.wheel[hal::kRight].velocity_rad_s, 2.0 * 2.0 * kPi / 10.0, 1e-6);
    EXPECT_NEAR(fb.wheel[hal::kLeft].velocity_rad_s, -2.0 * 2.0 * kPi / 10.0, 1e-6);
    EXPECT_TRUE(fb.wheel[0].valid);
    EXPECT_EQ(fb.wheel[0].age_ns, 300'000);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_EQ(fb.wheel[0].status, 8u);
    EXPECT_FALSE(fb.wheel[0].torque_valid);
}

TEST(OdriveCycle, SequenceCountsNewSamplesAndAgeUsesReadTimeWithoutTimestamp) {
    Running r;
    const std::uint32_t seq0 = [&] {
        hal::DriveFeedback fb;
        r.d.read(r.clock.now, fb);
        return fb.wheel[0].sequence;
    }();
    const std::int64_t t1 = r.clock.now + 1 * kMs;
    r.bus.inject(encoder_zero(0));  // no timestamp: stamped with this read's now
    hal::DriveFeedback fb;
    r.d.read(t1, fb);
    EXPECT_EQ(fb.wheel[0].sequence, seq0 + 1);
    EXPECT_EQ(fb.wheel[0].age_ns, 0);
    r.d.read(t1 + 500'000, fb);
    EXPECT_EQ(fb.wheel[0].sequence, seq0 + 1);
    EXPECT_EQ(fb.wheel[0].age_ns, 500'000);
}

TEST(OdriveCycle, TorqueEstimateAtTheWheelIsMotorTorqueTimesGearAndDirection) {
    Running r(10.0, Firmware::v0_6);
    const std::int64_t now = r.clock.now + 1 * kMs;
    // Get_Torques: target 0.5, estimate 0.5 Nm (00 00 00 3F)
    r.bus.inject(raw(0x01C, {0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x00, 0x3F}));
    r.bus.inject(raw(0x03C, {0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x00, 0x3F}));
    hal::DriveFeedback fb;
    r.d.read(now, fb);
    EXPECT_TRUE(fb.wheel[0].torque_valid);
    EXPECT_NEAR(fb.wheel[0].torque_nm, 5.0, 1e-9);
    EXPECT_NEAR(fb.wheel[1].torque_nm, -5.0, 1e-9);
}

TEST(OdriveCycle, IqTimesTorqueConstantGivesTorqueWhenConfigured) {
    Running r(1.0, Firmware::v0_5, 0.5);
    // Get_Iq: setpoint 3.0 A, measured 2.5 A
    r.bus.inject(raw(0x014, {0x00, 0x00, 0x40, 0x40, 0x00, 0x00, 0x20, 0x40}));
    r.bus.inject(raw(0x034, {0x00, 0x00, 0x40, 0x40, 0x00, 0x00, 0x20, 0x40}));
    hal::DriveFeedback fb;
    r.d.read(r.clock.now, fb);
    EXPECT_TRUE(fb.wheel[0].torque_valid);
    EXPECT_NEAR(fb.wheel[0].torque_nm, 1.25, 1e-9);
    EXPECT_FALSE(fb.wheel[1].torque_valid);  // no torque constant for the left motor
}

TEST(OdriveCycle, WriteSendsOneTorqueFramePerAxisConvertedToMotorTorque) {
    Running r(2.0);
    hal::DriveFeedback fb;
    r.feed(r.clock.now);
    r.d.read(r.clock.now, fb);
    hal::TorqueCommand cmd;
    cmd.torque_nm[hal::kRight] = 5.0;  // → motor 2.5 Nm = 00 00 20 40
    cmd.torque_nm[hal::kLeft] = 5.0;   // mirrored → motor -2.5 Nm = 00 00 20 C0
    r.d.write(r.clock.now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 2u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), raw(0x00E, {0x00, 0x00, 0x20, 0x40})));
    EXPECT_TRUE(same_frame(r.bus.sent(1), raw(0x02E, {0x00, 0x00, 0x20, 0xC0})));
}

TEST(OdriveCycle, NodeOneSetInputTorqueOneAndAHalf) {
    Running r;
    hal::TorqueCommand cmd;
    cmd.torque_nm[hal::kRight] = 0.0;
    cmd.torque_nm[hal::kLeft] = -1.5;  // mirrored: motor +1.5 Nm
    r.d.write(r.clock.now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 2u);
    EXPECT_TRUE(same_frame(r.bus.sent(1), raw(0x02E, {0x00, 0x00, 0xC0, 0x3F})));
}

TEST(OdriveCycle, NaNOrInfCommandSendsZeroToBothAxes) {
    Running r;
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = std::numeric_limits<double>::quiet_NaN();
    cmd.torque_nm[1] = 1.0;
    r.d.write(r.clock.now, cmd);
    cmd.torque_nm[0] = 1.0;
    cmd.torque_nm[1] = -std::numeric_limits<double>::infinity();
    r.d.write(r.clock.now, cmd);
    cmd.torque_nm[1] = 1e300;  // finite double, infinite float
    r.d.write(r.clock.now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 6u);
    for (int i = 0; i < 6; i += 2) {
        EXPECT_TRUE(same_frame(r.bus.sent(i), kZero0)) << i;
        EXPECT_TRUE(same_frame(r.bus.sent(i + 1), kZero1)) << i;
    }
    EXPECT_FALSE(r.d.any_fault());  // a bad command is not a drive fault
}

TEST(OdriveCycle, BadFramesAreCountedIgnoredAndNeverUsed) {
    Running r;
    const std::int64_t now = r.clock.now;
    r.feed(now);
    hal::DriveFeedback fb;
    r.d.read(now, fb);
    const hal::DriveFeedback before = fb;
    const std::uint32_t ignored0 = r.d.read(now, fb).rx_ignored;

    r.bus.inject(raw(0x009, {0x00, 0x00, 0xA0, 0x40}));                          // encoder, wrong DLC
    r.bus.inject(raw(0x009, {0x00, 0x00, 0xC0, 0x7F, 0x00, 0x00, 0x00, 0x40}));  // encoder, NaN position
    r.bus.inject(raw(0x029, {0x00, 0x00, 0xA0, 0x40, 0x00, 0x00, 0x80, 0x7F}));  // encoder, +Inf velocity
    r.bus.inject(raw(0x001, {0x00, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00}));  // heartbeat, unknown state 5
    r.bus.inject(raw(0x021, {0x00, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00}));        // heartbeat, DLC 7
    r.bus.inject(raw(0x0A9, {0x00, 0x00, 0xA0, 0x40, 0x00, 0x00, 0x00, 0x40}));  // node 5: foreign
    r.bus.inject(raw(0x00E, {0x00, 0x00, 0xC0, 0x3F}));                          // a host command echoed
    r.bus.inject(raw(0x01C, {0x00, 0x00, 0xC0, 0x7F, 0x00, 0x00, 0xC0, 0x7F}));  // Get_Torques NaN
    can::CanFrame ext = raw(0x009, {0x00, 0x00, 0xA0, 0x40, 0x00, 0x00, 0x00, 0x40});
    ext.extended = true;  // 29-bit id
    r.bus.inject(ext);
    r.bus.inject(test::rtr(0x009, 8));  // a remote frame
    const hal::LinkStatus ls = r.d.read(now, fb);
    EXPECT_EQ(ls.rx_frames, 0u);
    EXPECT_EQ(ls.rx_ignored, ignored0 + 10);
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(fb.wheel[i].angle_rad, before.wheel[i].angle_rad);
        EXPECT_EQ(fb.wheel[i].velocity_rad_s, before.wheel[i].velocity_rad_s);
        EXPECT_EQ(fb.wheel[i].sequence, before.wheel[i].sequence);
        EXPECT_FALSE(fb.wheel[i].torque_valid);
        EXPECT_FALSE(fb.wheel[i].fault);
        EXPECT_EQ(fb.wheel[i].status, 8u);
    }
    // and none of it turned into a torque command
    r.bus.clear_sent();
    hal::TorqueCommand cmd;
    r.d.write(now, cmd);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kZero0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kZero1));
}

TEST(OdriveCycle, ReadDrainsABoundedNumberOfFrames) {
    Running r;
    const std::size_t n = static_cast<std::size_t>(r.cfg.max_rx_frames_per_read) + 44;
    for (std::size_t i = 0; i < n; ++i) r.bus.inject(encoder_zero(0, r.clock.now));
    hal::DriveFeedback fb;
    EXPECT_EQ(r.d.read(r.clock.now, fb).rx_frames, static_cast<std::uint32_t>(r.cfg.max_rx_frames_per_read));
    EXPECT_EQ(r.bus.pending_rx(), 44u);
}

TEST(OdriveCycle, AxisErrorWhileRunningLatchesFaultZeroTorqueAndOneEstopPerAxis) {
    Running r;
    const std::int64_t now = r.clock.now + 1 * kMs;
    r.feed(now);
    r.bus.inject(heartbeat(1, 8, 0x00000800, now));  // left: watchdog expired
    hal::DriveFeedback fb;
    r.d.read(now, fb);
    EXPECT_TRUE(fb.wheel[hal::kLeft].fault);
    EXPECT_EQ(fb.wheel[hal::kLeft].error, 0x800u);
    EXPECT_FALSE(fb.wheel[hal::kRight].fault);
    EXPECT_EQ(r.d.fault(hal::kLeft), Fault::axis_error);
    EXPECT_EQ(fb.wheel[hal::kLeft].fault_kind, hal::DriveFault::drive_error);
    EXPECT_EQ(fb.wheel[hal::kRight].fault_kind, hal::DriveFault::none);

    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.0;
    cmd.torque_nm[1] = 1.0;
    r.d.write(now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 4u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kZero0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kZero1));
    EXPECT_TRUE(same_frame(r.bus.sent(2), kEstop0));
    EXPECT_TRUE(same_frame(r.bus.sent(3), kEstop1));
    r.bus.clear_sent();
    r.d.write(now, cmd);  // e-stop is sent once; zero torque continues
    ASSERT_EQ(r.bus.sent_count(), 2u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kZero0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kZero1));
}

TEST(OdriveCycle, EstopThatCouldNotBeQueuedIsResentNextCycle) {
    Running r;
    r.bus.inject(heartbeat(0, 8, 0x40, r.clock.now));
    hal::DriveFeedback fb;
    r.d.read(r.clock.now, fb);
    r.bus.fail_next_sends(3);  // both zero torques and the first e-stop
    hal::TorqueCommand cmd;
    r.d.write(r.clock.now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 1u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kEstop1));
    r.bus.clear_sent();
    r.d.write(r.clock.now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 3u);
    EXPECT_TRUE(same_frame(r.bus.sent(2), kEstop0));
    EXPECT_EQ(r.d.read(r.clock.now, fb).tx_dropped, 3u);
}

TEST(OdriveCycle, LeavingClosedLoopWhileRunningIsAFault) {
    Running r;
    r.bus.inject(heartbeat(0, 1, 0, r.clock.now));
    hal::DriveFeedback fb;
    r.d.read(r.clock.now, fb);
    EXPECT_TRUE(fb.wheel[0].fault);
    EXPECT_EQ(r.d.fault(0), Fault::not_closed_loop);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::state_lost);
    EXPECT_EQ(fb.wheel[0].status, 1u);
}

TEST(OdriveCycle, HeartbeatTimeoutIsAFault) {
    Running r;
    hal::DriveFeedback fb;
    std::int64_t now = r.clock.now;
    for (int i = 0; i < 49; ++i) {  // encoder estimates keep coming, heartbeats stop
        now += 1 * kMs;
        r.bus.inject(encoder_zero(0, now));
        r.bus.inject(encoder_zero(1, now));
        r.d.read(now, fb);
        ASSERT_FALSE(r.d.any_fault()) << "cycle " << i;
    }
    now += 2 * kMs;  // 51 ms since the last heartbeat > 50 ms
    r.bus.inject(encoder_zero(0, now));
    r.bus.inject(encoder_zero(1, now));
    r.d.read(now, fb);
    EXPECT_EQ(r.d.fault(0), Fault::heartbeat_timeout);
    EXPECT_EQ(r.d.fault(1), Fault::heartbeat_timeout);
    EXPECT_TRUE(fb.wheel[0].fault);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::heartbeat_lost);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::heartbeat_lost);
}

TEST(OdriveCycle, EncoderFeedbackTimeoutIsAFault) {
    Running r;
    hal::DriveFeedback fb;
    const std::int64_t t = r.clock.now;
    r.feed(t);
    r.d.read(t, fb);
    r.bus.inject(heartbeat(0, 8, 0, t + 21 * kMs));
    r.bus.inject(heartbeat(1, 8, 0, t + 21 * kMs));
    r.bus.inject(encoder_zero(1, t + 21 * kMs));
    r.d.read(t + 21 * kMs, fb);
    EXPECT_EQ(r.d.fault(0), Fault::feedback_timeout);
    EXPECT_EQ(r.d.fault(1), Fault::none);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::feedback_lost);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::none);
}

TEST(OdriveCycle, FaultStaysLatchedUntilTheNextStart) {
    Running r;
    hal::DriveFeedback fb;
    r.bus.inject(heartbeat(0, 8, 0x40, r.clock.now));
    r.d.read(r.clock.now, fb);
    ASSERT_EQ(r.d.fault(0), Fault::axis_error);
    r.feed(r.clock.now);  // healthy again
    r.d.read(r.clock.now, fb);
    EXPECT_TRUE(fb.wheel[0].fault);
    EXPECT_EQ(r.d.fault(0), Fault::axis_error);
    ASSERT_TRUE(r.d.start().ok);
    EXPECT_FALSE(r.d.any_fault());
}

TEST(OdriveCycle, LinkStatusReportsTheBusState) {
    Running r;
    hal::DriveFeedback fb;
    r.bus.set_link_state(can::LinkState::bus_off);
    hal::LinkStatus s = r.d.read(r.clock.now, fb);
    EXPECT_FALSE(s.ok);
    EXPECT_TRUE(s.bus_off);
    r.bus.set_link_state(can::LinkState::error_passive);
    s = r.d.read(r.clock.now, fb);
    EXPECT_TRUE(s.ok);
    EXPECT_TRUE(s.error_passive);
}

TEST(OdriveCycle, QueueFullSendsAreCountedAsDropped) {
    Running r;
    r.bus.fail_next_sends(1);
    hal::TorqueCommand cmd;
    r.d.write(r.clock.now, cmd);
    hal::DriveFeedback fb;
    EXPECT_EQ(r.d.read(r.clock.now, fb).tx_dropped, 1u);
}

// Issue 13: N (max_consecutive_tx_drops, 5) cycles in a row with a refused Set_Input_Torque trip
// with their own reason (tx_lost on both wheels), and the cycle then sends 0 Nm and Estop.
namespace {
// One cycle: the drives alive, `refused` of this write's sends refused by the bus.
hal::DriveFeedback cycle_with_refusals(Running& r, int refused, double torque_nm) {
    r.clock.now += 1 * kMs;
    r.feed(r.clock.now);
    hal::DriveFeedback fb;
    r.d.read(r.clock.now, fb);
    r.bus.fail_next_sends(refused);
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = torque_nm;
    cmd.torque_nm[1] = torque_nm;
    r.d.write(r.clock.now, cmd);
    r.bus.fail_next_sends(0);
    return fb;
}
}  // namespace

TEST(OdriveCycle, FiveCyclesInARowWithARefusedTorqueFrameTripTxLost) {
    Running r;
    ASSERT_EQ(r.cfg.max_consecutive_tx_drops, 5u);
    for (int i = 0; i < 4; ++i) {
        const hal::DriveFeedback fb = cycle_with_refusals(r, i % 2 == 0 ? 1 : 2, 1.5);  // one or both frames
        ASSERT_FALSE(fb.wheel[0].fault || fb.wheel[1].fault) << "cycle " << i;
        ASSERT_FALSE(r.d.any_fault()) << "cycle " << i;
    }
    r.bus.clear_sent();
    cycle_with_refusals(r, 1, 1.5);  // the fifth: the right wheel's frame refused, the left's goes out
    EXPECT_EQ(r.d.fault(0), Fault::tx_lost);
    EXPECT_EQ(r.d.fault(1), Fault::tx_lost);
    ASSERT_EQ(r.bus.sent_count(), 3u);  // left -1.5 Nm at the motor (mirrored), then Estop to both (estop_on_fault)
    EXPECT_TRUE(same_frame(r.bus.sent(0), raw(0x02E, {0x00, 0x00, 0xC0, 0xBF})));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kEstop0));
    EXPECT_TRUE(same_frame(r.bus.sent(2), kEstop1));
    r.bus.clear_sent();
    const hal::DriveFeedback fb = cycle_with_refusals(r, 0, 1.5);  // the queue drains again: still latched
    for (int w = 0; w < 2; ++w) {
        EXPECT_TRUE(fb.wheel[w].fault);
        EXPECT_EQ(fb.wheel[w].fault_kind, hal::DriveFault::tx_lost);
    }
    ASSERT_EQ(r.bus.sent_count(), 2u);  // 0 Nm to both axes
    EXPECT_TRUE(same_frame(r.bus.sent(0), kZero0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kZero1));
    hal::DriveFeedback after;
    EXPECT_EQ(r.d.read(r.clock.now, after).tx_dropped, 7u);  // 1 + 2 + 1 + 2 + 1
}

TEST(OdriveCycle, FourRefusedCyclesThenOneThatGoesOutDoNotTrip) {
    Running r;
    for (int round = 0; round < 3; ++round) {
        for (int i = 0; i < 4; ++i) cycle_with_refusals(r, 2, 1.0);
        r.bus.clear_sent();
        const hal::DriveFeedback fb = cycle_with_refusals(r, 0, 1.0);  // every frame out: the run ends
        EXPECT_FALSE(fb.wheel[0].fault) << "round " << round;
        ASSERT_EQ(r.bus.sent_count(), 2u);
        EXPECT_TRUE(same_frame(r.bus.sent(0), raw(0x00E, {0x00, 0x00, 0x80, 0x3F})));  // +1.0 Nm, still commanded
    }
    hal::DriveFeedback fb;
    r.clock.now += 1 * kMs;
    r.feed(r.clock.now);
    EXPECT_EQ(r.d.read(r.clock.now, fb).tx_dropped, 24u);
    EXPECT_FALSE(r.d.any_fault());
    EXPECT_FALSE(fb.wheel[0].fault || fb.wheel[1].fault);
}

TEST(OdriveCycle, TheTxTripFollowsTheConfiguredCountAndStartClearsTheRun) {
    Rig r;
    r.cfg.max_consecutive_tx_drops = 2;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    ASSERT_TRUE(d.start().ok);
    hal::TorqueCommand cmd;
    r.bus.fail_next_sends(2);
    d.write(r.clock.now, cmd);
    EXPECT_FALSE(d.any_fault());
    ASSERT_TRUE(d.start().ok);  // a new start forgets the run of refused cycles
    r.bus.fail_next_sends(2);
    d.write(r.clock.now, cmd);
    EXPECT_FALSE(d.any_fault());
    r.bus.fail_next_sends(1);
    d.write(r.clock.now, cmd);  // the second in a row
    EXPECT_EQ(d.fault(0), Fault::tx_lost);
    EXPECT_EQ(d.fault(1), Fault::tx_lost);
}

TEST(OdriveCycle, NothingIsSentBeforeStart) {
    Rig r;
    OdriveWheelDrives d(r.cfg, r.bus, r.clock);
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.0;
    d.write(r.clock.now, cmd);
    EXPECT_EQ(r.bus.sent_count(), 0u);
    hal::DriveFeedback fb;
    d.read(r.clock.now, fb);
    EXPECT_FALSE(fb.wheel[0].valid);
    EXPECT_EQ(fb.wheel[0].angle_rad, 0.0);
}

// ---------------- stop and e-stop ----------------

// The bus holds exactly `from` frames and then stop()'s four: torque 0 right, left, idle right, left.
static void expect_zero_then_idle(const can::FakeBus& bus, std::size_t from) {
    ASSERT_EQ(bus.sent_count(), from + 4);
    EXPECT_TRUE(same_frame(bus.sent(from + 0), kZero0));
    EXPECT_TRUE(same_frame(bus.sent(from + 1), kZero1));
    EXPECT_TRUE(same_frame(bus.sent(from + 2), kIdle0));
    EXPECT_TRUE(same_frame(bus.sent(from + 3), kIdle1));
}

TEST(OdriveStop, ZeroTorqueThenIdleAndNothingAfterwards) {
    Running r;
    const hal::StopResult s = r.d.stop();
    EXPECT_TRUE(s.confirmed) << s.message;
    EXPECT_STREQ(s.message, "right idle, left idle");
    EXPECT_EQ(s.frames_refused, 0u);
    expect_zero_then_idle(r.bus, 0);
    EXPECT_FALSE(r.d.running());
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.0;
    r.d.write(r.clock.now, cmd);
    EXPECT_EQ(r.bus.sent_count(), 4u);
}

// A TX queue full at the stop (ENOBUFS on a busy bus): every frame is retried until queued, in
// order, and the heartbeats that follow confirm idle.
TEST(OdriveStop, QueueFullAtTheStopIsRetriedThenConfirmedByIdleHeartbeats) {
    Running r;
    r.bus.fail_next_sends(7);
    const std::int64_t t0 = r.clock.now;
    const hal::StopResult s = r.d.stop();
    EXPECT_TRUE(s.confirmed) << s.message;
    EXPECT_TRUE(s.wheel_confirmed[0]);
    EXPECT_TRUE(s.wheel_confirmed[1]);
    EXPECT_EQ(s.frames_refused, 7u);
    EXPECT_EQ(s.frames_given_up, 0u);
    EXPECT_EQ(s.tx_dropped, 0u);
    EXPECT_EQ(s.elapsed_ns, 7 * r.cfg.start_poll_ns);  // one poll period per refusal
    EXPECT_EQ(r.clock.now - t0, s.elapsed_ns);
    expect_zero_then_idle(r.bus, 0);
}

// A drive that keeps reporting closed loop: torque 0 + idle again every heartbeat period, and
// after stop_timeout_ns NOT confirmed, naming the wheel, node and state.
TEST(OdriveStop, AnAxisThatNeverGoesIdleIsNotConfirmed) {
    Running r;
    r.drives.goes_idle[1] = false;
    const std::int64_t t0 = r.clock.now;
    const hal::StopResult s = r.d.stop();
    EXPECT_FALSE(s.confirmed);
    EXPECT_TRUE(s.wheel_confirmed[0]);
    EXPECT_FALSE(s.wheel_confirmed[1]);
    EXPECT_STREQ(s.message, "left wheel (node 1) still in state 8 (closed_loop_control)");
    EXPECT_GE(r.clock.now - t0, r.cfg.stop_timeout_ns);
    EXPECT_LT(r.clock.now - t0, r.cfg.stop_timeout_ns + 2 * r.cfg.start_poll_ns);
    // Resent to the left axis only, once per heartbeat period (10 ms here): 4 + 2 · ~49.
    std::size_t idle_left = 0, idle_right = 0;
    for (std::size_t i = 0; i < r.bus.sent_count(); ++i) {
        idle_left += same_frame(r.bus.sent(i), kIdle1) ? 1 : 0;
        idle_right += same_frame(r.bus.sent(i), kIdle0) ? 1 : 0;
    }
    EXPECT_EQ(idle_right, 1u);
    EXPECT_GE(idle_left, 45u);
    EXPECT_LE(idle_left, 51u);
}

// A bus that refuses everything (bus-off-like, queue never drains): bounded by the stop
// timeout, every frame given up and counted as dropped, and no drive heard from.
TEST(OdriveStop, ABusThatRefusesEverythingEndsAtTheDeadlineNotConfirmed) {
    Running r;
    r.bus.fail_next_sends(1'000'000);
    const std::int64_t t0 = r.clock.now;
    const hal::StopResult s = r.d.stop();
    EXPECT_FALSE(s.confirmed);
    EXPECT_EQ(s.frames_given_up, 4u);  // torque 0 and idle, both axes (the first send used up the deadline)
    EXPECT_GE(s.tx_dropped, 4u);
    EXPECT_NE(std::string(s.message).find("right wheel (node 0): no heartbeat since the stop request"),
              std::string::npos)
        << s.message;
    EXPECT_LE(r.clock.now - t0, r.cfg.stop_timeout_ns + 2 * r.cfg.start_poll_ns);
    EXPECT_EQ(r.bus.sent_count(), 0u);
}

// The fault path: the cycle's Estop (estop_on_fault) was refused by a full queue and the loop
// ended on the trip; stop() sends it first, retried, then torque 0 + idle.
TEST(OdriveStop, AFaultsRefusedEstopIsSentByTheStop) {
    Running r;
    r.clock.now += 100 * kMs;  // heartbeat and encoder timeouts
    hal::DriveFeedback fb;
    r.d.read(r.clock.now, fb);
    ASSERT_TRUE(r.d.any_fault());
    r.bus.fail_next_sends(4);  // the trip's zero torque (2) and both Estops (2)
    hal::TorqueCommand cmd;
    r.d.write(r.clock.now, cmd);
    EXPECT_EQ(r.bus.sent_count(), 0u);
    r.bus.fail_next_sends(3);
    const hal::StopResult s = r.d.stop();
    EXPECT_TRUE(s.confirmed) << s.message;
    EXPECT_EQ(s.frames_refused, 3u);
    EXPECT_EQ(s.tx_dropped, 4u);  // the trip's own, reported with the stop
    EXPECT_TRUE(same_frame(r.bus.sent(0), kEstop0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kEstop1));
    expect_zero_then_idle(r.bus, 2);
}

TEST(OdriveStop, EstopSendsEstopToBothAxesAndLatches) {
    Running r;
    r.d.estop();
    ASSERT_EQ(r.bus.sent_count(), 2u);
    EXPECT_TRUE(same_frame(r.bus.sent(0), kEstop0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kEstop1));
    EXPECT_EQ(r.d.fault(0), Fault::estop);
    EXPECT_EQ(r.d.fault(1), Fault::estop);
    hal::DriveFeedback fb;
    r.feed(r.clock.now);
    r.d.read(r.clock.now, fb);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::estop);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::estop);
    r.bus.clear_sent();
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 2.0;
    r.d.write(r.clock.now, cmd);
    ASSERT_EQ(r.bus.sent_count(), 2u);  // zero torque only, the e-stops were already sent
    EXPECT_TRUE(same_frame(r.bus.sent(0), kZero0));
    EXPECT_TRUE(same_frame(r.bus.sent(1), kZero1));
}

// ---------------- identifiers and bus load ----------------

TEST(OdriveRxIds, ExactlyTheDriveToHostMessagesOfBothNodes) {
    OdriveConfig c;
    c.axis[0].node_id = 0;
    c.axis[1].node_id = 1;
    const RxIds ids = odrive_rx_ids(c);
    const std::uint32_t want[12] = {0x001, 0x003, 0x009, 0x014, 0x017, 0x01C, 0x021, 0x023, 0x029, 0x034, 0x037, 0x03C};
    ASSERT_EQ(ids.size(), 12u);
    for (int i = 0; i < 12; ++i) EXPECT_EQ(ids.id[i], want[i]) << i;
}

TEST(OdriveBusLoad, WorkedExampleTwoAxesAt1kHzIs460BitsPerCycle) {
    // docs/can-protocols.md §3: per cycle two torque frames (4 bytes: 95 bits) and two encoder frames
    // (8 bytes: 135 bits) = 460 bits → 460,000 bit/s = 46 % of 1 Mbit/s.
    OdriveConfig c;
    c.encoder_rate_hz = 1000.0;
    c.heartbeat_rate_hz = 0.0;  // the worked example leaves the heartbeat out
    const BusLoad l = odrive_bus_load(c, 1000.0);
    EXPECT_DOUBLE_EQ(l.tx_bits_per_s, 190'000.0);
    EXPECT_DOUBLE_EQ(l.rx_bits_per_s, 270'000.0);
    EXPECT_DOUBLE_EQ(l.total_bits_per_s(), 460'000.0);
    EXPECT_DOUBLE_EQ(l.share(1'000'000.0), 0.46);
    EXPECT_GT(l.share(500'000.0), 0.9);  // does not fit at 500 kbit/s
}

TEST(OdriveBusLoad, HeartbeatTorquesAndIqAddTheirFrames) {
    OdriveConfig c;
    c.encoder_rate_hz = 1000.0;
    c.heartbeat_rate_hz = 10.0;  // 0.5 default 100 ms
    c.torques_rate_hz = 100.0;
    c.iq_rate_hz = 50.0;
    // 460,000 + 2 axes × 135 bits × (10 + 100 + 50) Hz = 460,000 + 43,200
    EXPECT_DOUBLE_EQ(odrive_bus_load_bits_per_s(c, 1000.0), 503'200.0);
    // at a 500 Hz loop the torque commands halve: 95,000 + 270,000 + 43,200
    EXPECT_DOUBLE_EQ(odrive_bus_load_bits_per_s(c, 500.0), 408'200.0);
}
