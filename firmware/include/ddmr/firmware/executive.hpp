// ddmr/firmware/executive.hpp — the fixed-rate loop around Cycle.
//
// Absolute-time schedule: cycle k is due at t0 + k·period. The clock decides what waiting
// means (lock-step: time jumps to the deadline; real time: clock_nanosleep TIMER_ABSTIME).
// Overrun policy: when a cycle wakes one or more whole periods late, the missed slots are
// skipped (counted) and the schedule re-phases to the next slot: never a burst of catch-up
// cycles. Stops after `max_cycles`, on a fault, at the trajectory's end, or when *stop is set
// (from a signal handler: a lock-free atomic). Allocation-free.
#pragma once

#include <atomic>
#include <cstdint>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/hal/clock.hpp"

namespace ddmr::fw {

struct ExecutiveStats {
    std::uint64_t cycles = 0;
    std::uint64_t overruns = 0;       // wake-ups at least one period late
    std::uint64_t skipped_slots = 0;  // periods skipped by re-phasing
    std::int64_t max_lateness_ns = 0;
    bool stopped_by_request = false;
};

inline ExecutiveStats run_fixed_rate(hal::Clock& clock, Cycle& cycle, std::int64_t period_ns,
                                     std::uint64_t max_cycles, const std::atomic<bool>* stop = nullptr) noexcept {
    ExecutiveStats st;
    std::int64_t deadline = clock.now_ns();
    while (st.cycles < max_cycles) {  // bounded by max_cycles
        if (stop != nullptr && stop->load(std::memory_order_relaxed)) {
            st.stopped_by_request = true;
            break;
        }
        const std::int64_t now = clock.wait_until(deadline);
        std::int64_t late = now - deadline;
        if (late >= period_ns) {
            const std::int64_t missed = late / period_ns;
            ++st.overruns;
            st.skipped_slots += static_cast<std::uint64_t>(missed);
            cycle.skip(static_cast<std::uint64_t>(missed));
            deadline += missed * period_ns;
            late -= missed * period_ns;
        }
        if (late > st.max_lateness_ns) st.max_lateness_ns = late;
        const SupervisorState s = cycle.step(now, late);
        ++st.cycles;
        deadline += period_ns;
        if (s != SupervisorState::run) break;
    }
    return st;
}

}  // namespace ddmr::fw
