// The Linux clock (drivers/clock): CLOCK_MONOTONIC readings, absolute and relative sleeps, and
// the hal::Clock made of them, which every real backend and the real-time loop share.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>

#include "ddmr/linux/monotonic_clock.hpp"

using namespace ddmr;

namespace {
template <class Chrono>
std::int64_t chrono_now_ns() {
    return static_cast<std::int64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Chrono::now().time_since_epoch()).count());
}
// A reading of `read` lies between two readings of Chrono's clock: it is that clock.
template <class Chrono, class Read>
void expect_reads_clock_of(Read read) {
    const std::int64_t before = chrono_now_ns<Chrono>();
    const std::int64_t r = read();
    const std::int64_t after = chrono_now_ns<Chrono>();
    EXPECT_LE(before, r);
    EXPECT_LE(r, after);
}
}  // namespace

// Frame stamps are compared with now_ns(): it must be CLOCK_MONOTONIC, the clock libstdc++'s
// steady_clock reads on Linux (not CLOCK_REALTIME, the wall clock: ~1.8e18 ns since 1970).
TEST(LinuxClock, MonotonicReadingIsSteadyClock) {
    expect_reads_clock_of<std::chrono::steady_clock>(linux_clock::monotonic_now_ns);
    linux_clock::MonotonicClock clk;
    expect_reads_clock_of<std::chrono::steady_clock>([&clk] { return clk.now_ns(); });
}

TEST(LinuxClock, RealtimeReadingIsTheSystemClock) {
    expect_reads_clock_of<std::chrono::system_clock>(linux_clock::realtime_now_ns);
}

TEST(LinuxClock, WaitUntilReturnsNoEarlierThanTheDeadline) {
    linux_clock::MonotonicClock clk;
    const std::int64_t t0 = clk.now_ns();
    const std::int64_t t1 = clk.wait_until(t0 + 1'000'000);
    EXPECT_GE(t1, t0 + 1'000'000);
    EXPECT_GE(clk.wait_until(t0), t1);          // a past deadline returns at once
    const std::int64_t t2 = clk.wait_until(0);  // before the clock's origin: at once as well
    EXPECT_LT(t2 - t1, 500'000'000) << "a past deadline slept";
}

TEST(LinuxClock, SleepsLastAtLeastWhatWasAsked) {
    const std::int64_t t0 = linux_clock::monotonic_now_ns();
    linux_clock::sleep_until_ns(t0 + 2'000'000);
    const std::int64_t t1 = linux_clock::monotonic_now_ns();
    EXPECT_GE(t1, t0 + 2'000'000);
    linux_clock::sleep_for_ns(1'000'000);
    EXPECT_GE(linux_clock::monotonic_now_ns(), t1 + 1'000'000);
    const std::int64_t t2 = linux_clock::monotonic_now_ns();
    linux_clock::sleep_for_ns(-5);  // nothing to sleep
    linux_clock::sleep_for_ns(0);
    EXPECT_LT(linux_clock::monotonic_now_ns() - t2, 500'000'000);
}
