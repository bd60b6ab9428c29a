// The supervisor's state machine and each trip, on hand-made inputs.
#include <cmath>

#include <gtest/gtest.h>

#include "ddmr/firmware/supervisor.hpp"

using namespace ddmr;
using fw::FaultReason;
using fw::Supervisor;
using fw::SupervisorState;

namespace {
hal::DriveFeedback good() {
    hal::DriveFeedback fb;
    for (auto& w : fb.wheel) {
        w.valid = true;
        w.age_ns = 1'000'000;  // 1 ms
    }
    return fb;
}
Supervisor running(fw::SupervisorConfig c = {}) {
    Supervisor s(1e-3, c);
    s.arming(0);
    s.armed(0);
    return s;
}
}  // namespace

TEST(Supervisor, InitArmingRunStoppingSafe) {
    Supervisor s(1e-3);
    EXPECT_EQ(s.state(), SupervisorState::init);
    EXPECT_FALSE(s.torque_allowed());
    s.arming(0);
    EXPECT_EQ(s.state(), SupervisorState::arming);
    s.armed(0);
    EXPECT_EQ(s.state(), SupervisorState::run);
    EXPECT_DOUBLE_EQ(s.output_scale(1), 1.0);
    s.request_stop(2);
    EXPECT_EQ(s.state(), SupervisorState::stopping);
    EXPECT_EQ(s.reason(), FaultReason::stop_request);
    ASSERT_EQ(s.log_size(), 3u);
    EXPECT_EQ(s.log()[2].from, SupervisorState::run);
    EXPECT_EQ(s.log()[2].to, SupervisorState::stopping);
}

TEST(Supervisor, ControlledStopRampsTorqueLinearlyToZeroInTheConfiguredTime) {
    fw::SupervisorConfig c;
    c.stop_ramp_s = 0.1;
    Supervisor s = running(c);
    s.request_stop(0);
    double prev = 1.0;
    int cycles = 0;
    double k = 1.0;
    while (s.state() == SupervisorState::stopping && cycles < 1000) {
        k = s.output_scale(static_cast<std::uint64_t>(cycles));
        EXPECT_NEAR(prev - k, 0.01, 1e-9);  // linear: 1 − n/N
        prev = k;
        ++cycles;
    }
    EXPECT_EQ(cycles, 100);  // 0.1 s at 1 kHz, the last cycle writes 0
    EXPECT_DOUBLE_EQ(k, 0.0);
    EXPECT_EQ(s.state(), SupervisorState::safe);
    EXPECT_DOUBLE_EQ(s.output_scale(200), 0.0);
}

TEST(Supervisor, FaultLatchesFirstReasonUntilExplicitReset) {
    Supervisor s = running();
    s.trip(5, FaultReason::feedback_stale, 1, 0.02);
    s.trip(6, FaultReason::non_finite, 0, 0.0);  // ignored: latched
    s.request_stop(7);                           // ignored too
    EXPECT_EQ(s.state(), SupervisorState::fault);
    EXPECT_EQ(s.reason(), FaultReason::feedback_stale);
    EXPECT_EQ(s.wheel(), 1);
    EXPECT_DOUBLE_EQ(s.value(), 0.02);
    EXPECT_DOUBLE_EQ(s.output_scale(8), 0.0);
    s.armed(9);  // cannot re-arm without reset
    EXPECT_EQ(s.state(), SupervisorState::fault);
    EXPECT_TRUE(s.reset(10));
    EXPECT_EQ(s.state(), SupervisorState::init);
    s.arming(11);
    s.armed(11);
    EXPECT_EQ(s.state(), SupervisorState::run);
}

TEST(Supervisor, TripWhileStoppingLatches) {
    Supervisor s = running();
    s.request_stop(1);
    s.trip(2, FaultReason::link_down, -1, 1.0);
    EXPECT_EQ(s.state(), SupervisorState::fault);
}

TEST(Supervisor, StaleFeedbackOlderThanNCycles) {
    fw::SupervisorConfig c;
    c.feedback_timeout_cycles = 10;
    Supervisor s = running(c);
    hal::DriveFeedback fb = good();
    fb.wheel[1].age_ns = 10'000'000;  // exactly 10 cycles: allowed
    EXPECT_TRUE(s.check_feedback(1, fb));
    fb.wheel[1].age_ns = 10'000'001;
    EXPECT_FALSE(s.check_feedback(2, fb));
    EXPECT_EQ(s.reason(), FaultReason::feedback_stale);
    EXPECT_EQ(s.wheel(), 1);
    EXPECT_NEAR(s.value(), 0.010000001, 1e-12);
}

TEST(Supervisor, TheTxTripHasItsOwnName) {
    EXPECT_STREQ(fw::to_string(FaultReason::tx_dropped), "tx_dropped");
    EXPECT_EQ(static_cast<std::uint32_t>(FaultReason::tx_dropped), 20u);  // the telemetry fault column
}

