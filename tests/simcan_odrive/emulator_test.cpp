// The simulated ODrive axes frame by frame: every frame that goes in or is expected out is written
// byte for byte from docs/can-protocols.md §1 (ids node << 5 | cmd, little-endian u32 / IEEE-754
// singles), never produced by the codecs under test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddmr/sim/can_emulators.hpp"
#include "frames.hpp"
#include "odrive_emulator.hpp"
#include "odrive_settings.hpp"

using namespace ddmr;
using simtest::le;
using simtest::raw;
using simtest::rtr;
using simtest::same_frame;
using simtest::two_floats;

namespace {

constexpr double kPi = std::numbers::pi;

// The shipped vcan wiring: right = node 0 (+1), left = node 1 (mirrored), direct drive,
// heartbeat 100 Hz, encoder estimates 1 kHz, firmware 0.5.
drivers::CanBackendConfig vcan_config() {
    drivers::CanBackendConfig c = odrive::odrive_can_config();
    c.interface = "vcan0";
    c.is_virtual = true;
    simtest::od(c).wheel[0] = {0, +1, 1.0, 0.0, 0.0};
    simtest::od(c).wheel[1] = {1, -1, 1.0, 0.0};
    simtest::od(c).odrive.heartbeat_rate_hz = 100.0;
    simtest::od(c).odrive.encoder_rate_hz = 1000.0;
    simtest::od(c).odrive.heartbeat_timeout_s = 0.05;
    return c;
}

// Host → drive frames, spelled out (node 0 = 0x00x, node 1 = 0x02x).
const can::CanFrame kClear0 = raw(0x018, {});
const can::CanFrame kTorqueMode0 = raw(0x00B, {0x01, 0, 0, 0, 0x01, 0, 0, 0});  // torque, passthrough
const can::CanFrame kTorqueMode1 = raw(0x02B, {0x01, 0, 0, 0, 0x01, 0, 0, 0});
const can::CanFrame kClosedLoop0 = raw(0x007, {0x08, 0, 0, 0});
const can::CanFrame kClosedLoop1 = raw(0x027, {0x08, 0, 0, 0});
const can::CanFrame kIdle0 = raw(0x007, {0x01, 0, 0, 0});
const can::CanFrame kEstop0 = raw(0x002, {});
const can::CanFrame kTorque5_0 = raw(0x00E, {0x00, 0x00, 0xA0, 0x40});  // 5.0 Nm
const can::CanFrame kTorque5_1 = raw(0x02E, {0x00, 0x00, 0xA0, 0x40});
const can::CanFrame kTorque2_0 = raw(0x00E, {0x00, 0x00, 0x00, 0x40});  // 2.0 Nm

// Drive → host heartbeats, 0.5 layout: [0..3] axis error, [4] state, [5] motor flag,
// [6] encoder flag, [7] bit 7 trajectory done (true: no trajectory is running).
const can::CanFrame kHbIdle0 = raw(0x001, {0, 0, 0, 0, 0x01, 0, 0, 0x80});
const can::CanFrame kHbIdle1 = raw(0x021, {0, 0, 0, 0, 0x01, 0, 0, 0x80});
const can::CanFrame kHbClosed0 = raw(0x001, {0, 0, 0, 0, 0x08, 0, 0, 0x80});
const can::CanFrame kHbClosed1 = raw(0x021, {0, 0, 0, 0, 0x08, 0, 0, 0x80});
const can::CanFrame kEncZero0 = raw(0x009, {0, 0, 0, 0, 0, 0, 0, 0});
const can::CanFrame kEncZero1 = raw(0x029, {0, 0, 0, 0, 0, 0, 0, 0});

struct Rig {
    drivers::CanBackendConfig cfg;
    std::unique_ptr<sim::SimRobot> robot;
    std::unique_ptr<sim::OdriveEmulator> emu;
    sim::FrameOut out;
    double t = 0.0;

