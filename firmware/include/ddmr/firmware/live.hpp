// ddmr/firmware/live.hpp — the live reference: velocity commands, timed paths and operator
// commands from outside the cycle (docs/live.md; the behaviour and its safety: docs/safety.md,
// "Live commands").
//
// The producer (a communication thread: DDS, or `ddmr run --commands FILE.csv`) validates what
// it receives and hands it over through LiveInputs (lock-free, live_mailbox.hpp):
//   - velocity commands through a latest-value mailbox (the newest wins);
//   - paths built in place into a slot of fixed capacity (prepare_path(), on the producer's
//     thread: the spline and its timing are made there, never in the cycle), then published;
//   - operator commands (arm, stop, e-stop, reset) through an SPSC ring;
// and reads back what the cycle did with them from the event ring (accepted / refused and why,
// clamped commands, timeouts) and the counters.
//
// LiveSource (a ReferenceSource, reference_source.hpp) turns them into the reference, inside the
// cycle (noexcept, no allocation, bounded):
//   - A jerk-limited shaper per channel (JerkShaper) takes the commanded v and ω to the reference
//     v_r, ω_r within |v| ≤ V, |v̇| ≤ A, |v̈| ≤ J (ω alike); v̇_r, ω̇_r are the shaper's
//     accelerations, continuous (piecewise linear in time), so the 2TSM gets the derivatives it
//     needs. The reference pose is integrated from v_r, ω_r (trapezoid in v, midpoint heading), so
//     the kinematic law holds heading and position against disturbances.
//   - A command older than the timeout (measured on the cycle's clock from its receive time) is
//     replaced by (0, 0): the reference decelerates to standstill within the limits.
//   - A command beyond the limits is clamped, counted and reported (LiveEvent velocity_clamped on
//     the first of a run of clamped commands); a non-finite one is dropped and counted.
//   - A path (prepared and checked against the limits by the producer: time-scaled to fit or
//     refused) is taken at a cycle boundary and followed from the current reference state: the
//     path's timed reference (a spline through its points, rest to rest) is tracked by the
//     reference itself (Kanayama's law on the reference unicycle, through the same shaper), so v,
//     ω, v̇, ω̇ and the pose stay continuous at the join and within the limits everywhere. Joined
//     while driving forward, the path's clock starts where the law asks for the current speed
//     (join_clock_s, live.cpp), and while the path moves the reference never reverses. A path
//     whose start is farther than path_join_max_m from the current reference pose is refused.
//     After the path's end the reference settles on its last point and holds at rest.
//   - Precedence: the newest input wins. A velocity command received after a path was accepted
//     ends the path (path_aborted, superseded_by_velocity); a path accepted after the last command
//     replaces the commands (a command stream still arriving takes over again with its next
//     command).
//   - request_stop() (the supervisor's decelerating stop): the target becomes (0, 0) for good, the
//     shaper brings v_r, ω_r to rest, and from then `finished` (v_r = ω_r = 0).
// Operator commands are applied at the start of a cycle by LiveOperatorHook (a Cycle StepHook):
// operator_verdict() is the table of which command each supervisor state accepts.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/live_mailbox.hpp"
#include "ddmr/firmware/reference_source.hpp"
#include "ddmr/firmware/spsc_ring.hpp"
#include "ddmr/firmware/time_scaling.hpp"
#include "ddmr/firmware/trajectory.hpp"

