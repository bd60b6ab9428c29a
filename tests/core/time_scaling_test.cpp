// The reference's path time (time_scaling.hpp): the start from rest and the stop along the path
// within their bounds, continuous, with v_r, ω_r, v̇_r, ω̇_r equal to the finite differences of the
// pose and the velocities; the relative frame; and the supervisor's hold of the standstill.
#include <cmath>

#include <gtest/gtest.h>

#include "ddmr/firmware/supervisor.hpp"
#include "ddmr/firmware/time_scaling.hpp"
#include "ddmr/firmware/trajectory.hpp"

using namespace ddmr;

namespace {
fw::TimeScaling scaling(double A, double J, double As, double Js, bool from_rest = true) {
    fw::TimeScaling s;
    s.start_from_rest = from_rest;
    s.start_sdd_max = A;
    s.start_sddd_max = J;
    s.stop_sdd_max = As;
    s.stop_sddd_max = Js;
    return s;
}

// Walks the source every h over [t0, t1] checking |s̈| ≤ A, |Δs̈/h| ≤ J, 0 ≤ ṡ ≤ 1, continuity.
void expect_within(const fw::TimeScaledSource& src, double t0, double t1, double A, double J) {
    constexpr double h = 1e-4;
    fw::PathState prev = src.path(t0);
    for (double t = t0 + h; t <= t1; t += h) {
        const fw::PathState x = src.path(t);
        ASSERT_LE(std::fabs(x.sdd), A + 1e-9) << "t " << t;
        ASSERT_LE(std::fabs(x.sdd - prev.sdd) / h, J * (1.0 + 1e-6) + 1e-6) << "t " << t;
        ASSERT_GE(x.sd, -1e-12) << "t " << t;
        ASSERT_LE(x.sd, 1.0 + 1e-12) << "t " << t;
        ASSERT_NEAR(x.sd, prev.sd, A * h + 1e-12) << "t " << t;   // ṡ continuous
        ASSERT_NEAR(x.s, prev.s, h * (1.0 + 1e-9)) << "t " << t;  // s continuous
        prev = x;
    }
}
}  // namespace

TEST(TimeScaling, StartFromRestTrapezoidTakesOneOverAPlusAOverJ) {
    const fw::LineTrajectory line(0, 0, 0, 1.0);
    const fw::TimeScaledSource src(line, scaling(0.5, 1.0, 0.5, 1.0));
    EXPECT_DOUBLE_EQ(src.start_ramp_s(), 1.0 / 0.5 + 0.5 / 1.0);  // 2.5 s
    EXPECT_EQ(src.path(0.0).sd, 0.0);
    EXPECT_EQ(src.path(0.0).sdd, 0.0);
    EXPECT_NEAR(src.path(0.5).sdd, 0.5, 1e-12);  // jerk phase done: s̈ = A
    EXPECT_NEAR(src.path(1.25).sd, 0.5, 1e-12);  // symmetric: half way at half time
    EXPECT_EQ(src.path(2.5).sd, 1.0);
    EXPECT_EQ(src.path(10.0).sd, 1.0);
    EXPECT_NEAR(src.path(10.0).s, 10.0 - 1.25, 1e-9);  // the ramp cost half its time in path time
    expect_within(src, 0.0, 4.0, 0.5, 1.0);
}

TEST(TimeScaling, StartTriangularWhenTheAccelerationBoundIsNotReached) {
    const fw::LineTrajectory line(0, 0, 0, 1.0);
    const fw::TimeScaledSource src(line, scaling(2.0, 1.0, 2.0, 1.0));  // A²/J = 4 ≥ 1
    EXPECT_DOUBLE_EQ(src.start_ramp_s(), 2.0);                          // 2·√(1/J)
    EXPECT_NEAR(src.path(1.0).sdd, 1.0, 1e-12);                         // peak √J
    expect_within(src, 0.0, 3.0, 2.0, 1.0);
}

