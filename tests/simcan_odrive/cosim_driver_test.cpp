// The firmware's real ODrive driver against the simulated ODrive axes in one process
// (LoopbackBus + SimNode + CoSimClock): start-up, torque signs, feedback conversion against the
// SimRobot's truth, injected drive errors, a silent bus, dropped feedback, Estop, watchdog.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "cosim.hpp"
#include "frames.hpp"

using namespace ddmr;
using odrive::Fault;
using simtest::CoSim;
using simtest::kMs;
using simtest::raw;
using simtest::shipped_can_config;

TEST(OdriveCoSim, ShippedConfigurationIsTheVcanWiring) {
    const drivers::CanBackendConfig c = shipped_can_config();
    EXPECT_EQ(c.protocol, "odrive");
    EXPECT_EQ(simtest::od(c).wheel[0].node_id, 0);
    EXPECT_EQ(simtest::od(c).wheel[1].node_id, 1);
    EXPECT_EQ(simtest::od(c).wheel[1].direction, -1);
    EXPECT_DOUBLE_EQ(simtest::od(c).odrive.encoder_rate_hz, 1000.0);
}

TEST(OdriveCoSim, StartSucceedsThroughTheRealStartUpSequence) {
    CoSim s(shipped_can_config());
    const hal::StartResult r = s.drv->start();
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_TRUE(s.drv->running());
    const double startup_s = s.t_s();
    std::printf(
        "[ measure  ] start-up: %.4f s simulated (clear errors, torque mode, 0 Nm, closed loop; "
        "first closed-loop heartbeat + encoder estimate)\n",
        startup_s);
    RecordProperty("startup_simulated_s", std::to_string(startup_s));
    EXPECT_LE(startup_s, 0.005);
    const sim::EmulatorStatus& st = s.emu->status();
    EXPECT_EQ(st.state[0], 8u);
    EXPECT_EQ(st.state[1], 8u);
    EXPECT_TRUE(st.torque_enabled[0]);
    EXPECT_TRUE(st.torque_enabled[1]);
    EXPECT_EQ(st.rx_frames, 8u);  // per axis: Clear_Errors, Set_Controller_Mode, Set_Input_Torque 0, Set_Axis_State 8
    EXPECT_EQ(st.rx_ignored, 0u);
    // The 0 Nm the driver sends before arming arrives while the axis is idle: refused (harmless).
    EXPECT_EQ(st.refused_torque, 2u);
    EXPECT_EQ(s.emu->axis(0).control_mode, odrive::ControlMode::torque);
    EXPECT_EQ(s.emu->axis(1).input_mode, odrive::InputMode::passthrough);
}

TEST(OdriveCoSim, TorqueMovesBothWheelsWithTheRightSign) {
    CoSim s(shipped_can_config());
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 500; ++k) s.cycle(3.0, 3.0);
    ASSERT_FALSE(s.drv->any_fault());
    const sim::PlantState& p = s.robot->plant().state();
    EXPECT_GT(p.v, 0.05);  // forward
    EXPECT_GT(p.phi_r, 0.05);
    EXPECT_GT(p.phi_l, 0.05);
    EXPECT_NEAR(p.w, 0.0, 0.05);  // straight (the disturbance acts on both channels)
    EXPECT_DOUBLE_EQ(s.emu->status().commanded_torque_nm[0], 3.0);
    EXPECT_DOUBLE_EQ(s.emu->status().commanded_torque_nm[1], 3.0);
    EXPECT_EQ(s.emu->axis(0).input_torque_nm, 3.0f);   // node 0, direction +1
    EXPECT_EQ(s.emu->axis(1).input_torque_nm, -3.0f);  // node 1 is mirrored: −3 Nm on its motor
    const double w0 = p.w;
    for (int k = 0; k < 300; ++k) s.cycle(3.0, -3.0);
    EXPECT_GT(s.robot->plant().state().w, w0 + 0.05);  // right forward, left back: turning left (ω > 0)
    EXPECT_DOUBLE_EQ(s.emu->status().commanded_torque_nm[1], -3.0);
    EXPECT_EQ(s.emu->axis(1).input_torque_nm, 3.0f);
}

