// Odometry against the analytic arc; trajectory derivatives against finite differences.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/firmware/odometry.hpp"
#include "ddmr/firmware/trajectory.hpp"

using namespace ddmr::fw;

TEST(Odometry, ConstantWheelSpeedArcEndsOnTheAnalyticCircle) {
    const double R = 0.25, L = 1.0;
    Odometry odo(R, L);
    const Pose start{1.0, -2.0, 0.3};
    odo.reset(start, 0.0, 0.0);
    const double wr = 5.0, wl = 3.0;  // [rad/s]
    const double v = R * (wr + wl) / 2.0, w = R * (wr - wl) / (2.0 * L);
    const double dt = 1e-3;
    const int n = 12345;
    for (int k = 1; k <= n; ++k) odo.update(wr * k * dt, wl * k * dt, wr, wl);
    const double T = n * dt;
    const double x = start.x_m + v / w * (std::sin(start.theta_rad + w * T) - std::sin(start.theta_rad));
    const double y = start.y_m - v / w * (std::cos(start.theta_rad + w * T) - std::cos(start.theta_rad));
    EXPECT_NEAR(odo.pose().x_m, x, 1e-6);
    EXPECT_NEAR(odo.pose().y_m, y, 1e-6);
    EXPECT_NEAR(std::remainder(odo.pose().theta_rad - (start.theta_rad + w * T), 2 * M_PI), 0.0, 1e-9);
    EXPECT_NEAR(odo.v_m_s(), v, 1e-12);
    EXPECT_NEAR(odo.omega_rad_s(), w, 1e-12);
}

TEST(Odometry, StraightLineWithEqualWheels) {
    Odometry odo(0.25, 1.0);
    odo.reset(Pose{0, 0, M_PI / 2}, 10.0, 10.0);
    odo.update(14.0, 14.0, 4.0, 4.0);  // 4 rad of wheel = 1 m
    EXPECT_NEAR(odo.pose().x_m, 0.0, 1e-12);
    EXPECT_NEAR(odo.pose().y_m, 1.0, 1e-12);
}

// Unequal wheels (calibrated radii, docs/deploy.md "Calibration"): the smaller left wheel turns
// more for the same metre; the odometry that knows the radii sees a straight line, the one that
// assumes equal wheels a left turn.
TEST(Odometry, UnequalWheelsStraightLine) {
    const double rr = 0.2525, rl = 0.2475, R = 0.25;
    Odometry knows(R, 1.0, rr / R, rl / R), assumes(R, 1.0);
    knows.reset(Pose{0, 0, 0}, 0.0, 0.0);
    assumes.reset(Pose{0, 0, 0}, 0.0, 0.0);
    knows.update(1.0 / rr, 1.0 / rl, 1.0 / rr, 1.0 / rl);  // 1 m of each wheel
    assumes.update(1.0 / rr, 1.0 / rl, 1.0 / rr, 1.0 / rl);
    EXPECT_NEAR(knows.pose().x_m, 1.0, 1e-12);
    EXPECT_NEAR(knows.pose().y_m, 0.0, 1e-12);
    EXPECT_NEAR(knows.pose().theta_rad, 0.0, 1e-12);
    EXPECT_NEAR(knows.omega_rad_s(), 0.0, 1e-12);
    EXPECT_LT(assumes.pose().theta_rad, -0.005);  // believes it turned right (the left wheel "travelled" more)
}

