// The cycle's contract with timing enabled: zero heap allocations per cycle, with the executive
// filling CycleTiming and the cycle timing its I/O, on the lock-step clock and on the real
// monotonic clock (a short run whose timing figures are not checked).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "alloc_counter.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/sim/sim_drives.hpp"

using namespace ddmr;

namespace {
void expect_no_allocation(hal::Clock& clock, std::int64_t period_ns, std::uint64_t cycles) {
    const fw::Model model(fw::RobotParams::paper());
    const fw::CircleTrajectory traj(0, 0, 5, 1, 0);
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, {});
    sim::PlantConfig pc;
    pc.initial_pose = {4.5, -0.5, 1.0};
    sim::SimRobot robot(pc, {});
    sim::SimWheelDrives drives(robot);
    auto ring = std::make_unique<fw::TelemetryRing>();
    auto timing = std::make_unique<fw::CycleTiming>();
    fw::CycleConfig cc;
    cc.dt_s = static_cast<double>(period_ns) * 1e-9;
    cc.initial_pose = pc.initial_pose;
    fw::Cycle cycle(cc, model, drives, traj, kin, dyn, ring.get(), &clock);
    ASSERT_TRUE(drives.start().ok);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    fw::ExecutiveConfig ec;
    ec.max_cycles = cycles;
    ec.overrun_budget = 1'000'000;  // the budget check runs, never trips here
    ec.timing = timing.get();

    const std::uint64_t before = test::allocations_this_thread();
    const fw::ExecutiveStats st = fw::run_fixed_rate(clock, cycle, ec);
    const std::uint64_t after = test::allocations_this_thread();
    EXPECT_EQ(st.cycles, cycles);
    EXPECT_EQ(timing->wake_latency.count(), cycles);
    EXPECT_EQ(after - before, 0u) << "heap allocations during " << cycles << " timed cycles";
}
}  // namespace

TEST(ZeroAllocationWithTiming, LockStepClock) {
    ASSERT_TRUE(test::alloc_counter_active());
    sim::LockStepClock clock;
    expect_no_allocation(clock, 1'000'000, 5000);
}

TEST(ZeroAllocationWithTiming, RealMonotonicClock) {
    ASSERT_TRUE(test::alloc_counter_active());
    linux_clock::MonotonicClock clock;
    expect_no_allocation(clock, 100'000, 500);  // 50 ms of real time at 10 kHz (overruns allowed)
}

TEST(ZeroAllocationWithTiming, ALiveRunThroughTheRunnerWithTheScriptedProducer) {
    // The whole `ddmr run` path with live.enabled (tools/runner.cpp): the disarmed wait, then the
    // loop while the scripted producer's thread posts velocity commands (one beyond the limits),
    // a path and operator commands (a refused reset, the stop that ends the run). The cycle's
    // thread allocates nothing from the first cycle to the last.
    ASSERT_TRUE(test::alloc_counter_active());
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ddmr_exec_live_alloc";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "p.csv") << "x,y\n0,0\n1,0.3\n2,0.2\n";
    std::ofstream(dir / "c.csv") << "0, arm\n0.2, velocity, 0.5, 0.1\n0.6, velocity, 3, 0.1\n1.0, path, p.csv\n"
                                    "2, reset\n3, velocity, 0.3, -0.2\n5, stop\n";
    host::AppConfig cfg = host::load_app_config(std::string(DDMR_SOURCE_DIR) + "/config/live.yaml");
    cfg.live_commands_file = (dir / "c.csv").string();
    cfg.telemetry = false;
    cfg.duration_s = 20.0;
    host::RunHooks hooks;
    hooks.allocations_this_thread = &test::allocations_this_thread;
    const host::RunResult r = host::run(cfg, hooks);
    EXPECT_TRUE(r.live_armed);
    EXPECT_TRUE(r.allocations_counted);
    EXPECT_GT(r.exec.cycles, 1000u);
    EXPECT_EQ(r.state, fw::SupervisorState::safe);
    EXPECT_EQ(r.cycle_allocations, 0u) << "heap allocations on the cycle's thread in a live run";
}