TEST(TimeScaling, WithoutStartFromRestThePathTimeIsTheTimeExactly) {
    const fw::CircleTrajectory circle(0, 0, 5, 1, 0);
    fw::TimeScaledSource src(circle, scaling(0.5, 1.0, 0.5, 1.0, false));
    for (double t : {0.0, 1e-3, 0.123, 7.0, 39.999}) {
        const fw::Reference a = src.next(t), b = circle.sample(t);
        EXPECT_EQ(a.pose.x_m, b.pose.x_m);
        EXPECT_EQ(a.pose.y_m, b.pose.y_m);
        EXPECT_EQ(a.v_m_s, b.v_m_s);
        EXPECT_EQ(a.w_rad_s, b.w_rad_s);
        EXPECT_EQ(a.dv_m_s2, b.dv_m_s2);
    }
}

TEST(TimeScaling, StopFromFullSpeedReachesRestWithinTheComputedDistanceAndHolds) {
    const fw::LineTrajectory line(1.0, 2.0, 0.0, 0.8);
    fw::TimeScaledSource src(line, scaling(0.5, 1.0, 0.4, 0.8));
    // trapezoid 1 → 0: T = 1/A + A/J, path time covered T/2
    EXPECT_NEAR(src.stop_distance(), 0.5 * (1.0 / 0.4 + 0.4 / 0.8), 1e-12);
    const double t_stop = 5.0;
    const fw::Reference before = src.next(t_stop - 1e-3);
    EXPECT_FALSE(before.finished);
    src.request_stop();
    const fw::Reference at = src.next(t_stop);
    ASSERT_TRUE(src.stop_planned());
    EXPECT_EQ(at.v_m_s, 0.8);  // the stop starts from where the reference is: no jump
    EXPECT_NEAR(src.stop_end_s(), t_stop + 1.0 / 0.4 + 0.4 / 0.8, 1e-12);
    expect_within(src, t_stop, t_stop + 4.0, 0.4, 0.8);
    const fw::Reference end = src.next(src.stop_end_s());
    EXPECT_TRUE(end.finished);
    EXPECT_EQ(end.v_m_s, 0.0);
    EXPECT_EQ(end.dv_m_s2, 0.0);
    const double x_stop = at.pose.x_m;
    EXPECT_NEAR(end.pose.x_m - x_stop, 0.8 * src.stop_distance(), 1e-9);  // v · path distance
    const fw::Reference later = src.next(src.stop_end_s() + 100.0);
    EXPECT_TRUE(later.finished);
    EXPECT_EQ(later.pose.x_m, end.pose.x_m);  // standstill: the pose is held
    EXPECT_EQ(later.v_m_s, 0.0);
    // Linear deceleration of the reference within v·A_stop, jerk within v·J_stop.
    double prev_dv = src.next(t_stop).dv_m_s2;
    for (double t = t_stop + 1e-3; t < t_stop + 4.0; t += 1e-3) {
        const fw::Reference r = src.next(t);
        ASSERT_LE(std::fabs(r.dv_m_s2), 0.8 * 0.4 + 1e-9);
        ASSERT_LE(std::fabs(r.dv_m_s2 - prev_dv) / 1e-3, 0.8 * 0.8 * (1.0 + 1e-6));
        prev_dv = r.dv_m_s2;
    }
}

TEST(TimeScaling, StopDuringTheStartRampNeverExceedsFullSpeedAndReachesRest) {
    const fw::LineTrajectory line(0, 0, 0, 1.0);
    for (double t_stop : {0.2, 0.7, 1.5, 2.3}) {
        fw::TimeScaledSource src(line, scaling(0.5, 1.0, 0.3, 0.6));
        src.next(t_stop - 1e-3);
        src.request_stop();
        src.next(t_stop);
        expect_within(src, t_stop, t_stop + 10.0, 0.5, 1.0);
        const fw::Reference end = src.next(src.stop_end_s() + 1e-6);
        EXPECT_TRUE(end.finished) << t_stop;
        EXPECT_NEAR(src.path(src.stop_end_s()).sd, 0.0, 1e-12) << t_stop;
        EXPECT_EQ(end.v_m_s, 0.0) << t_stop;
        EXPECT_LE(src.stop_end_s() - t_stop, 0.5 / 1.0 + 1.0 / 0.3 + 0.3 / 0.6 + 1e-9) << t_stop;
    }
}

