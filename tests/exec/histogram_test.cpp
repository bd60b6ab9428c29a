// Fixed-bin timing histograms (firmware/timing.hpp): 1 µs bins, overflow, exact min / mean /
// max, the truncated mean (cyclictest's "Avg"), percentiles by the shared rule, merge.
#include <gtest/gtest.h>

#include <memory>

#include "ddmr/firmware/timing.hpp"

using ddmr::fw::BasicHistogram;
using ddmr::fw::percentile_bin;

TEST(Histogram, EmptyHasZeroStatistics) {
    BasicHistogram<10> h;
    EXPECT_EQ(h.count(), 0u);
    EXPECT_EQ(h.min_ns(), 0);
    EXPECT_EQ(h.max_ns(), 0);
    EXPECT_EQ(h.mean_ns(), 0.0);
    EXPECT_EQ(h.percentile_ns(0.5), 0);
    EXPECT_EQ(percentile_bin(h.bins(), 10, 0, 0.5), -2);
}

TEST(Histogram, SamplesLandInTheirTruncatedMicrosecondBin) {
    BasicHistogram<10> h;
    h.add(0);     // bin 0
    h.add(999);   // bin 0
    h.add(1000);  // bin 1
    h.add(1999);  // bin 1
    h.add(9999);  // bin 9, the last one
    EXPECT_EQ(h.bin(0), 2u);
    EXPECT_EQ(h.bin(1), 2u);
    EXPECT_EQ(h.bin(9), 1u);
    EXPECT_EQ(h.overflow(), 0u);
    EXPECT_EQ(h.count(), 5u);
    EXPECT_EQ(h.bin(10), 0u);  // out of range reads as empty
}

TEST(Histogram, AtOrAboveCapacityGoesToOverflowAndMaxStaysExact) {
    BasicHistogram<10> h;
    h.add(10'000);     // exactly 10 µs: first value past the last bin
    h.add(2'500'000);  // 2.5 ms
    h.add(3'000);
    EXPECT_EQ(h.overflow(), 2u);
    EXPECT_EQ(h.bin(3), 1u);
    EXPECT_EQ(h.count(), 3u);
    EXPECT_EQ(h.max_ns(), 2'500'000);
    EXPECT_EQ(h.min_ns(), 3'000);
}

TEST(Histogram, MinMeanMaxAreExactAndTruncatedMeanFollowsCyclictest) {
    BasicHistogram<100> h;
    for (std::int64_t v : {1'500, 2'500, 4'000, 12'345}) h.add(v);
    EXPECT_EQ(h.min_ns(), 1'500);
    EXPECT_EQ(h.max_ns(), 12'345);
    EXPECT_DOUBLE_EQ(h.mean_ns(), (1'500 + 2'500 + 4'000 + 12'345) / 4.0);
    EXPECT_DOUBLE_EQ(h.mean_truncated_us(), (1 + 2 + 4 + 12) / 4.0);
}

TEST(Histogram, NegativeSampleCountsInBinZeroAndKeepsItsValueAsMin) {
    BasicHistogram<10> h;
    h.add(-500);
    h.add(2'000);
    EXPECT_EQ(h.bin(0), 1u);
    EXPECT_EQ(h.min_ns(), -500);
    EXPECT_EQ(h.percentile_ns(0.0), 0);  // bin 0's lower edge
}

TEST(Histogram, PercentilesAreTheBinOfTheCeilRankedSample) {
    BasicHistogram<1000> h;
    for (int us = 1; us <= 100; ++us) h.add(us * 1000 + 400);  // 1.4 µs … 100.4 µs, one each
    EXPECT_EQ(h.percentile_ns(0.5), 50'000);                   // 50th of 100
    EXPECT_EQ(h.percentile_ns(0.99), 99'000);                  // 99th
    EXPECT_EQ(h.percentile_ns(0.999), 100'000);                // ⌈99.9⌉ = 100th
    EXPECT_EQ(h.percentile_ns(1.0), 100'000);
    EXPECT_EQ(h.percentile_ns(0.0), 1'000);    // q = 0: the first sample
    EXPECT_EQ(h.percentile_ns(0.011), 2'000);  // ⌈1.1⌉ = 2nd
}

TEST(Histogram, PercentileInTheOverflowIsTheExactMax) {
    BasicHistogram<10> h;
    for (int i = 0; i < 98; ++i) h.add(5'000);
    h.add(50'000);
    h.add(70'000);
    EXPECT_EQ(h.percentile_ns(0.5), 5'000);
    EXPECT_EQ(h.percentile_ns(0.99), 70'000);  // 99th sample overflowed → max
    EXPECT_EQ(percentile_bin(h.bins(), 10, h.overflow(), 0.99), -1);
}

TEST(Histogram, SharedRuleOnAForeignHistogram) {
    // A cyclictest-style table: 3 samples at 7 µs, 1 at 9 µs, 1 overflow.
    const std::uint64_t bins[10] = {0, 0, 0, 0, 0, 0, 0, 3, 0, 1};
    EXPECT_EQ(percentile_bin(bins, 10, 1, 0.5), 7);
    EXPECT_EQ(percentile_bin(bins, 10, 1, 0.8), 9);
    EXPECT_EQ(percentile_bin(bins, 10, 1, 0.81), -1);
    EXPECT_EQ(percentile_bin(bins, 10, 1, -3.0), 7);  // clamped to q = 0
}

TEST(Histogram, MergeAddsEverythingAndClearEmpties) {
    BasicHistogram<10> a, b;
    a.add(1'000);
    a.add(20'000);
    b.add(500);
    b.add(3'000);
    a.merge(b);
    EXPECT_EQ(a.count(), 4u);
    EXPECT_EQ(a.bin(0), 1u);
    EXPECT_EQ(a.bin(1), 1u);
    EXPECT_EQ(a.bin(3), 1u);
    EXPECT_EQ(a.overflow(), 1u);
    EXPECT_EQ(a.min_ns(), 500);
    EXPECT_EQ(a.max_ns(), 20'000);
    a.clear();
    EXPECT_EQ(a.count(), 0u);
    EXPECT_EQ(a.overflow(), 0u);
    EXPECT_EQ(a.bin(1), 0u);
    a.add(4'200);
    EXPECT_EQ(a.min_ns(), 4'200);
    EXPECT_EQ(a.max_ns(), 4'200);
}

TEST(Histogram, TheRunHistogramCoversTenMilliseconds) {
    auto t = std::make_unique<ddmr::fw::CycleTiming>();
    t->wake_latency.add(9'999'999);
    t->wake_latency.add(10'000'000);
    EXPECT_EQ(t->wake_latency.bin(9999), 1u);
    EXPECT_EQ(t->wake_latency.overflow(), 1u);
    t->clear();
    EXPECT_EQ(t->wake_latency.count(), 0u);
}
