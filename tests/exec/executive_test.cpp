// The executive's overrun policy and overrun budget, with a fake clock whose wake-ups are late
// exactly when the test says so (no real time involved: never timing-sensitive).
//   - a slow wake-up is counted, the missed slots are skipped, the schedule re-phases to the
//     next slot: no burst of catch-up cycles (every later deadline lies ahead of the clock);
//   - the reference time keeps its phase with the clock (record t = slot · dt);
//   - the overrun budget trips the supervisor on the (N+1)-th overrun, with zero torque out in
//     that very cycle, and the loop ends; no budget (-1) never trips;
//   - the timing histograms get one sample per cycle (raw wake-up latency, compute, I/O).
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/sim/sim_drives.hpp"

using namespace ddmr;

namespace {

constexpr std::int64_t kPeriod = 1'000'000;  // 1 kHz: the Rig's CycleConfig::dt_s (the executive's period)

// wait_until(d) jumps to d plus the delay scheduled for that wake-up (0 by default); a deadline
// in the past returns the current time (as clock_nanosleep does). Also advances `work_ns` per
// now_ns() call after a wake-up, so the cycle sees compute/I/O time pass.
class LateClock final : public hal::Clock {
public:
    std::vector<std::int64_t> delay;      // [wake-up index] extra lateness [ns]
    std::vector<std::int64_t> deadlines;  // every deadline asked for
    std::vector<std::int64_t> wakes;      // every time returned
    std::int64_t work_ns = 0;             // added per now_ns() call

    std::int64_t now_ns() noexcept override {
        t_ += work_ns;
        return t_;
    }
    std::int64_t wait_until(std::int64_t deadline) noexcept override {
        const std::size_t i = deadlines.size();
        deadlines.push_back(deadline);
        if (deadline > t_) t_ = deadline;
        if (i < delay.size()) t_ += delay[i];
        wakes.push_back(t_);
        return t_;
    }

private:
    std::int64_t t_ = 0;
};

// Records what the cycle writes, on top of the simulated robot.
class RecordingDrives final : public hal::WheelDrives {
public:
    explicit RecordingDrives(hal::WheelDrives& inner) : inner_(inner) {}
    hal::StartResult start() override { return inner_.start(); }
    hal::LinkStatus read(std::int64_t now, hal::DriveFeedback& out) noexcept override { return inner_.read(now, out); }
    void write(std::int64_t now, const hal::TorqueCommand& cmd) noexcept override {
        last = cmd;
        ++writes;
        inner_.write(now, cmd);
    }
    hal::StopResult stop() noexcept override { return inner_.stop(); }
    hal::TorqueCommand last{};
    int writes = 0;

private:
    hal::WheelDrives& inner_;
};

struct Rig {
    fw::Model model{fw::RobotParams::paper()};
    fw::CircleTrajectory traj{0, 0, 5, 1, 0};
    fw::KinematicController kin{fw::KinematicLaw::kanayama, {}};
    fw::DynamicController dyn{fw::DynamicLaw::twotsm, model, {}};
    sim::PlantConfig pc = [] {
        sim::PlantConfig p;
        p.initial_pose = {4.5, -0.5, 1.0};
        return p;
    }();
    sim::SimRobot robot{pc, {}};
    sim::SimWheelDrives sim_drives{robot};
    RecordingDrives drives{sim_drives};
    std::unique_ptr<fw::TelemetryRing> ring = std::make_unique<fw::TelemetryRing>();
    LateClock clock;
    std::unique_ptr<fw::Cycle> cycle;

    explicit Rig(double dt_s = 1e-3) {
        fw::CycleConfig cc;
        cc.dt_s = dt_s;
        cc.initial_pose = pc.initial_pose;
        cycle = std::make_unique<fw::Cycle>(cc, model, drives, traj, kin, dyn, ring.get(), &clock);
        EXPECT_TRUE(drives.start().ok);
        EXPECT_TRUE(cycle->begin(clock.now_ns()));
    }
    std::vector<fw::Record> records() {
        std::vector<fw::Record> out;
        fw::Record r;
        while (ring->pop(r)) out.push_back(r);
        return out;
    }
};

}  // namespace

TEST(OverrunPolicy, OnTimeRunHasNoOverrunsAndOneCyclePerPeriod) {
    Rig rig;
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, 20);
    EXPECT_EQ(st.cycles, 20u);
    EXPECT_EQ(st.overruns, 0u);
    EXPECT_EQ(st.skipped_slots, 0u);
    for (std::size_t i = 1; i < rig.clock.deadlines.size(); ++i)
        EXPECT_EQ(rig.clock.deadlines[i] - rig.clock.deadlines[i - 1], kPeriod);
}