    explicit Rig(const drivers::CanBackendConfig& c = vcan_config(), const sim::OdriveEmulatorOptions& o = {})
        : cfg(c) {
        sim::PlantConfig pc;
        pc.disturbance.enabled = false;  // a robot at rest stays at rest: exact zero frames
        robot = std::make_unique<sim::SimRobot>(pc, sim::SensorConfig{});
        emu = std::make_unique<sim::OdriveEmulator>(cfg, o);
    }
    std::vector<can::CanFrame> frames() const { return {out.frames.begin(), out.frames.begin() + out.n}; }
    // One frame from the host at the current time; what the drives answer at once.
    std::vector<can::CanFrame> send(const can::CanFrame& f) {
        out.clear();
        emu->on_frame(f, t, out);
        return frames();
    }
    // One drive tick at t_s (robot advanced first, as SimNode does); the frames emitted.
    std::vector<can::CanFrame> tick(double t_s) {
        t = t_s;
        robot->advance_to(t_s);
        out.clear();
        emu->tick(t_s, *robot, out);
        return frames();
    }
    // Ticks at `rate_hz` from t (exclusive) up to t_end (inclusive); every frame emitted.
    std::vector<can::CanFrame> run_until(double t_end, double rate_hz = 2000.0) {
        std::vector<can::CanFrame> all;
        const auto k0 = static_cast<long>(std::llround(t * rate_hz));
        const auto k1 = static_cast<long>(std::llround(t_end * rate_hz));
        for (long k = k0 + 1; k <= k1; ++k) {
            auto f = tick(static_cast<double>(k) / rate_hz);
            all.insert(all.end(), f.begin(), f.end());
        }
        return all;
    }
    void arm_both() {
        send(kClear0);
        send(kTorqueMode0);
        send(kTorqueMode1);
        send(kClosedLoop0);
        send(kClosedLoop1);
    }
};

const can::CanFrame* last_with_id(const std::vector<can::CanFrame>& v, std::uint32_t id) {
    for (auto it = v.rbegin(); it != v.rend(); ++it)
        if (it->id == id && !it->rtr) return &*it;
    return nullptr;
}
int count_id(const std::vector<can::CanFrame>& v, std::uint32_t id) {
    int n = 0;
    for (const auto& f : v) n += f.id == id ? 1 : 0;
    return n;
}

}  // namespace

TEST(OdriveEmulator, BootsIdleAndSendsHeartbeatAndEncoderEstimatesAtTheFirstTick) {
    Rig r;
    const auto f = r.tick(0.0);
    ASSERT_EQ(f.size(), 4u);
    EXPECT_TRUE(same_frame(f[0], kHbIdle0));
    EXPECT_TRUE(same_frame(f[1], kEncZero0));
    EXPECT_TRUE(same_frame(f[2], kHbIdle1));
    EXPECT_TRUE(same_frame(f[3], kEncZero1));
    EXPECT_EQ(r.emu->status().state[0], 1u);
    EXPECT_EQ(r.emu->status().state[1], 1u);
    EXPECT_FALSE(r.emu->status().torque_enabled[0]);
    EXPECT_STREQ(r.emu->protocol(), "odrive");
}

TEST(OdriveEmulator, CyclicRatesAreTheConfiguredOnes) {
    Rig r;
    auto all = r.tick(0.0);
    const auto rest = r.run_until(0.9995);  // 1 s of 2 kHz ticks: t = 0 .. 0.9995
    all.insert(all.end(), rest.begin(), rest.end());
    EXPECT_EQ(count_id(all, 0x001), 100);  // heartbeat 100 Hz
    EXPECT_EQ(count_id(all, 0x021), 100);
    EXPECT_EQ(count_id(all, 0x009), 1000);  // encoder estimates 1 kHz
    EXPECT_EQ(count_id(all, 0x029), 1000);
    EXPECT_EQ(all.size(), 2200u);  // nothing else (Get_Iq / Get_Torques rates are 0)
}

