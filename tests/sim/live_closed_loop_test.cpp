// The live reference in closed loop on the in-process simulated robot (live.hpp, docs/live.md),
// judged on the simulation's ground truth (hal::GroundTruth): velocity commands drive the robot at
// the commanded v and ω; the robot stops within timeout + stopping time after the commands cease;
// a live path is tracked; an operator e-stop gives zero torque from the next cycle; operator
// commands refused where they make no sense, with the reason.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/live.hpp"
#include "ddmr/sim/sim_drives.hpp"

using namespace ddmr;

namespace {

constexpr std::int64_t kPeriodNs = 1'000'000;

fw::LiveConfig live_config() {
    fw::LiveConfig c;
    c.limits = {1.0, 1.0, 0.5, 1.0, 1.0, 2.0};
    return c;
}

struct Rig {
    fw::Model model{fw::RobotParams::paper()};
    fw::KinematicController kin{fw::KinematicLaw::kanayama, {}};
    fw::DynamicController dyn{fw::DynamicLaw::twotsm, model, {}};
    sim::SimRobot robot{sim::PlantConfig{}, sim::SensorConfig{}};  // at the origin, disturbance on
    sim::SimWheelDrives drives{robot};
    sim::LockStepClock clock;
    std::unique_ptr<fw::LiveInputs> in = std::make_unique<fw::LiveInputs>();
    fw::LiveConfig lc = live_config();
    fw::LiveSource source{*in, lc};
    fw::LiveOperatorHook hook{*in};
    fw::CycleConfig cc;
    std::unique_ptr<fw::Cycle> cycle;
    Rig() {
        cc.supervisor.stop_decelerates = true;
        cc.supervisor.stop_hold_s = 0.3;
        cycle = std::make_unique<fw::Cycle>(cc, model, drives, source, kin, dyn, nullptr, nullptr);
        cycle->set_step_hook(&hook);
        EXPECT_TRUE(drives.start().ok);
        EXPECT_TRUE(cycle->begin(clock.now_ns()));
    }
    double t() const { return static_cast<double>(cycle->cycle_index()) * 1e-3; }
    std::int64_t now_ns() const { return static_cast<std::int64_t>(cycle->cycle_index()) * kPeriodNs; }
    fw::SupervisorState step() {
        return cycle->step(clock.wait_until(static_cast<std::int64_t>(cycle->cycle_index()) * kPeriodNs), 0);
    }
    hal::TrueState truth() const { return drives.ground_truth()->true_state(); }
    std::vector<fw::LiveEvent> events() {
        std::vector<fw::LiveEvent> v;
        fw::LiveEvent e;
        while (in->pop_event(e)) v.push_back(e);
        return v;
    }
};

}  // namespace

TEST(LiveClosedLoop, VelocityCommandsDriveTheRobotAtTheCommandedSpeedsThenItStopsAfterTheTimeout) {
    Rig rig;
    const double v_cmd = 0.6, w_cmd = 0.2, t_last = 15.0;
    double sum_ev2 = 0.0, sum_ew2 = 0.0;
    int n = 0;
    double t_still = -1.0, v_at_timeout = 0.0;
    while (rig.t() < 22.0) {
        if (rig.cycle->cycle_index() % 100 == 0 && rig.t() <= t_last + 1e-9)  // 10 Hz, like a teleop
            rig.in->post_velocity({v_cmd, w_cmd, false, 0, rig.now_ns()});
        ASSERT_EQ(rig.step(), fw::SupervisorState::run) << "t " << rig.t();
        const hal::TrueState ts = rig.truth();
        if (rig.t() > 8.0 && rig.t() <= t_last) {
            sum_ev2 += (ts.v_m_s - v_cmd) * (ts.v_m_s - v_cmd);
            sum_ew2 += (ts.omega_rad_s - w_cmd) * (ts.omega_rad_s - w_cmd);
            ++n;
        }
        if (std::fabs(rig.t() - (t_last + 0.45)) < 5e-4) v_at_timeout = ts.v_m_s;
        if (rig.t() > t_last && t_still < 0 && std::fabs(ts.v_m_s) < 0.005 && std::fabs(ts.omega_rad_s) < 0.005)
            t_still = rig.t();
    }
    // Stated tolerance: RMS of (true − commanded) within 5 mm/s and 5 mrad/s in steady state.
    std::printf(
        "live velocity commands: true - commanded RMS v %.6f m/s, omega %.6f rad/s; at rest %.3f s after the last "
        "command\n",
        std::sqrt(sum_ev2 / n), std::sqrt(sum_ew2 / n), t_still - t_last);
    EXPECT_LT(std::sqrt(sum_ev2 / n), 0.005);
    EXPECT_LT(std::sqrt(sum_ew2 / n), 0.005);
    EXPECT_NEAR(v_at_timeout, v_cmd, 0.01) << "still driving just before the timeout";
    // At rest within timeout + the limits' stopping time (0.6/0.5 + 0.5/1 = 1.7 s) + 0.3 s of tracking lag.
    const double stop_s = fw::JerkShaper::stop_time(v_cmd, 0.5, 1.0);
    ASSERT_GT(t_still, 0.0);
    EXPECT_LT(t_still, t_last + rig.lc.command_timeout_s + stop_s + 0.3);
    EXPECT_GT(t_still, t_last + rig.lc.command_timeout_s + stop_s - 0.3);  // decelerated, not dropped
    EXPECT_EQ(rig.in->counters.timeouts.load(), 1u);
}

