// The Fukao model (docs/paper-notes.md N1/N2) with hand-computed values.
#include <gtest/gtest.h>

#include "ddmr/firmware/model.hpp"

using namespace ddmr::fw;

TEST(Model, PaperRobotDerivedParameters) {
    const RobotParams p = RobotParams::paper();
    EXPECT_DOUBLE_EQ(p.mass_kg, 80.0);
    EXPECT_DOUBLE_EQ(p.wheel_inertia_kgm2, 0.03125);
    EXPECT_NEAR(p.body_inertia_kgm2, 11.7, 1e-12);  // 70·0.15² + 2·5·1² + 2·1·0.25² = 1.575 + 10 + 0.125
    EXPECT_NEAR(p.A(), 81.0, 1e-12);                // 80 + 2·0.03125/0.0625
    EXPECT_NEAR(p.B(), 12.7, 1e-12);                // 11.7 + 2·1·0.03125/0.0625
}

TEST(Model, CTimesCInverseIsIdentity) {
    const Model m(RobotParams::paper());
    EXPECT_TRUE((m.C * m.C_inv).isApprox(Mat2::Identity(), 1e-14));
    EXPECT_TRUE((m.M * m.M_inv).isApprox(Mat2::Identity(), 1e-14));
    // C = [[4, 4], [4, -4]] for R = 0.25, L = 1
    EXPECT_DOUBLE_EQ(m.C(0, 0), 4.0);
    EXPECT_DOUBLE_EQ(m.C(1, 1), -4.0);
}

TEST(Model, AccelerationsForHandComputedStates) {
    const Model m(RobotParams::paper());
    const double mcd = 70.0 * 0.15;  // 10.5
    // At rest, equal torques 10 Nm: v̇ = (10+10)/0.25 / 81 = 80/81, ω̇ = 0.
    Vec2 a = m.acceleration(Vec2(0, 0), Vec2(10, 10), Vec2(0, 0));
    EXPECT_NEAR(a[0], 80.0 / 81.0, 1e-12);
    EXPECT_NEAR(a[1], 0.0, 1e-12);
    // Opposite torques +5 / −5: ω̇ = L(5+5)/R / B = 40/12.7.
    a = m.acceleration(Vec2(0, 0), Vec2(5, -5), Vec2(0, 0));
    EXPECT_NEAR(a[0], 0.0, 1e-12);
    EXPECT_NEAR(a[1], 40.0 / 12.7, 1e-12);
    // Moving v = 1, ω = 2, no torque: v̇ = m_c d ω²/A = 10.5·4/81, ω̇ = −m_c d ω v / B = −21/12.7 (N1 sign).
    a = m.acceleration(Vec2(1, 2), Vec2(0, 0), Vec2(0, 0));
    EXPECT_NEAR(a[0], mcd * 4.0 / 81.0, 1e-12);
    EXPECT_NEAR(a[1], -mcd * 2.0 / 12.7, 1e-12);
    // Disturbance enters as a generalized force: ρ = [1, 1].
    a = m.acceleration(Vec2(0, 0), Vec2(0, 0), Vec2(1, 1));
    EXPECT_NEAR(a[0], 1.0 / 81.0, 1e-12);
    EXPECT_NEAR(a[1], 1.0 / 12.7, 1e-12);
}

TEST(Model, WheelAndBodyVelocitiesRoundTrip) {
    const Model m(RobotParams::paper());
    const Vec2 w = m.body_to_wheels(Vec2(1.0, 0.2));  // (1 + 0.2)/0.25, (1 − 0.2)/0.25
    EXPECT_NEAR(w[0], 4.8, 1e-12);
    EXPECT_NEAR(w[1], 3.2, 1e-12);
    const Vec2 q = m.wheels_to_body(w[0], w[1]);
    EXPECT_NEAR(q[0], 1.0, 1e-12);
    EXPECT_NEAR(q[1], 0.2, 1e-12);
}

TEST(SignPower, OddAndNeverNaN) {
    EXPECT_DOUBLE_EQ(sig(-8.0, 1.0 / 3.0), -2.0);
    EXPECT_DOUBLE_EQ(sig(8.0, 1.0 / 3.0), 2.0);
    EXPECT_DOUBLE_EQ(sig(0.0, 0.6), 0.0);
    EXPECT_FALSE(std::isnan(sig(-1e-300, 0.6)));
}

// Unequal wheels (a calibration result, docs/deploy.md "Calibration"): each wheel's own radius in
// C, its inverse and the wheel maps; equal scales are the paper's matrices exactly.
TEST(Model, UnequalWheelsUseEachWheelsOwnRadius) {
    RobotParams p = RobotParams::paper();
    p.right_wheel_scale = 1.01;  // right 0.2525 m
    p.left_wheel_scale = 0.99;   // left 0.2475 m
    const Model m(p);
    EXPECT_TRUE((m.C * m.C_inv).isApprox(Mat2::Identity(), 1e-14));
    EXPECT_DOUBLE_EQ(m.C(0, 0), 1.0 / 0.2525);  // force of the right wheel's torque
    EXPECT_DOUBLE_EQ(m.C(0, 1), 1.0 / 0.2475);
    // 1 m/s straight: each wheel at v / its radius, and back.
    const Vec2 w = m.body_to_wheels(Vec2(1.0, 0.0));
    EXPECT_NEAR(w[0], 1.0 / 0.2525, 1e-12);
    EXPECT_NEAR(w[1], 1.0 / 0.2475, 1e-12);
    const Vec2 q = m.wheels_to_body(w[0], w[1]);
    EXPECT_NEAR(q[0], 1.0, 1e-12);
    EXPECT_NEAR(q[1], 0.0, 1e-12);
    const Model e(RobotParams::paper());
    EXPECT_EQ(e.C(1, 1), -4.0);
    EXPECT_EQ(e.C_inv(0, 1), 0.125);
}