TEST(Supervisor, DriveFaultKindsMapToReasonsAndEstop) {
    struct Case {
        hal::DriveFault kind;
        SupervisorState state;
        FaultReason reason;
    };
    for (const Case& c : {Case{hal::DriveFault::drive_error, SupervisorState::fault, FaultReason::drive_fault},
                          Case{hal::DriveFault::none, SupervisorState::fault, FaultReason::drive_fault},
                          Case{hal::DriveFault::heartbeat_lost, SupervisorState::fault, FaultReason::heartbeat_lost},
                          Case{hal::DriveFault::state_lost, SupervisorState::fault, FaultReason::drive_state},
                          Case{hal::DriveFault::feedback_lost, SupervisorState::fault, FaultReason::feedback_stale},
                          Case{hal::DriveFault::tx_lost, SupervisorState::fault, FaultReason::tx_dropped},
                          Case{hal::DriveFault::estop, SupervisorState::estop, FaultReason::estop_request}}) {
        Supervisor s = running();
        hal::DriveFeedback fb = good();
        fb.wheel[0].fault = true;
        fb.wheel[0].fault_kind = c.kind;
        fb.wheel[0].error = 0x2310;
        EXPECT_FALSE(s.check_feedback(3, fb));
        EXPECT_EQ(s.state(), c.state);
        EXPECT_EQ(s.reason(), c.reason);
        EXPECT_EQ(s.code(), 0x2310u);
        EXPECT_EQ(s.wheel(), 0);
    }
}

TEST(Supervisor, InvalidAndNonFiniteFeedback) {
    Supervisor a = running();
    hal::DriveFeedback fb = good();
    fb.wheel[0].valid = false;
    EXPECT_FALSE(a.check_feedback(0, fb));
    EXPECT_EQ(a.reason(), FaultReason::feedback_invalid);
    Supervisor b = running();
    fb = good();
    fb.wheel[1].velocity_rad_s = NAN;
    EXPECT_FALSE(b.check_feedback(0, fb));
    EXPECT_EQ(b.reason(), FaultReason::non_finite);
}

TEST(Supervisor, BusOffAndErrorPassive) {
    Supervisor a = running();
    hal::LinkStatus l;
    l.bus_off = true;
    EXPECT_FALSE(a.check_link(0, l));
    EXPECT_EQ(a.reason(), FaultReason::link_down);
    Supervisor b = running();
    hal::LinkStatus p;
    p.error_passive = true;
    EXPECT_FALSE(b.check_link(0, p));
    EXPECT_EQ(b.reason(), FaultReason::link_error_passive);
    fw::SupervisorConfig c;
    c.trip_on_error_passive = false;
    Supervisor d = running(c);
    EXPECT_TRUE(d.check_link(0, p));
}

TEST(Supervisor, TorqueDemandBeyondTheLimitForLongerThanT) {
    fw::SupervisorConfig c;
    c.saturation_time_s = 0.05;
    Supervisor s = running(c);
    const bool over[2] = {false, true};
    const double demand[2] = {1.0, -150.0};
    for (int k = 0; k < 50; ++k) ASSERT_TRUE(s.check_saturation(static_cast<std::uint64_t>(k), over, demand)) << k;
    EXPECT_FALSE(s.check_saturation(50, over, demand));
    EXPECT_EQ(s.reason(), FaultReason::torque_saturated);
    EXPECT_EQ(s.wheel(), 1);
    EXPECT_DOUBLE_EQ(s.value(), -150.0);
    // A break in the saturation restarts the timer.
    Supervisor t = running(c);
    const bool none[2] = {false, false};
    for (int k = 0; k < 200; ++k)
        ASSERT_TRUE(t.check_saturation(static_cast<std::uint64_t>(k), k % 40 ? over : none, demand));
}

TEST(Supervisor, RunawaySpeedAndTrackingError) {
    fw::SupervisorConfig c;
    c.max_wheel_speed_rad_s = 40.0;
    c.max_tracking_error_m = 1.0;
    c.tracking_check_after_s = 5.0;
    Supervisor s = running(c);
    const double ok[2] = {39.0, -39.0}, fast[2] = {1.0, -41.0};
    EXPECT_TRUE(s.check_runaway(0, 1.0, ok, 3.0));  // far from the path, but still in the transient
    EXPECT_FALSE(s.check_runaway(1, 1.0, fast, 0.0));
    EXPECT_EQ(s.reason(), FaultReason::runaway_speed);
    EXPECT_DOUBLE_EQ(s.value(), -41.0);
    Supervisor t = running(c);
    EXPECT_FALSE(t.check_runaway(0, 5.0, ok, 1.5));
    EXPECT_EQ(t.reason(), FaultReason::runaway_tracking);
    EXPECT_DOUBLE_EQ(t.value(), 1.5);
}

TEST(Supervisor, TransitionLogIsBoundedAndCounts) {
    Supervisor s(1e-3);
    for (int i = 0; i < 20; ++i) {
        s.arming(static_cast<std::uint64_t>(i));
        s.armed(static_cast<std::uint64_t>(i));
        s.trip(static_cast<std::uint64_t>(i), FaultReason::link_down, -1, 0);
        s.reset(static_cast<std::uint64_t>(i));
    }
    EXPECT_EQ(s.transitions(), 80u);
    EXPECT_EQ(s.log_size(), Supervisor::kLogSize);
    EXPECT_EQ(s.log()[0].to, SupervisorState::arming);  // the first ones are kept
}