TEST(LiveClosedLoop, APathSentLiveIsTrackedAndTheRobotEndsOnItsLastPoint) {
    Rig rig;
    for (int k = 0; k < 500; ++k) rig.step();  // at rest, holding
    std::vector<fw::PathPoint> pts;
    for (int i = 0; i <= 10; ++i) {
        fw::PathPoint p;
        p.x_m = 0.4 * i;  // leaves the robot's pose along its heading (as a planner's path does), then curves
        p.y_m = 0.6 * (1.0 - std::cos(0.4 * i / 2.0));
        pts.push_back(p);
    }
    const fw::PathStatus st = rig.in->post_path(pts, rig.lc, 1e-3, rig.now_ns());
    ASSERT_TRUE(st.ok()) << fw::to_string(st.reason);
    // The path's curve, densely (its own spline): the robot's distance to it.
    auto slot = std::make_unique<fw::LivePath>();
    ASSERT_TRUE(fw::prepare_path(*slot, pts, rig.lc, 1e-3, 0).ok());
    std::vector<fw::Pose> curve;
    for (int i = 0; i <= 4000; ++i) curve.push_back(slot->trajectory->sample(slot->duration_s * i / 4000.0).pose);
    double sum2 = 0.0, worst = 0.0;
    int n = 0;
    const double t_end = rig.t() + st.duration_s + 4.0;
    while (rig.t() < t_end) {
        ASSERT_EQ(rig.step(), fw::SupervisorState::run);
        const hal::TrueState ts = rig.truth();
        double d = 1e9;
        for (const fw::Pose& p : curve) d = std::min(d, std::hypot(ts.x_m - p.x_m, ts.y_m - p.y_m));
        sum2 += d * d;
        worst = std::max(worst, d);
        ++n;
    }
    // Stated: RMS distance of the true robot to the path's curve within 5 mm, worst 2 cm.
    std::printf("live path: true robot to the path's curve RMS %.5f m, worst %.5f m\n", std::sqrt(sum2 / n), worst);
    EXPECT_LT(std::sqrt(sum2 / n), 0.005);
    EXPECT_LT(worst, 0.02);
    const hal::TrueState end = rig.truth();
    EXPECT_NEAR(end.x_m, pts.back().x_m, 0.02);
    EXPECT_NEAR(end.y_m, pts.back().y_m, 0.02);
    EXPECT_LT(std::fabs(end.v_m_s), 0.005);
    const std::vector<fw::LiveEvent> ev = rig.events();
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::path_accepted);
    EXPECT_EQ(ev[1].kind, fw::LiveEventKind::path_finished);
}

