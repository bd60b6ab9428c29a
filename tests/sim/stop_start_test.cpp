// The controlled stop and the start on the simulated robot (time_scaling.hpp, docs/safety.md):
// a decelerating stop brings the true robot to rest on its path (no coasting once the drives are
// off), the torque-ramp stop it replaces leaves it rolling at speed; a fault during the stop is zero
// torque at once; the end of the run's duration is such a stop too; a start from rest does not
// jump.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/time_scaling.hpp"
#include "ddmr/sim/sim_drives.hpp"

using namespace ddmr;

namespace {

fw::TimeScaling ramps(bool from_rest) {
    fw::TimeScaling s;
    s.start_from_rest = from_rest;
    s.start_sdd_max = 0.5;   // v = 1 m/s: 0.5 m/s²
    s.start_sddd_max = 1.0;  // 1 m/s³
    s.stop_sdd_max = 0.5;
    s.stop_sddd_max = 1.0;
    return s;
}

struct Rig {
    fw::Model model{fw::RobotParams::paper()};
    fw::LineTrajectory line{0, 0, 0, 1.0};
    fw::TimeScaledSource source;
    fw::KinematicController kin{fw::KinematicLaw::kanayama, {}};
    fw::DynamicController dyn{fw::DynamicLaw::twotsm, model, {}};
    sim::SimRobot robot{sim::PlantConfig{}, sim::SensorConfig{}};  // at the origin, on the line
    sim::SimWheelDrives drives{robot};
    sim::LockStepClock clock;
    fw::CycleConfig cc;
    std::unique_ptr<fw::Cycle> cycle;
    double peak_torque_first_s = 0.0;
    Rig(bool decelerate, bool from_rest) : source(line, ramps(from_rest)) {
        cc.supervisor.stop_decelerates = decelerate;
        cc.supervisor.stop_hold_s = 0.5;
        cc.supervisor.stop_ramp_s = 0.5;
        cycle = std::make_unique<fw::Cycle>(cc, model, drives, source, kin, dyn, nullptr, nullptr);
        EXPECT_TRUE(drives.start().ok);
        EXPECT_TRUE(cycle->begin(clock.now_ns()));
    }
    // Steps by hand (the executive's schedule: cycle k at k·dt); returns the state.
    fw::SupervisorState step() {
        const std::uint64_t k = cycle->cycle_index();
        const fw::SupervisorState s = cycle->step(clock.wait_until(static_cast<std::int64_t>(k) * 1'000'000), 0);
        const fw::Record& r = cycle->last();
        if (r.t < 1.0) peak_torque_first_s = std::max({peak_torque_first_s, std::fabs(r.tau_r), std::fabs(r.tau_l)});
        return s;
    }
    // The drives are off: zero torque, the plant runs on for `s` seconds.
    double coast_distance(double s) {
        const sim::PlantState x0 = robot.plant().state();
        robot.set_torque(0.0, 0.0);
        robot.advance_to(robot.time_s() + s);
        const sim::PlantState x1 = robot.plant().state();
        return std::hypot(x1.x - x0.x, x1.y - x0.y);
    }
};

}  // namespace

TEST(DeceleratingStop, TheRobotComesToRestOnItsPathThenTheDrivesAreDisabled) {
    Rig rig(true, true);
    for (int i = 0; i < 8000; ++i) ASSERT_EQ(rig.step(), fw::SupervisorState::run);
    const double x_at_request = rig.cycle->last().x_ref;
    EXPECT_NEAR(x_at_request, 8.0 - 1.25, 0.01);  // the start ramp cost 1.25 s of path time
    EXPECT_GT(rig.robot.plant().state().v, 0.95);
    rig.cycle->request_stop();
    int cycles = 0, holding = 0;
    double max_off_path = 0.0;
    while (rig.step() == fw::SupervisorState::stopping) {
        ++cycles;
        ASSERT_LT(cycles, 20000);
        const fw::Record& r = rig.cycle->last();
        max_off_path = std::max(max_off_path, std::fabs(rig.robot.plant().state().y));
        if (r.v_traj == 0.0) {
            ++holding;
            EXPECT_NE(r.tau_r, 0.0);  // under control while held (the disturbance acts)
        }
    }
    EXPECT_EQ(rig.cycle->state(), fw::SupervisorState::safe);
    EXPECT_EQ(rig.cycle->fault(), fw::FaultReason::stop_request);
    EXPECT_EQ(rig.cycle->last().tau_r, 0.0);  // the cycle that goes safe writes zero torque
    EXPECT_EQ(rig.cycle->last().tau_l, 0.0);
    EXPECT_NEAR(cycles, 2500 + 500, 3);  // the 2.5 s deceleration, then the 0.5 s hold
    EXPECT_NEAR(holding, 500, 2);
    const sim::PlantState x = rig.robot.plant().state();
    EXPECT_LT(std::fabs(x.v), 0.01) << "true plant speed at the disable";
    EXPECT_NEAR(x.x, x_at_request + 1.25, 0.02);  // the stop's distance: v · stop_distance()
    EXPECT_LT(max_off_path, 0.01);
    EXPECT_LT(rig.coast_distance(2.0), 0.03) << "the robot rolled on after the disable";
}

