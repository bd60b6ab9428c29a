// The real Cia402WheelDrives driver against the simulated CiA 402 drives, in one process and in
// lock-step (rig.hpp): the real start-up sequence, torque signs on both wheels, feedback
// conversion against the SimRobot's truth, the drive-error and stop-answering fault switches,
// and a 10 % feedback drop. Configurations are the shipped files (config/cia402-vcan.yaml,
// config/cia402-zlac-can0.yaml), so the firmware and the simulated drives agree by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "rig.hpp"

namespace ddmr::simcan_test {
namespace {

using cia402::DriveState;
using cia402::NmtState;

double truth_angle(const Rig& r, int w) {
    return w == 0 ? r.robot.plant().state().phi_r : r.robot.plant().state().phi_l;
}
double truth_rate(const Rig& r, int w) {
    return w == 0 ? r.robot.plant().wheel_rate_r() : r.robot.plant().wheel_rate_l();
}

TEST(CoSimCst, StartUpThroughTheRealSequence) {
    const Scenario s = cst_scenario();
    auto rig = std::make_unique<Rig>(s);
    const hal::StartResult r = rig->start();
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_STREQ(r.message, "cia402: 2 node(s) in cyclic synchronous torque, operation enabled");
    const double t_start = static_cast<double>(rig->started_at_ns) * 1e-9;
    std::printf("[ simcan  ] CST one node per wheel: start() took %.4f s simulated, %llu SDO requests\n", t_start,
                static_cast<unsigned long long>(rig->emu.sdo_requests()));
    ::testing::Test::RecordProperty("startup_s_cst", std::to_string(t_start));
    EXPECT_LT(t_start, 0.5);
    for (int n = 0; n < 2; ++n) {
        EXPECT_EQ(rig->emu.nmt_state(n), NmtState::operational);
        EXPECT_EQ(rig->emu.heartbeat_ms(n), 100);
        // The emulator's mapping is what the driver wrote: TPDO1 [pos, vel], TPDO2 [sw, torque], RPDO1 [cw, tt].
        EXPECT_EQ(rig->emu.tpdo_map(n, 0).count, 2);
        EXPECT_EQ(rig->emu.tpdo_map(n, 0).entry[0].encoded(), 0x60640020u);
        EXPECT_EQ(rig->emu.tpdo_map(n, 0).entry[1].encoded(), 0x606C0020u);
        EXPECT_EQ(rig->emu.tpdo_map(n, 1).entry[0].encoded(), 0x60410010u);
        EXPECT_EQ(rig->emu.tpdo_map(n, 1).entry[1].encoded(), 0x60770010u);
        EXPECT_EQ(rig->emu.rpdo_map(n, 0).entry[0].encoded(), 0x60400010u);
        EXPECT_EQ(rig->emu.rpdo_map(n, 0).entry[1].encoded(), 0x60710010u);
        EXPECT_EQ(rig->emu.tpdo_map(n, 2).count, 0);
    }
    for (int w = 0; w < 2; ++w) {
        EXPECT_EQ(rig->emu.drive_state(w), DriveState::operation_enabled);
        EXPECT_EQ(rig->emu.mode_of_operation(w), 10);
    }
    EXPECT_EQ(rig->emu.status().refused_torque, 0u);
    // The first read after start() already has feedback (start() waits for the first TPDOs).
    rig->link = rig->drv.read(rig->deadline_ns, rig->fb);
    EXPECT_TRUE(rig->fb.wheel[0].valid);
    EXPECT_TRUE(rig->fb.wheel[1].valid);
    EXPECT_FALSE(rig->fb.wheel[0].fault);
    rig->drv.stop();
    rig->clock.wait_until(rig->clock.now_ns() + 2'000'000);
    EXPECT_EQ(rig->emu.drive_state(0), DriveState::quick_stop_active);
    EXPECT_EQ(rig->emu.nmt_state(0), NmtState::pre_operational);
}

TEST(CoSimCst, TorqueMovesBothWheelsWithTheRightSignAndFeedbackMatchesTheTruth) {
    const Scenario s = cst_scenario();
    auto rig = std::make_unique<Rig>(s);
    ASSERT_TRUE(rig->start().ok);
    const double tick = 1.0 / kNodeRateHz;
    double max_angle_err = 0.0, max_vel_err = 0.0;
    for (int k = 0; k < 500; ++k) {  // 0.5 s forward: +5 Nm on both wheels
        rig->cycle(5.0, 5.0);
        if (k < 2) continue;
        for (int w = 0; w < 2; ++w) {
            const hal::WheelFeedback& f = rig->fb.wheel[w];
            ASSERT_TRUE(f.valid);
            ASSERT_FALSE(f.fault) << f.error;
            // The TPDO was sampled one node tick before this read (the SYNC of the last write).
            const double rate = truth_rate(*rig, w);
            const double angle_tol =
                std::fabs(rate) * tick * 1.2 + 2.0 * 6.283185307179586 / s.cia402().encoder_counts_per_rev;
            const double angle_err = std::fabs(f.angle_rad - truth_angle(*rig, w));
            EXPECT_LE(angle_err, angle_tol) << "wheel " << w << " k " << k;
            const double vel_err = std::fabs(f.velocity_rad_s - rate);
            EXPECT_LE(vel_err, 0.02) << "wheel " << w << " k " << k;
            max_angle_err = std::max(max_angle_err, angle_err);
            max_vel_err = std::max(max_vel_err, vel_err);
        }
    }
    // +5 Nm at each wheel: 100 ‰ of 50 Nm; the mirrored left drive got -100 ‰ and drives forward.
    EXPECT_EQ(rig->emu.target_torque_raw(0), 100);
    EXPECT_EQ(rig->emu.target_torque_raw(1), -100);
    EXPECT_DOUBLE_EQ(rig->emu.status().commanded_torque_nm[0], 5.0);
    EXPECT_DOUBLE_EQ(rig->emu.status().commanded_torque_nm[1], 5.0);
    EXPECT_NEAR(rig->fb.wheel[0].torque_nm, 5.0, 1e-9);  // torque actual, back in wheel Nm
    EXPECT_NEAR(rig->fb.wheel[1].torque_nm, 5.0, 1e-9);
    EXPECT_GT(truth_rate(*rig, 0), 0.5);
    EXPECT_GT(truth_rate(*rig, 1), 0.5);
    EXPECT_GT(rig->robot.plant().state().v, 0.1);
    EXPECT_GT(rig->fb.wheel[0].velocity_rad_s, 0.5);
    EXPECT_GT(rig->fb.wheel[1].velocity_rad_s, 0.5);
    std::printf("[ simcan  ] feedback vs truth: max angle error %.2e rad, max velocity error %.2e rad/s\n",
                max_angle_err, max_vel_err);
    // Turn: right forward, left backward → the robot turns counter-clockwise (ω > 0).
    const double theta0 = rig->robot.plant().state().theta;
    for (int k = 0; k < 500; ++k) rig->cycle(5.0, -5.0);
    EXPECT_GT(rig->robot.plant().state().w, 0.0);
    EXPECT_GT(rig->robot.plant().state().theta, theta0);
    EXPECT_LT(rig->fb.wheel[1].torque_nm, 0.0);
    EXPECT_EQ(rig->emu.target_torque_raw(1), 100);  // mirrored: backwards is +‰
    EXPECT_EQ(rig->emu.status().refused_torque, 0u);
}

TEST(CoSimCst, PositionWrapsInTheDriveAndUnwrapsInTheDriver) {
    const Scenario s = cst_scenario();
    sim::Cia402EmulatorOptions opt;
    opt.position_offset_counts[0] = 0x7FFFF000;   // right counts up through +2^31
    opt.position_offset_counts[1] = -0x7FFFF000;  // mirrored left counts down through -2^31
    auto rig = std::make_unique<Rig>(s, sim::FaultSwitches{}, opt);
    ASSERT_TRUE(rig->start().ok);
    rig->cycle(0.0, 0.0);
    const double a0[2] = {rig->fb.wheel[0].angle_rad, rig->fb.wheel[1].angle_rad};
    const double t0[2] = {truth_angle(*rig, 0), truth_angle(*rig, 1)};
    for (int k = 0; k < 1500; ++k) rig->cycle(20.0, 20.0);
    for (int w = 0; w < 2; ++w) {
        const double moved = truth_angle(*rig, w) - t0[w];
        EXPECT_GT(moved * s.cia402().encoder_counts_per_rev / 6.283185307179586, 4096.0)
            << "the wheel must cross the int32 wrap";
        EXPECT_NEAR(rig->fb.wheel[w].angle_rad - a0[w], moved, std::fabs(truth_rate(*rig, w)) * 6e-4 + 1e-3) << w;
    }
}

TEST(CoSimCst, InjectedDriveErrorIsReportedWithTheEmcyCode) {
    const Scenario s = cst_scenario();
    sim::FaultSwitches faults;
    faults.drive_error_at_s = 0.3;
    faults.drive_error_wheel = 1;
    auto rig = std::make_unique<Rig>(s, faults);
    ASSERT_TRUE(rig->start().ok);
    double fault_seen_s = -1.0;
    while (rig->t_s() < 0.5) {
        rig->cycle(2.0, 2.0);
        if (fault_seen_s < 0.0 && rig->fb.wheel[1].fault) fault_seen_s = rig->t_s();
    }
    ASSERT_GE(fault_seen_s, 0.3);
    EXPECT_LE(fault_seen_s, 0.3 + 0.0025);  // within two periods
    const std::uint32_t e = rig->fb.wheel[1].error;
    EXPECT_EQ(e & 0xFFFFu, 0x2310u);      // the EMCY code
    EXPECT_EQ((e >> 16) & 0xFFu, 0x03u);  // its error register
    EXPECT_NE((e >> 24) & cia402::kFaultEmcy, 0u);
    EXPECT_NE((e >> 24) & cia402::kFaultDriveFault, 0u);  // and the statusword in the TPDO
    EXPECT_EQ(rig->fb.wheel[1].status & 0x4Fu, 0x08u);    // Fault
    EXPECT_FALSE(rig->fb.wheel[0].fault);                 // the other node is fine
    EXPECT_EQ(rig->emu.drive_state(1), DriveState::fault);
    EXPECT_EQ(rig->emu.status().error[1], 0x2310u);
    EXPECT_DOUBLE_EQ(rig->emu.status().commanded_torque_nm[1], 0.0);  // the faulted drive applies none
    EXPECT_DOUBLE_EQ(rig->emu.status().commanded_torque_nm[0], 0.0);  // the driver commands 0 to both
    // A new start() resets the fault over SDO and brings the drive back.
    const hal::StartResult r = rig->drv.start();
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(rig->emu.drive_state(1), DriveState::operation_enabled);
    EXPECT_EQ(rig->emu.status().error[1], 0u);
}

TEST(CoSimCst, StopAnsweringTripsTheHeartbeatConsumer) {
    const Scenario s = cst_scenario();
    sim::FaultSwitches faults;
    faults.stop_answering_at_s = 0.3;
    auto rig = std::make_unique<Rig>(s, faults);
    ASSERT_TRUE(rig->start().ok);
    double trip_s = -1.0;
    while (rig->t_s() < 0.8) {
        rig->cycle(1.0, 1.0);
        if (trip_s < 0.0 && rig->fb.wheel[0].fault) trip_s = rig->t_s();
    }
    // The last heartbeat came at most 100 ms before the silence; the consumer allows 300 ms.
    ASSERT_GT(trip_s, 0.0);
    EXPECT_GT(trip_s, 0.3 + 0.2);
    EXPECT_LE(trip_s, 0.3 + 0.3 + 0.002);
    for (int w = 0; w < 2; ++w) {
        EXPECT_TRUE(rig->fb.wheel[w].fault);
        EXPECT_EQ(rig->drv.fault_causes(w), cia402::kFaultHeartbeatTimeout);
        EXPECT_GT(rig->fb.wheel[w].age_ns, 400'000'000);  // no TPDO since the silence
    }
    std::printf("[ simcan  ] stop answering at 0.300 s: heartbeat consumer tripped at %.3f s\n", trip_s);
}

TEST(CoSimCst, TenPercentFeedbackDropIsTolerated) {
    const Scenario s = cst_scenario();
    sim::FaultSwitches faults;
    faults.drop_share = 0.1;
    faults.seed = 7;
    auto rig = std::make_unique<Rig>(s, faults);
    ASSERT_TRUE(rig->start().ok);
    std::uint32_t last_seq[2] = {0, 0};
    int stale[2] = {0, 0};
    std::int64_t max_age = 0;
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        rig->cycle(2.0, 2.0);
        for (int w = 0; w < 2; ++w) {
            const hal::WheelFeedback& f = rig->fb.wheel[w];
            ASSERT_FALSE(f.fault) << "wheel " << w << " error " << f.error;
            if (k > 0 && f.sequence == last_seq[w]) ++stale[w];
            last_seq[w] = f.sequence;
            max_age = std::max(max_age, f.age_ns);
        }
    }
    for (int w = 0; w < 2; ++w) {
        EXPECT_GT(stale[w], n * 5 / 100) << w;
        EXPECT_LT(stale[w], n * 15 / 100) << w;
    }
    EXPECT_LT(max_age, 10'000'000);  // below the cycle's 10 ms feedback timeout
    EXPECT_GT(rig->node.counters().tx_dropped, 300u);
    std::printf(
        "[ simcan  ] 10 %% drop: %d (right) and %d (left) of %d cycles without new feedback, max age %.1f ms; "
        "%llu of %llu frames dropped\n",
        stale[0], stale[1], n, static_cast<double>(max_age) * 1e-6,
        static_cast<unsigned long long>(rig->node.counters().tx_dropped),
        static_cast<unsigned long long>(rig->node.counters().tx_dropped + rig->node.counters().tx_frames));
}

TEST(CoSimCst, DriveWithoutCstRefusesTheModeAndStartFailsNamingIt) {
    const Scenario s = cst_scenario();
    sim::Cia402EmulatorOptions opt;
    opt.supported_modes = (1u << 1) | (1u << 3) | (1u << 4);  // a ZLAC-style drive
    auto rig = std::make_unique<Rig>(s, sim::FaultSwitches{}, opt);
    const hal::StartResult r = rig->start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): SDO download 0x6060:00 = 10 aborted: 0x06090030 value range of parameter "
                 "exceeded (modes of operation)");
}