TEST(LiveClosedLoop, AnOperatorEstopMidRunGivesZeroTorqueFromTheNextCycle) {
    Rig rig;
    while (rig.t() < 5.0) {
        if (rig.cycle->cycle_index() % 100 == 0) rig.in->post_velocity({0.5, 0.1, false, 0, rig.now_ns()});
        ASSERT_EQ(rig.step(), fw::SupervisorState::run);
    }
    const fw::Record before = rig.cycle->last();
    ASSERT_GT(std::fabs(before.tau_r) + std::fabs(before.tau_l), 0.1);  // torque flows while driving
    ASSERT_TRUE(rig.in->post_operator({fw::OperatorAction::estop, rig.now_ns()}));
    EXPECT_EQ(rig.step(), fw::SupervisorState::estop);
    EXPECT_EQ(rig.cycle->last().tau_r, 0.0);
    EXPECT_EQ(rig.cycle->last().tau_l, 0.0);
    EXPECT_EQ(rig.cycle->fault(), fw::FaultReason::estop_request);
    const std::vector<fw::LiveEvent> ev = rig.events();
    ASSERT_FALSE(ev.empty());
    EXPECT_EQ(ev.back().kind, fw::LiveEventKind::operator_accepted);
    EXPECT_EQ(ev.back().action, fw::OperatorAction::estop);
    // latched: a second e-stop and an arm are refused, a reset leaves it (back to init)
    rig.in->post_operator({fw::OperatorAction::estop, rig.now_ns()});
    rig.in->post_operator({fw::OperatorAction::arm, rig.now_ns()});
    rig.in->post_operator({fw::OperatorAction::reset, rig.now_ns()});
    rig.hook.before_step(*rig.cycle);
    const std::vector<fw::LiveEvent> ev2 = rig.events();
    ASSERT_EQ(ev2.size(), 3u);
    EXPECT_EQ(ev2[0].reason, fw::LiveReason::already_latched);
    EXPECT_EQ(ev2[1].kind, fw::LiveEventKind::operator_refused);
    EXPECT_EQ(ev2[1].reason, fw::LiveReason::latched_reset_first);
    EXPECT_EQ(ev2[2].kind, fw::LiveEventKind::operator_accepted);
    EXPECT_EQ(rig.cycle->state(), fw::SupervisorState::init);
}

TEST(LiveClosedLoop, OperatorCommandsRefusedWhileRunningAndAStopBringsTheRobotToRestThenSafe) {
    Rig rig;
    while (rig.t() < 4.0) {
        if (rig.cycle->cycle_index() % 100 == 0) rig.in->post_velocity({0.5, 0.0, false, 0, rig.now_ns()});
        rig.step();
    }
    rig.in->post_operator({fw::OperatorAction::reset, rig.now_ns()});
    rig.in->post_operator({fw::OperatorAction::arm, rig.now_ns()});
    ASSERT_EQ(rig.step(), fw::SupervisorState::run);
    std::vector<fw::LiveEvent> ev = rig.events();
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::operator_refused);
    EXPECT_EQ(ev[0].reason, fw::LiveReason::not_latched);  // reset while running
    EXPECT_EQ(ev[1].reason, fw::LiveReason::already_armed);
    rig.in->post_operator({fw::OperatorAction::stop, rig.now_ns()});
    EXPECT_EQ(rig.step(), fw::SupervisorState::stopping);
    rig.in->post_operator({fw::OperatorAction::stop, rig.now_ns()});
    rig.step();
    ev = rig.events();
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::operator_accepted);
    EXPECT_EQ(ev[1].reason, fw::LiveReason::already_stopping);
    fw::SupervisorState s = fw::SupervisorState::stopping;
    const double t_stop = rig.t();
    while (s == fw::SupervisorState::stopping && rig.t() < t_stop + 10.0) {
        if (rig.cycle->cycle_index() % 100 == 0) rig.in->post_velocity({0.5, 0.0, false, 0, rig.now_ns()});  // ignored
        s = rig.step();
    }
    EXPECT_EQ(s, fw::SupervisorState::safe);
    EXPECT_LT(rig.t() - t_stop, fw::JerkShaper::stop_time(0.5, 0.5, 1.0) + rig.cc.supervisor.stop_hold_s + 0.05);
    EXPECT_LT(std::fabs(rig.truth().v_m_s), 0.005);
    // trip a fault: arm refused (reset first), reset accepted
    auto rig2 = std::make_unique<Rig>();
    rig2->cycle->trip_overrun_budget(1);
    rig2->in->post_operator({fw::OperatorAction::arm, 0});
    rig2->in->post_operator({fw::OperatorAction::stop, 0});
    rig2->in->post_operator({fw::OperatorAction::reset, 0});
    rig2->hook.before_step(*rig2->cycle);
    ev = rig2->events();
    ASSERT_EQ(ev.size(), 3u);
    EXPECT_EQ(ev[0].reason, fw::LiveReason::latched_reset_first);
    EXPECT_EQ(ev[1].reason, fw::LiveReason::not_running);
    EXPECT_EQ(ev[2].kind, fw::LiveEventKind::operator_accepted);
    EXPECT_EQ(rig2->cycle->state(), fw::SupervisorState::init);
}

