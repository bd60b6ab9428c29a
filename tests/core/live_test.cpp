// The live inputs (live_mailbox.hpp, live.hpp): the mailboxes (single-thread semantics and a
// two-thread stress test for torn reads), the jerk-limited shaper against its analytic bounds,
// the command timeout, clamping, path preparation (refusals, time scaling), path joining
// (continuity at the join), precedence, the decelerating stop, the operator-command table.
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/firmware/live.hpp"

using namespace ddmr;

namespace {

constexpr double kDt = 1e-3;

std::int64_t ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

fw::LiveConfig config() {
    fw::LiveConfig c;
    c.limits = {1.0, 1.0, 0.5, 1.0, 1.0, 2.0};
    return c;
}

std::vector<fw::LiveEvent> drain(fw::LiveInputs& in) {
    std::vector<fw::LiveEvent> v;
    fw::LiveEvent e;
    while (in.pop_event(e)) v.push_back(e);
    return v;
}

// Limits checked at every step of a run of the source (the shaper's own bounds).
struct LimitCheck {
    fw::LiveLimits l;
    fw::Reference prev{};
    bool have = false;
    double max_jump_m = 0.0;
    void operator()(const fw::Reference& r) {
        constexpr double kTol = 1e-9;
        EXPECT_LE(std::fabs(r.v_m_s), l.v_m_s + kTol);
        EXPECT_LE(std::fabs(r.w_rad_s), l.w_rad_s + kTol);
        EXPECT_LE(std::fabs(r.dv_m_s2), l.accel_m_s2 + kTol);
        EXPECT_LE(std::fabs(r.dw_rad_s2), l.alpha_rad_s2 + kTol);
        if (have) {
            EXPECT_LE(std::fabs(r.dv_m_s2 - prev.dv_m_s2) / kDt, l.jerk_m_s3 * (1 + 1e-6) + kTol);
            EXPECT_LE(std::fabs(r.dw_rad_s2 - prev.dw_rad_s2) / kDt, l.angular_jerk_rad_s3 * (1 + 1e-6) + kTol);
            // v consistent with its derivative (trapezoid): v̇_r is the derivative the 2TSM gets
            EXPECT_NEAR(r.v_m_s - prev.v_m_s, (r.dv_m_s2 + prev.dv_m_s2) / 2 * kDt, 1e-9);
            const double jump = std::hypot(r.pose.x_m - prev.pose.x_m, r.pose.y_m - prev.pose.y_m);
            max_jump_m = std::max(max_jump_m, jump);
            EXPECT_LE(jump, l.v_m_s * kDt + 1e-9);  // the pose moves continuously
        }
        prev = r;
        have = true;
    }
};

}  // namespace

// ---- mailboxes ----

TEST(LatestValue, TakesTheNewestOnceAndNothingElse) {
    fw::LatestValue<int> m;
    int v = -1;
    EXPECT_FALSE(m.take(v));
    m.publish(1);
    ASSERT_TRUE(m.take(v));
    EXPECT_EQ(v, 1);
    EXPECT_FALSE(m.take(v));
    m.publish(2);
    m.publish(3);
    ASSERT_TRUE(m.take(v));
    EXPECT_EQ(v, 3);
    EXPECT_FALSE(m.take(v));
    EXPECT_EQ(m.published(), 3u);
}

TEST(LatestValue, TwoThreadsNoTornReadAndNeverOlder) {
    struct Big {
        std::array<std::uint64_t, 16> w{};
    };
    auto m = std::make_unique<fw::LatestValue<Big>>();
    // The producer runs until the consumer has taken many values while it was writing (on a loaded
    // machine the threads may otherwise barely overlap).
    constexpr std::uint64_t kN = 300000, kTakes = 2000;
    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> taken{0};
    std::uint64_t published = 0;
    std::thread producer([&] {
        Big b;
        for (std::uint64_t i = 1; i <= kN || taken.load(std::memory_order_relaxed) < kTakes; ++i) {
            b.w.fill(i);
            m->publish(b);
            published = i;
        }
        done = true;
    });
    std::uint64_t last = 0, takes = 0, torn = 0, older = 0;
    Big b;
    for (;;) {
        const bool finished = done.load();
        while (m->take(b)) {
            ++takes;
            taken.store(takes, std::memory_order_relaxed);
            for (std::uint64_t x : b.w) torn += x != b.w[0] ? 1 : 0;
            older += b.w[0] <= last ? 1 : 0;
            last = b.w[0];
        }
        if (finished) break;
    }
    producer.join();
    EXPECT_EQ(torn, 0u);
    EXPECT_EQ(older, 0u);
    EXPECT_EQ(last, published);  // the last value always arrives
    EXPECT_GE(takes, kTakes);
}

