// The cycle's contract: after initialisation, zero heap allocations per cycle (counting
// allocator over every malloc / operator new of this thread).
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/live.hpp"
#include "ddmr/firmware/time_scaling.hpp"
#include "ddmr/sim/sim_drives.hpp"
#include "velocity_command_source.hpp"

using namespace ddmr;

namespace {
void run_cycles(fw::DynamicLaw dlaw, fw::KinematicLaw klaw, const sim::SensorConfig& sensors,
                fw::InnerEstimator est = fw::InnerEstimator::backward_difference) {
    const fw::Model model(fw::RobotParams::paper());
    const fw::CircleTrajectory traj(0, 0, 5, 1, 0);
    const fw::KinematicController kin(klaw, {});
    fw::DynamicController dyn(dlaw, model, {});
    sim::PlantConfig pc;
    pc.initial_pose = {4.5, -0.5, 1.0};
    sim::SimRobot robot(pc, sensors);
    sim::SimWheelDrives drives(robot);
    auto ring = std::make_unique<fw::TelemetryRing>();
    sim::LockStepClock clock;
    fw::CycleConfig cc;
    cc.initial_pose = pc.initial_pose;
    cc.inner_estimator = est;
    fw::Cycle cycle(cc, model, drives, traj, kin, dyn, ring.get(), &clock);
    ASSERT_TRUE(drives.start().ok);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    // warm-up: one cycle
    cycle.step(clock.wait_until(1'000'000), 0);

    const std::uint64_t before = test::allocations_this_thread();
    // 10,000 cycles; the ring (32768) never fills, so nothing is dropped either.
    const fw::ExecutiveStats st = fw::run_fixed_rate(clock, cycle, 10000);
    const std::uint64_t after = test::allocations_this_thread();
    EXPECT_EQ(st.cycles, 10000u);
    EXPECT_EQ(cycle.state(), fw::SupervisorState::run);
    EXPECT_EQ(after - before, 0u) << "heap allocations during 10,000 cycles";
    EXPECT_TRUE(cycle.metrics().truth);  // the true-state path (hal::GroundTruth) was part of it
}
}  // namespace

TEST(ZeroAllocation, CounterIsActive) {
    ASSERT_TRUE(test::alloc_counter_active());
    const std::uint64_t before = test::allocations_this_thread();
    void* volatile p = ::operator new(16);  // a call, not a new-expression: cannot be elided
    ::operator delete(p);
    EXPECT_EQ(test::allocations_this_thread() - before, 1u);
}

TEST(ZeroAllocation, TheMirrorCountsAnotherThreadsAllocationsAsTheyHappen) {
    // RunHooks::mirror_allocations: the cycle thread's count, read from another thread (the DDS
    // diagnostics) while it runs; only that thread's allocations, none after the mirror ends.
    ASSERT_TRUE(test::alloc_counter_active());
    std::atomic<std::uint64_t> mirror{0};
    std::atomic<int> phase{0};
    std::thread t([&] {
        test::mirror_this_thread(&mirror);
        for (int i = 0; i < 5; ++i) {
            void* volatile p = ::operator new(32);
            ::operator delete(p);
        }
        phase = 1;
        while (phase.load() != 2) std::this_thread::yield();
        test::mirror_this_thread(nullptr);
        void* volatile p = ::operator new(32);  // after the mirror ended: not counted in it
        ::operator delete(p);
    });
    while (phase.load() != 1) std::this_thread::yield();
    EXPECT_EQ(mirror.load(), 5u) << "read while the thread still runs";
    void* volatile p = ::operator new(32);  // this thread's: not the mirrored one's
    ::operator delete(p);
    EXPECT_EQ(mirror.load(), 5u);
    phase = 2;
    t.join();
    EXPECT_EQ(mirror.load(), 5u);
}

TEST(ZeroAllocation, FullLoopOnTheSimulatedRobotTwoTsmKanayama) {
    ASSERT_TRUE(test::alloc_counter_active());
    run_cycles(fw::DynamicLaw::twotsm, fw::KinematicLaw::kanayama, {});
}

TEST(ZeroAllocation, EveryLawAndQuantisedDelayedEncoders) {
    ASSERT_TRUE(test::alloc_counter_active());
    sim::SensorConfig s;
    s.counts_per_rev = 4096;
    s.feedback_delay_s = 0.002;
    for (auto d : {fw::DynamicLaw::lsm, fw::DynamicLaw::tsm, fw::DynamicLaw::pi})
        for (auto k : {fw::KinematicLaw::pursuit, fw::KinematicLaw::kanayama}) run_cycles(d, k, s);
}

