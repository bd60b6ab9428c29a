// ddmr/host/live.hpp — the live interface on the application side (docs/live.md): the clock the
// producers stamp receive times on, the producer seam (a communication thread: DDS, or the
// scripted producer of `ddmr run --commands FILE.csv`), the scripted producer itself and the
// texts of the cycle's events. The firmware side is ddmr/firmware/live.hpp.
//
// One producer per run (the mailboxes are single-producer): the runner starts it before the
// disarmed wait and stops (joins) it after the loop. Start-up / producer side only: allocates.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "ddmr/firmware/live.hpp"
#include "ddmr/hal/clock.hpp"

namespace ddmr::host {

struct AppConfig;
struct RecordTap;  // io.hpp

// Receive times for the live inputs, on the cycle's clock: CLOCK_MONOTONIC in a real-time run
// (the cycle's t = 0 is `origin_ns`, set when the loop starts), k·period in lock-step (the
// cycle's own count: the virtual time the cycle has reached; origin 0).
class LiveClock {
public:
    LiveClock(bool realtime, std::int64_t period_ns, const fw::LiveInputs& inputs) noexcept
        : realtime_(realtime), period_ns_(period_ns), in_(inputs) {}
    std::int64_t now_ns() const noexcept;
    // The cycle's time [s] (negative before the first cycle in real time).
    double cycle_time_s() const noexcept;
    std::int64_t cycle_time_ns() const noexcept;  // the same in [ns] (−1 before the first cycle in real time)
    bool loop_started() const noexcept { return origin_ns_.load(std::memory_order_acquire) != kNotStarted; }
    void set_origin_ns(std::int64_t t0) noexcept { origin_ns_.store(t0, std::memory_order_release); }
    bool realtime() const noexcept { return realtime_; }

private:
    static constexpr std::int64_t kNotStarted = std::numeric_limits<std::int64_t>::min();
    bool realtime_;
    std::int64_t period_ns_;
    const fw::LiveInputs& in_;
    std::atomic<std::int64_t> origin_ns_{kNotStarted};
};

// The producer seam: the runner calls start() once before the disarmed wait (inputs made, the
// clock running) and stop() once after the loop; the producer fills the mailboxes from its own
// thread (LiveInputs' producer-side calls, ddmr/firmware/live.hpp) and is the one consumer of
// the event ring. exhausted(): it will send nothing more (a finished script): a disarmed wait
// ends then. log(): what it reports for the summary (after stop()).
class LiveProducer {
public:
    virtual ~LiveProducer() = default;
    virtual void start(fw::LiveInputs& inputs, const fw::LiveConfig& cfg, double dt_s, const LiveClock& clock) = 0;
    virtual void stop() = 0;
    virtual bool exhausted() const { return false; }
    // Lock-step pacing: the cycle's clock must not pass this time [ns on the cycle's clock] before
    // the producer has played what is due by then (LockStepPacing below). Default: never holds.
    virtual std::int64_t hold_until_ns() const { return std::numeric_limits<std::int64_t>::max(); }
    virtual std::vector<std::string> log() const { return {}; }
    // The records the producer wants handed on (the DDS state out): the runner attaches it to
    // the telemetry writer thread (io.hpp), which fills it from the records it pops; never the
    // cycle. Asked once, before start(). Default: none.
    virtual RecordTap* record_tap() { return nullptr; }
};

// One row of a commands file: `time_s, kind, values...` (docs/live.md).
struct ScriptRow {
    enum class Kind { velocity, path, op };
    double t_s = 0.0;
    Kind kind = Kind::velocity;
    double v_m_s = 0.0, w_rad_s = 0.0;
    std::vector<fw::PathPoint> path;
    fw::OperatorAction action = fw::OperatorAction::arm;
    int row = 0;  // in the file (1-based)
};
// Parses a commands file (InputError naming the file and row on a bad row; a path row's
// waypoint file is relative to the commands file's folder).
std::vector<ScriptRow> load_live_script(const std::string& file);
std::vector<ScriptRow> parse_live_script(const std::string& text, const std::string& name, const std::string& dir);

// Plays a script on its own thread at the rows' times on the cycle's clock (rows at t ≤ 0 at
// once, before the first cycle: where `arm` goes), then keeps reading the events until stop().
class ScriptedProducer final : public LiveProducer {
public:
    explicit ScriptedProducer(std::vector<ScriptRow> rows) : rows_(std::move(rows)) {}
    ~ScriptedProducer() override { stop(); }
    void start(fw::LiveInputs& inputs, const fw::LiveConfig& cfg, double dt_s, const LiveClock& clock) override;
    void stop() override;
    bool exhausted() const override { return exhausted_.load(); }
    std::int64_t hold_until_ns() const override { return next_due_ns_.load(std::memory_order_acquire); }
    std::vector<std::string> log() const override { return log_; }

private:
    void run(fw::LiveInputs& in, const fw::LiveConfig& cfg, double dt_s, const LiveClock& clock);
    std::vector<ScriptRow> rows_;
    std::thread thread_;
    std::atomic<bool> done_{false};
    std::atomic<bool> exhausted_{false};
    std::atomic<std::int64_t> next_due_ns_{std::numeric_limits<std::int64_t>::min()};  // the next row's time
    std::vector<std::string> log_;  // the producer's thread's until joined
};

// The lock-step clock of a live run with a producer that paces (hold_until_ns()): the cycle at
// deadline d waits (sleeping 50 µs at a time, lock-step only) until the producer has played every
// row due by d, so a scripted run takes its inputs at exactly the rows' times, and is
// reproducible like any lock-step run. Real time never waits for the producer.
class LockStepPacing final : public hal::Clock {
public:
    LockStepPacing(hal::Clock& inner, const LiveProducer& producer) noexcept : inner_(inner), p_(producer) {}
    std::int64_t now_ns() noexcept override { return inner_.now_ns(); }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override;

private:
    hal::Clock& inner_;
    const LiveProducer& p_;
};

// "t 3.000 s: path_accepted path 2 (12.500 s)", "t 9.000 s: operator_refused reset (not_latched)", ...
std::string format_live_event(const fw::LiveEvent& e);

// The firmware's LiveConfig from the application's (limits:, live:) and the robot's start pose.
fw::LiveConfig make_live_config(const AppConfig& cfg);

}  // namespace ddmr::host