TEST(SlotExchange, ProducerNeverWritesASlotTheConsumerHolds) {
    struct Payload {
        std::uint32_t seq = 0;
        std::array<std::uint32_t, 512> data{};
    };
    auto x = std::make_unique<fw::SlotExchange<Payload, 3>>();
    constexpr std::uint32_t kN = 20000, kTakes = 500;
    std::atomic<bool> done{false};
    std::atomic<std::uint32_t> taken{0};
    std::uint32_t published = 0;
    std::thread producer([&] {
        for (std::uint32_t i = 1; i <= kN || taken.load(std::memory_order_relaxed) < kTakes;) {
            Payload* p = x->acquire();
            if (p == nullptr) {
                std::this_thread::yield();
                continue;
            }
            p->seq = i;
            p->data.fill(i);
            EXPECT_EQ(x->publish(), i);
            published = i;
            ++i;
            if (i % 4 == 0) std::this_thread::yield();  // let the consumer in now and then
        }
        done = true;
    });
    const Payload* held = nullptr;
    std::uint32_t held_seq = 0, takes = 0, bad = 0, older = 0;
    const auto intact = [](const Payload* p, std::uint32_t seq) {
        if (p->seq != seq) return false;
        for (std::uint32_t v : p->data)
            if (v != seq) return false;
        return true;
    };
    for (int spin = 0;; ++spin) {
        const bool finished = done.load();
        Payload* p = x->take();
        if (p == nullptr && finished) break;  // all published, the last one taken
        if (p != nullptr) {
            ++takes;
            taken.store(takes, std::memory_order_relaxed);
            bad += intact(p, p->seq) ? 0 : 1;
            older += p->seq <= held_seq ? 1 : 0;
            if (held != nullptr) {
                bad += intact(held, held_seq) ? 0 : 1;  // untouched while it was ours
                x->release(held);
            }
            held = p;
            held_seq = p->seq;
        }
        if (held != nullptr && spin % 7 == 0) bad += intact(held, held_seq) ? 0 : 1;
    }
    producer.join();
    EXPECT_EQ(bad, 0u);
    EXPECT_EQ(older, 0u);
    EXPECT_EQ(held_seq, published);
    EXPECT_GE(takes, kTakes);
    EXPECT_EQ(x->superseded() + takes, published);  // each published value taken or superseded
}

// ---- shaper ----

TEST(JerkShaper, LimitsAtEveryStepAndReachesTheTargetInTheAnalyticTime) {
    const double X = 1.0, A = 0.5, J = 1.0;
    fw::JerkShaper s(X, A, J);
    struct Leg {
        double target, expect_s;
    };
    // 0 → 1: Δ = 1 ≥ A²/J: Δ/A + A/J = 2.5 s; 1 → −1: 4.5 s; −1 → −0.9: Δ < A²/J: 2√(Δ/J)
    const Leg legs[] = {{1.0, 2.5}, {-1.0, 4.5}, {-0.9, 2.0 * std::sqrt(0.1)}, {5.0, 1.9 / A + A / J}};
    for (const Leg& g : legs) {
        const double x0 = s.x(), target = std::clamp(g.target, -X, X);
        double a_prev = s.a(), t_reach = -1.0;
        for (int i = 1; i <= 8000; ++i) {
            s.step(g.target, kDt);
            ASSERT_LE(std::fabs(s.x()), X);
            ASSERT_LE(std::fabs(s.a()), A + 1e-12);
            ASSERT_LE(std::fabs(s.a() - a_prev) / kDt, J * (1 + 1e-9)) << "step " << i;
            // no overshoot of the target
            if (target > x0) {  // no overshoot beyond J·h² (the header's bound)
                ASSERT_LE(s.x(), target + J * kDt * kDt);
            } else {
                ASSERT_GE(s.x(), target - J * kDt * kDt);
            }
            a_prev = s.a();
            if (t_reach < 0 && s.x() == target && s.a() == 0.0) t_reach = i * kDt;
        }
        ASSERT_GT(t_reach, 0.0) << "target " << g.target << " not reached";
        EXPECT_NEAR(t_reach, g.expect_s, 3 * kDt) << "target " << g.target;
        EXPECT_EQ(s.x(), target);  // and stays there, exactly (no chatter)
        EXPECT_EQ(s.a(), 0.0);
    }
    EXPECT_NEAR(fw::JerkShaper::stop_time(1.0, A, J), 2.5, 1e-12);
    EXPECT_NEAR(fw::JerkShaper::stop_time(0.16, A, J), 0.8, 1e-12);
}