namespace {
void expect_feedback_is_the_truth(CoSim& s) {
    for (int i = 0; i < 2; ++i) {
        const hal::WheelFeedback& f = s.fb.wheel[i];
        const sim::WheelSample truth = s.robot->sample(i);
        ASSERT_TRUE(f.valid);
        EXPECT_EQ(f.status, 8u);
        EXPECT_EQ(f.error, 0u);
        EXPECT_FALSE(f.fault);
        // float32 turns on the bus: relative 1e-6
        EXPECT_NEAR(f.angle_rad, truth.angle_rad, 1e-6 * std::abs(truth.angle_rad) + 1e-6) << "wheel " << i;
        EXPECT_NEAR(f.velocity_rad_s, truth.velocity_rad_s, 1e-6 * std::abs(truth.velocity_rad_s) + 1e-6)
            << "wheel " << i;
    }
}
}  // namespace

TEST(OdriveCoSim, FeedbackComesBackAsTheWheelsTruth) {
    auto c = shipped_can_config();
    simtest::od(c).wheel[0].gear_ratio = 2.5;
    simtest::od(c).wheel[1].gear_ratio = 4.0;
    CoSim s(c);
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 500; ++k) {
        s.cycle(4.0, 2.0);
        if (k > 1) expect_feedback_is_the_truth(s);
        if (HasFailure()) return;
    }
    EXPECT_GT(s.fb.wheel[0].angle_rad, 0.1);
    EXPECT_GT(s.fb.wheel[0].velocity_rad_s, s.fb.wheel[1].velocity_rad_s);
    // The motors turn gear × direction times the wheel.
    EXPECT_NEAR(s.emu->axis(1).input_torque_nm, -2.0 / 4.0, 1e-7);
    EXPECT_NEAR(s.emu->axis(0).input_torque_nm, 4.0 / 2.5, 1e-6);
    EXPECT_DOUBLE_EQ(s.emu->status().commanded_torque_nm[1], 2.0);
}

TEST(OdriveCoSim, Firmware06TorqueFeedbackFromGetTorques) {
    auto c = shipped_can_config();
    simtest::od(c).odrive.firmware = odrive::Firmware::v0_6;
    simtest::od(c).odrive.torques_rate_hz = 1000.0;
    simtest::od(c).wheel[1].gear_ratio = 2.0;
    CoSim s(c);
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 200; ++k) s.cycle(1.5, -2.5);
    expect_feedback_is_the_truth(s);
    for (int i = 0; i < 2; ++i) {
        ASSERT_TRUE(s.fb.wheel[i].torque_valid);
        EXPECT_NEAR(s.fb.wheel[i].torque_nm, s.robot->plant().applied_torque(i), 1e-5);
    }
    EXPECT_NEAR(s.fb.wheel[1].torque_nm, -2.5, 1e-5);
}

TEST(OdriveCoSim, InjectedDriveErrorIsReportedWithItsCode) {
    sim::FaultSwitches f;
    f.drive_error_at_s = 0.2;
    f.drive_error_wheel = 1;  // left
    CoSim s(shipped_can_config(), f);
    ASSERT_TRUE(s.drv->start().ok);
    const int n = s.cycles_until_fault(1000, 1.0, 1.0);
    ASSERT_TRUE(s.drv->any_fault());
    const double t_detect = s.t_s();
    std::printf("[ measure  ] drive error injected at 0.200 s, driver fault at %.4f s\n", t_detect);
    EXPECT_LE(t_detect, 0.2 + 0.010 + 0.002);  // within one heartbeat period (100 Hz)
    EXPECT_LT(n, 1000);
    EXPECT_EQ(s.drv->fault(1), Fault::axis_error);
    EXPECT_EQ(s.drv->fault(0), Fault::none);
    EXPECT_TRUE(s.fb.wheel[1].fault);
    EXPECT_EQ(s.fb.wheel[1].error, sim::odrive_codes::kAxisMotorFailed);  // 0x40
    EXPECT_EQ(s.fb.wheel[1].status, 1u);                                  // idle
    // The driver zeroes both wheels and sends Estop to both axes (estop_on_fault): both latch it.
    for (int k = 0; k < 30; ++k) s.cycle(1.0, 1.0);
    EXPECT_EQ(s.emu->status().error[0], sim::odrive_codes::kAxisEstopRequested);
    EXPECT_EQ(s.emu->status().error[1], sim::odrive_codes::kAxisEstopRequested | sim::odrive_codes::kAxisMotorFailed);
    EXPECT_EQ(s.emu->status().state[0], 1u);
    EXPECT_EQ(s.emu->status().commanded_torque_nm[0], 0.0);
    EXPECT_EQ(s.emu->status().commanded_torque_nm[1], 0.0);
    EXPECT_EQ(s.fb.wheel[1].error, 0x4040u);  // the newest heartbeat
}