TEST(OdriveEmulator, SlowerTicksNeverBurstCyclicFrames) {
    Rig r;
    r.tick(0.0);
    const auto all = r.run_until(1.0, 500.0);  // ticks every 2 ms: one estimate per tick, no catch-up
    EXPECT_EQ(count_id(all, 0x009), 500);
    EXPECT_EQ(count_id(all, 0x001), 100);
}

TEST(OdriveEmulator, TorqueBeforeClosedLoopIsRefusedAndCounted) {
    Rig r;
    r.tick(0.0);
    EXPECT_TRUE(r.send(kTorque5_0).empty());
    EXPECT_EQ(r.emu->status().refused_torque, 1u);
    r.send(kTorqueMode0);
    EXPECT_TRUE(r.send(kTorque5_0).empty());  // torque mode but idle: still refused
    EXPECT_EQ(r.emu->status().refused_torque, 2u);
    r.tick(0.001);
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    EXPECT_EQ(r.emu->status().commanded_torque_nm[0], 0.0);
    EXPECT_EQ(r.emu->axis(0).input_torque_nm, 0.0f);  // refused means not stored either
}

TEST(OdriveEmulator, ClosedLoopInTheDefaultPositionModeRefusesTorque) {
    Rig r;
    r.tick(0.0);
    r.send(kClosedLoop0);  // 0.5 default control mode is position (3)
    const auto f = r.tick(0.01);
    ASSERT_NE(last_with_id(f, 0x001), nullptr);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbClosed0));
    r.send(kTorque5_0);
    EXPECT_EQ(r.emu->status().refused_torque, 1u);
    r.tick(0.0105);
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    EXPECT_FALSE(r.emu->status().torque_enabled[0]);
}

TEST(OdriveEmulator, StartUpSequenceThenMotorTorqueTimesGearAndDirectionAtTheWheel) {
    auto cfg = vcan_config();
    simtest::od(cfg).wheel[0].gear_ratio = 3.0;  // right: 3 motor turns per wheel turn
    Rig r(cfg);
    r.tick(0.0);
    r.arm_both();
    const auto f = r.tick(0.01);
    ASSERT_NE(last_with_id(f, 0x001), nullptr);
    ASSERT_NE(last_with_id(f, 0x021), nullptr);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbClosed0));
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), kHbClosed1));
    r.send(kTorque5_0);
    r.send(kTorque5_1);
    EXPECT_EQ(r.emu->status().refused_torque, 0u);
    r.tick(0.0105);
    EXPECT_DOUBLE_EQ(r.robot->torque_command(0), 15.0);  // 5 Nm × 3 × (+1)
    EXPECT_DOUBLE_EQ(r.robot->torque_command(1), -5.0);  // 5 Nm × 1 × (−1): the mirrored motor
    EXPECT_DOUBLE_EQ(r.emu->status().commanded_torque_nm[0], 15.0);
    EXPECT_DOUBLE_EQ(r.emu->status().commanded_torque_nm[1], -5.0);
    EXPECT_TRUE(r.emu->status().torque_enabled[0]);
    EXPECT_TRUE(r.emu->status().torque_enabled[1]);
}