// ---- the source on velocity commands ----

TEST(LiveSource, StartsAtRestAtItsStartPoseAndHolds) {
    auto in = std::make_unique<fw::LiveInputs>();
    fw::LiveConfig c = config();
    c.start = {1.0, 2.0, 0.5};
    fw::LiveSource src(*in, c);
    for (int k = 0; k < 1000; ++k) {
        const fw::Reference r = src.next(k * kDt);
        ASSERT_EQ(r.v_m_s, 0.0);
        ASSERT_EQ(r.pose.x_m, 1.0);
        ASSERT_EQ(r.pose.theta_rad, 0.5);
        ASSERT_FALSE(r.finished);
    }
}

TEST(LiveSource, CommandTimeoutDeceleratesAtReceivePlusTimeoutAndRestsWithinTheStoppingTime) {
    auto in = std::make_unique<fw::LiveInputs>();
    const fw::LiveConfig c = config();
    fw::LiveSource src(*in, c);
    LimitCheck check{c.limits};
    const double last_cmd_s = 3.0;
    double t_decel = -1.0, t_rest = -1.0;
    for (int k = 0; k <= 7000; ++k) {
        const double t = k * kDt;
        if (k % 100 == 0 && t <= last_cmd_s + 1e-9) in->post_velocity({0.5, 0.2, false, 0, ns(t)});  // 10 Hz
        const fw::Reference r = src.next(t);
        check(r);
        if (t > 2.0 && t < last_cmd_s) {  // at the command in steady state
            ASSERT_EQ(r.v_m_s, 0.5);
            ASSERT_EQ(r.w_rad_s, 0.2);
        }
        if (t_decel < 0 && t > last_cmd_s && r.dv_m_s2 < 0) t_decel = t;
        if (t_rest < 0 && t_decel > 0 && r.v_m_s == 0.0 && r.w_rad_s == 0.0 && r.dv_m_s2 == 0.0 && r.dw_rad_s2 == 0.0)
            t_rest = t;
    }
    ASSERT_GT(t_decel, 0.0);
    EXPECT_NEAR(t_decel, last_cmd_s + c.command_timeout_s, kDt + 1e-9);
    const double stop = std::max(fw::JerkShaper::stop_time(0.5, 0.5, 1.0), fw::JerkShaper::stop_time(0.2, 1.0, 2.0));
    ASSERT_GT(t_rest, 0.0);
    EXPECT_LE(t_rest, t_decel + stop + 2 * kDt);
    EXPECT_GE(t_rest, t_decel + stop - 3 * kDt);  // and not faster than the limits allow
    const std::vector<fw::LiveEvent> ev = drain(*in);
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::velocity_timeout);
    EXPECT_EQ(in->counters.timeouts.load(), 1u);
    EXPECT_EQ(in->counters.velocity_taken.load(), 31u);
}

TEST(LiveSource, ThePoseIsIntegratedFromTheShapedVelocities) {
    auto in = std::make_unique<fw::LiveInputs>();
    fw::LiveConfig c = config();
    c.command_timeout_s = 100.0;
    fw::LiveSource src(*in, c);
    in->post_velocity({0.5, 0.0, false, 0, 0});
    fw::Reference r;
    for (int k = 0; k <= 5000; ++k) r = src.next(k * kDt);
    // 0 → 0.5 m/s at A = 0.5, J = 1 takes 1.5 s and covers 0.375 m (symmetric ramp: half the
    // speed over its duration); then 3.5 s at 0.5 m/s
    EXPECT_NEAR(r.pose.x_m, 0.375 + 3.5 * 0.5, 1e-6);
    EXPECT_NEAR(r.pose.y_m, 0.0, 1e-12);
}