// A path sent while the robot drives at 0.5 m/s on velocity commands, its first pose at the
// current reference pose, along its heading (a planner's path from where the robot is): the
// path's time law starts at rest there. The join is smooth from the current reference state
// (live.cpp, LiveSource::join_clock_s): the reference never reverses, its v, ω, v̇, ω̇ and jerks stay
// within the limits, the torque has no step larger than while accelerating on the commands, the
// reference and the true robot stay on the path, and it ends at rest at the path's last point.
// (Before the fix the path's clock started at rest at its first point: the reference braked, backed
// up at up to 0.31 m/s, and the robot went 0.44 m off the path, docs/live.md "Paths".)
TEST(LiveClosedLoop, APathSentWhileDrivingAtSpeedIsJoinedWithoutReversingAndFollowed) {
    Rig rig;
    const fw::LiveLimits& l = rig.lc.limits;
    double step_cmd = 0.0;  // the largest torque change per cycle while driving on the commands
    fw::Record prev = rig.cycle->last();
    while (rig.t() < 4.0) {
        if (rig.cycle->cycle_index() % 100 == 0) rig.in->post_velocity({0.5, 0.0, false, 0, rig.now_ns()});
        ASSERT_EQ(rig.step(), fw::SupervisorState::run);
        const fw::Record& r = rig.cycle->last();
        if (rig.t() > 0.5)
            step_cmd = std::max({step_cmd, std::fabs(r.tau_r - prev.tau_r), std::fabs(r.tau_l - prev.tau_l)});
        prev = r;
    }
    const fw::Reference at = rig.source.last();
    ASSERT_NEAR(at.v_m_s, 0.5, 1e-9);
    // Line 0.7 m on the reference's heading, then an arc of radius 1 m (0.8 m) through a curvature
    // ramp of 0.5 m: 2.0 m, 101 poses, stamped over 6 s (time-scaled to fit the limits).
    std::vector<fw::PathPoint> pts;
    {
        double x = at.pose.x_m, y = at.pose.y_m, th = at.pose.theta_rad;
        const double ds = 0.02;
        for (int k = 0; k <= 100; ++k) {
            fw::PathPoint p;
            p.has_stamp = true;
            p.stamp_s = 100.0 + 0.06 * k;
            p.x_m = x;
            p.y_m = y;
            pts.push_back(p);
            for (int j = 0; j < 20; ++j) {
                const double s = (k + (j + 0.5) / 20) * ds;
                const double kappa = s < 0.7 ? 0.0 : s < 1.2 ? (s - 0.7) / 0.5 : 1.0;
                const double h = ds / 20;
                x += h * std::cos(th + 0.5 * h * kappa);
                y += h * std::sin(th + 0.5 * h * kappa);
                th += h * kappa;
            }
        }
    }
    const fw::PathStatus st = rig.in->post_path(pts, rig.lc, 1e-3, rig.now_ns());
    ASSERT_TRUE(st.ok()) << fw::to_string(st.reason);
    auto slot = std::make_unique<fw::LivePath>();
    ASSERT_TRUE(fw::prepare_path(*slot, pts, rig.lc, 1e-3, 0).ok());
    std::vector<fw::Pose> curve;
    for (int i = 0; i <= 4000; ++i) curve.push_back(slot->trajectory->sample(slot->duration_s * i / 4000.0).pose);
    const auto dist = [&](double x, double y) {
        double d = 1e9;
        for (const fw::Pose& p : curve) d = std::min(d, std::hypot(x - p.x_m, y - p.y_m));
        return d;
    };
    const double t_join = rig.t();
    const double t_end = t_join + st.duration_s + rig.lc.path_settle_s + 0.5;
    double tau0 = -1.0, v_min_settle = 0.0;
    double v_min = 1e9, v_max = 0.0, worst_ref = 0.0, worst_true = 0.0, step_join = 0.0;
    fw::Reference rprev = rig.source.last();
    while (rig.t() < t_end) {
        ASSERT_EQ(rig.step(), fw::SupervisorState::run) << "t " << rig.t();
        const fw::Reference r = rig.source.last();
        const fw::Record& rec = rig.cycle->last();
        if (tau0 < 0.0) tau0 = rig.source.path_time_s();  // where the path's clock started
        // While the path moves (its clock before its end) the reference never reverses; after its
        // end the settling on its last point may (as from rest: the same -8.4 mm/s on this path).
        if (rig.source.mode() == fw::LiveMode::path && rig.source.path_time_s() < st.duration_s)
            v_min = std::min(v_min, r.v_m_s);
        else v_min_settle = std::min(v_min_settle, r.v_m_s);
        v_max = std::max(v_max, r.v_m_s);
        // the limits at every step (as the shaper's own test): no reference-acceleration step
        constexpr double kTol = 1e-9;
        ASSERT_LE(std::fabs(r.v_m_s), l.v_m_s + kTol);
        ASSERT_LE(std::fabs(r.w_rad_s), l.w_rad_s + kTol);
        ASSERT_LE(std::fabs(r.dv_m_s2), l.accel_m_s2 + kTol);
        ASSERT_LE(std::fabs(r.dw_rad_s2), l.alpha_rad_s2 + kTol);
        ASSERT_LE(std::fabs(r.dv_m_s2 - rprev.dv_m_s2) / 1e-3, l.jerk_m_s3 * (1 + 1e-6) + kTol) << "t " << rig.t();
        ASSERT_LE(std::fabs(r.dw_rad_s2 - rprev.dw_rad_s2) / 1e-3, l.angular_jerk_rad_s3 * (1 + 1e-6) + kTol)
            << "t " << rig.t();
        step_join = std::max({step_join, std::fabs(rec.tau_r - prev.tau_r), std::fabs(rec.tau_l - prev.tau_l)});
        prev = rec;
        rprev = r;
        if (rig.cycle->cycle_index() % 5 == 0) {
            worst_ref = std::max(worst_ref, dist(r.pose.x_m, r.pose.y_m));
            const hal::TrueState ts = rig.truth();
            worst_true = std::max(worst_true, dist(ts.x_m, ts.y_m));
        }
    }
    const hal::TrueState end = rig.truth();
    const fw::Reference rend = rig.source.last();
    std::printf(
        "path joined at 0.5 m/s: its clock from %.3f s of %.3f s; reference v in [%.4f, %.4f] m/s while the path "
        "moves, "
        "min %.4f m/s settling after its end; to the path's curve: reference worst %.5f m, "
        "true robot worst %.5f m; torque step per cycle: join and path %.4f Nm, on the commands %.4f Nm; "
        "end: true %.4f m from the last point, reference %.4f m\n",
        tau0, st.duration_s, v_min, v_max, v_min_settle, worst_ref, worst_true, step_join, step_cmd,
        std::hypot(end.x_m - pts.back().x_m, end.y_m - pts.back().y_m),
        std::hypot(rend.pose.x_m - pts.back().x_m, rend.pose.y_m - pts.back().y_m));
    EXPECT_GE(v_min, -1e-6) << "the reference reversed on a forward path";  // the shaper's J h² (live.hpp)
    const double v_path = fw::sample_peaks(*slot->trajectory, slot->duration_s, 1e-3).v;
    std::printf("path's own peak speed %.4f m/s\n", v_path);
    EXPECT_LE(v_max, std::max(0.5, v_path) + 0.01) << "the reference surged after the path";
    EXPECT_GT(tau0, 0.0) << "the path's clock started at rest";
    // Measured 10.1 mm for both (on the arc; the same path from rest: 10.2 mm): about twice.
    EXPECT_LT(worst_ref, 0.02);
    EXPECT_LT(worst_true, 0.02);
    EXPECT_LT(step_join, 2.0 * step_cmd) << "a torque step at the join";  // measured 0.057 vs 0.054 Nm
    EXPECT_NEAR(end.x_m, pts.back().x_m, 0.01);
    EXPECT_NEAR(end.y_m, pts.back().y_m, 0.01);
    EXPECT_LT(std::fabs(end.v_m_s), 0.005);
    EXPECT_EQ(rend.v_m_s, 0.0);
    EXPECT_EQ(rig.source.mode(), fw::LiveMode::hold);
    const std::vector<fw::LiveEvent> ev = rig.events();
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::path_accepted);
    EXPECT_EQ(ev[1].kind, fw::LiveEventKind::path_finished);
}