TEST(TimeScaling, AStopBeforeAnyMotionIsAtRestAtOnce) {
    const fw::LineTrajectory line(0, 0, 0, 1.0);
    fw::TimeScaledSource src(line, scaling(0.5, 1.0, 0.5, 1.0));
    src.request_stop();
    const fw::Reference r = src.next(0.0);
    EXPECT_TRUE(r.finished);
    EXPECT_EQ(r.v_m_s, 0.0);
}

// The chain rule against finite differences, on a path whose own v and ω vary (the eight), in the
// start ramp, at speed and in the stop.
TEST(TimeScaling, VelocitiesAndTheirDerivativesMatchFiniteDifferences) {
    const fw::EightTrajectory eight(0, 0, 3, 12);
    fw::TimeScaledSource src(eight, scaling(0.4, 0.5, 0.3, 0.4));
    constexpr double h = 1e-5;
    const auto check = [&](double t) {
        const fw::Reference a = src.next(t - h), b = src.next(t), c = src.next(t + h);
        const double dx = (c.pose.x_m - a.pose.x_m) / (2 * h), dy = (c.pose.y_m - a.pose.y_m) / (2 * h);
        const double dth = fw::wrap_angle(c.pose.theta_rad - a.pose.theta_rad) / (2 * h);
        EXPECT_NEAR(dx, b.v_m_s * std::cos(b.pose.theta_rad), 1e-6) << "t " << t;
        EXPECT_NEAR(dy, b.v_m_s * std::sin(b.pose.theta_rad), 1e-6) << "t " << t;
        EXPECT_NEAR(dth, b.w_rad_s, 1e-6) << "t " << t;
        EXPECT_NEAR((c.v_m_s - a.v_m_s) / (2 * h), b.dv_m_s2, 1e-5) << "t " << t;
        EXPECT_NEAR((c.w_rad_s - a.w_rad_s) / (2 * h), b.dw_rad_s2, 1e-5) << "t " << t;
    };
    for (double t : {0.3, 1.0, 2.1, 3.3, 6.0, 9.5}) check(t);  // start ramp (4.3 s) and beyond
    src.request_stop();
    src.next(10.0);
    for (double t : {10.2, 11.0, 12.5, 13.9}) check(t);
    EXPECT_GT(std::fabs(src.next(11.0).dv_m_s2), 0.0);  // the stop is really in there
}

TEST(TimeScaling, RelativeToStartReadsTheTrajectoryInTheStartFrame) {
    const fw::LineTrajectory line(0, 0, 0, 1.0);  // straight ahead from the origin
    fw::TimeScaling s = scaling(0.5, 1.0, 0.5, 1.0, false);
    s.relative = true;
    s.frame = {1.0, 2.0, 1.5707963267948966};
    fw::TimeScaledSource src(line, s);
    const fw::Reference r0 = src.next(0.0), r3 = src.next(3.0);
    EXPECT_DOUBLE_EQ(r0.pose.x_m, 1.0);
    EXPECT_DOUBLE_EQ(r0.pose.y_m, 2.0);
    EXPECT_DOUBLE_EQ(r0.pose.theta_rad, 1.5707963267948966);
    EXPECT_NEAR(r3.pose.x_m, 1.0, 1e-12);  // along the robot's heading (+y)
    EXPECT_NEAR(r3.pose.y_m, 5.0, 1e-12);
    EXPECT_EQ(r3.v_m_s, 1.0);
}