TEST(LiveSource, CommandsBeyondTheLimitsAreClampedCountedReportedOnceNonFiniteDropped) {
    auto in = std::make_unique<fw::LiveInputs>();
    const fw::LiveConfig c = config();
    fw::LiveSource src(*in, c);
    LimitCheck check{c.limits};
    for (int k = 0; k < 3000; ++k) {
        if (k % 50 == 0) in->post_velocity({5.0, -3.0, false, 0, ns(k * kDt)});
        check(src.next(k * kDt));
    }
    EXPECT_EQ(src.last().v_m_s, 1.0);
    EXPECT_EQ(src.last().w_rad_s, -1.0);
    in->post_velocity({std::nan(""), 0.0, false, 0, ns(3.0)});
    src.next(3.0);
    EXPECT_EQ(in->counters.velocity_clamped.load(), 60u);
    EXPECT_EQ(in->counters.velocity_dropped.load(), 1u);
    const std::vector<fw::LiveEvent> ev = drain(*in);
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::velocity_clamped);
    EXPECT_EQ(ev[0].reason, fw::LiveReason::beyond_limits);
    EXPECT_EQ(ev[0].value, 5.0);
    EXPECT_EQ(ev[1].kind, fw::LiveEventKind::velocity_dropped);
}

TEST(LiveSource, RequestStopBringsItToRestThenFinished) {
    auto in = std::make_unique<fw::LiveInputs>();
    fw::LiveConfig c = config();
    c.command_timeout_s = 100.0;
    fw::LiveSource src(*in, c);
    in->post_velocity({0.8, 0.3, false, 0, 0});
    int k = 0;
    for (; k <= 3000; ++k) src.next(k * kDt);
    src.request_stop();
    in->post_velocity({0.8, 0.3, false, 0, ns(3.1)});  // ignored from now on
    const double t_stop = k * kDt;
    double t_fin = -1.0;
    for (; k <= 8000; ++k) {
        const fw::Reference r = src.next(k * kDt);
        if (t_fin < 0 && r.finished) t_fin = k * kDt;
        if (t_fin > 0) {
            ASSERT_TRUE(r.finished);
            ASSERT_EQ(r.v_m_s, 0.0);
            ASSERT_EQ(r.w_rad_s, 0.0);
        }
    }
    ASSERT_GT(t_fin, 0.0);
    EXPECT_LE(t_fin - t_stop, fw::JerkShaper::stop_time(0.8, 0.5, 1.0) + 2 * kDt);
}

// ---- paths ----

namespace {
std::vector<fw::PathPoint> line_path(double x0, double y0, double length, int n, double t0 = -1.0, double dt = 0.0) {
    std::vector<fw::PathPoint> p;
    for (int i = 0; i < n; ++i) {
        fw::PathPoint q;
        q.x_m = x0 + length * i / (n - 1);
        q.y_m = y0 + 0.3 * std::sin(q.x_m);  // a gentle curve
        if (t0 >= 0) {
            q.has_stamp = true;
            q.stamp_s = t0 + dt * i;
        }
        p.push_back(q);
    }
    return p;
}
}  // namespace

TEST(PreparePath, RefusesBadPathsWithTheReasonAndThePoint) {
    auto slot = std::make_unique<fw::LivePath>();
    const fw::LiveConfig c = config();
    const auto reason = [&](const std::vector<fw::PathPoint>& p) { return fw::prepare_path(*slot, p, c, kDt, 0); };
    EXPECT_EQ(reason({}).reason, fw::LiveReason::too_few_points);
    EXPECT_EQ(reason(line_path(0, 0, 2, 1)).reason, fw::LiveReason::too_few_points);
    EXPECT_EQ(reason(line_path(0, 0, 2, static_cast<int>(fw::kMaxLivePathPoints) + 1)).reason,
              fw::LiveReason::too_many_points);
    std::vector<fw::PathPoint> p = line_path(0, 0, 2, 5, 10.0, 1.0);
    p[2].has_stamp = false;
    fw::PathStatus st = reason(p);
    EXPECT_EQ(st.reason, fw::LiveReason::mixed_stamps);
    EXPECT_EQ(st.index, 3u);
    p = line_path(0, 0, 2, 5, 10.0, 1.0);
    p[3].stamp_s = p[2].stamp_s;
    st = reason(p);
    EXPECT_EQ(st.reason, fw::LiveReason::unordered_stamps);
    EXPECT_EQ(st.index, 4u);
    p = line_path(0, 0, 2, 5);
    p[1].y_m = std::numeric_limits<double>::infinity();
    st = reason(p);
    EXPECT_EQ(st.reason, fw::LiveReason::non_finite);
    EXPECT_EQ(st.index, 2u);
    p = line_path(0, 0, 2, 5);
    p[2] = p[1];
    st = reason(p);
    EXPECT_EQ(st.reason, fw::LiveReason::repeated_point);
    EXPECT_EQ(st.index, 2u);
    fw::LiveConfig slow = c;
    slow.path_speed_m_s = 0.0;
    EXPECT_EQ(fw::prepare_path(*slot, line_path(0, 0, 2, 5), slow, kDt, 0).reason, fw::LiveReason::bad_speed);
}