TEST(OdriveEmulator, EncoderEstimatesAreMotorTurnsAndTurnsPerSecond) {
    auto cfg = vcan_config();
    simtest::od(cfg).wheel[0].gear_ratio = 3.0;
    Rig r(cfg);
    r.tick(0.0);
    r.arm_both();
    r.send(kTorque2_0);                            // right: 2 Nm motor × 3 = 6 Nm at the wheel
    r.send(raw(0x02E, {0x00, 0x00, 0xC0, 0xC0}));  // left: −6 Nm motor → +6 Nm at the wheel: straight ahead
    r.run_until(0.2);
    const auto f = r.tick(0.2005);  // no estimate due at 0.2005 (1 kHz): poll them
    EXPECT_EQ(last_with_id(f, 0x009), nullptr);
    const auto a0 = r.send(rtr(0x009, 8));
    const auto a1 = r.send(rtr(0x029, 8));
    ASSERT_EQ(a0.size(), 1u);
    ASSERT_EQ(a1.size(), 1u);
    const sim::WheelSample s0 = r.robot->sample(0), s1 = r.robot->sample(1);
    ASSERT_GT(s0.angle_rad, 0.01);  // both wheels went forward
    ASSERT_GT(s1.angle_rad, 0.001);
    // [0..3] position [turns], [4..7] velocity [turns/s] of the MOTOR = wheel × gear × direction / 2π
    const double k0 = 3.0 * 1.0 / (2 * kPi), k1 = 1.0 * -1.0 / (2 * kPi);
    EXPECT_TRUE(same_frame(
        a0[0], two_floats(0x009, static_cast<float>(s0.angle_rad * k0), static_cast<float>(s0.velocity_rad_s * k0))));
    EXPECT_TRUE(same_frame(
        a1[0], two_floats(0x029, static_cast<float>(s1.angle_rad * k1), static_cast<float>(s1.velocity_rad_s * k1))));
    // The cyclic one at the next millisecond has the same layout.
    const auto g = r.tick(0.201);
    ASSERT_NE(last_with_id(g, 0x029), nullptr);
    const sim::WheelSample s1b = r.robot->sample(1);
    EXPECT_TRUE(same_frame(*last_with_id(g, 0x029), two_floats(0x029, static_cast<float>(s1b.angle_rad * k1),
                                                               static_cast<float>(s1b.velocity_rad_s * k1))));
}

TEST(OdriveEmulator, EstopLatchesUntilClearErrors) {
    Rig r;
    r.tick(0.0);
    r.arm_both();
    r.send(kTorque5_0);
    r.tick(0.0005);
    EXPECT_EQ(r.robot->torque_command(0), 5.0);
    r.send(kEstop0);
    auto f = r.tick(0.01);
    ASSERT_NE(last_with_id(f, 0x001), nullptr);
    // ESTOP_REQUESTED = 0x4000 (ODrive 0.5 Axis.Error), state idle
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0x00, 0x40, 0, 0, 0x01, 0, 0, 0x80})));
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    EXPECT_EQ(r.emu->status().error[0], 0x4000u);
    EXPECT_EQ(r.emu->status().state[1], 8u);  // the other axis is not touched
    r.send(kClosedLoop0);                     // re-arming with the error: stays idle with it
    r.send(kTorque5_0);
    f = r.tick(0.02);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0x00, 0x40, 0, 0, 0x01, 0, 0, 0x80})));
    EXPECT_EQ(r.emu->status().refused_torque, 1u);
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    r.send(kClear0);
    r.send(kClosedLoop0);
    f = r.tick(0.03);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbClosed0));
    // The input torque survives the disarm (as on a real ODrive): 5 Nm again once re-armed.
    EXPECT_EQ(r.robot->torque_command(0), 5.0);
}

TEST(OdriveEmulator, EstopActsWhateverThePayload) {
    Rig r;
    r.tick(0.0);
    r.arm_both();
    r.send(raw(0x022, {0xFF}));  // DLC 1: a 0.5 axis does not look at the payload
    r.tick(0.01);
    EXPECT_EQ(r.emu->status().error[1], 0x4000u);
    EXPECT_EQ(r.emu->status().state[1], 1u);
}

TEST(OdriveEmulator, IdleRequestDisarms) {
    Rig r;
    r.tick(0.0);
    r.arm_both();
    r.send(kTorque5_0);
    r.tick(0.0005);
    r.send(kIdle0);
    const auto f = r.tick(0.01);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbIdle0));
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    EXPECT_EQ(r.emu->status().error[0], 0u);
}