namespace ddmr::fw {

// ---- what crosses from the producer ----

struct VelocityCommand {
    double v_m_s = 0.0;           // [m/s]
    double w_rad_s = 0.0;         // [rad/s]
    bool has_stamp = false;       // the message carried a header stamp
    std::int64_t stamp_ns = 0;    // [ns] the header stamp (informative)
    std::int64_t receive_ns = 0;  // [ns] receive time on the cycle's clock (LiveInputs::clock_ns)
};

enum class OperatorAction : std::uint8_t { arm = 0, stop = 1, estop = 2, reset = 3 };
const char* to_string(OperatorAction a) noexcept;

struct OperatorCommand {
    OperatorAction action = OperatorAction::stop;
    std::int64_t receive_ns = 0;  // [ns]
};

struct PathPoint {
    bool has_stamp = false;
    double stamp_s = 0.0;  // [s] the pose's header stamp (any epoch; differences are used)
    double x_m = 0.0;
    double y_m = 0.0;
    double yaw_rad = 0.0;  // informative: the heading is the path's tangent (a forward path)
};

inline constexpr std::size_t kMaxLivePathPoints = kMaxWaypoints;
// A path point farther from the odometry origin is refused (LiveReason::too_far_out): finite
// but huge coordinates (1e154 m) would overflow the spline's lengths into inf / NaN.
inline constexpr double kMaxLiveCoordinate_m = 1e6;

// ---- what comes back ----

enum class LiveEventKind : std::uint8_t {
    velocity_clamped = 0,   // value: the commanded |v| or |ω| beyond its limit (first of a run)
    velocity_dropped = 1,   // non-finite
    velocity_timeout = 2,   // value: age of the last command [s]; the reference decelerates
    path_accepted = 3,      // seq: the path's sequence number; value: its duration [s]
    path_refused = 4,       // reason; value: e.g. the join distance [m]
    path_finished = 5,      // at rest on its last point
    path_aborted = 6,       // reason: superseded_by_velocity / superseded_by_path / stop_requested
    operator_accepted = 7,  // action
    operator_refused = 8,   // action, reason
};
const char* to_string(LiveEventKind k) noexcept;

enum class LiveReason : std::uint8_t {
    none = 0,
    beyond_limits,  // clamped (velocity), or beyond path_max_slowdown after time scaling (path)
    non_finite,
    too_few_points,    // a path needs 2
    too_many_points,   // more than kMaxLivePathPoints
    repeated_point,    // two consecutive points closer than 1 nm
    unordered_stamps,  // stamps not strictly increasing
    mixed_stamps,      // some points stamped, others not
    bad_speed,         // unstamped path and live path speed not > 0
    start_too_far,     // value: distance from the current reference [m]
    superseded_by_velocity,
    superseded_by_path,
    stop_requested,
    no_slot,              // producer: every slot busy this instant (retry)
    already_armed,        // arm in run / stopping / arming
    latched_reset_first,  // arm in fault / e-stop: reset first
    session_over,         // arm / stop in safe: the run is over (restart `ddmr run`)
    not_running,          // stop in fault / e-stop
    already_stopping,
    already_latched,  // e-stop in e-stop / fault (torque already 0)
    not_latched,      // reset in init / arming / run / stopping
    before_arm,       // a path or velocity command received before the robot was armed
    too_far_out,      // a path point beyond kMaxLiveCoordinate_m (value: the point's index)
};
const char* to_string(LiveReason r) noexcept;

struct LiveEvent {
    LiveEventKind kind = LiveEventKind::velocity_clamped;
    LiveReason reason = LiveReason::none;
    OperatorAction action = OperatorAction::arm;
    std::uint32_t seq = 0;    // path sequence number (path events)
    std::uint64_t cycle = 0;  // the cycle it happened in (LiveSource: its step count)
    double t_s = 0.0;         // [s] the cycle's time it happened at
    double value = 0.0;
};

// Counters the producer may read at any time (diagnostics); written by the cycle only.
struct LiveCounters {
    std::atomic<std::uint32_t> velocity_taken{0};
    std::atomic<std::uint32_t> velocity_clamped{0};
    std::atomic<std::uint32_t> velocity_dropped{0};
    std::atomic<std::uint32_t> timeouts{0};
    std::atomic<std::uint32_t> paths_accepted{0};
    std::atomic<std::uint32_t> paths_refused{0};
    std::atomic<std::uint32_t> operator_accepted{0};
    std::atomic<std::uint32_t> operator_refused{0};
    std::atomic<std::uint32_t> events_dropped{0};  // the event ring was full
    std::atomic<std::uint32_t> cycles{0};          // next() calls (the cycle's progress)
};

// ---- limits and configuration (from `limits:` and `live:`; docs/live.md) ----

struct LiveLimits {
    double v_m_s = 1.0;                // |v_r|
    double w_rad_s = 1.0;              // |ω_r|
    double accel_m_s2 = 0.5;           // |v̇_r|
    double alpha_rad_s2 = 1.0;         // |ω̇_r|
    double jerk_m_s3 = 1.0;            // |v̈_r|
    double angular_jerk_rad_s3 = 2.0;  // |ω̈_r|
};

struct LiveConfig {
    LiveLimits limits{};
    double command_timeout_s = 0.5;  // [s] a command older than this: decelerate to rest
    double path_speed_m_s = 0.5;     // [m/s] peak speed of a path without stamps
    double path_join_max_m = 0.5;    // [m] a path starting farther from the reference is refused
    double path_max_slowdown = 2.0;  // a path slower than its stamps by more than this is refused
    double path_accel_share = 0.5;   // of the accel limits a path may use (the rest: the join, the tracking)
    double path_settle_s = 3.0;      // [s] after a path's end: settling on its last point, then hold
    double tracker_kx = 2.0;         // [1/s]   the reference's tracking of a path (Kanayama)
    double tracker_ky = 8.0;         // [1/m²]
    double tracker_ktheta = 4.0;     // [1/m]
    Pose start{};                    // the reference starts at rest here (the robot's initial pose)
};

// ---- the shaper ----

// One channel: the state x (v or ω) and its derivative a, driven towards a target with
// |x| ≤ X, |a| ≤ A, |ȧ| ≤ J. Each step picks the acceleration that would, braking at jerk J
// afterwards, just reach the target (the time-optimal jerk-limited law in discrete form, for the
// trapezoid integration used), and in its last two steps lands on the target dead-beat: on a
// constant target no overshoot beyond J·h² (rounding of the switching instant to the grid; |x| ≤ X
// always) and, once there, no chatter: x = target, a = 0 exactly.
class JerkShaper {
public:
    JerkShaper() = default;
    JerkShaper(double x_max, double a_max, double j_max) noexcept : X_(x_max), A_(a_max), J_(j_max) {}
    // Advance by h [s] towards `target` (clamped to ±X). h ≤ 0: no change.
    void step(double target, double h) noexcept;
    void reset(double x = 0.0, double a = 0.0) noexcept {
        x_ = x;
        a_ = a;
    }
    double x() const noexcept { return x_; }
    double a() const noexcept { return a_; }
    bool at_rest() const noexcept { return x_ == 0.0 && a_ == 0.0; }
    // [s] from (x, 0) to rest at the limits (x/A + A/J, or 2√(x/J) when A is not reached).
    static double stop_time(double x, double a_max, double j_max) noexcept;

private:
    double X_ = 1.0, A_ = 1.0, J_ = 1.0;
    double x_ = 0.0, a_ = 0.0;
};

// ---- a path in a slot ----

// Built by prepare_path() on the producer's thread, followed by the cycle.
struct LivePath {
    std::array<PathPoint, kMaxLivePathPoints> points{};
    std::size_t n = 0;
    std::optional<WaypointTrajectory> trajectory;  // the timed reference (rest to rest)
    double duration_s = 0.0;                       // [s] as run (after time scaling)
    double slowdown = 1.0;                         // ≥ 1: time scaling to fit the limits
    std::int64_t receive_ns = 0;                   // [ns] when it arrived (precedence)
};

struct PathStatus {
    LiveReason reason = LiveReason::none;  // none: ready to publish
    std::uint32_t index = 0;               // the offending point (1-based) where there is one
    double slowdown = 1.0;                 // time scaling applied (≥ 1)
    double duration_s = 0.0;
    bool ok() const noexcept { return reason == LiveReason::none; }
};

// Producer side: validate `points` and build the timed path into `out` (stamps give the
// duration: last − first; none: the spline's peak speed is cfg.path_speed_m_s), checked against
// the limits (v, ω, and path_accel_share of v̇, ω̇, sampled every dt_s) and slowed to fit; refused
// beyond path_max_slowdown. O(n) plus ~16k spline evaluations per build; never in the cycle.
PathStatus prepare_path(LivePath& out, std::span<const PathPoint> points, const LiveConfig& cfg, double dt_s,
                        std::int64_t receive_ns) noexcept;

// ---- the mailboxes, all in one object (made before the first cycle) ----

class LiveInputs {
public:
    static constexpr std::size_t kOperatorCapacity = 16;
    static constexpr std::size_t kEventCapacity = 256;