TEST(OdriveCoSim, StartFailsWithTheAxisErrorOfAFaultedDrive) {
    sim::FaultSwitches f;
    f.drive_error_at_s = 0.0;
    f.drive_error_wheel = 0;
    CoSim s(shipped_can_config(), f);
    const hal::StartResult r = s.drv->start();
    EXPECT_FALSE(r.ok);
    EXPECT_NE(std::string(r.message).find("right wheel (node 0): axis error 0x00000040 in state 1"), std::string::npos)
        << r.message;
    EXPECT_EQ(std::string(r.message).find("left wheel"), std::string::npos) << r.message;
    EXPECT_NEAR(s.t_s(), 2.0, 0.002);  // start_timeout_s
    s.clock->wait_until(s.clock->now_ns() + kMs);
    EXPECT_EQ(s.emu->status().state[1], 1u);  // the driver sent idle to both after the timeout
}

TEST(OdriveCoSim, StopAnsweringTripsOnFeedbackTimeout) {
    sim::FaultSwitches f;
    f.stop_answering_at_s = 0.3;
    CoSim s(shipped_can_config(), f);
    ASSERT_TRUE(s.drv->start().ok);
    s.cycles_until_fault(1000);
    ASSERT_TRUE(s.drv->any_fault());
    const double t = s.t_s();
    std::printf("[ measure  ] drives silent from 0.300 s, driver fault at %.4f s\n", t);
    EXPECT_EQ(s.drv->fault(0), Fault::feedback_timeout);  // 20 ms, before the 50 ms heartbeat timeout
    EXPECT_EQ(s.drv->fault(1), Fault::feedback_timeout);
    EXPECT_GT(t, 0.3 + 0.020 - 0.001);
    EXPECT_LE(t, 0.3 + 0.020 + 0.002);
}

TEST(OdriveCoSim, StopAnsweringTripsOnHeartbeatTimeoutWhenThatComesFirst) {
    auto c = shipped_can_config();
    simtest::od(c).feedback_timeout_s = 0.2;  // longer than the 50 ms heartbeat timeout
    sim::FaultSwitches f;
    f.stop_answering_at_s = 0.3;
    CoSim s(c, f);
    ASSERT_TRUE(s.drv->start().ok);
    s.cycles_until_fault(1000);
    const double t = s.t_s();
    EXPECT_EQ(s.drv->fault(0), Fault::heartbeat_timeout);
    EXPECT_EQ(s.drv->fault(1), Fault::heartbeat_timeout);
    // last heartbeat before 0.3 s at 0.29 s (100 Hz from t = 0) + 50 ms
    EXPECT_GT(t, 0.29 + 0.050 - 0.001);
    EXPECT_LE(t, 0.30 + 0.050 + 0.002);
}

TEST(OdriveCoSim, TenPercentFeedbackDropIsTolerated) {
    sim::FaultSwitches f;
    f.drop_share = 0.1;  // of the encoder estimates (drop_feedback_only)
    f.seed = 7;
    CoSim s(shipped_can_config(), f);
    ASSERT_TRUE(s.drv->start().ok);
    std::uint32_t seq0[2] = {0, 0};
    std::int64_t max_age = 0;
    for (int k = 0; k < 3000; ++k) {
        s.cycle(1.0, 1.0);
        if (k == 0) seq0[0] = s.fb.wheel[0].sequence, seq0[1] = s.fb.wheel[1].sequence;
        for (const auto& w : s.fb.wheel) max_age = std::max(max_age, w.age_ns);
        ASSERT_FALSE(s.drv->any_fault()) << "cycle " << k;
    }
    const sim::SimNodeCounters& nc = s.node->counters();
    const double encoder_frames = 2.0 * 3000.0;
    const double share = static_cast<double>(nc.tx_dropped) / encoder_frames;
    std::printf("[ measure  ] dropped %llu encoder frames (%.1f %%), newest sample at most %.1f ms old at read\n",
                static_cast<unsigned long long>(nc.tx_dropped), 100.0 * share, static_cast<double>(max_age) * 1e-6);
    EXPECT_GT(share, 0.08);
    EXPECT_LT(share, 0.12);
    const std::uint32_t got = s.fb.wheel[0].sequence - seq0[0];
    EXPECT_GT(got, 2600u);
    EXPECT_LT(got, 2800u);
    EXPECT_LT(max_age, 10 * kMs);  // the cycle's own staleness limit (paper.yaml supervisor) holds
}

