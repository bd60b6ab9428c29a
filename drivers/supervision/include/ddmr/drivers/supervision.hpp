// ddmr/drivers/supervision.hpp — wheel supervision, written once for every protocol driver.
//
// A protocol driver (drivers/<protocol>/) keeps only its codec and its state machine; what is
// the same for every wheel drive on a CAN bus lives here:
//   - frame_stamp_ns: the receive time of a frame (kernel stamp, else the read's now);
//   - Watchdog: the time of the last awaited message (heartbeat, feedback) and its timeout [ns];
//   - WheelSupervisor: one wheel's latched fault causes (a protocol-defined bit mask, latched
//     until reset(); the first cause to latch is kept apart), its newest-sample stamp and
//     sequence number, and the diagnosis: the protocol's FaultMapping table (cause bits →
//     hal::DriveFault, most specific first) applied to every latched cause or to the first one;
//   - must_zero_torque: the cycle's decision to command 0 Nm to both wheels (a latched fault on
//     either wheel or a non-finite command: a differential drive with one wheel driven spins);
//   - DriveCounters: the frames ignored on receive and dropped on send (totals since
//     construction), the bounded counted drain, and the hal::LinkStatus of a can::CanBus;
//   - TxDropStreak: the cycles in a row whose torque frames the bus refused, and the trip after
//     N of them (can.max_consecutive_tx_drops; the protocol latches its cause on both wheels,
//     diagnosed hal::DriveFault::tx_lost);
//   - StopSequence: stop()'s bounded retry-and-confirm (below), outside the cycle.
// The cause bits, what latches them and the table are the protocol's (its diagnosis: an
// ODrive axis error and a CiA 402 EMCY are both hal::DriveFault::drive_error); the rules above
// are not.
//
// Everything here but StopSequence is cycle-safe: noexcept, no allocation, no lock, O(1) or
// bounded by the caller's frame budget. StopSequence is stop()'s: noexcept, no allocation, but it
// waits on the clock, bounded by its deadline.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ddmr/can/bus.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"

namespace ddmr::drivers {

// [ns] When `f` was received: its kernel timestamp, or `now_ns` (the read that took it in) when
// the bus gave none.
constexpr std::int64_t frame_stamp_ns(const can::CanFrame& f, std::int64_t now_ns) noexcept {
    return f.timestamp_ns != 0 ? f.timestamp_ns : now_ns;
}

// An awaited periodic message (heartbeat, feedback): the time it last arrived (its receive stamp,
// frame_stamp_ns). Expired when more than timeout_ns passed since (timeout 0 = not supervised).
// feed() never moves the time back: a frame stamped before the last feed (a backlog queued before
// the baseline a driver sets at its first read) does not age the watchdog.
class Watchdog {
public:
    void feed(std::int64_t t_ns) noexcept { last_ns_ = t_ns > last_ns_ ? t_ns : last_ns_; }
    std::int64_t last_ns() const noexcept { return last_ns_; }
    bool expired(std::int64_t now_ns, std::int64_t timeout_ns) const noexcept {
        return timeout_ns > 0 && now_ns - last_ns_ > timeout_ns;
    }

private:
    std::int64_t last_ns_ = 0;  // [ns] time of the last feed
};

// One row of a protocol's diagnosis: any of `causes` latched → `kind`.
struct FaultMapping {
    std::uint32_t causes;
    hal::DriveFault kind;
};

// The first row of `table` that shares a bit with `causes`; hal::DriveFault::protocol for a
// cause the table does not name; none for 0.
hal::DriveFault diagnose(std::uint32_t causes, std::span<const FaultMapping> table) noexcept;

class WheelSupervisor {
public:
    // Latch cause bits (0 = nothing). The first call with a non-zero mask sets first_cause() to
    // that mask's lowest bit.
    void latch(std::uint32_t causes) noexcept {
        if (causes_ == 0 && causes != 0) first_ = causes & (~causes + 1u);
        causes_ |= causes;
    }
    void latch_if(bool condition, std::uint32_t causes) noexcept {
        if (condition) latch(causes);
    }
    bool faulted() const noexcept { return causes_ != 0; }
    std::uint32_t causes() const noexcept { return causes_; }
    std::uint32_t first_cause() const noexcept { return first_; }

    // A position/velocity sample arrived, received at stamp_ns (frame_stamp_ns).
    void on_sample(std::int64_t stamp_ns) noexcept {
        sample_ns_ = stamp_ns;
        ++sequence_;
    }
    // [ns] now − the newest sample's receive time; negative when it arrived during this read.
    std::int64_t age_ns(std::int64_t now_ns) const noexcept { return now_ns - sample_ns_; }
    std::uint32_t sequence() const noexcept { return sequence_; }