TEST(OverrunPolicy, ThePeriodIsTheCyclesDtEverywhere) {
    // dt has one source, CycleConfig::dt_s: the schedule, the supervisor and the record times
    // all follow it (400 Hz here).
    Rig rig(2.5e-3);
    EXPECT_EQ(rig.cycle->period_ns(), 2'500'000);
    EXPECT_EQ(rig.cycle->supervisor().dt_s(), 2.5e-3);
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, 8);
    EXPECT_EQ(st.cycles, 8u);
    EXPECT_EQ(st.overruns, 0u);
    for (std::size_t i = 1; i < rig.clock.deadlines.size(); ++i)
        EXPECT_EQ(rig.clock.deadlines[i] - rig.clock.deadlines[i - 1], 2'500'000);
    const std::vector<fw::Record> recs = rig.records();
    ASSERT_EQ(recs.size(), 8u);
    for (std::size_t k = 0; k < recs.size(); ++k) EXPECT_DOUBLE_EQ(recs[k].t, static_cast<double>(k) * 2.5e-3);
    // The integral of the velocity error advanced by dt per cycle: e = Σ ė·dt.
    double e = 0.0;
    for (const fw::Record& r : recs) e += r.ed_v * 2.5e-3;
    EXPECT_NEAR(recs.back().e_v, e, 1e-15);
}

TEST(OverrunPolicy, AGivenStartIsSlotZeroSoTheScheduleIsT0PlusKPeriods) {
    Rig rig;
    rig.clock.work_ns = 100'000;  // every clock read after this costs 0.1 ms of "time"
    const std::int64_t t0 = 5'000'000;
    fw::ExecutiveConfig ec;
    ec.max_cycles = 4;
    ec.start_ns = t0;  // the caller read t0, then spent time (cycle.begin()) before the loop
    fw::run_fixed_rate(rig.clock, *rig.cycle, ec);
    ASSERT_EQ(rig.clock.deadlines.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(rig.clock.deadlines[k], t0 + static_cast<std::int64_t>(k) * kPeriod);
}

TEST(OverrunPolicy, SlowWakeUpIsCountedSkippedAndRePhasedWithoutBurst) {
    Rig rig;
    rig.clock.delay.assign(20, 0);
    rig.clock.delay[5] = 3 * kPeriod + kPeriod / 2;  // wake-up 5 is 3.5 periods late
    const std::int64_t t0 = rig.clock.now_ns();
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, 12);
    EXPECT_EQ(st.cycles, 12u);
    EXPECT_EQ(st.overruns, 1u);
    EXPECT_EQ(st.skipped_slots, 3u);
    EXPECT_EQ(rig.cycle->cycle_index(), 12u + 3u);  // the schedule moved on by the skipped slots
    // The lateness of the re-phased cycle is what is left within its slot.
    EXPECT_EQ(st.max_lateness_ns, kPeriod / 2);

    const auto& d = rig.clock.deadlines;
    const auto& w = rig.clock.wakes;
    ASSERT_EQ(d.size(), 12u);
    // Slots 0..5 in order; after the late wake-up at slot 5 (+3.5 periods = slot 8.5), the next
    // deadline is slot 9: the next free slot, not slots 6, 7, 8 in a burst.
    for (std::size_t i = 0; i <= 5; ++i) EXPECT_EQ(d[i], t0 + static_cast<std::int64_t>(i) * kPeriod);
    EXPECT_EQ(d[6], t0 + 9 * kPeriod);
    for (std::size_t i = 7; i < d.size(); ++i) EXPECT_EQ(d[i] - d[i - 1], kPeriod);
    // No catch-up: every deadline after a wake-up lies ahead of that wake-up.
    for (std::size_t i = 0; i + 1 < d.size(); ++i)
        EXPECT_GT(d[i + 1], w[i]) << "deadline " << i + 1 << " already passed";

    // Reference time keeps phase with the clock: each record's t is its slot · dt.
    const std::vector<fw::Record> recs = rig.records();
    ASSERT_EQ(recs.size(), 12u);
    std::vector<std::uint64_t> ks;
    for (const fw::Record& r : recs) ks.push_back(r.cycle);
    EXPECT_EQ(ks, (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 8, 9, 10, 11, 12, 13, 14}));
    for (std::size_t i = 0; i < recs.size(); ++i) {
        const double slot_t = static_cast<double>(d[i] - t0) * 1e-9;  // the slot this cycle was due in
        if (i == 5) EXPECT_NEAR(recs[i].t, 8e-3, 1e-12);              // woke in slot 8: re-phased into it
        else EXPECT_NEAR(recs[i].t, slot_t, 1e-12);
    }
    EXPECT_NEAR(recs[5].lateness, 0.5e-3, 1e-12);
}