TEST(OdriveEmulator, InjectedDriveErrorReportsMotorFailedAndStays) {
    Rig r;
    r.tick(0.0);
    r.arm_both();
    r.send(kTorque5_0);
    r.tick(0.0005);
    r.emu->inject_drive_error(0, 0.001, r.out);
    auto f = r.tick(0.01);
    // MOTOR_FAILED = 0x40 in the axis error, motor-error flag in byte 5, idle
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0x40, 0, 0, 0, 0x01, 0x01, 0, 0x80})));
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    EXPECT_FALSE(r.emu->status().torque_enabled[0]);
    // Get_Motor_Error (0x03 in 0.5): DRV_FAULT = 0x8 as a u64
    const auto m = r.send(rtr(0x003, 8));
    ASSERT_EQ(m.size(), 1u);
    EXPECT_TRUE(same_frame(m[0], raw(0x003, {0x08, 0, 0, 0, 0, 0, 0, 0})));
    // Clear_Errors clears it, but the fault is in the hardware: arming raises it again.
    r.send(kClear0);
    f = r.tick(0.02);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbIdle0));
    r.send(kClosedLoop0);
    f = r.tick(0.03);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0x40, 0, 0, 0, 0x01, 0x01, 0, 0x80})));
}

TEST(OdriveEmulator, WatchdogFedByEveryFrameExpiresWithoutThem) {
    sim::OdriveEmulatorOptions o;
    o.watchdog_enabled = true;
    o.watchdog_timeout_s = 0.05;
    Rig r(vcan_config(), o);
    r.tick(0.0);
    r.arm_both();
    // Fed every 10 ms, by anything addressed to the axis (here: an encoder poll and a heartbeat
    // from someone else on the node id): no expiry for 1 s.
    for (int k = 1; k <= 100; ++k) {
        r.run_until(0.01 * k);
        r.send(rtr(0x009, 8));
        r.send(raw(0x021, {0, 0, 0, 0, 1, 0, 0, 0}));
    }
    EXPECT_EQ(r.emu->status().state[0], 8u);
    EXPECT_EQ(r.emu->status().state[1], 8u);
    // Silence: both axes expire 50 ms later with WATCHDOG_TIMER_EXPIRED = 0x800.
    const auto f = r.run_until(1.06);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0x00, 0x08, 0, 0, 0x01, 0, 0, 0x80})));
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0x00, 0x08, 0, 0, 0x01, 0, 0, 0x80})));
    EXPECT_EQ(r.emu->axis(0).watchdog_expiries, 1u);
}

// The configuration's can.odrive.watchdog_* reach the emulator through the factory (as sim-node
// builds it); Set_Input_Torque every cycle feeds it; silence expires it: idle, error bit 0x800 in
// the heartbeat, torque 0 on the robot.
TEST(OdriveEmulator, WatchdogFromTheConfigurationFedBySetInputTorque) {
    auto c = vcan_config();
    simtest::od(c).odrive.watchdog_enabled = true;
    simtest::od(c).odrive.watchdog_timeout_s = 0.2;
    const auto emu = sim::make_odrive_emulator(c);
    sim::PlantConfig pc;
    pc.disturbance.enabled = false;
    sim::SimRobot robot(pc, sim::SensorConfig{});
    sim::FrameOut out;
    double t = 0.0;
    auto rx = [&](const can::CanFrame& f) {
        out.clear();
        emu->on_frame(f, t, out);
    };
    auto tick_to = [&](double t_end) {  // 1 kHz ticks; the frames of the last one in `out`
        while (t < t_end - 1e-9) {
            t += 0.001;
            robot.advance_to(t);
            out.clear();
            emu->tick(t, robot, out);
        }
    };
    tick_to(0.001);
    for (const auto& f : {kClear0, kTorqueMode0, kTorqueMode1, kClosedLoop0, kClosedLoop1}) rx(f);
    for (int k = 1; k <= 500; ++k) {  // 0.5 s of Set_Input_Torque 2 Nm to axis 0, 0 Nm to axis 1, every 1 ms
        rx(kTorque2_0);
        rx(raw(0x02E, {0, 0, 0, 0}));
        tick_to(0.001 + 0.001 * k);
    }
    EXPECT_EQ(emu->status().state[0], 8u);
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 2.0);
    tick_to(0.699);  // the last feed at 0.500 s: 199 ms of silence, not yet
    EXPECT_EQ(emu->status().state[0], 8u) << std::hex << emu->status().error[0];
    tick_to(0.701);                             // 201 ms > 200 ms: expired
    EXPECT_EQ(emu->status().state[0], 1u);      // IDLE
    EXPECT_EQ(emu->status().error[0], 0x800u);  // WATCHDOG_TIMER_EXPIRED
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);
    EXPECT_FALSE(emu->status().torque_enabled[0]);
    // The next heartbeat shows it: axis error 0x00000800, state 1 (idle), trajectory done.
    std::vector<can::CanFrame> f;
    const can::CanFrame* hb = nullptr;
    for (int k = 0; k < 20 && hb == nullptr; ++k) {  // heartbeat 100 Hz: within 10 ticks
        tick_to(t + 0.001);
        f.assign(out.frames.begin(), out.frames.begin() + out.n);
        hb = last_with_id(f, 0x001);
    }
    ASSERT_NE(hb, nullptr);
    EXPECT_TRUE(same_frame(*hb, raw(0x001, {0x00, 0x08, 0, 0, 0x01, 0, 0, 0x80})));
}