    // Sets fb.fault and fb.fault_kind from the latched causes (every one, or only the first).
    enum class Diagnosis : std::uint8_t { every_cause, first_cause };
    void report(hal::WheelFeedback& fb, std::span<const FaultMapping> table, Diagnosis d) const noexcept {
        fb.fault = faulted();
        fb.fault_kind = diagnose(d == Diagnosis::first_cause ? first_ : causes_, table);
    }

    // Back to no fault, no sample (start()).
    void reset() noexcept { *this = WheelSupervisor{}; }

private:
    std::uint32_t causes_ = 0;
    std::uint32_t first_ = 0;
    std::int64_t sample_ns_ = 0;  // [ns]
    std::uint32_t sequence_ = 0;
};

// True when this cycle must command 0 Nm to both wheels: a fault latched on either wheel or a
// NaN/Inf in either wheel's command.
inline bool must_zero_torque(const WheelSupervisor (&wheel)[hal::kWheels], const hal::TorqueCommand& cmd) noexcept {
    return wheel[0].faulted() || wheel[1].faulted() || !std::isfinite(cmd.torque_nm[0]) ||
           !std::isfinite(cmd.torque_nm[1]);
}

// The driver's frame counters (totals since construction, as hal::LinkStatus reports them).
class DriveCounters {
public:
    // Drains at most max_frames frames (can::drain_frames: receive_batch calls); `handle(frame)`
    // returns true when it used the frame, false counts it as ignored. Returns the frames used.
    template <class Handle>
    std::uint32_t drain(can::CanBus& bus, std::size_t max_frames, Handle&& handle) noexcept {
        std::uint32_t accepted = 0;
        can::drain_frames(bus, max_frames, [&](const can::CanFrame& f) {
            if (handle(f)) ++accepted;
            else ++rx_ignored_;
        });
        return accepted;
    }
    void ignored() noexcept { ++rx_ignored_; }
    // One frame that could not be sent / a batch of `attempted` of which `sent` went out.
    void dropped() noexcept { ++tx_dropped_; }
    void sent(std::size_t attempted, std::size_t sent) noexcept {
        tx_dropped_ += static_cast<std::uint32_t>(attempted - sent);
    }
    // bus.send(f), counted; true when it went out.
    bool send(can::CanBus& bus, const can::CanFrame& f) noexcept {
        if (bus.send(f) == can::SendResult::ok) return true;
        ++tx_dropped_;
        return false;
    }
    std::uint32_t rx_ignored() const noexcept { return rx_ignored_; }
    std::uint32_t tx_dropped() const noexcept { return tx_dropped_; }

    // The link part of a LinkStatus (ok = not bus-off and not down) with these counters.
    hal::LinkStatus link_status(const can::CanBus& bus) const noexcept;
    // The counters into a LinkStatus filled earlier.
    void report(hal::LinkStatus& ls) const noexcept {
        ls.rx_ignored = rx_ignored_;
        ls.tx_dropped = tx_dropped_;
    }

private:
    std::uint32_t rx_ignored_ = 0;
    std::uint32_t tx_dropped_ = 0;
};

// The cycles in a row in which the bus refused at least one of the cycle's torque frames (queue
// full: a busy bus, a small txqueuelen; a transport error). Each refusal is also counted in
// DriveCounters; a refusal now and then only loses one period's command (the drive keeps the
// previous one), but N in a row means the wheels are no longer under the cycle's control: the
// driver then latches its tx cause on both wheels (hal::DriveFault::tx_lost, the supervisor's
// trip tx_dropped) and the cycle writes 0 Nm from then on. Cycle-safe, O(1).
class TxDropStreak {
public:
    // One write()'s torque frames: `all_sent` when every one of them went out. True when this
    // cycle makes `limit` cycles in a row with a refused torque frame (limit 0: never).
    bool cycle(bool all_sent, std::uint32_t limit) noexcept {
        run_ = all_sent ? 0 : run_ + 1;
        return limit > 0 && run_ >= limit;
    }
    std::uint32_t run() const noexcept { return run_; }
    void reset() noexcept { run_ = 0; }

private:
    std::uint32_t run_ = 0;
};

// stop()'s message from each wheel's part (`right`, `left`): both joined by ", " when confirmed,
// else only the unconfirmed wheels' parts, joined by "; ". Uses r.confirmed / r.wheel_confirmed.
void stop_message(hal::StopResult& r, const char* right, const char* left) noexcept;

// stop()'s frames and its confirmation, bounded by one deadline (the backend's stop timeout,
// e.g. can.stop_timeout_s, from the call on). A bus refuses a send when its TX queue is full
// (ENOBUFS / EAGAIN: a busy bus, a small txqueuelen): send() then waits a poll period and tries
// again until the frame is queued or the deadline passes — every refused attempt is counted
// (refused()), a frame never queued too (given_up(), and DriveCounters::dropped). await() then
// polls (the protocol's `confirmed()`: drain the bus, look at the drives' state) every poll
// period until it returns true or the deadline passes; `resend()` is called every resend period
// meanwhile (the stop command again: a frame the drive missed, or a TPDO's SYNC).
// Usage (ODrive):  StopSequence s(bus, clock, counters, timeout, poll);
//                  s.send(zero torque) for each axis; s.send(idle) for each axis;
//                  bool ok = s.await(resend_ns, [&]{ drain; return both idle; }, [&]{ idle again; });
// Work: at most deadline / poll clock waits; each wait is clock.wait_until (a real clock sleeps,
// a co-simulation clock steps the simulated drives).
class StopSequence {
public:
    StopSequence(can::CanBus& bus, hal::Clock& clock, DriveCounters& counters, std::int64_t timeout_ns,
                 std::int64_t poll_ns) noexcept
        : bus_(bus),
          clock_(clock),
          counters_(counters),
          t0_(clock.now_ns()),
          deadline_(t0_ + (timeout_ns > 0 ? timeout_ns : 0)),
          poll_ns_(poll_ns > 0 ? poll_ns : 1) {}

