// drivers/supervision (ddmr_drive_supervision) on its own: the rules every protocol driver
// shares, with hand-picked values (the drivers' own tests show them through the protocols).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/drivers/supervision.hpp"

namespace ddmr::drivers {
namespace {

// ---------------- frame_stamp_ns ----------------

TEST(FrameStamp, KernelStampWinsOverTheReadsNow) {
    can::CanFrame f{};
    f.timestamp_ns = 1'234'567;
    EXPECT_EQ(frame_stamp_ns(f, 9'000'000), 1'234'567);
    f.timestamp_ns = 0;  // no stamp from the bus: the read that took it in
    EXPECT_EQ(frame_stamp_ns(f, 9'000'000), 9'000'000);
    static_assert(frame_stamp_ns(can::CanFrame{}, 42) == 42);
}

// ---------------- Watchdog ----------------

TEST(Watchdog, ExpiresOnlyStrictlyAfterTheTimeout) {
    Watchdog w;
    w.feed(1'000);
    EXPECT_FALSE(w.expired(1'000 + 500, 500));  // exactly the timeout: not yet
    EXPECT_TRUE(w.expired(1'000 + 501, 500));
}

TEST(Watchdog, TimeoutZeroIsNotSupervised) {
    Watchdog w;
    w.feed(0);
    EXPECT_FALSE(w.expired(std::numeric_limits<std::int64_t>::max() / 2, 0));
    EXPECT_FALSE(w.expired(1'000'000'000, -5));  // a negative timeout is no supervision either
}

TEST(Watchdog, FeedNeverMovesTheTimeBack) {
    Watchdog w;
    w.feed(5'000);
    w.feed(3'000);  // a backlog frame stamped before the last feed
    EXPECT_EQ(w.last_ns(), 5'000);
    EXPECT_FALSE(w.expired(5'400, 500));  // still aged from 5,000, not from 3,000
    EXPECT_TRUE(w.expired(5'501, 500));
    w.feed(6'000);
    EXPECT_EQ(w.last_ns(), 6'000);
}

// ---------------- diagnose ----------------

constexpr std::uint32_t kA = 1u << 0, kB = 1u << 1, kC = 1u << 2, kUnmapped = 1u << 7;
constexpr FaultMapping kTable[] = {
    {kA | kB, hal::DriveFault::drive_error},  // most specific first
    {kC, hal::DriveFault::heartbeat_lost},
    {kB, hal::DriveFault::state_lost},  // shadowed by the first row: never reached for kB
};

TEST(Diagnose, NoCauseIsNone) { EXPECT_EQ(diagnose(0, kTable), hal::DriveFault::none); }

TEST(Diagnose, TheFirstRowSharingABitWinsWhateverTheBitOrder) {
    EXPECT_EQ(diagnose(kC, kTable), hal::DriveFault::heartbeat_lost);
    EXPECT_EQ(diagnose(kC | kA, kTable), hal::DriveFault::drive_error);  // row 0 before row 1
    EXPECT_EQ(diagnose(kB, kTable), hal::DriveFault::drive_error);       // row 0 names kB too
    EXPECT_EQ(diagnose(kC | kUnmapped, kTable), hal::DriveFault::heartbeat_lost);
}

TEST(Diagnose, ACauseTheTableDoesNotNameIsProtocol) {
    EXPECT_EQ(diagnose(kUnmapped, kTable), hal::DriveFault::protocol);
    EXPECT_EQ(diagnose(kA, std::span<const FaultMapping>{}), hal::DriveFault::protocol);
}

// ---------------- WheelSupervisor ----------------

TEST(WheelSupervisor, FirstCauseIsTheLowestBitOfTheFirstLatch) {
    WheelSupervisor s;
    EXPECT_FALSE(s.faulted());
    EXPECT_EQ(s.first_cause(), 0u);
    s.latch(0);  // nothing
    EXPECT_FALSE(s.faulted());
    s.latch(kC | kB);
    EXPECT_EQ(s.first_cause(), kB);
    s.latch(kA);  // later causes add up, the first stays
    EXPECT_EQ(s.causes(), kA | kB | kC);
    EXPECT_EQ(s.first_cause(), kB);
    s.latch_if(false, kUnmapped);
    EXPECT_EQ(s.causes(), kA | kB | kC);
    s.latch_if(true, kUnmapped);
    EXPECT_EQ(s.causes(), kA | kB | kC | kUnmapped);
}

TEST(WheelSupervisor, ReportsEveryCauseOrOnlyTheFirst) {
    WheelSupervisor s;
    s.latch(kC);
    s.latch(kA);
    hal::WheelFeedback fb;
    s.report(fb, kTable, WheelSupervisor::Diagnosis::first_cause);
    EXPECT_TRUE(fb.fault);
    EXPECT_EQ(fb.fault_kind, hal::DriveFault::heartbeat_lost);  // kC latched first
    s.report(fb, kTable, WheelSupervisor::Diagnosis::every_cause);
    EXPECT_EQ(fb.fault_kind, hal::DriveFault::drive_error);  // kA's row is the more specific
    WheelSupervisor ok;
    ok.report(fb, kTable, WheelSupervisor::Diagnosis::every_cause);
    EXPECT_FALSE(fb.fault);
    EXPECT_EQ(fb.fault_kind, hal::DriveFault::none);
}

TEST(WheelSupervisor, SampleAgeSequenceAndReset) {
    WheelSupervisor s;
    s.on_sample(10'000);
    s.on_sample(12'000);
    EXPECT_EQ(s.sequence(), 2u);
    EXPECT_EQ(s.age_ns(15'000), 3'000);
    EXPECT_EQ(s.age_ns(11'000), -1'000);  // arrived during the read
    s.latch(kA);
    s.reset();
    EXPECT_FALSE(s.faulted());
    EXPECT_EQ(s.first_cause(), 0u);
    EXPECT_EQ(s.sequence(), 0u);
    s.latch(kC);  // after a reset the next latch is the first again
    EXPECT_EQ(s.first_cause(), kC);
}

// ---------------- must_zero_torque ----------------

TEST(MustZeroTorque, AFaultOnEitherWheelOrANonFiniteCommand) {
    WheelSupervisor w[hal::kWheels];
    hal::TorqueCommand cmd;
    cmd.torque_nm[0] = 1.0;
    cmd.torque_nm[1] = -2.0;
    EXPECT_FALSE(must_zero_torque(w, cmd));
    cmd.torque_nm[1] = std::nan("");
    EXPECT_TRUE(must_zero_torque(w, cmd));
    cmd.torque_nm[1] = -std::numeric_limits<double>::infinity();
    EXPECT_TRUE(must_zero_torque(w, cmd));
    cmd.torque_nm[1] = 0.0;
    w[1].latch(kA);  // the left wheel's fault stops the right one too
    EXPECT_TRUE(must_zero_torque(w, cmd));
    w[1].reset();
    w[0].latch(kB);
    EXPECT_TRUE(must_zero_torque(w, cmd));
}

// ---------------- DriveCounters ----------------

TEST(DriveCounters, DrainCountsWhatTheHandlerRefusesAndStopsAtTheBound) {
    static can::FakeBus bus;  // large fixed storage
    for (std::uint32_t id = 1; id <= 10; ++id) {
        can::CanFrame f{};
        f.id = id;
        bus.inject(f);
    }
    DriveCounters c;
    const std::uint32_t used = c.drain(bus, 6, [](const can::CanFrame& f) { return f.id % 2 == 0; });
    EXPECT_EQ(used, 3u);            // ids 2, 4, 6
    EXPECT_EQ(c.rx_ignored(), 3u);  // ids 1, 3, 5
    EXPECT_EQ(bus.pending_rx(), 4u);
    c.ignored();
    EXPECT_EQ(c.rx_ignored(), 4u);
}

TEST(DriveCounters, RefusedSendsAndBatchesAreDropped) {
    static can::FakeBus bus;
    DriveCounters c;
    can::CanFrame f{};
    f.id = 0x123;
    EXPECT_TRUE(c.send(bus, f));
    bus.fail_next_sends(1);
    EXPECT_FALSE(c.send(bus, f));
    EXPECT_EQ(c.tx_dropped(), 1u);
    c.sent(4, 1);
    EXPECT_EQ(c.tx_dropped(), 4u);
    c.sent(3, 3);
    c.dropped();
    EXPECT_EQ(c.tx_dropped(), 5u);
    c.ignored();
    bus.set_link_state(can::LinkState::error_passive);
    hal::LinkStatus ls = c.link_status(bus);
    EXPECT_TRUE(ls.ok);
    EXPECT_TRUE(ls.error_passive);
    EXPECT_FALSE(ls.bus_off);
    EXPECT_EQ(ls.tx_dropped, 5u);
    EXPECT_EQ(ls.rx_ignored, 1u);
    bus.set_link_state(can::LinkState::bus_off);
    ls = c.link_status(bus);
    EXPECT_FALSE(ls.ok);
    EXPECT_TRUE(ls.bus_off);
    bus.set_link_state(can::LinkState::down);
    EXPECT_FALSE(c.link_status(bus).ok);
    bus.set_link_state(can::LinkState::error_active);
}

// ---------------- TxDropStreak ----------------

TEST(TxDropStreak, TripsOnTheNthRefusedCycleInARow) {
    TxDropStreak s;
    for (int i = 0; i < 4; ++i) EXPECT_FALSE(s.cycle(false, 5)) << i;
    EXPECT_EQ(s.run(), 4u);
    EXPECT_TRUE(s.cycle(false, 5));
    EXPECT_TRUE(s.cycle(false, 5));  // and stays true while it lasts (the driver latches once)
}

TEST(TxDropStreak, ACycleThatGoesOutEndsTheRun) {
    TxDropStreak s;
    for (int round = 0; round < 3; ++round) {
        for (int i = 0; i < 4; ++i) EXPECT_FALSE(s.cycle(false, 5));
        EXPECT_FALSE(s.cycle(true, 5));
        EXPECT_EQ(s.run(), 0u);
    }
    s.cycle(false, 5);
    s.reset();
    EXPECT_EQ(s.run(), 0u);
}

TEST(TxDropStreak, LimitZeroNeverTripsAndOneTripsAtOnce) {
    TxDropStreak never;
    for (int i = 0; i < 1000; ++i) EXPECT_FALSE(never.cycle(false, 0));
    TxDropStreak at_once;
    EXPECT_FALSE(at_once.cycle(true, 1));
    EXPECT_TRUE(at_once.cycle(false, 1));
}

// ---------------- stop_message ----------------

// ---------------- StopSequence ----------------

struct ManualClock final : hal::Clock {
    std::int64_t t = 1'000'000'000;
    std::int64_t now_ns() noexcept override { return t; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override {
        if (deadline_ns > t) t = deadline_ns;
        return t;
    }
};

TEST(StopSequence, AThreadPreemptedPastTheDeadlineReadsWhatArrivedBeforeItGivesUp) {
    // The drives' confirmation arrives while the stopping thread is away: it asked, was refused,
    // and was preempted for 800 ms before it read the clock (a loaded host: a HIL run's stop
    // reported NOT CONFIRMED with the drives' idle heartbeats on the bus from 47 ms on).
    static can::FakeBus bus;
    ManualClock clock;
    DriveCounters counters;
    StopSequence seq(bus, clock, counters, 500'000'000, 1'000'000);
    int asked = 0;
    bool arrived = false;
    const bool ok = seq.await(
        10'000'000,
        [&] {
            ++asked;
            if (asked == 3) {  // refused, then preempted: the clock jumps past the deadline
                clock.t += 800'000'000;
                arrived = true;  // ... and the confirmation queued meanwhile
                return false;
            }
            return arrived;
        },
        [] {});
    EXPECT_TRUE(ok);
    EXPECT_EQ(asked, 4);  // exactly one more look after the deadline
    EXPECT_GE(seq.elapsed_ns(), 800'000'000);
}

TEST(StopSequence, NothingArrivedIsStillNotConfirmedAtTheDeadlineAfterOneLastLook) {
    static can::FakeBus bus;
    ManualClock clock;
    DriveCounters counters;
    StopSequence seq(bus, clock, counters, 50'000'000, 1'000'000);
    int asked = 0, resent = 0;
    EXPECT_FALSE(seq.await(
        10'000'000, [&] { return ++asked < 0; }, [&] { ++resent; }));
    EXPECT_EQ(asked, 52);  // t0, every 1 ms poll to the deadline (50), one last look
    EXPECT_EQ(resent, 4);  // at 10, 20, 30, 40 ms
    EXPECT_EQ(seq.elapsed_ns(), 50'000'000);
}

TEST(StopMessage, ConfirmedJoinsBothElseOnlyTheUnconfirmed) {
    hal::StopResult r;
    r.confirmed = true;
    stop_message(r, "right idle", "left idle");
    EXPECT_STREQ(r.message, "right idle, left idle");
    r.confirmed = false;
    r.wheel_confirmed[0] = true;
    r.wheel_confirmed[1] = false;
    stop_message(r, "right idle", "left in 8");
    EXPECT_STREQ(r.message, "left in 8");
    r.wheel_confirmed[0] = false;
    stop_message(r, "right in 8", "left in 8");
    EXPECT_STREQ(r.message, "right in 8; left in 8");
}

}  // namespace
}  // namespace ddmr::drivers