    LatestValue<VelocityCommand> velocity;
    SlotExchange<LivePath, 3> paths;
    SpscRing<OperatorCommand, kOperatorCapacity> operator_commands;
    SpscRing<LiveEvent, kEventCapacity> events;  // cycle → producer
    LiveCounters counters;

    // Producer side, the calls a communication thread makes (docs/live.md):
    void post_velocity(const VelocityCommand& c) noexcept { velocity.publish(c); }
    bool post_operator(const OperatorCommand& c) noexcept { return operator_commands.push(c); }
    // Build and publish a path in one go (prepare_path into a free slot). reason no_slot: retry.
    PathStatus post_path(std::span<const PathPoint> points, const LiveConfig& cfg, double dt_s,
                         std::int64_t receive_ns) noexcept;
    bool pop_event(LiveEvent& e) noexcept { return events.pop(e); }

    // Cycle side.
    void emit(const LiveEvent& e) noexcept {
        if (!events.push(e)) counters.events_dropped.fetch_add(1, std::memory_order_relaxed);
    }
};

// ---- the source ----

enum class LiveMode : std::uint8_t { hold = 0, velocity = 1, path = 2, stopping = 3 };

class LiveSource final : public ReferenceSource {
public:
    LiveSource(LiveInputs& inputs, const LiveConfig& cfg) noexcept;
    Reference next(double t_s) noexcept override;
    void request_stop() noexcept override { stop_requested_ = true; }