TEST(PreparePath, StampsGiveTheDurationAndAPathTooFastIsTimeScaledOrRefused) {
    auto slot = std::make_unique<fw::LivePath>();
    const fw::LiveConfig c = config();
    // 4 m in 20 s: well within the limits, the stamps' duration as it is
    fw::PathStatus st = fw::prepare_path(*slot, line_path(0, 0, 4, 9, 100.0, 2.5), c, kDt, 7);
    ASSERT_TRUE(st.ok()) << fw::to_string(st.reason);
    EXPECT_NEAR(st.duration_s, 20.0, 1e-9);
    EXPECT_EQ(st.slowdown, 1.0);
    EXPECT_EQ(slot->receive_ns, 7);
    // 4 m in 5 s: the quintic's peak speed 1.875·0.8 = 1.5 m/s > 1 m/s: slowed by ≈1.5 (and the accel share)
    st = fw::prepare_path(*slot, line_path(0, 0, 4, 9, 0.0, 5.0 / 8), c, kDt, 0);
    ASSERT_TRUE(st.ok()) << fw::to_string(st.reason);
    EXPECT_GT(st.slowdown, 1.5);
    EXPECT_LT(st.slowdown, c.path_max_slowdown);
    EXPECT_NEAR(st.duration_s, 5.0 * st.slowdown, 1e-6);
    const fw::TrajectoryPeaks pk = fw::sample_peaks(*slot->trajectory, st.duration_s, kDt);
    EXPECT_LE(pk.v, c.limits.v_m_s);
    EXPECT_LE(pk.dv, c.path_accel_share * c.limits.accel_m_s2);
    // 4 m in 1 s: beyond path_max_slowdown
    st = fw::prepare_path(*slot, line_path(0, 0, 4, 9, 0.0, 1.0 / 8), c, kDt, 0);
    EXPECT_EQ(st.reason, fw::LiveReason::beyond_limits);
    EXPECT_GT(st.slowdown, c.path_max_slowdown);
}