TEST(ZeroAllocation, EveryEstimatorWithQuantisedDelayedEncoders) {
    // The observers of estimator.hpp inside the cycle (torque history, prediction): no allocation.
    ASSERT_TRUE(test::alloc_counter_active());
    sim::SensorConfig s;
    s.counts_per_rev = 4096;
    s.feedback_delay_s = 0.002;
    for (auto e : {fw::InnerEstimator::eso, fw::InnerEstimator::levant})
        for (auto d : {fw::DynamicLaw::twotsm, fw::DynamicLaw::lsm, fw::DynamicLaw::pi})
            run_cycles(d, fw::KinematicLaw::kanayama, s, e);
    run_cycles(fw::DynamicLaw::twotsm, fw::KinematicLaw::kanayama, {}, fw::InnerEstimator::eso);  // ideal sensors
}

TEST(ZeroAllocation, AReferenceSourceFedFromAnotherThread) {
    // The ReferenceSource seam: velocity commands pushed by a producer thread while the cycle
    // runs; the cycle's thread allocates nothing.
    ASSERT_TRUE(test::alloc_counter_active());
    const fw::Model model(fw::RobotParams::paper());
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, {});
    sim::SimRobot robot({}, {});
    sim::SimWheelDrives drives(robot);
    auto ring = std::make_unique<fw::TelemetryRing>();
    sim::LockStepClock clock;
    auto commands = std::make_unique<test::CommandRing>();
    test::VelocityCommandSource source(*commands, fw::Pose{});
    ASSERT_TRUE(commands->push({0.8, 0.1}));
    fw::Cycle cycle(fw::CycleConfig{}, model, drives, source, kin, dyn, ring.get(), &clock);
    ASSERT_TRUE(drives.start().ok);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    std::atomic<bool> done{false};
    std::thread producer([&] {
        for (int i = 0; !done.load(std::memory_order_relaxed); ++i) {
            commands->push({0.8 + 0.01 * (i % 10), 0.1});  // a full ring just refuses
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    const std::uint64_t before = test::allocations_this_thread();
    const fw::ExecutiveStats st = fw::run_fixed_rate(clock, cycle, 10000);
    const std::uint64_t after = test::allocations_this_thread();
    done = true;
    producer.join();
    EXPECT_EQ(st.cycles, 10000u);
    EXPECT_EQ(cycle.state(), fw::SupervisorState::run);
    EXPECT_GE(source.consumed(), 1u);
    EXPECT_EQ(after - before, 0u) << "heap allocations during 10,000 cycles with an external reference source";
}

TEST(ZeroAllocation, TheTimeScaledSourceThroughStartRunDeceleratingStopAndHold) {
    // Start from rest, run, the stop at the duration's end decelerating along the eight, the
    // standstill held, safe: every phase of TimeScaledSource and of the supervisor's stop.
    ASSERT_TRUE(test::alloc_counter_active());
    const fw::Model model(fw::RobotParams::paper());
    const fw::EightTrajectory traj(0, 0, 5, 40);
    fw::TimeScaling ts;
    ts.start_from_rest = true;
    ts.relative = true;
    ts.frame = {0.0, 0.0, 0.0};
    fw::TimeScaledSource source(traj, ts);
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, {});
    sim::PlantConfig pc;
    pc.initial_pose = {0.0, 0.0, traj.sample(0.0).pose.theta_rad};
    sim::SimRobot robot(pc, {});
    sim::SimWheelDrives drives(robot);
    auto ring = std::make_unique<fw::TelemetryRing>();
    sim::LockStepClock clock;
    fw::CycleConfig cc;
    cc.initial_pose = pc.initial_pose;
    cc.supervisor.stop_decelerates = true;
    cc.supervisor.stop_hold_s = 0.2;
    fw::Cycle cycle(cc, model, drives, source, kin, dyn, ring.get(), &clock);
    ASSERT_TRUE(drives.start().ok);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    const std::uint64_t before = test::allocations_this_thread();
    const fw::ExecutiveStats st = fw::run_fixed_rate(clock, cycle, 5000);
    const std::uint64_t after = test::allocations_this_thread();
    EXPECT_TRUE(st.stopped_at_duration_end);
    EXPECT_TRUE(source.stop_planned());
    EXPECT_GT(st.cycles, 5000u + 200u);
    EXPECT_EQ(cycle.state(), fw::SupervisorState::safe);
    EXPECT_EQ(after - before, 0u) << "heap allocations during the time-scaled run and its stop";
}

TEST(ZeroAllocation, TheLiveSourceWithAProducerPostingCommandsPathsAndOperatorCommands) {
    // The live reference (live.hpp) fed by a producer thread while the cycle runs: velocity
    // commands (some beyond the limits, some non-finite), paths (accepted, superseding one another
    // and ended by commands), operator commands (refused while running); then an operator stop:
    // the decelerating stop, the hold, safe. Zero allocations on the cycle's thread throughout.
    ASSERT_TRUE(test::alloc_counter_active());
    const fw::Model model(fw::RobotParams::paper());
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, {});
    sim::SimRobot robot({}, {});
    sim::SimWheelDrives drives(robot);
    auto ring = std::make_unique<fw::TelemetryRing>();
    sim::LockStepClock clock;
    auto in = std::make_unique<fw::LiveInputs>();
    fw::LiveConfig lc;
    lc.limits = {1.0, 1.0, 0.5, 1.0, 1.0, 2.0};
    lc.path_join_max_m = 100.0;  // every path joins, wherever the reference is
    fw::LiveSource source(*in, lc);
    fw::LiveOperatorHook hook(*in);
    fw::CycleConfig cc;
    cc.supervisor.stop_decelerates = true;
    cc.supervisor.stop_hold_s = 0.2;
    cc.supervisor.max_tracking_error_m = 0.0;
    fw::Cycle cycle(cc, model, drives, source, kin, dyn, ring.get(), &clock);
    cycle.set_step_hook(&hook);
    std::vector<fw::PathPoint> path;
    for (int i = 0; i < 20; ++i) path.push_back({false, 0.0, 0.2 * i, 0.1 * std::sin(0.2 * i), 0.0});
    ASSERT_TRUE(drives.start().ok);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    std::atomic<bool> done{false};
    std::atomic<int> paths_posted{0};
    std::thread producer([&] {
        fw::LiveEvent e;
        bool stop_sent = false;
        for (int i = 0; !done.load(std::memory_order_relaxed); ++i) {
            const std::int64_t now = static_cast<std::int64_t>(in->counters.cycles.load()) * 1'000'000;
            in->post_velocity({i % 7 == 0 ? 3.0 : 0.4, i % 11 == 0 ? std::nan("") : 0.1, false, 0, now});
            if (i % 40 == 0 && in->post_path(path, lc, 1e-3, now).ok()) ++paths_posted;
            if (i % 25 == 0)
                in->post_operator({i % 50 == 0 ? fw::OperatorAction::reset : fw::OperatorAction::arm, now});
            if (!stop_sent && in->counters.cycles.load() >= 6000)
                stop_sent = in->post_operator({fw::OperatorAction::stop, now});
            while (in->pop_event(e)) {}
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    const std::uint64_t before = test::allocations_this_thread();
    // The lock-step loop runs free: the producer's stop (posted from cycle 6000 on) must arrive
    // before the budget runs out. 200000 cycles (~0.6 s of the loop's CPU, seconds under ASan) is
    // a hang guard, not a race a loaded host can lose (docs/hil.md "Wall-clock bounds").
    constexpr std::uint64_t kBudget = 200000;
    const fw::ExecutiveStats st = fw::run_fixed_rate(clock, cycle, kBudget);
    const std::uint64_t after = test::allocations_this_thread();
    done = true;
    producer.join();
    EXPECT_FALSE(st.stopped_at_duration_end);  // the operator's stop ended it
    EXPECT_GT(st.cycles, 6000u);
    EXPECT_LT(st.cycles, kBudget);
    EXPECT_EQ(cycle.state(), fw::SupervisorState::safe);
    EXPECT_EQ(cycle.fault(), fw::FaultReason::stop_request);
    EXPECT_GE(in->counters.velocity_taken.load(), 10u);
    EXPECT_GE(in->counters.velocity_clamped.load(), 1u);
    EXPECT_GE(paths_posted.load(), 1);
    EXPECT_GE(in->counters.operator_refused.load(), 1u);
    EXPECT_EQ(after - before, 0u) << "heap allocations on the cycle's thread with live inputs arriving";
}