TEST(OdriveEmulator, WatchdogOffByDefault) {
    Rig r;
    r.tick(0.0);
    r.arm_both();
    r.run_until(2.0);
    EXPECT_EQ(r.emu->status().state[0], 8u);
    EXPECT_EQ(r.emu->status().error[0], 0u);
}

TEST(OdriveEmulator, UnknownStateIsInvalidStateAndTheNextRequestClearsIt) {
    Rig r;
    r.tick(0.0);
    r.send(raw(0x007, {0x05, 0, 0, 0}));  // 5 is not an axis state
    auto f = r.tick(0.01);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0x01, 0, 0, 0, 0x01, 0, 0, 0x80})));
    r.send(kTorqueMode0);
    r.send(kClosedLoop0);  // 0.5 auto-clears INVALID_STATE on a new request
    f = r.tick(0.02);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbClosed0));
}

TEST(OdriveEmulator, CalibrationRunsForTheProcedureTimeThenIdle) {
    sim::OdriveEmulatorOptions o;
    o.procedure_time_s = 0.2;
    Rig r(vcan_config(), o);
    r.tick(0.0);
    r.send(raw(0x007, {0x03, 0, 0, 0}));  // full calibration sequence
    auto f = r.tick(0.01);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0, 0, 0, 0, 0x03, 0, 0, 0x80})));
    r.send(kTorqueMode0);
    r.send(kTorque5_0);  // not closed loop: refused
    EXPECT_EQ(r.emu->status().refused_torque, 1u);
    f = r.run_until(0.22);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), kHbIdle0));
    // Homing without endstops (0.5): HOMING_WITHOUT_ENDSTOP = 0x20000 at once, idle.
    r.send(raw(0x007, {0x0B, 0, 0, 0}));
    f = r.tick(0.23);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x001), raw(0x001, {0, 0, 0x02, 0, 0x01, 0, 0, 0x80})));
}

TEST(OdriveEmulator, PollsAreAnsweredOnTheirOwnId) {
    Rig r;
    r.tick(0.0);
    auto a = r.send(rtr(0x017, 8));  // bus voltage / current: 24 V, 0 A
    ASSERT_EQ(a.size(), 1u);
    EXPECT_TRUE(same_frame(a[0], raw(0x017, {0x00, 0x00, 0xC0, 0x41, 0, 0, 0, 0})));
    a = r.send(rtr(0x034, 8));  // Get_Iq node 1: 0 A, 0 A
    ASSERT_EQ(a.size(), 1u);
    EXPECT_TRUE(same_frame(a[0], raw(0x034, {0, 0, 0, 0, 0, 0, 0, 0})));
    a = r.send(raw(0x009, {}));  // 0.5 answers a DLC-0 data frame like a remote frame
    ASSERT_EQ(a.size(), 1u);
    EXPECT_TRUE(same_frame(a[0], kEncZero0));
    // Not pollable in 0.5: the heartbeat id and 0x1C (Get_ADC_Voltage there, not emulated).
    const auto ignored = r.emu->status().rx_ignored;
    EXPECT_TRUE(r.send(rtr(0x001, 8)).empty());
    EXPECT_TRUE(r.send(rtr(0x01C, 8)).empty());
    EXPECT_EQ(r.emu->status().rx_ignored, ignored + 2);
    EXPECT_EQ(r.emu->axis(0).polls_answered, 2u);
}

