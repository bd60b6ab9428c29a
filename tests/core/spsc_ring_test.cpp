// The telemetry ring: FIFO order, drop on full (never block), concurrent producer/consumer.
#include <thread>

#include <gtest/gtest.h>

#include "ddmr/firmware/spsc_ring.hpp"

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
    while (!r.push(UINT64_MAX)) {
    }
    consumer.join();
    EXPECT_TRUE(in_order);
    EXPECT_EQ(received + dropped, n);
}