namespace {
// Finite-difference check of every analytic quantity of a trajectory at time t.
void expect_consistent(const Trajectory& tr, double t, const char* name) {
    const double h = 1e-5;
    const Reference a = tr.sample(t - h), b = tr.sample(t + h), r = tr.sample(t);
    const double dx = (b.pose.x_m - a.pose.x_m) / (2 * h);
    const double dy = (b.pose.y_m - a.pose.y_m) / (2 * h);
    const double dth = std::remainder(b.pose.theta_rad - a.pose.theta_rad, 2 * M_PI) / (2 * h);
    EXPECT_NEAR(dx, r.v_m_s * std::cos(r.pose.theta_rad), 1e-6) << name << " t=" << t;
    EXPECT_NEAR(dy, r.v_m_s * std::sin(r.pose.theta_rad), 1e-6) << name << " t=" << t;
    EXPECT_NEAR(dth, r.w_rad_s, 1e-6) << name << " t=" << t;
    EXPECT_NEAR((b.v_m_s - a.v_m_s) / (2 * h), r.dv_m_s2, 1e-6) << name << " t=" << t;
    EXPECT_NEAR((b.w_rad_s - a.w_rad_s) / (2 * h), r.dw_rad_s2, 1e-5) << name << " t=" << t;
}
}  // namespace

TEST(Trajectory, CircleDerivativesAgreeWithFiniteDifferences) {
    CircleTrajectory c(0.5, -1.0, 5.0, 1.0, 0.2);
    for (double t : {0.1, 3.0, 17.3, 39.0}) expect_consistent(c, t, "circle");
    const Reference r = c.sample(0.0);
    EXPECT_NEAR(r.pose.x_m, 0.5 + 5.0 * std::cos(0.2), 1e-12);
    EXPECT_NEAR(r.w_rad_s, 0.2, 1e-12);
}

TEST(Trajectory, FigureEightDerivativesAgreeWithFiniteDifferences) {
    EightTrajectory e(0.0, 0.0, 5.0, 40.0);
    for (double t : {0.1, 5.0, 10.0, 13.7, 20.0, 31.1}) expect_consistent(e, t, "eight");
}

TEST(Trajectory, LineDerivativesAgreeWithFiniteDifferences) {
    LineTrajectory l(1.0, 2.0, 0.7, 0.8);
    for (double t : {0.1, 2.0, 30.0}) expect_consistent(l, t, "line");
}

TEST(Trajectory, WaypointSplineDerivativesAgreeWithFiniteDifferences) {
    WaypointTrajectory w({{0, 0}, {4, 0}, {6, 3}, {3, 6}, {0, 5}}, 1.0);
    ASSERT_GT(w.duration_s(), 0.0);
    for (double f : {0.05, 0.2, 0.33, 0.5, 0.71, 0.9}) expect_consistent(w, f * w.duration_s(), "waypoints");
    // Passes through its waypoints at rest at both ends.
    const Reference s = w.sample(0.0), e = w.sample(w.duration_s() + 1.0);
    EXPECT_NEAR(s.pose.x_m, 0.0, 1e-12);
    EXPECT_NEAR(e.pose.x_m, 0.0, 1e-9);
    EXPECT_NEAR(e.pose.y_m, 5.0, 1e-9);
    EXPECT_NEAR(s.v_m_s, 0.0, 1e-12);
    EXPECT_TRUE(e.finished);
    EXPECT_FALSE(w.sample(0.5 * w.duration_s()).finished);
}

// peak_speed_m_s is the reference's highest speed, on a curved spline too (the chord-length
// parameter's |p'| exceeds 1 between knots: the nominal T = 15 S/(8 v) gave 1.169 m/s for 1.0).
TEST(Trajectory, WaypointPeakSpeedIsTheHighestSpeed) {
    const auto peak_of = [](const WaypointTrajectory& w) {
        double peak = 0.0;
        const int n = 200000;
        for (int i = 0; i <= n; ++i) peak = std::max(peak, std::abs(w.sample(w.duration_s() * i / n).v_m_s));
        return peak;
    };
    const WaypointTrajectory curvy({{0, 0}, {4, 0}, {6, 3}, {3, 6}, {0, 5}}, 1.0);
    EXPECT_NEAR(peak_of(curvy), 1.0, 1e-5);
    const WaypointTrajectory square({{0, 0}, {2, 0}, {2, 2}, {0, 2}, {0, 0}}, 0.7);
    EXPECT_NEAR(peak_of(square), 0.7, 1e-5);
    // The spline overshoots the chord length between its knots: the run takes longer than on a
    // straight path of the same chord length (15 S / (8 v) = 15 · 8 / (8 · 0.7) s).
    EXPECT_GT(square.duration_s(), 15.0 * 8.0 / (8.0 * 0.7) * 1.05);
    // A straight path: |p'| = 1, T = 15 S / (8 v) exactly (S = 4 m, v = 2 m/s).
    const WaypointTrajectory line({{0, 0}, {4, 0}}, 2.0);
    EXPECT_NEAR(line.duration_s(), 3.75, 1e-12);
    EXPECT_NEAR(peak_of(line), 2.0, 1e-9);
}