TEST(LiveSource, APathJoinsFromAMovingReferenceContinuouslyAndEndsAtRestOnItsLastPoint) {
    auto in = std::make_unique<fw::LiveInputs>();
    fw::LiveConfig c = config();
    fw::LiveSource src(*in, c);
    LimitCheck check{c.limits};
    int k = 0;
    for (; k <= 3000; ++k) {  // driving on commands: 0.5 m/s straight on
        if (k % 100 == 0) in->post_velocity({0.5, 0.0, false, 0, ns(k * kDt)});
        check(src.next(k * kDt));
    }
    const fw::Reference at_join = src.last();
    ASSERT_NEAR(at_join.v_m_s, 0.5, 1e-12);
    // a path from 0.2 m ahead of the reference (the last command still in force), unstamped at 0.5 m/s
    const std::vector<fw::PathPoint> path = line_path(at_join.pose.x_m + 0.2, 0.0, 3.0, 7);
    const fw::PathStatus st = in->post_path(path, c, kDt, ns(k * kDt));
    ASSERT_TRUE(st.ok()) << fw::to_string(st.reason);
    const int k_join = k;
    double max_dev = 0.0;
    for (; k <= k_join + static_cast<int>((st.duration_s + c.path_settle_s + 1.0) / kDt); ++k) {
        const fw::Reference r = src.next(k * kDt);
        check(r);  // the limits hold across the join and along the path
        if (k == k_join) {
            EXPECT_EQ(src.mode(), fw::LiveMode::path);
        }
        // distance of the reference from the path's curve (its nearest sample)
        double best = 1e9;
        for (double x = path.front().x_m; x <= path.back().x_m; x += 1e-3)
            best = std::min(best, std::hypot(r.pose.x_m - x, r.pose.y_m - 0.3 * std::sin(x)));
        if (k > k_join + static_cast<int>(0.5 * st.duration_s / kDt)) max_dev = std::max(max_dev, best);
    }
    EXPECT_LT(max_dev, 0.05) << "the reference follows the path's curve once joined (second half of the path)";
    std::printf(
        "join from 0.5 m/s, 0.2 m ahead, 0.29 m to the side: worst distance to the curve in the second half %.4f m\n",
        max_dev);
    const fw::Reference end = src.last();
    EXPECT_EQ(src.mode(), fw::LiveMode::hold);
    EXPECT_EQ(end.v_m_s, 0.0);
    EXPECT_NEAR(end.pose.x_m, path.back().x_m, 0.02);
    EXPECT_NEAR(end.pose.y_m, path.back().y_m, 0.02);
    const std::vector<fw::LiveEvent> ev = drain(*in);
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::path_accepted);
    EXPECT_EQ(ev[0].cycle, static_cast<std::uint64_t>(k_join));  // at the first cycle boundary
    EXPECT_EQ(ev[1].kind, fw::LiveEventKind::path_finished);
}

TEST(LiveSource, APathStartingTooFarIsRefusedAndAVelocityCommandEndsAPath) {
    auto in = std::make_unique<fw::LiveInputs>();
    const fw::LiveConfig c = config();
    fw::LiveSource src(*in, c);
    int k = 0;
    src.next(0.0);
    ASSERT_TRUE(in->post_path(line_path(2.0, 0.0, 3.0, 5), c, kDt, ns(0.0005)).ok());
    src.next(++k * kDt);
    EXPECT_EQ(src.mode(), fw::LiveMode::hold);
    std::vector<fw::LiveEvent> ev = drain(*in);
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::path_refused);
    EXPECT_EQ(ev[0].reason, fw::LiveReason::start_too_far);
    EXPECT_NEAR(ev[0].value, std::hypot(2.0, 0.3 * std::sin(2.0)), 1e-12);
    // a path from here, then a newer velocity command: the command wins
    ASSERT_TRUE(in->post_path(line_path(0.1, 0.0, 3.0, 5), c, kDt, ns(k * kDt)).ok());
    src.next(++k * kDt);
    EXPECT_EQ(src.mode(), fw::LiveMode::path);
    for (; k < 1000; ++k) src.next(k * kDt);
    in->post_velocity({0.0, 0.0, false, 0, ns(k * kDt)});
    src.next(k * kDt);
    EXPECT_EQ(src.mode(), fw::LiveMode::velocity);
    ev = drain(*in);
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[1].kind, fw::LiveEventKind::path_aborted);
    EXPECT_EQ(ev[1].reason, fw::LiveReason::superseded_by_velocity);
    EXPECT_EQ(in->counters.paths_accepted.load(), 1u);
    EXPECT_EQ(in->counters.paths_refused.load(), 1u);
}

TEST(LiveSource, WhatArrivedBeforeTheArmIsRefusedAtTheArm) {
    // A planner's path and a teleop command sent while the robot waited disarmed: neither may
    // run the moment the operator arms (the runner sets the arm's receive time).
    auto in = std::make_unique<fw::LiveInputs>();
    const fw::LiveConfig c = config();
    fw::LiveSource src(*in, c);
    ASSERT_TRUE(in->post_path(line_path(0.0, 0.0, 3.0, 5), c, kDt, ns(-5.0)).ok());
    in->post_velocity({0.5, 0.1, false, 0, ns(-0.001)});
    src.set_accept_after_ns(ns(0.0));
    for (int k = 0; k < 200; ++k) {
        const fw::Reference r = src.next(k * kDt);
        ASSERT_EQ(r.v_m_s, 0.0) << k;
        ASSERT_EQ(r.w_rad_s, 0.0) << k;
    }
    EXPECT_EQ(src.mode(), fw::LiveMode::hold);
    const std::vector<fw::LiveEvent> ev = drain(*in);
    ASSERT_EQ(ev.size(), 2u);
    EXPECT_EQ(ev[0].kind, fw::LiveEventKind::path_refused);
    EXPECT_EQ(ev[0].reason, fw::LiveReason::before_arm);
    EXPECT_EQ(ev[1].kind, fw::LiveEventKind::velocity_dropped);
    EXPECT_EQ(ev[1].reason, fw::LiveReason::before_arm);
    EXPECT_EQ(in->counters.paths_refused.load(), 1u);
    // what arrives at or after the arm is taken
    in->post_velocity({0.5, 0.0, false, 0, ns(0.2)});
    for (int k = 200; k < 400; ++k) src.next(k * kDt);
    EXPECT_EQ(src.mode(), fw::LiveMode::velocity);
    EXPECT_GT(src.last().v_m_s, 0.0);
}

