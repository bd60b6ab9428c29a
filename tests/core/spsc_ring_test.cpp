// The telemetry ring: FIFO order, drop on full (never block), concurrent producer/consumer,
// and full-size telemetry records that arrive whole (no torn record) across two threads.
#include <chrono>
#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

#include "ddmr/firmware/spsc_ring.hpp"
#include "ddmr/firmware/telemetry.hpp"

using ddmr::fw::SpscRing;

TEST(SpscRing, FullRingRefusesWithoutBlockingAndKeepsOrder) {
    SpscRing<int, 4> r;
    for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.push(i));
    EXPECT_FALSE(r.push(99));
    EXPECT_EQ(r.free_slots(), 0u);
    int v = -1;
    for (int i = 0; i < 4; ++i) {
        ASSERT_TRUE(r.pop(v));
        EXPECT_EQ(v, i);
    }
    EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, ConcurrentProducerConsumerLosesNothingThatWasAccepted) {
    static SpscRing<std::uint64_t, 1024> r;
    constexpr std::uint64_t n = 200000;
    std::uint64_t dropped = 0;
    std::uint64_t received = 0, expected_next = 0;
    bool in_order = true;
    std::thread consumer([&] {
        std::uint64_t v;
        for (;;) {  // until the producer's end marker
            if (!r.pop(v)) continue;
            if (v == UINT64_MAX) break;
            if (v < expected_next) in_order = false;
            expected_next = v + 1;
            ++received;
        }
    });
    for (std::uint64_t i = 0; i < n; ++i)
        if (!r.push(i)) ++dropped;
    while (!r.push(UINT64_MAX)) {}
    consumer.join();
    EXPECT_TRUE(in_order);
    EXPECT_EQ(received + dropped, n);
}

namespace {
// Every field of record k is a function of k and of the field's position: a record assembled
// from two pushes (a slot read while the producer rewrites it) cannot satisfy all of them.
// Integers below 2^53 times small factors: exact in double.
void fill(ddmr::fw::Record& r, std::uint64_t k) {
    r.cycle = k;
    r.state = static_cast<std::uint32_t>(k * 3u + 1u);
    r.fault = static_cast<std::uint32_t>(k ^ 0xA5A5A5A5u);
    r.flags = static_cast<std::uint32_t>(k * 7u);
    double f = 1.0;
#define DDMR_FILL_FIELD(name, unit) r.name = static_cast<double>(k) * 64.0 + f++;
    DDMR_TELEMETRY_FIELDS(DDMR_FILL_FIELD)
#undef DDMR_FILL_FIELD
}
// The number of fields of r that do not belong to record r.cycle.
int torn_fields(const ddmr::fw::Record& r) {
    ddmr::fw::Record want;
    fill(want, r.cycle);
    int bad = (r.state != want.state) + (r.fault != want.fault) + (r.flags != want.flags);
#define DDMR_CHECK_FIELD(name, unit) bad += r.name != want.name;
    DDMR_TELEMETRY_FIELDS(DDMR_CHECK_FIELD)
#undef DDMR_CHECK_FIELD
    return bad;
}
}  // namespace

TEST(SpscRing, FullSizeTelemetryRecordsCrossTwoThreadsWhole) {
    // A small ring of real Records across two threads, in alternating phases of 2000 records:
    //  - fast: the producer keeps the ring full (it retries a refused push), so the consumer
    //    reads slots the producer is waiting to reuse (catches a pop that frees its slot before
    //    its copy is done);
    //  - slow: the producer pauses after each push, so the consumer drains the ring and waits on
    //    the head (catches a push that publishes its index before its copy is done).
    // Either bug shows as torn or lost records. Both sides yield now and then (a loaded machine).
    using Ring = SpscRing<ddmr::fw::Record, 16>;
    static Ring r;
    static_assert(sizeof(ddmr::fw::Record) > 300, "the real, full-size record");
    constexpr std::uint64_t n = 200000;
    std::uint64_t received = 0, torn = 0, out_of_order = 0, refused = 0;
    std::thread consumer([&] {
        ddmr::fw::Record rec;
        std::uint64_t next = 0;
        unsigned idle = 0;
        for (;;) {
            if (!r.pop(rec)) {
                if (++idle % 4096 == 0) std::this_thread::yield();
                continue;
            }
            if (rec.cycle == UINT64_MAX) break;
            if (torn_fields(rec) != 0) ++torn;
            if (rec.cycle != next) ++out_of_order;
            next = rec.cycle + 1;
            ++received;
        }
    });
    ddmr::fw::Record rec;
    for (std::uint64_t k = 0; k < n; ++k) {
        fill(rec, k);
        while (!r.push(rec)) {
            ++refused;
            std::this_thread::yield();
        }
        if ((k / 2000) % 2 == 1) {  // slow phase: let the consumer catch up and wait (~1 µs)
            const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(1);
            while (std::chrono::steady_clock::now() < until) {}
        }
    }
    ddmr::fw::Record end;
    end.cycle = UINT64_MAX;
    while (!r.push(end)) std::this_thread::yield();
    consumer.join();
    EXPECT_EQ(torn, 0u);
    EXPECT_EQ(out_of_order, 0u);  // every record, once, in order
    EXPECT_EQ(received, n);
    EXPECT_GT(refused, 0u);  // the ring did run full: slots were reused under the consumer
}

TEST(SpscRing, TornRecordDetectorSeesAMixedRecord) {
    // The check above can fail: a record with the tail of another one is caught.
    ddmr::fw::Record a, b;
    fill(a, 10);
    fill(b, 11);
    EXPECT_EQ(torn_fields(a), 0);
    a.tau_l = b.tau_l;
    a.io_time = b.io_time;
    EXPECT_EQ(torn_fields(a), 2);
}
