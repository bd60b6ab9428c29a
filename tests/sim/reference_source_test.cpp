// The reference-source seam (reference_source.hpp): the Cycle asks its ReferenceSource once per
// step at the schedule's time, and a source fed from outside the cycle (velocity commands through
// an SPSC ring) drives the simulated robot with no change to the Cycle.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/sim/sim_drives.hpp"
#include "velocity_command_source.hpp"

using namespace ddmr;

namespace {

struct Rig {
    fw::Model model{fw::RobotParams::paper()};
    fw::KinematicController kin{fw::KinematicLaw::kanayama, {}};
    fw::DynamicController dyn{fw::DynamicLaw::twotsm, model, {}};
    sim::SimRobot robot{sim::PlantConfig{}, sim::SensorConfig{}};
    sim::SimWheelDrives drives{robot};
    sim::LockStepClock clock;
    test::CommandRing commands;
    test::VelocityCommandSource source{commands, fw::Pose{}};
    fw::CycleConfig cc;
    std::unique_ptr<fw::Cycle> cycle;
    Rig() {
        cycle = std::make_unique<fw::Cycle>(cc, model, drives, source, kin, dyn, nullptr, nullptr);
        EXPECT_TRUE(drives.start().ok);
        EXPECT_TRUE(cycle->begin(clock.now_ns()));
    }
};

}  // namespace

TEST(ReferenceSource, TheCycleAsksOncePerStepAtTheSchedulesTime) {
    Rig rig;
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, 250);
    EXPECT_EQ(st.cycles, 250u);
    EXPECT_EQ(rig.source.calls(), 250u);
    EXPECT_DOUBLE_EQ(rig.source.last_t(), 249 * rig.cc.dt_s);  // lock-step: no lateness, t = k·dt
}

TEST(ReferenceSource, VelocityCommandsFromOutsideTheCycleDriveTheRobot) {
    Rig rig;
    ASSERT_TRUE(rig.commands.push({1.0, 0.2}));  // 1 m/s on a 5 m radius
    fw::run_fixed_rate(rig.clock, *rig.cycle, 10000);
    ASSERT_EQ(rig.cycle->state(), fw::SupervisorState::run);
    EXPECT_EQ(rig.source.consumed(), 1u);
    const fw::Record& r = rig.cycle->last();
    EXPECT_EQ(r.v_traj, 1.0);
    EXPECT_EQ(r.omega_traj, 0.2);
    EXPECT_LT(r.distance, 0.01);                                      // on the commanded arc
    EXPECT_NEAR(r.x_ref, 5.0 * std::sin(0.2 * (10.0 - 1e-3)), 1e-6);  // the source's own integration

    // A new command from outside, mid-run: the same Cycle follows it.
    ASSERT_TRUE(rig.commands.push({0.5, -0.1}));
    fw::run_fixed_rate(rig.clock, *rig.cycle, 5000);
    ASSERT_EQ(rig.cycle->state(), fw::SupervisorState::run);
    EXPECT_EQ(rig.source.consumed(), 2u);
    EXPECT_EQ(rig.cycle->last().v_traj, 0.5);
    EXPECT_EQ(rig.cycle->last().omega_traj, -0.1);
    EXPECT_LT(rig.cycle->last().distance, 0.01);
    EXPECT_NEAR(rig.cycle->last().v, 0.5, 0.01);
}
