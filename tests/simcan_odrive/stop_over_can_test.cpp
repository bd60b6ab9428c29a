// The controlled stop over the ODrive driver and the simulated ODrive axes (co-simulation): with
// the decelerating stop (the default on `backend: can`) the robot is at rest on its path when the
// axes go idle and stays there; with the torque-ramp stop the axes go idle at speed and the robot
// rolls on (issue 13's "the stop coasts").
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>

#include "cosim.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/time_scaling.hpp"

using namespace ddmr;

namespace {
struct StopResult {
    fw::SupervisorState state = fw::SupervisorState::run;
    fw::FaultReason reason = fw::FaultReason::none;
    double v_at_idle = 0.0;   // [m/s] true speed when the drives' stop was confirmed
    double rolled_m = 0.0;    // true distance covered in the 2 s after it
    double off_path_m = 0.0;  // |y| at the end (the line is y = 0)
    double x_at_idle = 0.0;   // [m] true position along the line when the stop was confirmed
    bool confirmed = false;
    std::uint32_t axis_state[2] = {0, 0};
};

StopResult run_line_and_stop(bool decelerate) {
    const fw::Model model(fw::RobotParams::paper());
    const fw::LineTrajectory line(0, 0, 0, 1.0);
    fw::TimeScaling ts;  // 0.5 m/s², 1 m/s³ at 1 m/s
    ts.start_sdd_max = ts.stop_sdd_max = 0.5;
    ts.start_sddd_max = ts.stop_sddd_max = 1.0;
    fw::TimeScaledSource source(line, ts);
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, {});
    simtest::CoSim s(simtest::shipped_can_config());
    fw::CycleConfig cc;
    cc.supervisor.stop_decelerates = decelerate;
    cc.supervisor.stop_hold_s = 0.3;
    fw::Cycle cycle(cc, model, *s.drv, source, kin, dyn, nullptr, nullptr);
    StopResult r;
    if (!s.drv->start().ok) return r;
    if (!cycle.begin(s.clock->now_ns())) return r;
    std::atomic<bool> stop{false};
    fw::run_fixed_rate(*s.clock, cycle, 6000);  // decelerate: the duration's end is the stop
    if (!decelerate) {
        stop = true;
        fw::run_fixed_rate(*s.clock, cycle, 1000000, &stop);
    }
    r.state = cycle.state();
    r.reason = cycle.fault();
    const hal::StopResult sr = s.drv->stop();  // as the runner does: zero torque, idle, confirmed
    r.confirmed = sr.confirmed;
    const sim::PlantState a = s.robot->plant().state();
    r.v_at_idle = a.v;
    r.x_at_idle = a.x;
    s.clock->wait_until(s.clock->now_ns() + 2'000'000'000);  // the host silent, the drives idle
    const sim::PlantState b = s.robot->plant().state();
    r.rolled_m = std::hypot(b.x - a.x, b.y - a.y);
    r.off_path_m = std::fabs(b.y);
    const sim::EmulatorStatus st = s.emu->status();
    r.axis_state[0] = st.state[0];
    r.axis_state[1] = st.state[1];
    return r;
}
}  // namespace

TEST(OdriveStop, TheDeceleratingStopIdlesTheAxesWithTheRobotAtRestOnItsPath) {
    const StopResult r = run_line_and_stop(true);
    std::printf(
        "[ measure  ] decelerating stop over CAN: true speed at idle %.5f m/s at x %.4f m, rolled %.4f m in 2 s, "
        "off path %.4f m\n",
        r.v_at_idle, r.x_at_idle, r.rolled_m, r.off_path_m);
    EXPECT_EQ(r.state, fw::SupervisorState::safe);
    EXPECT_EQ(r.reason, fw::FaultReason::duration_end);
    EXPECT_TRUE(r.confirmed);
    EXPECT_EQ(r.axis_state[0], 1u);  // idle
    EXPECT_EQ(r.axis_state[1], 1u);
    EXPECT_LT(std::fabs(r.v_at_idle), 0.01);
    EXPECT_NEAR(r.x_at_idle, 6.0 - 1.25 + 1.25, 0.02);  // s(6 s) = 4.75 (the start ramp), + the stop's 1.25
    EXPECT_LT(r.rolled_m, 0.03);
    EXPECT_LT(r.off_path_m, 0.02);
}

TEST(OdriveStop, TheTorqueRampStopIdlesTheAxesAtSpeedAndTheRobotRollsOn) {
    const StopResult r = run_line_and_stop(false);
    std::printf("[ measure  ] torque-ramp stop over CAN: true speed at idle %.5f m/s, rolled %.4f m in 2 s\n",
                r.v_at_idle, r.rolled_m);
    EXPECT_EQ(r.state, fw::SupervisorState::safe);
    EXPECT_TRUE(r.confirmed);
    EXPECT_GT(r.v_at_idle, 0.9);
    EXPECT_GT(r.rolled_m, 1.5);
}
