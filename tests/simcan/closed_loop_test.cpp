// The paper circle (config/paper.yaml: 2TSM + Kanayama, the paper's plant and disturbance) run
// by the firmware's fw::Cycle over the real CiA 402 driver and the simulated CiA 402 drives, in
// co-simulation over the in-memory CAN bus, against the same scenario run in-process
// (host::run with the simulated robot as the HAL backend).
#include <gtest/gtest.h>

#include <cstdio>

#include "cosim_cycle.hpp"
#include "ddmr/host/runner.hpp"

namespace ddmr::simcan_test {
namespace {

constexpr double kSeconds = 20.0;

TEST(CoSimClosedLoop, PaperCircleOverCanopenIsWithinTwiceTheInProcessError) {
    host::AppConfig ref = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    ref.duration_s = kSeconds;
    ref.telemetry = false;
    ref.realtime = false;
    const host::RunResult in_process = host::run(ref);
    ASSERT_EQ(in_process.state, fw::SupervisorState::run) << fw::to_string(in_process.fault);

    Scenario s = cst_scenario();  // the same paper scenario (base: paper.yaml) over CiA 402
    auto co = std::make_unique<CoSimCycle>(s);
    ASSERT_TRUE(co->begin()) << co->message;
    const double t_start = static_cast<double>(co->rig->started_at_ns) * 1e-9;
    const fw::ExecutiveStats st = co->run(kSeconds);
    EXPECT_EQ(st.cycles, static_cast<std::uint64_t>(kSeconds * 1000));
    EXPECT_EQ(st.overruns, 0u);
    ASSERT_EQ(co->cycle.state(), fw::SupervisorState::run)
        << fw::to_string(co->cycle.fault()) << " wheel " << co->cycle.fault_wheel() << " code "
        << co->cycle.fault_code();

    const double rms_can = co->cycle.metrics().rms_distance();
    const double rms_ref = in_process.metrics.rms_distance();
    std::printf(
        "[ simcan  ] paper circle %.0f s, RMS distance error after %.0f s: over CiA 402 co-sim %.3f mm "
        "(max %.3f mm), in-process %.3f mm (max %.3f mm); start-up %.4f s simulated\n",
        kSeconds, s.app.cycle.transient_s, rms_can * 1e3, co->cycle.metrics().max_d * 1e3, rms_ref * 1e3,
        in_process.metrics.max_d * 1e3, t_start);
    ::testing::Test::RecordProperty("rms_mm_cia402_cosim", std::to_string(rms_can * 1e3));
    ::testing::Test::RecordProperty("rms_mm_in_process", std::to_string(rms_ref * 1e3));
    EXPECT_LE(rms_can, 0.010);
    EXPECT_LE(rms_can, 2.0 * rms_ref);
    // The drives applied what the firmware commanded, and nothing was refused or ignored.
    EXPECT_EQ(co->rig->emu.status().refused_torque, 0u);
    EXPECT_EQ(co->rig->emu.status().rx_ignored, 0u);
    EXPECT_EQ(co->rig->link.rx_ignored, 0u);
    EXPECT_EQ(co->rig->node.counters().emulator_overflow, 0u);
    EXPECT_EQ(co->rig->node.counters().tx_failed, 0u);
    // The odometry the firmware closed its loop on is the plant's truth (ideal encoders here,
    // 2^20 counts/rev on the drives): position error below 1 cm after 20 s.
    const sim::PlantState& x = co->rig->robot.plant().state();
    const fw::Record& last = co->cycle.last();
    EXPECT_NEAR(last.x, x.x, 0.01);
    EXPECT_NEAR(last.y, x.y, 0.01);
}

}  // namespace
}  // namespace ddmr::simcan_test
