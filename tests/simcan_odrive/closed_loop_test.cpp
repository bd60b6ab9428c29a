// The paper circle (config/paper.yaml: 2TSM + Kanayama, 1 kHz) closed over CAN: the firmware's
// cycle → OdriveWheelDrives → LoopbackBus → simulated ODrive axes → SimRobot, in co-simulation,
// against the same scenario in-process (host::run, backend sim).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "closed_loop.hpp"
#include "ddmr/host/runner.hpp"

using namespace ddmr;
using simtest::CanRun;
using simtest::paper_scenario;
using simtest::run_circle_over_can;
using simtest::shipped_can_config;

TEST(OdriveClosedLoop, PaperCircleOverCoSimulatedCanMatchesTheInProcessRun) {
    const host::AppConfig cfg = paper_scenario(20.0);
    ASSERT_EQ(cfg.backend, "sim");
    ASSERT_EQ(cfg.dynamic_law, fw::DynamicLaw::twotsm);
    ASSERT_EQ(cfg.kinematic_law, fw::KinematicLaw::kanayama);
    ASSERT_EQ(cfg.trajectory.type, host::TrajectoryType::circle);

    const host::RunResult ref = host::run(cfg);
    ASSERT_EQ(ref.state, fw::SupervisorState::run);
    ASSERT_EQ(ref.exec.cycles, 20000u);

    const CanRun can = run_circle_over_can(cfg, shipped_can_config());
    ASSERT_TRUE(can.started) << can.start_message;
    EXPECT_EQ(can.state, fw::SupervisorState::run)
        << fw::to_string(can.fault) << " wheel " << can.fault_wheel << " code " << can.fault_code;
    EXPECT_EQ(can.exec.cycles, 20000u);
    EXPECT_EQ(can.exec.overruns, 0u);

    const double rms_can = can.metrics.rms_distance();
    const double rms_ref = ref.metrics.rms_distance();
    std::printf(
        "[ measure  ] paper circle 20 s, RMS distance after 5 s: in-process %.6f m (max %.6f), "
        "co-simulated CAN %.6f m (max %.6f), ratio %.2f; start-up %.4f s simulated\n",
        rms_ref, ref.metrics.max_d, rms_can, can.metrics.max_d, rms_can / rms_ref, can.startup_s);
    std::printf(
        "[ measure  ] peak torque in-process %.2f Nm, CAN %.2f Nm; drives: rx %llu, ignored %llu, "
        "refused torque %llu; node tx %llu\n",
        ref.metrics.peak_torque_nm, can.metrics.peak_torque_nm, static_cast<unsigned long long>(can.drives.rx_frames),
        static_cast<unsigned long long>(can.drives.rx_ignored),
        static_cast<unsigned long long>(can.drives.refused_torque),
        static_cast<unsigned long long>(can.node.tx_frames));
    RecordProperty("rms_distance_can_m", std::to_string(rms_can));
    RecordProperty("rms_distance_in_process_m", std::to_string(rms_ref));
    EXPECT_GT(can.metrics.samples_after_transient, 14000u);
    EXPECT_LE(rms_can, 0.010);
    EXPECT_LE(rms_can, 2.0 * rms_ref);
    // The fast terminal 2TSM of config/paper.yaml (docs/paper-notes.md N7) clamps at 100 Nm for
    // 62 cycles of the off-path start (the paper form: 0); over CAN exactly as in-process.
    EXPECT_EQ(can.metrics.saturated_cycles, ref.metrics.saturated_cycles);
    EXPECT_LE(can.metrics.saturated_cycles, 100u);
    // Every torque command after start-up was taken by the drives (only the 2 sent before arming were refused).
    EXPECT_EQ(can.drives.refused_torque, 2u);
    EXPECT_EQ(can.drives.rx_ignored, 0u);
    // The robot is on the circle (radius 5 m around the origin) at the end.
    EXPECT_NEAR(std::hypot(can.final_x, can.final_y), 5.0, 0.01);
}