TEST(OdriveCoSim, DriverEstopLatchesInTheDrivesUntilTheNextStart) {
    CoSim s(shipped_can_config());
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 100; ++k) s.cycle(2.0, 2.0);
    s.drv->estop();
    const auto refused0 = s.emu->status().refused_torque;
    for (int k = 0; k < 200; ++k) s.cycle(2.0, 2.0);  // the host keeps writing (0 Nm now)
    EXPECT_EQ(s.drv->fault(0), Fault::estop);
    EXPECT_EQ(s.drv->fault(1), Fault::estop);
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(s.emu->status().error[i], sim::odrive_codes::kAxisEstopRequested);
        EXPECT_EQ(s.emu->status().state[i], 1u);
        EXPECT_EQ(s.emu->status().commanded_torque_nm[i], 0.0);
        EXPECT_EQ(s.fb.wheel[i].error, 0x4000u);
    }
    EXPECT_GE(s.emu->status().refused_torque, refused0 + 2 * 199);
    // Only Clear_Errors (the next start()) releases it.
    s.drv->stop();
    const hal::StartResult r = s.drv->start();
    ASSERT_TRUE(r.ok) << r.message;
    for (int k = 0; k < 50; ++k) s.cycle(2.0, 2.0);
    EXPECT_FALSE(s.drv->any_fault());
    EXPECT_EQ(s.emu->status().commanded_torque_nm[0], 2.0);
}

TEST(OdriveCoSim, AnEstopFrameFromElsewhereLatchesAndTheDriverSeesIt) {
    CoSim s(shipped_can_config());
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 50; ++k) s.cycle(2.0, 2.0);
    ASSERT_EQ(s.bus->host().send(raw(0x022, {})), can::SendResult::ok);  // Estop to node 1, as an e-stop box would
    s.cycles_until_fault(100, 2.0, 2.0);
    EXPECT_EQ(s.drv->fault(1), Fault::axis_error);
    EXPECT_EQ(s.fb.wheel[1].error, 0x4000u);
    for (int k = 0; k < 200; ++k) s.cycle(2.0, 2.0);
    EXPECT_EQ(s.emu->status().error[1] & sim::odrive_codes::kAxisEstopRequested,
              sim::odrive_codes::kAxisEstopRequested);
    EXPECT_EQ(s.emu->status().state[1], 1u);
    EXPECT_EQ(s.emu->status().commanded_torque_nm[0], 0.0);  // the driver zeroed and e-stopped the other one too
}

TEST(OdriveCoSim, StopPutsBothAxesIdle) {
    CoSim s(shipped_can_config());
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 50; ++k) s.cycle(2.0, 2.0);
    s.drv->stop();
    s.clock->wait_until(s.clock->now_ns() + kMs);
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(s.emu->status().state[i], 1u);
        EXPECT_EQ(s.emu->status().error[i], 0u);
        EXPECT_EQ(s.emu->status().commanded_torque_nm[i], 0.0);
    }
    EXPECT_EQ(s.emu->axis(0).input_torque_nm, 0.0f);  // stop() sent 0 Nm before idle
}

TEST(OdriveCoSim, DriverFeedsTheWatchdogAndItBitesWhenTheHostStopsWriting) {
    sim::OdriveEmulatorOptions o;
    o.watchdog_enabled = true;
    o.watchdog_timeout_s = 0.05;  // as config/odrive-can0.yaml recommends for the real drives
    CoSim s(shipped_can_config(), {}, o);
    ASSERT_TRUE(s.drv->start().ok);
    for (int k = 0; k < 1000; ++k) s.cycle(1.0, 1.0);
    EXPECT_FALSE(s.drv->any_fault());
    EXPECT_EQ(s.emu->axis(0).watchdog_expiries, 0u);
    for (int k = 0; k < 100 && !s.drv->any_fault(); ++k) s.cycle(1.0, 1.0, /*write=*/false);
    ASSERT_TRUE(s.drv->any_fault());
    EXPECT_EQ(s.drv->fault(0), Fault::axis_error);
    EXPECT_EQ(s.fb.wheel[0].error, sim::odrive_codes::kAxisWatchdogTimerExpired);  // 0x800
    EXPECT_EQ(s.emu->axis(0).watchdog_expiries, 1u);
}