TEST(OverrunPolicy, ComputeLongerThanAPeriodIsAnOverrunToo) {
    Rig rig;
    rig.clock.work_ns = 400'000;  // every now_ns() inside the cycle costs 0.4 ms: a cycle takes > 1 period
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, 10);
    EXPECT_EQ(st.cycles, 10u);
    EXPECT_GT(st.overruns, 0u);
    const auto& d = rig.clock.deadlines;
    for (std::size_t i = 0; i + 1 < d.size(); ++i) EXPECT_GT(d[i + 1], d[i]);
    EXPECT_EQ(rig.cycle->cycle_index(), 10u + st.skipped_slots);
}

TEST(OverrunBudget, TheBudgetPlusOneOverrunTripsTheSupervisorWithZeroTorque) {
    Rig rig;
    rig.clock.delay.assign(40, 0);
    for (std::size_t i : {3u, 6u, 9u, 12u}) rig.clock.delay[i] = 2 * kPeriod;  // four overruns
    fw::ExecutiveConfig ec;
    ec.max_cycles = 30;
    ec.overrun_budget = 2;  // two tolerated: the third trips
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, ec);
    EXPECT_TRUE(st.overrun_budget_tripped);
    EXPECT_EQ(st.overruns, 3u);
    EXPECT_EQ(st.cycles, 10u);  // cycles 0..9: the loop ended in the cycle of the third overrun
    EXPECT_EQ(rig.cycle->state(), fw::SupervisorState::fault);
    EXPECT_EQ(rig.cycle->fault(), fw::FaultReason::overrun_budget);
    EXPECT_EQ(rig.cycle->fault_code(), 3u);
    EXPECT_EQ(rig.drives.last.torque_nm[0], 0.0);
    EXPECT_EQ(rig.drives.last.torque_nm[1], 0.0);
    EXPECT_EQ(rig.cycle->last().fault, static_cast<std::uint32_t>(fw::FaultReason::overrun_budget));
}

TEST(OverrunBudget, ZeroBudgetTripsOnTheFirstOverrun) {
    Rig rig;
    rig.clock.delay.assign(10, 0);
    rig.clock.delay[4] = kPeriod;  // exactly one period late is an overrun
    fw::ExecutiveConfig ec;
    ec.max_cycles = 10;
    ec.overrun_budget = 0;
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, ec);
    EXPECT_TRUE(st.overrun_budget_tripped);
    EXPECT_EQ(st.cycles, 5u);
    EXPECT_EQ(rig.cycle->fault(), fw::FaultReason::overrun_budget);
}

TEST(OverrunBudget, NoBudgetNeverTripsAndJustUnderAPeriodIsNoOverrun) {
    Rig rig;
    rig.clock.delay.assign(40, 0);
    for (std::size_t i = 2; i < 40; i += 3) rig.clock.delay[i] = 2 * kPeriod;
    rig.clock.delay[1] = kPeriod - 1;  // late, but within its period: lateness, not an overrun
    fw::ExecutiveConfig ec;
    ec.max_cycles = 40;
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, ec);
    EXPECT_FALSE(st.overrun_budget_tripped);
    EXPECT_EQ(st.cycles, 40u);
    EXPECT_EQ(st.overruns, 13u);
    EXPECT_EQ(rig.cycle->state(), fw::SupervisorState::run);
}

TEST(CycleTiming, OneSamplePerCycleWithRawWakeUpLatencyComputeAndIo) {
    Rig rig;
    rig.clock.delay.assign(10, 0);
    rig.clock.delay[2] = 250'000;              // 250 µs late
    rig.clock.delay[7] = 2 * kPeriod + 7'000;  // an overrun: raw latency 2.007 ms
    rig.clock.work_ns = 1'000;                 // each clock reading inside the cycle: +1 µs
    auto timing = std::make_unique<fw::CycleTiming>();
    fw::ExecutiveConfig ec;
    ec.max_cycles = 10;
    ec.timing = timing.get();
    const fw::ExecutiveStats st = fw::run_fixed_rate(rig.clock, *rig.cycle, ec);
    ASSERT_EQ(st.cycles, 10u);
    EXPECT_EQ(timing->wake_latency.count(), 10u);
    EXPECT_EQ(timing->compute.count(), 10u);
    EXPECT_EQ(timing->io.count(), 10u);
    EXPECT_EQ(timing->wake_latency.max_ns(), 2 * kPeriod + 7'000);  // before re-phasing
    EXPECT_EQ(timing->wake_latency.bin(250), 1u);
    // The cycle reads the clock around read() and write() and at its end (+1 µs each):
    // I/O = (read) 1 µs + (write) 1 µs, compute = the rest.
    EXPECT_EQ(timing->io.min_ns(), 2'000);
    EXPECT_EQ(timing->io.max_ns(), 2'000);
    EXPECT_GT(timing->compute.min_ns(), 0);
    const fw::Record& r = rig.cycle->last();
    EXPECT_NEAR(r.io_time, 2e-6, 1e-12);
    EXPECT_NEAR(r.compute_time, static_cast<double>(timing->compute.max_ns()) * 1e-9, 1e-12);
}
