// ddmr/firmware/executive.hpp — the fixed-rate loop around Cycle.
//
// Absolute-time schedule: cycle k is due at t0 + k·period, the period being the cycle's own
// (Cycle::period_ns(), from CycleConfig::dt_s: one source of dt). The clock decides what waiting
// means (lock-step: time jumps to the deadline; real time: clock_nanosleep TIMER_ABSTIME).
// Overrun policy: when a cycle wakes one or more whole periods late, the missed slots are
// skipped (counted) and the schedule re-phases to the next slot: never a burst of catch-up
// cycles; the cycle's reference time moves on by the skipped slots (Cycle::skip), so the
// trajectory keeps its phase with the wall clock. Overrun budget: with `overrun_budget` = N ≥ 0,
// the (N+1)-th overrun of the run trips the supervisor (FaultReason::overrun_budget, code =
// overruns): that very cycle writes zero torque and the loop ends. Stops after `max_cycles`,
// on a fault, after the controlled stop that follows the trajectory's end (and, with a decelerating
// stop, the one that follows max_cycles: FaultReason::duration_end), after the
// controlled stop that follows *stop being set (from a signal handler: a lock-free atomic), or
// at once, before the next cycle, when *stop_now is set (a second signal: the caller's
// WheelDrives::stop() then sends zero torque and disables the drives without the ramp).
//
// Timing (optional, `timing` non-null): per cycle the raw wake-up latency (now − deadline,
// before any re-phasing: the figure cyclictest measures), and the cycle's compute and I/O
// times from its record (filled when the Cycle has a clock) go into CycleTiming's fixed-bin
// histograms (timing.hpp). Per cycle: one wait_until(), the step, three histogram adds.
// Allocation-free, no lock, no exception; the only system call is the clock's.
#pragma once

#include <atomic>
#include <cstdint>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/timing.hpp"
#include "ddmr/hal/clock.hpp"

namespace ddmr::fw {

struct ExecutiveStats {
    std::uint64_t cycles = 0;
    std::uint64_t overruns = 0;        // wake-ups at least one period late
    std::uint64_t skipped_slots = 0;   // periods skipped by re-phasing
    std::int64_t max_lateness_ns = 0;  // after re-phasing (what the cycle records as lateness)
    bool stopped_by_request = false;
    bool stopped_now = false;  // *stop_now ended the loop (the ramp was cut short)
    bool overrun_budget_tripped = false;
    bool stopped_at_duration_end = false;  // max_cycles reached: a decelerating controlled stop followed
};

struct ExecutiveConfig {
    std::uint64_t max_cycles = 0;
    const std::atomic<bool>* stop = nullptr;
    const std::atomic<bool>* stop_now = nullptr;  // set: no further cycle (the caller stops the drives)
    std::int64_t overrun_budget = -1;             // overruns tolerated per run; the next one faults. < 0: none
    CycleTiming* timing = nullptr;                // filled per cycle when non-null
    std::int64_t start_ns = 0;  // [ns] the first cycle's deadline on the clock (slot 0, t = 0); 0 = now.
                                // A caller that logs the loop's t0 passes it, so t0 + k·period
                                // is the schedule exactly (cycle.begin() takes time before it)
};

namespace detail {
inline std::int64_t seconds_to_ns(double s) noexcept {
    const double ns = s * 1e9;
    return static_cast<std::int64_t>(ns < 0.0 ? ns - 0.5 : ns + 0.5);
}
}  // namespace detail

inline ExecutiveStats run_fixed_rate(hal::Clock& clock, Cycle& cycle, const ExecutiveConfig& cfg) noexcept {
    const std::int64_t period_ns = cycle.period_ns();
    const std::uint64_t max_cycles = cfg.max_cycles;
    const std::atomic<bool>* stop = cfg.stop;
    CycleTiming* const timing = cfg.timing;
    ExecutiveStats st;
    std::int64_t deadline = cfg.start_ns != 0 ? cfg.start_ns : clock.now_ns();
    // Bounded: max_cycles, plus at most the controlled stop after a stop request (the torque ramp,
    // or a decelerating stop: bounded by the supervisor's stop_timeout_s plus stop_hold_s).
    const bool decelerating_stop = cycle.supervisor().config().stop_decelerates;
    for (;;) {
        if (st.cycles >= max_cycles) {
            // The run's duration is over: with a decelerating stop the robot is brought to rest
            // along its path like any controlled stop, not left to the drives' disable.
            if (decelerating_stop && cycle.state() == SupervisorState::run) {
                cycle.request_stop(FaultReason::duration_end);
                st.stopped_at_duration_end = true;
            }
            if (cycle.state() != SupervisorState::stopping) break;
        }
        if (cfg.stop_now != nullptr && cfg.stop_now->load(std::memory_order_relaxed)) {
            st.stopped_by_request = st.stopped_now = true;
            if (cycle.state() == SupervisorState::run) cycle.request_stop();
            break;
        }
        if (!st.stopped_by_request && stop != nullptr && stop->load(std::memory_order_relaxed)) {
            st.stopped_by_request = true;
            cycle.request_stop();  // controlled stop: torque ramps to 0, then safe
        }
        const std::int64_t now = clock.wait_until(deadline);
        std::int64_t late = now - deadline;
        const std::int64_t raw_late = late;
        if (late >= period_ns) {
            const std::int64_t missed = late / period_ns;
            ++st.overruns;
            cycle.set_overruns(static_cast<std::uint32_t>(st.overruns));  // into the records (diagnostics)
            if (cfg.overrun_budget >= 0 && !st.overrun_budget_tripped &&
                st.overruns > static_cast<std::uint64_t>(cfg.overrun_budget)) {
                st.overrun_budget_tripped = true;
                cycle.trip_overrun_budget(static_cast<std::uint32_t>(st.overruns));
            }
            st.skipped_slots += static_cast<std::uint64_t>(missed);
            cycle.skip(static_cast<std::uint64_t>(missed));
            deadline += missed * period_ns;
            late -= missed * period_ns;
        }
        if (late > st.max_lateness_ns) st.max_lateness_ns = late;
        const SupervisorState s = cycle.step(now, late);
        if (timing != nullptr) {
            const Record& r = cycle.last();
            timing->wake_latency.add(raw_late);
            timing->compute.add(detail::seconds_to_ns(r.compute_time));
            timing->io.add(detail::seconds_to_ns(r.io_time));
        }
        ++st.cycles;
        deadline += period_ns;
        if (s != SupervisorState::run && s != SupervisorState::stopping) break;
    }
    return st;
}

inline ExecutiveStats run_fixed_rate(hal::Clock& clock, Cycle& cycle, std::uint64_t max_cycles,
                                     const std::atomic<bool>* stop = nullptr) noexcept {
    ExecutiveConfig cfg;
    cfg.max_cycles = max_cycles;
    cfg.stop = stop;
    return run_fixed_rate(clock, cycle, cfg);
}

}  // namespace ddmr::fw
