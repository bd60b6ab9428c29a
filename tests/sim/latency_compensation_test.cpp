// Latency compensation in the cycle (cycle.hpp): the reference is sampled at the cycle's actual
// time (slot + lateness) and the pose is predicted from the drives' samples to that instant by
// velocity × age; the q̈ estimate uses the samples' own interval and holds without a new sample.
// Checked against hand-computed values on scripted feedback, and with the compensation off.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "ddmr/firmware/cycle.hpp"

using namespace ddmr;

namespace {

// Feedback exactly as the test sets it; records what the cycle wrote.
class ScriptedDrives final : public hal::WheelDrives {
public:
    hal::StartResult start() override { return hal::StartResult{true, {}}; }
    hal::LinkStatus read(std::int64_t, hal::DriveFeedback& out) noexcept override {
        out = fb;
        hal::LinkStatus l;
        l.ok = true;
        return l;
    }
    void write(std::int64_t, const hal::TorqueCommand&) noexcept override {}
    hal::StopResult stop() noexcept override { return {}; }
    hal::DriveFeedback fb{};
    void set(double angle_rad, double vel_rad_s, std::int64_t age_ns, std::uint32_t seq) {
        for (auto& w : fb.wheel) {
            w.valid = true;
            w.angle_rad = angle_rad;
            w.velocity_rad_s = vel_rad_s;
            w.age_ns = age_ns;
            w.sequence = seq;
        }
    }
};

struct Rig {
    fw::Model model{fw::RobotParams::paper()};  // R = 0.25 m, L = 1 m
    fw::CircleTrajectory traj{0, 0, 5, 1, 0};
    fw::KinematicController kin{fw::KinematicLaw::kanayama, {}};
    fw::DynamicController dyn{fw::DynamicLaw::twotsm, model, {}};
    ScriptedDrives drives;
    std::unique_ptr<fw::TelemetryRing> ring = std::make_unique<fw::TelemetryRing>();
    fw::CycleConfig cc;
    std::unique_ptr<fw::Cycle> cycle;
    explicit Rig(bool compensate) {
        cc.initial_pose = {5.0, 0.0, M_PI / 2};  // on the circle, heading along it
        cc.latency_compensation = compensate;
        cc.supervisor.feedback_timeout_cycles = 100;
        cycle = std::make_unique<fw::Cycle>(cc, model, drives, traj, kin, dyn, ring.get(), nullptr);
        drives.set(0.0, 4.0, 0, 1);  // both wheels 4 rad/s: 1 m/s straight ahead
        cycle->arming();
        EXPECT_TRUE(cycle->begin(0));
    }
};

}  // namespace

TEST(LatencyCompensation, ReferenceAtTheCyclesActualTimeAndPosePredictedByTheSampleAge) {
    Rig rig(true);
    // cycle 0 at slot 0, woken 1.5 ms late; the samples (angle 0: no motion since begin) are 2 ms old
    rig.drives.set(0.0, 4.0, 2'000'000, 2);
    rig.cycle->step(1'500'000, 1'500'000);
    const fw::Record& r = rig.cycle->last();
    const fw::Reference ref = rig.traj.sample(0.0015);
    EXPECT_DOUBLE_EQ(r.x_ref, ref.pose.x_m);
    EXPECT_DOUBLE_EQ(r.y_ref, ref.pose.y_m);
    EXPECT_NE(r.y_ref, rig.traj.sample(0.0).pose.y_m);
    // heading +y at 1 m/s: 2 ms of prediction = 2 mm along +y, by hand
    EXPECT_NEAR(r.x, 5.0, 1e-12);
    EXPECT_NEAR(r.y, 0.002, 1e-12);
    EXPECT_NEAR(r.theta, M_PI / 2, 1e-12);
}

TEST(LatencyCompensation, OffMeansReferenceAtTheSlotAndPoseAtTheSample) {
    Rig rig(false);
    rig.drives.set(0.0, 4.0, 2'000'000, 2);
    rig.cycle->step(1'500'000, 1'500'000);
    const fw::Record& r = rig.cycle->last();
    EXPECT_DOUBLE_EQ(r.x_ref, rig.traj.sample(0.0).pose.x_m);
    EXPECT_DOUBLE_EQ(r.y_ref, rig.traj.sample(0.0).pose.y_m);
    EXPECT_NEAR(r.y, 0.0, 1e-12);
}

TEST(LatencyCompensation, PredictionIsNotTakenIntoTheOdometry) {
    Rig rig(true);
    rig.drives.set(0.0, 4.0, 3'000'000, 2);  // 3 ms old: +3 mm predicted
    rig.cycle->step(0, 0);
    EXPECT_NEAR(rig.cycle->last().y, 0.003, 1e-12);
    rig.drives.set(0.0, 4.0, 0, 3);  // a fresh sample with the same angle: no motion, no prediction
    rig.cycle->step(1'000'000, 0);
    EXPECT_NEAR(rig.cycle->last().y, 0.0, 1e-12);
}

TEST(LatencyCompensation, AccelerationEstimateUsesTheSamplesIntervalAndHoldsWithoutANewOne) {
    Rig on(true);
    Rig off(false);
    // cycle 0: a sample at 0 (age 0) with v = 1 m/s; the estimator starts from it
    for (Rig* r : {&on, &off}) {
        r->drives.set(0.0, 4.0, 0, 2);
        r->cycle->step(0, 0);
    }
    // cycle 1 (t = 1 ms): no new sample (same sequence, 1 ms older): compensated, q̈ holds at 0;
    // uncompensated, the same velocity gives a zero difference: also 0
    for (Rig* r : {&on, &off}) {
        r->drives.set(0.0, 4.0, 1'000'000, 2);
        r->cycle->step(1'000'000, 0);
    }
    const double edd_on_1 = on.cycle->last().edd_v + on.cycle->last().dv_ref;  // = q̈ estimate (v)
    const double edd_off_1 = off.cycle->last().edd_v + off.cycle->last().dv_ref;
    EXPECT_NEAR(edd_on_1, 0.0, 1e-12);
    EXPECT_NEAR(edd_off_1, 0.0, 1e-12);
    // cycle 2 (t = 2 ms): a new sample taken at 2 ms with v = 1.002 m/s (wheels 4.008 rad/s):
    // the difference is 0.002 m/s over the samples' 2 ms = 1 m/s² (compensated) against
    // 0.002 / 1 ms = 2 m/s² (nominal dt); both then through the same low-pass
    for (Rig* r : {&on, &off}) {
        r->drives.set(0.0, 4.008, 0, 3);
        r->cycle->step(2'000'000, 0);
    }
    const double qdd_on = on.cycle->last().edd_v + on.cycle->last().dv_ref;
    const double qdd_off = off.cycle->last().edd_v + off.cycle->last().dv_ref;
    const double a = std::exp(-2.0 * M_PI * 100.0 * 1e-3);  // accel_filter_hz 100 at dt 1 ms
    EXPECT_NEAR(qdd_on, (1.0 - a) * 1.0, 1e-9);
    EXPECT_NEAR(qdd_off, (1.0 - a) * 2.0, 1e-9);
}