// What the decelerating stop replaces (and the simulation's paper scenario keeps): the torque is
// faded while the reference runs on, and the robot leaves the stop at speed.
TEST(DeceleratingStop, TheTorqueRampStopLeavesTheRobotRolling) {
    Rig rig(false, true);
    for (int i = 0; i < 8000; ++i) rig.step();
    rig.cycle->request_stop();
    while (rig.step() == fw::SupervisorState::stopping) {}
    ASSERT_EQ(rig.cycle->state(), fw::SupervisorState::safe);
    EXPECT_GT(rig.robot.plant().state().v, 0.9);
    EXPECT_GT(rig.coast_distance(2.0), 1.5);
}

TEST(DeceleratingStop, AFaultDuringTheStopIsZeroTorqueAtOnce) {
    Rig rig(true, false);
    for (int i = 0; i < 3000; ++i) rig.step();
    rig.cycle->request_stop();
    for (int i = 0; i < 500; ++i) ASSERT_EQ(rig.step(), fw::SupervisorState::stopping);
    ASSERT_NE(rig.cycle->last().tau_r, 0.0);  // decelerating under control
    rig.cycle->trip_overrun_budget(7);
    EXPECT_EQ(rig.step(), fw::SupervisorState::fault);
    EXPECT_EQ(rig.cycle->last().tau_r, 0.0);
    EXPECT_EQ(rig.cycle->last().tau_l, 0.0);
    EXPECT_EQ(rig.robot.torque_command(0), 0.0);
    EXPECT_EQ(rig.robot.torque_command(1), 0.0);
}

TEST(DeceleratingStop, TheEndOfTheDurationIsAControlledStopToo) {
    Rig rig(true, true);
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, 6000);
    EXPECT_TRUE(st.stopped_at_duration_end);
    EXPECT_EQ(rig.cycle->state(), fw::SupervisorState::safe);
    EXPECT_EQ(rig.cycle->fault(), fw::FaultReason::duration_end);
    EXPECT_NEAR(static_cast<double>(st.cycles), 6000 + 2500 + 500, 3);
    EXPECT_LT(std::fabs(rig.robot.plant().state().v), 0.01);
}

TEST(DeceleratingStop, AStopSignalDuringTheRunDeceleratesThroughTheExecutive) {
    Rig rig(true, true);
    fw::run_fixed_rate(rig.clock, *rig.cycle, 100);  // duration reached: stops (from 0.05 m/s)
    ASSERT_EQ(rig.cycle->state(), fw::SupervisorState::safe);
    Rig rig2(true, true);
    std::atomic<bool> stop{false};
    for (int i = 0; i < 5000; ++i) rig2.step();
    stop = true;
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig2.clock, *rig2.cycle, 1000000, &stop);
    EXPECT_TRUE(st.stopped_by_request);
    EXPECT_EQ(rig2.cycle->state(), fw::SupervisorState::safe);
    EXPECT_EQ(rig2.cycle->fault(), fw::FaultReason::stop_request);
    EXPECT_LT(std::fabs(rig2.robot.plant().state().v), 0.01);
}

TEST(StartFromRest, TheStartDoesNotJump) {
    Rig ramped(true, true), jumped(true, false);
    for (int i = 0; i < 1000; ++i) {
        ramped.step();
        jumped.step();
    }
    EXPECT_EQ(ramped.cycle->state(), fw::SupervisorState::run);
    // The full-speed start asks 1 m/s of a robot at rest at once; the ramp asks 0.5 m/s² at most.
    EXPECT_LT(ramped.peak_torque_first_s, 0.25 * jumped.peak_torque_first_s)
        << "ramped " << ramped.peak_torque_first_s << " Nm, full-speed start " << jumped.peak_torque_first_s << " Nm";
    EXPECT_LT(ramped.robot.plant().state().v, 0.5 * 1.0 * 1.0 + 0.05);  // ṡ(1 s) = J·t²/2 = 0.5
}