TEST(PreparePath, HugeFiniteCoordinatesAreRefusedNotTurnedIntoNaN) {
    // 1e200 m is finite (the network side lets it through) but overflows the spline's lengths.
    auto slot = std::make_unique<fw::LivePath>();
    const fw::LiveConfig c = config();
    std::vector<fw::PathPoint> p = line_path(0, 0, 2, 5);
    p[3].x_m = 1e200;
    fw::PathStatus st = fw::prepare_path(*slot, p, c, kDt, 0);
    EXPECT_EQ(st.reason, fw::LiveReason::too_far_out);
    EXPECT_EQ(st.index, 4u);
    p = line_path(0, 0, 2, 5);
    p[1].y_m = -2e6;
    EXPECT_EQ(fw::prepare_path(*slot, p, c, kDt, 0).reason, fw::LiveReason::too_far_out);
    EXPECT_FALSE(slot->trajectory.has_value());
}

TEST(JerkShaper, ANonFiniteTargetIsTakenAsZeroAndTheShaperStaysUsable) {
    fw::JerkShaper sh(1.0, 1.0, 2.0);
    for (int k = 0; k < 2000; ++k) sh.step(0.5, kDt);
    sh.step(std::numeric_limits<double>::quiet_NaN(), kDt);
    sh.step(std::numeric_limits<double>::infinity(), kDt);
    EXPECT_TRUE(std::isfinite(sh.x()));
    for (int k = 0; k < 4000; ++k) sh.step(0.25, kDt);
    EXPECT_NEAR(sh.x(), 0.25, 1e-9);
}

// ---- operator commands ----

TEST(OperatorVerdict, EachCommandOnlyWhereItMakesSense) {
    using S = fw::SupervisorState;
    using A = fw::OperatorAction;
    using R = fw::LiveReason;
    EXPECT_EQ(fw::operator_verdict(S::init, A::arm), R::none);
    EXPECT_EQ(fw::operator_verdict(S::run, A::arm), R::already_armed);
    EXPECT_EQ(fw::operator_verdict(S::fault, A::arm), R::latched_reset_first);
    EXPECT_EQ(fw::operator_verdict(S::estop, A::arm), R::latched_reset_first);
    EXPECT_EQ(fw::operator_verdict(S::safe, A::arm), R::session_over);
    EXPECT_EQ(fw::operator_verdict(S::run, A::stop), R::none);
    EXPECT_EQ(fw::operator_verdict(S::init, A::stop), R::none);
    EXPECT_EQ(fw::operator_verdict(S::stopping, A::stop), R::already_stopping);
    EXPECT_EQ(fw::operator_verdict(S::fault, A::stop), R::not_running);
    EXPECT_EQ(fw::operator_verdict(S::run, A::estop), R::none);
    EXPECT_EQ(fw::operator_verdict(S::stopping, A::estop), R::none);
    EXPECT_EQ(fw::operator_verdict(S::init, A::estop), R::none);
    EXPECT_EQ(fw::operator_verdict(S::estop, A::estop), R::already_latched);
    EXPECT_EQ(fw::operator_verdict(S::fault, A::reset), R::none);
    EXPECT_EQ(fw::operator_verdict(S::estop, A::reset), R::none);
    EXPECT_EQ(fw::operator_verdict(S::run, A::reset), R::not_latched);
    EXPECT_EQ(fw::operator_verdict(S::init, A::reset), R::not_latched);
    EXPECT_EQ(fw::operator_verdict(S::safe, A::reset), R::session_over);
}