TEST(Trajectory, ValidParametersHaveAnOkStatus) {
    EXPECT_TRUE(CircleTrajectory(0, 0, 5, 1, 0).status().ok());
    EXPECT_TRUE(EightTrajectory(0, 0, 5, 40).status().ok());
    EXPECT_TRUE(LineTrajectory(0, 0, 0, 1).status().ok());
    const WaypointTrajectory w({{0, 0}, {1, 0}}, 1.0);
    EXPECT_TRUE(w.status().ok());
    EXPECT_STREQ(w.status().message, "");
    EXPECT_EQ(w.size(), 2u);
}

TEST(Trajectory, InvalidParametersAreReportedNotThrown) {
    const CircleTrajectory c(0, 0, 0.0, 1, 0);
    EXPECT_EQ(c.status().error, TrajectoryError::bad_radius);
    EXPECT_STREQ(c.status().message, "circle radius must be > 0");
    EXPECT_EQ(EightTrajectory(0, 0, 5, -1).status().error, TrajectoryError::bad_eight);
    EXPECT_STREQ(EightTrajectory(0, 0, -5, 1).status().message, "figure-eight size and period must be > 0");

    const WaypointTrajectory rep({{0, 0}, {1, 0}, {1, 0}}, 1.0);
    EXPECT_EQ(rep.status().error, TrajectoryError::repeated_waypoint);
    EXPECT_STREQ(rep.status().message, "waypoints 2 and 3 are the same point");
    const WaypointTrajectory one({{0, 0}}, 1.0);
    EXPECT_STREQ(one.status().message, "a waypoint path needs at least 2 points, got 1");
    EXPECT_STREQ(WaypointTrajectory({{0, 0}, {1, 0}}, 0.0).status().message, "waypoint peak speed must be > 0");
    const WaypointTrajectory nan({{0, 0}, {1, 0}, {std::nan(""), 2}}, 1.0);
    EXPECT_STREQ(nan.status().message, "waypoint 3 is not finite");
    // An invalid path is never run; if sampled it holds the origin, finished, with size 0.
    EXPECT_EQ(rep.size(), 0u);
    const Reference r = rep.sample(1.0);
    EXPECT_TRUE(r.finished);
    EXPECT_EQ(r.pose.x_m, 0.0);
    EXPECT_EQ(r.v_m_s, 0.0);
}

TEST(Trajectory, WaypointCapacityIsTheCompileTimeConstant) {
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t k = 0; k < kMaxWaypoints; ++k)
        pts.emplace_back(static_cast<double>(k), static_cast<double>(k % 2));
    const auto full = std::make_unique<WaypointTrajectory>(pts, 1.0);
    ASSERT_TRUE(full->status().ok()) << full->status().message;
    EXPECT_EQ(full->size(), kMaxWaypoints);
    // It ends on the last point.
    const Reference e = full->sample(full->duration_s() + 1.0);
    EXPECT_NEAR(e.pose.x_m, static_cast<double>(kMaxWaypoints - 1), 1e-9);
    pts.emplace_back(static_cast<double>(kMaxWaypoints), 0.0);
    const auto over = std::make_unique<WaypointTrajectory>(pts, 1.0);
    EXPECT_EQ(over->status().error, TrajectoryError::too_many_waypoints);
    EXPECT_EQ(std::string(over->status().message), "a waypoint path holds at most " + std::to_string(kMaxWaypoints) +
                                                       " points, got " + std::to_string(kMaxWaypoints + 1));
}
