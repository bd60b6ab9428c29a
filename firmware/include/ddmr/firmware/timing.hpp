// ddmr/firmware/timing.hpp — per-cycle timing: fixed-bin duration histograms, allocation-free.
//
// What the executive measures every cycle (all durations in ns, on the cycle's clock):
//   wake-up latency  actual start − planned start (the schedule's deadline), the figure
//                    cyclictest reports for the same kind of sleep;
//   compute time     the cycle's own work: from the end of read() to the start of write()
//                    (estimate → reference → control → limit);
//   I/O time         the backend's read() + write() (CAN: the socket calls; sim: the plant).
// Each goes into a histogram of 1 µs bins, like cyclictest's `-h`: bin i counts the samples
// whose value truncated to whole microseconds is i (0 ≤ i < Bins); anything ≥ Bins µs is counted
// in the overflow bin (its exact maximum is still kept). Alongside: count, exact min / max /
// mean, and the mean of the truncated values (what cyclictest's "Avg" is, for ratios).
//
// Cost: add() is O(1) (a division, three compares, three adds); percentile() is O(Bins) and
// is for the summary, after the loop. Storage is inside the object (8 bytes per bin: the
// default 10,000-bin histogram is 80 KB, CycleTiming 240 KB): create it before the first cycle,
// never on a real-time thread's stack. No allocation, no exception, no system call; portable.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

namespace ddmr::fw {

// The percentile rule shared by every histogram of 1 µs bins (ours and cyclictest's, parsed):
// the index of the bin holding the ⌈q·n⌉-th smallest sample (q in [0, 1], n = in-range + overflow;
// q = 0 → the first sample). Returns -1 when that sample is in the overflow bin, -2 when empty.
// O(bins).
inline std::int64_t percentile_bin(const std::uint64_t* bins, std::size_t n_bins, std::uint64_t overflow,
                                   double q) noexcept {
    std::uint64_t n = overflow;
    for (std::size_t i = 0; i < n_bins; ++i) n += bins[i];
    if (n == 0) return -2;
    if (!(q > 0.0)) q = 0.0;  // NaN too
    if (q > 1.0) q = 1.0;
    const double want_d = q * static_cast<double>(n);
    std::uint64_t rank = static_cast<std::uint64_t>(want_d);
    if (static_cast<double>(rank) < want_d) ++rank;  // ceil
    if (rank == 0) rank = 1;
    std::uint64_t cum = 0;
    for (std::size_t i = 0; i < n_bins; ++i) {
        cum += bins[i];
        if (cum >= rank) return static_cast<std::int64_t>(i);
    }
    return -1;
}

template <std::size_t Bins>
class BasicHistogram {
    static_assert(Bins >= 1, "at least one bin");

public:
    static constexpr std::size_t kBins = Bins;
    static constexpr std::int64_t kBinNs = 1000;  // 1 µs

    // One sample [ns]. A negative sample (a clock going backwards: never on CLOCK_MONOTONIC)
    // counts in bin 0; min keeps its value.
    void add(std::int64_t ns) noexcept {
        ++count_;
        sum_ns_ += ns;
        if (ns < min_ns_) min_ns_ = ns;
        if (ns > max_ns_) max_ns_ = ns;
        const std::int64_t us = ns > 0 ? ns / kBinNs : 0;
        sum_trunc_us_ += static_cast<std::uint64_t>(us);
        if (us >= static_cast<std::int64_t>(Bins)) ++overflow_;
        else ++bins_[us];
    }

    void clear() noexcept {  // in place (a temporary would put 8·Bins bytes on the stack)
        for (std::size_t i = 0; i < Bins; ++i) bins_[i] = 0;
        overflow_ = count_ = sum_trunc_us_ = 0;
        sum_ns_ = 0;
        min_ns_ = std::numeric_limits<std::int64_t>::max();
        max_ns_ = std::numeric_limits<std::int64_t>::min();
    }

    // Adds every sample of `o` (same capacity).
    void merge(const BasicHistogram& o) noexcept {
        for (std::size_t i = 0; i < Bins; ++i) bins_[i] += o.bins_[i];
        overflow_ += o.overflow_;
        count_ += o.count_;
        sum_ns_ += o.sum_ns_;
        sum_trunc_us_ += o.sum_trunc_us_;
        if (o.min_ns_ < min_ns_) min_ns_ = o.min_ns_;
        if (o.max_ns_ > max_ns_) max_ns_ = o.max_ns_;
    }

    std::uint64_t count() const noexcept { return count_; }
    std::uint64_t overflow() const noexcept { return overflow_; }  // samples ≥ Bins µs
    std::uint64_t bin(std::size_t i) const noexcept { return i < Bins ? bins_[i] : 0; }
    const std::uint64_t* bins() const noexcept { return bins_; }
    // Exact extremes and mean [ns]; 0 when empty.
    std::int64_t min_ns() const noexcept { return count_ ? min_ns_ : 0; }
    std::int64_t max_ns() const noexcept { return count_ ? max_ns_ : 0; }
    double mean_ns() const noexcept {
        return count_ ? static_cast<double>(sum_ns_) / static_cast<double>(count_) : 0.0;
    }
    // Mean of the samples truncated to whole µs (cyclictest's convention for its "Avg").
    double mean_truncated_us() const noexcept {
        return count_ ? static_cast<double>(sum_trunc_us_) / static_cast<double>(count_) : 0.0;
    }
    // The q-quantile [ns] at 1 µs resolution: the lower edge of the bin of the ⌈q·n⌉-th smallest
    // sample (percentile_bin); the exact max when that sample overflowed; 0 when empty.
    std::int64_t percentile_ns(double q) const noexcept {
        const std::int64_t b = percentile_bin(bins_, Bins, overflow_, q);
        if (b == -2) return 0;
        if (b == -1) return max_ns_;
        const std::int64_t v = b * kBinNs;
        return v > max_ns_ ? max_ns_ : v;  // a negative sample in bin 0
    }

private:
    std::uint64_t bins_[Bins] = {};
    std::uint64_t overflow_ = 0;
    std::uint64_t count_ = 0;
    std::int64_t sum_ns_ = 0;
    std::uint64_t sum_trunc_us_ = 0;
    std::int64_t min_ns_ = std::numeric_limits<std::int64_t>::max();
    std::int64_t max_ns_ = std::numeric_limits<std::int64_t>::min();
};

// 10,000 bins: 0 … 9.999 ms at 1 µs (ten periods at 1 kHz); beyond is overflow.
inline constexpr std::size_t kTimingBins = 10000;
using TimingHistogram = BasicHistogram<kTimingBins>;

// The three per-cycle figures of one run. The executive fills it when given one.
struct CycleTiming {
    TimingHistogram wake_latency;  // actual − planned start [ns]
    TimingHistogram compute;       // the step minus its I/O [ns]
    TimingHistogram io;            // backend read() + write() [ns]
    void clear() noexcept {
        wake_latency.clear();
        compute.clear();
        io.clear();
    }
};

}  // namespace ddmr::fw
