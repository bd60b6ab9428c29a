// The simulated robot: integration accuracy, disturbance reproducibility, encoders, payload.
#include <cmath>

#include <gtest/gtest.h>

#include "ddmr/sim/sim_drives.hpp"
#include "ddmr/sim/sim_robot.hpp"

using namespace ddmr;

namespace {
sim::PlantConfig quiet() {
    sim::PlantConfig c;
    c.disturbance.enabled = false;
    return c;
}
}  // namespace

TEST(Plant, ConstantTorqueFromRestMatchesTheClosedForm) {
    sim::Plant p(quiet());
    const double tau[2] = {10.0, 10.0};
    for (int i = 0; i < 10000; ++i) p.substep(tau);  // 1 s
    // ω stays 0, so v̇ = (20/R)/A = 80/81 exactly: v(1) = 80/81, x(1) = 40/81.
    EXPECT_NEAR(p.state().v, 80.0 / 81.0, 1e-12);
    EXPECT_NEAR(p.state().x, 40.0 / 81.0, 1e-9);
    EXPECT_NEAR(p.state().w, 0.0, 1e-15);
    EXPECT_NEAR(p.state().phi_r, p.state().x / 0.25, 1e-9);
    EXPECT_NEAR(p.time_s(), 1.0, 1e-12);
}

TEST(Plant, TorqueIsSaturatedAtTheMotorLimit) {
    sim::PlantConfig c = quiet();
    c.torque_max_nm = 5.0;
    sim::Plant p(c);
    const double tau[2] = {50.0, -1e9};
    p.substep(tau);
    EXPECT_DOUBLE_EQ(p.applied_torque(0), 5.0);
    EXPECT_DOUBLE_EQ(p.applied_torque(1), -5.0);
    const double nan_tau[2] = {NAN, 1.0};
    p.substep(nan_tau);
    EXPECT_DOUBLE_EQ(p.applied_torque(0), 0.0);
}

TEST(Plant, SameSeedSameDisturbanceOtherSeedOther) {
    sim::PlantConfig c;
    c.seed = 7;
    sim::Plant a(c), b(c);
    c.seed = 8;
    sim::Plant d(c);
    const double tau[2] = {0, 0};
    bool differs = false;
    for (int i = 0; i < 1000; ++i) {
        a.substep(tau);
        b.substep(tau);
        d.substep(tau);
        EXPECT_EQ(a.last_disturbance()[0], b.last_disturbance()[0]);
        const double n = a.last_disturbance()[0] - std::sin(10.0 * (i * 1e-4));
        EXPECT_LE(std::fabs(n), 0.1 + 1e-12);  // |n| ≤ 0.1 (N8)
        differs = differs || a.last_disturbance()[0] != d.last_disturbance()[0];
    }
    EXPECT_TRUE(differs);
}

TEST(Plant, PayloadChangesTheTrueMassFromItsTime) {
    sim::PlantConfig c = quiet();
    c.payload_time_s = 0.5;
    c.payload_mass_factor = 1.5;
    sim::Plant p(c);
    const double tau[2] = {10.0, 10.0};
    for (int i = 0; i < 5000; ++i) p.substep(tau);
    const double v_half = p.state().v;
    EXPECT_NEAR(v_half, 0.5 * 80.0 / 81.0, 1e-9);
    for (int i = 0; i < 5000; ++i) p.substep(tau);
    // A' = 120 + 1 = 121 after the change.
    EXPECT_NEAR(p.state().v - v_half, 0.5 * 80.0 / 121.0, 1e-6);
}

TEST(SimRobot, EncoderIsQuantisedToItsResolution) {
    sim::SensorConfig s;
    s.counts_per_rev = 4096;
    sim::SimRobot r(quiet(), s);
    r.set_torque(3.0, 3.0);
    r.advance_to(0.7);
    const sim::WheelSample w = r.sample(0);
    const double count = w.angle_rad / (2 * M_PI) * 4096;
    EXPECT_NEAR(count, std::round(count), 1e-9);
    EXPECT_LE(r.plant().state().phi_r - w.angle_rad, 2 * M_PI / 4096 + 1e-12);
    EXPECT_GE(r.plant().state().phi_r - w.angle_rad, 0.0);
    // The PLL velocity follows the true wheel rate: on average over 0.5 s of 1 ms samples it
    // agrees within 1 %; a single sample carries the quantisation noise (≈ count · bandwidth).
    double sum_est = 0.0, sum_true = 0.0;
    for (int k = 1; k <= 500; ++k) {
        r.advance_to(0.7 + k * 1e-3);
        sum_est += r.sample(0).velocity_rad_s;
        sum_true += r.plant().wheel_rate_r();
    }
    EXPECT_NEAR(sum_est / sum_true, 1.0, 0.01);
    EXPECT_NEAR(r.sample(0).velocity_rad_s, r.plant().wheel_rate_r(), 2.0 * 2 * M_PI / 4096 * 1000.0);
}

TEST(SimRobot, FeedbackDelayReportsAnOlderSample) {
    sim::SensorConfig s;
    s.feedback_delay_s = 0.002;
    sim::SimRobot r(quiet(), s);
    r.set_torque(10.0, 10.0);
    r.advance_to(0.1);
    const sim::WheelSample w = r.sample(0);
    EXPECT_NEAR(r.time_s() - w.t_s, 0.002, 1e-9);
    EXPECT_LT(w.velocity_rad_s, r.plant().wheel_rate_r());
}

TEST(SimRobot, DelayLongerThanTheLineIsRefused) {
    sim::SensorConfig s;
    s.feedback_delay_s = 1.0;
    EXPECT_THROW(sim::SimRobot(quiet(), s), std::invalid_argument);
}

TEST(SimWheelDrives, ReadAdvancesThePlantToTheClockTime) {
    sim::SimRobot r(quiet(), {});
    sim::SimWheelDrives d(r);
    ASSERT_TRUE(d.start().ok);
    hal::DriveFeedback fb;
    d.read(1'000'000'000, fb);  // origin
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = cmd.torque_nm[1] = 10.0;
    d.write(1'000'000'000, cmd);
    d.read(2'000'000'000, fb);
    EXPECT_NEAR(r.time_s(), 1.0, 1e-9);
    EXPECT_TRUE(fb.wheel[0].valid);
    EXPECT_NEAR(fb.wheel[0].velocity_rad_s, 80.0 / 81.0 / 0.25, 1e-9);
    EXPECT_EQ(fb.wheel[0].age_ns, 0);
}