// --- the ZLAC8015D-style dual-channel node, profile torque, event-driven PDOs ------------------
TEST(CoSimZlac, StartUpTorqueSignsAndFeedback) {
    const Scenario s = zlac_scenario();
    auto rig = std::make_unique<Rig>(s);
    const hal::StartResult r = rig->start();
    ASSERT_TRUE(r.ok) << r.message;
    const double t_start = static_cast<double>(rig->started_at_ns) * 1e-9;
    std::printf("[ simcan  ] ZLAC-style dual channel: start() took %.4f s simulated, %llu SDO requests\n", t_start,
                static_cast<unsigned long long>(rig->emu.sdo_requests()));
    ::testing::Test::RecordProperty("startup_s_zlac", std::to_string(t_start));
    EXPECT_EQ(rig->emu.node_count(), 1);
    EXPECT_EQ(rig->emu.mode_of_operation(0), 4);
    EXPECT_EQ(rig->emu.drive_state(0), DriveState::operation_enabled);
    EXPECT_EQ(rig->emu.drive_state(1), DriveState::operation_enabled);
    // RPDO1 [cw, tt :02 (right), tt :01 (left)]; TPDO3 [sw, tq :02, tq :01].
    EXPECT_EQ(rig->emu.rpdo_map(0, 0).count, 3);
    EXPECT_EQ(rig->emu.rpdo_map(0, 0).entry[1].encoded(), 0x60710210u);
    EXPECT_EQ(rig->emu.rpdo_map(0, 0).entry[2].encoded(), 0x60710110u);
    EXPECT_EQ(rig->emu.tpdo_map(0, 2).entry[0].encoded(), 0x60410010u);

    double max_vel_err = 0.0;
    for (int k = 0; k < 250; ++k) {  // 0.5 s at 500 Hz, +3 Nm forward on both
        rig->cycle(3.0, 3.0);
        for (int w = 0; w < 2; ++w) {
            ASSERT_TRUE(rig->fb.wheel[w].valid);
            ASSERT_FALSE(rig->fb.wheel[w].fault) << rig->fb.wheel[w].error;
            if (k < 5) continue;
            const double rate = truth_rate(*rig, w);
            // Event-driven, inhibit 2 ms: the sample is at most ~2.5 ms old; 0.1 rpm resolution.
            EXPECT_NEAR(rig->fb.wheel[w].velocity_rad_s, rate, 0.03) << w << " " << k;
            EXPECT_NEAR(rig->fb.wheel[w].angle_rad, truth_angle(*rig, w), std::fabs(rate) * 3e-3 + 3e-3) << w;
            max_vel_err = std::max(max_vel_err, std::fabs(rig->fb.wheel[w].velocity_rad_s - rate));
        }
    }
    // 3 Nm with the (placeholder) 1 Nm/A: 3000 mA on the right (:02), -3000 mA on the mirrored left.
    EXPECT_EQ(rig->emu.target_torque_raw(0), 3000);
    EXPECT_EQ(rig->emu.target_torque_raw(1), -3000);
    EXPECT_DOUBLE_EQ(rig->emu.status().commanded_torque_nm[0], 3.0);
    EXPECT_DOUBLE_EQ(rig->emu.status().commanded_torque_nm[1], 3.0);
    EXPECT_NEAR(rig->fb.wheel[0].torque_nm, 3.0, 1e-9);  // 30 × 0.1 A
    EXPECT_NEAR(rig->fb.wheel[1].torque_nm, 3.0, 1e-9);
    EXPECT_GT(truth_rate(*rig, 0), 0.3);
    EXPECT_GT(truth_rate(*rig, 1), 0.3);
    EXPECT_GT(rig->fb.wheel[0].velocity_rad_s, 0.3);
    EXPECT_GT(rig->fb.wheel[1].velocity_rad_s, 0.3);
    EXPECT_EQ(rig->emu.status().refused_torque, 0u);
    std::printf("[ simcan  ] ZLAC-style feedback: max velocity error %.3f rad/s\n", max_vel_err);

    rig->drv.stop();
    rig->clock.wait_until(rig->clock.now_ns() + 2'000'000);
    EXPECT_EQ(rig->emu.drive_state(0), DriveState::quick_stop_active);
    EXPECT_EQ(rig->emu.drive_state(1), DriveState::quick_stop_active);
}

TEST(CoSimZlac, InjectedErrorOnOneMotorFaultsTheNode) {
    const Scenario s = zlac_scenario();
    sim::FaultSwitches faults;
    faults.drive_error_at_s = 0.4;
    faults.drive_error_wheel = 0;
    auto rig = std::make_unique<Rig>(s, faults);
    ASSERT_TRUE(rig->start().ok);
    while (rig->t_s() < 0.5) rig->cycle(1.0, 1.0);
    for (int w = 0; w < 2; ++w) {
        EXPECT_TRUE(rig->fb.wheel[w].fault) << w;
        EXPECT_EQ(rig->fb.wheel[w].error & 0xFFFFu, 0x2310u) << w;
    }
    EXPECT_EQ(rig->emu.drive_state(0), DriveState::fault);
}

}  // namespace
}  // namespace ddmr::simcan_test