TEST(OdriveEmulator, ForeignAndMalformedFrames) {
    Rig r;
    r.tick(0.0);
    r.send(raw(0x047, {0x08, 0, 0, 0}));  // node 2: not ours, not counted
    can::CanFrame ext = kClosedLoop0;
    ext.extended = true;  // a 29-bit id is not CAN Simple for these axes
    r.send(ext);
    EXPECT_EQ(r.emu->status().rx_frames, 0u);
    EXPECT_EQ(r.emu->status().state[0], 1u);
    r.arm_both();
    const auto frames_before = r.emu->status().rx_frames;
    r.send(raw(0x00E, {0x00, 0x00}));                    // DLC 2
    r.send(raw(0x00E, {0x00, 0x00, 0xC0, 0x7F}));        // NaN
    r.send(raw(0x00B, {0x07, 0, 0, 0, 0x01, 0, 0, 0}));  // control mode 7
    r.send(raw(0x018, {0x00, 0x00}));                    // Clear_Errors DLC 2
    r.send(raw(0x01F, {}));                              // a command the emulator does not know
    EXPECT_EQ(r.emu->status().rx_frames, frames_before + 5);
    EXPECT_EQ(r.emu->status().rx_ignored, 5u);
    EXPECT_EQ(r.emu->status().refused_torque, 0u);
    r.tick(0.001);
    EXPECT_EQ(r.robot->torque_command(0), 0.0);
    EXPECT_EQ(r.emu->axis(0).control_mode, odrive::ControlMode::torque);
}

TEST(OdriveEmulator, TorqueRampInputMode) {
    Rig r;
    r.tick(0.0);
    r.send(raw(0x00B, {0x01, 0, 0, 0, 0x06, 0, 0, 0}));  // torque control, torque ramp
    r.send(kClosedLoop0);
    r.send(kTorque5_0);
    r.run_until(1.0);  // 0.5 default torque_ramp_rate 0.01 Nm/s
    EXPECT_NEAR(r.robot->torque_command(0), 0.01, 1e-9);
}

TEST(OdriveEmulator, IqAtItsRateWithTheTorqueConstant) {
    auto cfg = vcan_config();
    simtest::od(cfg).odrive.iq_rate_hz = 100.0;
    simtest::od(cfg).wheel[0].torque_constant_nm_per_a = 0.5;
    Rig r(cfg);
    auto all = r.tick(0.0);
    r.arm_both();
    r.send(kTorque2_0);
    const auto more = r.run_until(0.9995);
    all.insert(all.end(), more.begin(), more.end());
    EXPECT_EQ(count_id(all, 0x014), 100);
    EXPECT_EQ(count_id(all, 0x034), 100);
    // 2 Nm / 0.5 Nm/A = 4 A setpoint and measured (the plant applies it unsaturated)
    EXPECT_TRUE(same_frame(*last_with_id(all, 0x014), two_floats(0x014, 4.0f, 4.0f)));
    // Get_Torques is 0.6 only
    EXPECT_EQ(count_id(all, 0x01C), 0);
}