TEST(TimeScaling, PathRateBoundIsTheTighterOfTheConstrainedTerms) {
    EXPECT_DOUBLE_EQ(fw::path_rate_bound(0.5, 1.0, 1.0, 0.2, 9.0), 0.5);  // min(0.5, 5)
    EXPECT_DOUBLE_EQ(fw::path_rate_bound(0.5, 1.0, 0.1, 1.0, 9.0), 0.1);
    EXPECT_DOUBLE_EQ(fw::path_rate_bound(0.5, 0.0, 1.0, 0.5, 9.0), 2.0);  // no speed: ω only
    EXPECT_DOUBLE_EQ(fw::path_rate_bound(0.0, 1.0, 0.0, 1.0, 9.0), 9.0);  // no limit at all
}

TEST(TimeScaling, SamplePeaksFindsTheLargestValuesAndTheirTimes) {
    const fw::EightTrajectory eight(0, 0, 4, 20);  // x = 4 sin(Ωt): |v| peaks at t = 0 with 4Ω·√(1+1)... sampled
    const fw::TrajectoryPeaks p = fw::sample_peaks(eight, 20.0, 1e-3);
    EXPECT_TRUE(p.finite);
    double vmax = 0.0;
    for (double t = 0; t <= 20.0; t += 1e-3) vmax = std::max(vmax, std::fabs(eight.sample(t).v_m_s));
    EXPECT_DOUBLE_EQ(p.v, vmax);
    EXPECT_DOUBLE_EQ(std::fabs(eight.sample(p.t_v).v_m_s), p.v);
    EXPECT_GT(p.dw, 0.0);
}

// ---- the supervisor's side of a decelerating stop ----

namespace {
fw::Supervisor decelerating(double hold_s, double timeout_s) {
    fw::SupervisorConfig c;
    c.stop_decelerates = true;
    c.stop_hold_s = hold_s;
    c.stop_timeout_s = timeout_s;
    fw::Supervisor s(1e-3, c);
    s.arming(0);
    s.armed(0);
    return s;
}
}  // namespace

TEST(SupervisorDeceleratingStop, FullControlUntilRestThenTheHoldThenSafe) {
    fw::Supervisor s = decelerating(0.1, 30.0);
    s.request_stop(1);
    ASSERT_EQ(s.state(), fw::SupervisorState::stopping);
    std::uint64_t k = 1;
    for (int i = 0; i < 3000; ++i) ASSERT_EQ(s.output_scale(++k, false), 1.0);  // decelerating: no fade
    int held = 0;
    while (s.output_scale(++k, true) == 1.0) {
        ASSERT_EQ(s.state(), fw::SupervisorState::stopping);
        ++held;
        ASSERT_LT(held, 1000);
    }
    EXPECT_EQ(held, 100);  // 0.1 s at 1 kHz held under control, the next cycle writes 0
    EXPECT_EQ(s.state(), fw::SupervisorState::safe);
    EXPECT_EQ(s.output_scale(++k, true), 0.0);
}

TEST(SupervisorDeceleratingStop, AReferenceThatNeverRestsTripsAtTheTimeout) {
    fw::Supervisor s = decelerating(0.1, 0.5);
    s.request_stop(1);
    int cycles = 0;
    while (s.output_scale(static_cast<std::uint64_t>(cycles + 2), false) == 1.0) ASSERT_LT(++cycles, 10000);
    EXPECT_EQ(cycles, 500);
    EXPECT_EQ(s.state(), fw::SupervisorState::fault);
    EXPECT_EQ(s.reason(), fw::FaultReason::stop_timeout);
}

TEST(SupervisorDeceleratingStop, AFaultWhileStoppingIsZeroTorqueAtOnce) {
    fw::Supervisor s = decelerating(0.5, 30.0);
    s.request_stop(1);
    EXPECT_EQ(s.output_scale(2, false), 1.0);
    s.trip(3, fw::FaultReason::feedback_stale, 1, 0.02);
    EXPECT_EQ(s.output_scale(3, false), 0.0);
    EXPECT_EQ(s.state(), fw::SupervisorState::fault);
}