    // Queues `f`, retrying while the bus says queue full, until the deadline. False when it was
    // never queued (deadline passed, or a transport error).
    bool send(const can::CanFrame& f) noexcept {
        for (;;) {
            const can::SendResult r = bus_.send(f);
            if (r == can::SendResult::ok) return true;
            ++refused_;
            const std::int64_t now = clock_.now_ns();
            if (r == can::SendResult::error || now >= deadline_) {
                ++given_up_;
                counters_.dropped();
                return false;
            }
            clock_.wait_until(now + poll_ns_);
        }
    }

    // Polls confirmed() until true (returns true) or the deadline (returns false), calling
    // resend() every resend_ns (0: never). confirmed() is asked once more when the deadline is
    // found passed: a thread preempted between a refusal and the clock read (a loaded host: the
    // drives' confirmations queued meanwhile) reads what arrived before it says NOT CONFIRMED.
    // Bounded: one more call, no wait.
    template <class Confirmed, class Resend>
    bool await(std::int64_t resend_ns, Confirmed&& confirmed, Resend&& resend) noexcept {
        std::int64_t next_resend = resend_ns > 0 ? clock_.now_ns() + resend_ns : deadline_ + 1;
        for (;;) {
            if (confirmed()) {
                finish(clock_.now_ns());
                return true;
            }
            const std::int64_t now = clock_.now_ns();
            if (now >= deadline_) {
                const bool late = confirmed();
                finish(clock_.now_ns());
                return late;
            }
            if (now >= next_resend) {
                resend();
                next_resend = now + resend_ns;
            }
            clock_.wait_until(now + poll_ns_);
        }
    }

    bool expired() const noexcept { return clock_.now_ns() >= deadline_; }
    std::uint32_t refused() const noexcept { return refused_; }
    std::uint32_t given_up() const noexcept { return given_up_; }
    // [ns] from construction to the end of await() (or to now, before it ended).
    std::int64_t elapsed_ns() const noexcept { return (done_ ? done_ns_ : clock_.now_ns()) - t0_; }
    std::int64_t timeout_ns() const noexcept { return deadline_ - t0_; }

    // The counts and time into `r` (confirmed flags and message are the protocol's).
    void report(hal::StopResult& r) const noexcept {
        r.frames_refused = refused_;
        r.frames_given_up = given_up_;
        r.tx_dropped = counters_.tx_dropped();
        r.elapsed_ns = elapsed_ns();
        r.confirmed = r.wheel_confirmed[0] && r.wheel_confirmed[1];
    }

private:
    void finish(std::int64_t now_ns) noexcept {
        done_ = true;
        done_ns_ = now_ns;
    }

    can::CanBus& bus_;
    hal::Clock& clock_;
    DriveCounters& counters_;
    std::int64_t t0_;           // [ns]
    std::int64_t deadline_;     // [ns]
    std::int64_t poll_ns_;      // [ns]
    std::int64_t done_ns_ = 0;  // [ns] when await() ended
    bool done_ = false;
    std::uint32_t refused_ = 0;
    std::uint32_t given_up_ = 0;
};

}  // namespace ddmr::drivers