TEST(OdriveEmulator, Firmware06HeartbeatClearErrorsEstopGetErrorAndTorques) {
    auto cfg = vcan_config();
    simtest::od(cfg).odrive.firmware = odrive::Firmware::v0_6;
    simtest::od(cfg).odrive.torques_rate_hz = 100.0;
    Rig r(cfg);
    auto f = r.tick(0.0);
    // 0.6 layout: [5] procedure result, [6] bit 0 trajectory done
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0, 0, 0, 0, 0x01, 0, 0x01, 0})));
    r.send(raw(0x038, {0x00}));  // 0.6 Clear_Errors, identify = 0
    r.send(kTorqueMode1);
    r.send(kClosedLoop1);
    r.send(raw(0x02E, {0x00, 0x00, 0x00, 0x3F}));  // 0.5 Nm
    EXPECT_EQ(r.emu->status().rx_ignored, 0u);
    r.tick(0.005);  // the torque is applied from here on
    f = r.tick(0.01);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0, 0, 0, 0, 0x08, 0, 0x01, 0})));
    // Get_Torques: target, estimate [Nm motor]
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x03C), two_floats(0x03C, 0.5f, 0.5f)));
    EXPECT_DOUBLE_EQ(r.robot->torque_command(1), -0.5);
    // Estop: ESTOP_REQUESTED = 0x02000000 (0.6 ODriveError) in active errors and disarm reason
    r.send(raw(0x022, {}));
    f = r.tick(0.02);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0, 0, 0, 0x02, 0x01, 0, 0x01, 0})));
    const auto e = r.send(rtr(0x023, 8));
    ASSERT_EQ(e.size(), 1u);
    EXPECT_TRUE(same_frame(e[0], raw(0x023, {0, 0, 0, 0x02, 0, 0, 0, 0x02})));
    // 0.6: the heartbeat can be polled, a DLC-0 data frame is not a poll
    EXPECT_EQ(r.send(rtr(0x021, 8)).size(), 1u);
    EXPECT_TRUE(r.send(raw(0x029, {})).empty());
    // Procedures report BUSY, then SUCCESS
    r.send(raw(0x038, {0x00}));
    r.send(raw(0x027, {0x04, 0, 0, 0}));  // motor calibration
    f = r.tick(0.03);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0, 0, 0, 0, 0x04, 0x01, 0x01, 0})));
    f = r.run_until(0.6);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0, 0, 0, 0, 0x01, 0x00, 0x01, 0})));
    // Injected fault: DRV_FAULT = 0x20
    r.emu->inject_drive_error(1, 0.6, r.out);
    f = r.tick(0.61);
    EXPECT_TRUE(same_frame(*last_with_id(f, 0x021), raw(0x021, {0x20, 0, 0, 0, 0x01, 0, 0x01, 0})));
}

TEST(OdriveEmulator, RxIdsAreEveryCommandAndPollOfBothNodes) {
    Rig r;
    const std::vector<std::uint32_t> ids = r.emu->rx_ids();
    const std::vector<std::uint32_t> want = {0x002, 0x007, 0x00B, 0x00D, 0x00E, 0x00F, 0x018, 0x001, 0x003,
                                             0x009, 0x014, 0x017, 0x01C, 0x022, 0x027, 0x02B, 0x02D, 0x02E,
                                             0x02F, 0x038, 0x021, 0x023, 0x029, 0x034, 0x037, 0x03C};
    EXPECT_EQ(ids, want);
}

TEST(OdriveEmulator, ConfigurationErrorsAreClear) {
    auto c = vcan_config();
    simtest::od(c).wheel[1].node_id = 0;
    try {
        sim::OdriveEmulator e(c);
        FAIL() << "same node ids accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("same node id"), std::string::npos) << e.what();
    }
    c = vcan_config();
    c.protocol = "cia402";
    EXPECT_THROW(sim::make_odrive_emulator(c), std::invalid_argument);
    sim::OdriveEmulatorOptions o;
    o.watchdog_timeout_s = 0.0;
    EXPECT_THROW(sim::OdriveEmulator(vcan_config(), o), std::invalid_argument);
}

TEST(OdriveEmulator, TheFactoryDispatchesToIt) {
    const auto e = sim::make_drive_emulator(vcan_config());
    ASSERT_NE(e, nullptr);
    EXPECT_STREQ(e->protocol(), "odrive");
}