    // The receive times' clock at t = 0 of the cycle ([ns]; the loop's t0 on CLOCK_MONOTONIC in
    // real time, 0 in lock-step). Set before the first cycle.
    void set_time_origin_ns(std::int64_t t0_ns) noexcept { origin_ns_ = t0_ns; }
    // Inputs received before t_ns (on the receive times' clock) are refused (LiveReason::before_arm):
    // the runner sets it to the accepted arm's receive time, so a path or command sent while the
    // robot waited disarmed never runs the moment it is armed. Set before the first cycle.
    void set_accept_after_ns(std::int64_t t_ns) noexcept { accept_after_ns_ = t_ns; }
    LiveMode mode() const noexcept { return mode_; }
    // [s] the followed path's clock at the last cycle (its time law's τ; 0 when no path is followed).
    double path_time_s() const noexcept { return path_ != nullptr ? t_prev_ - path_t0_s_ : 0.0; }
    const Reference& last() const noexcept { return ref_; }
    const LiveConfig& config() const noexcept { return cfg_; }

private:
    void emit(LiveEventKind k, LiveReason r, double value, std::uint32_t seq = 0) noexcept;
    void end_path(LiveReason why) noexcept;
    // [s] where the path's clock starts when it is taken (0 from rest; the reasoning: live.cpp).
    double join_clock_s(const LivePath& p) const noexcept;
    LiveInputs& in_;
    LiveConfig cfg_;
    JerkShaper v_, w_;
    Reference ref_{};
    LiveMode mode_ = LiveMode::hold;
    VelocityCommand cmd_{};
    double cmd_recv_s_ = 0.0;
    bool have_cmd_ = false;
    bool timed_out_ = false;
    bool clamping_ = false;
    LivePath* path_ = nullptr;
    std::uint32_t path_seq_ = 0;
    double path_t0_s_ = 0.0;
    double path_recv_s_ = 0.0;
    bool stop_requested_ = false;
    double t_prev_ = 0.0;
    bool have_t_ = false;
    std::int64_t origin_ns_ = 0;
    std::int64_t accept_after_ns_ = INT64_MIN;
    std::uint64_t k_ = 0;
};

// ---- operator commands ----

// Which state accepts which command (docs/safety.md, "Live commands"): LiveReason::none = accept.
LiveReason operator_verdict(SupervisorState s, OperatorAction a) noexcept;

// Applies the operator commands that have arrived (at most kOperatorCapacity per cycle) at the
// start of each step: stop → the controlled stop, e-stop → latched, zero torque in this very
// step, reset → leaves a latched state. `arm` is the runner's (before the loop: the drives start
// then); in the loop it is refused as already armed. Every command gives an event.
class LiveOperatorHook final : public StepHook {
public:
    explicit LiveOperatorHook(LiveInputs& inputs) noexcept : in_(inputs) {}
    void before_step(Cycle& cycle) noexcept override;

private:
    LiveInputs& in_;
};

}  // namespace ddmr::fw
