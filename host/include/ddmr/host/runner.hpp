// ddmr/host/runner.hpp — wires one run from an AppConfig (the one place objects are made) and runs it.
//
// Every object the cycle touches is created here before the first cycle; the run then goes
// through fw::run_fixed_rate. Used by `ddmr run` and by the tests and studies that need a
// whole run in-process.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/time_scaling.hpp"
#include "ddmr/firmware/timing.hpp"
#include "ddmr/firmware/trajectory.hpp"
#include "ddmr/hal/wheel_drives.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/live.hpp"
#include "ddmr/host/realtime.hpp"

namespace ddmr::host {

// The reference of a run, made and checked before anything else (plan_reference):
//  - the trajectory, checked against `limits:` (v, ω, v̇, ω̇ sampled densely over the run): beyond a
//    limit is a ConfigError naming the time and the value; a waypoint path is slowed to fit
//    instead (its peak speed lowered; `note` says so);
//  - the time scaling (start from rest, decelerating stop, relative to the start pose), its
//    path-time bounds from reference.start / reference.stop and `limits:` (time_scaling.hpp);
//  - the start offset: the robot's start pose (initial_pose: the odometry starts there) against the
//    reference's first pose; beyond reference.max_start_offset_m / _rad the run refuses to arm
//    (ConfigError naming both poses), before any backend is made.
struct ReferencePlan {
    std::unique_ptr<fw::Trajectory> trajectory;
    bool time_scaled = false;  // a TimeScaledSource runs it (else the trajectory as it is)
    fw::TimeScaling scaling{};
    fw::TrajectoryPeaks peaks{};  // of the trajectory (as run)
    std::string note;             // for the summary ("" = nothing to say)
};
ReferencePlan plan_reference(const AppConfig& cfg);

// The start pose a configuration leaves out (AppConfig::initial_pose_given), per trajectory, from
// the reference's start pose P0 = (x0, y0, θ0):
//  - reference.relative_to_start: the origin (the trajectory is given in the robot's start frame);
//  - reference.max_start_offset_m > 0 (the arming check; the default on `can`): P0 itself;
//  - otherwise the paper's off-path start relative to P0 (Section 5): 0.5 m behind, 0.5 m to the
//    left, heading 30° to the right, i.e. P0 ⊕ (−0.5 m, +0.5 m, −π/6). On the paper circle
//    (centre 0, radius 5, phase 0, 1 m/s: P0 = (5, 0, π/2)) that is (4.5, −0.5, π/3), 0.5 m
//    inside and behind, computed from the circle's own parameters so that it is exactly the
//    pose config/paper.yaml used to state.
// Fills cfg.cycle.initial_pose and cfg.plant.initial_pose (the flags stay: a later change of the
// trajectory, `--trajectory`, resolves again). The parser calls it (except for a waypoint file,
// read only when the run is made), `run` and `plan_reference` on their copy, `ddmr sim-node` on
// its configuration. Idempotent. Throws what making the trajectory throws (a bad waypoint file).
void resolve_initial_pose(AppConfig& cfg);

struct RunResult {
    fw::RunMetrics metrics{};
    fw::ExecutiveStats exec{};
    fw::SupervisorState state = fw::SupervisorState::run;  // at the end of the loop (before the drives are disabled)
    fw::Supervisor supervisor{0.0};  // final supervisor (transition log; state safe); dt 0 until set
    fw::FaultReason fault = fw::FaultReason::none;
    int fault_wheel = -1;
    std::uint32_t fault_code = 0;
    std::uint64_t telemetry_written = 0;
    bool telemetry_io_error = false;
    bool allocations_counted = false;
    std::uint64_t cycle_allocations = 0;  // heap allocations on the cycle thread during the loop
    double gamma2 = 0.0;
    double beta = 0.0;
    std::string backend_message;
    std::string telemetry_path;
    std::int64_t t0_clock_ns = 0;  // clock reading at the first cycle (real time: CLOCK_MONOTONIC)
    // The drives' stop after the loop: confirmed or not (then `ddmr run` exits 1), per wheel,
    // refused frames, how long (format_stop_line).
    hal::StopResult stop{};
    bool stop_ran = false;
    // Real-time runs only: the per-cycle timing histograms (wake-up latency, compute, I/O) and
    // what became of each real-time setting of the cycle thread.
    std::shared_ptr<const fw::CycleTiming> timing;
    RealtimeReport realtime;
    std::string reference_note;  // ReferencePlan::note
    // live.enabled (docs/live.md): the counters, and what the producer and the cycle reported
    // (accepted / refused commands and paths, timeouts), in order.
    bool live = false;
    bool live_armed = false;  // the run was armed (not: it ended in the disarmed wait)
    std::string live_counters;
    std::vector<std::string> live_log;
};

struct RunHooks {
    // Counts the calling thread's allocations (set when the counter is built in).
    std::uint64_t (*allocations_this_thread)() = nullptr;
    // Mirrors the calling thread's allocations into an atomic another thread reads (null: end).
    // With it and a producer's RecordTap, the cycle thread's allocations during the loop are
    // counted live into RecordTap::cycle_allocations (the DDS diagnostics).
    void (*mirror_allocations)(std::atomic<std::uint64_t>*) = nullptr;
    const std::atomic<bool>* stop = nullptr;      // set: controlled stop (ramp), then the drives' stop()
    const std::atomic<bool>* stop_now = nullptr;  // set: no further cycle, the drives' stop() at once
    // Makes the CAN backend (set by the executable when CAN drivers are built in).
    std::function<std::unique_ptr<hal::WheelDrives>(const AppConfig&)> make_can_backend;
    // The system calls behind the real-time settings (null: the real ones; tests inject refusals).
    RtSystem* rt_system = nullptr;
    // Called once at start-up with a warning to show (a refused real-time setting).
    std::function<void(const std::string&)> warn;
    // The live inputs' producer (the DDS communication thread; live.hpp), with live.enabled. One
    // producer per run: with `--commands` too it is a ConfigError. Must outlive run().
    LiveProducer* live_producer = nullptr;
};

// Throws std::runtime_error / ConfigError for start-up failures (bad waypoint file, backend
// that will not start, output folder not writable). ConfigError, before anything is made, for
// a real backend (`backend: can`) on the lock-step clock: it needs `loop.realtime`.
RunResult run(const AppConfig& cfg, const RunHooks& hooks = {});

// "min 2.1 us, mean 4.0 us, p50 4 us, p99 9 us, p99.9 15 us, max 31.2 us" (+ ", N >= 10 ms" on overflow).
std::string format_timing_stats(const fw::TimingHistogram& h);

// "drives stop: CONFIRMED (right idle, left idle) in 12 ms" or "drives stop: NOT CONFIRMED:
// left wheel (node 1) still in state 8 (closed_loop_control) after 500 ms; 3 frames refused by
// the bus", plus the refused / given-up counts when there were any.
std::string format_stop_line(const hal::StopResult& s);

// The multi-line human summary printed by `ddmr run` (the drives' stop line included).
std::string format_summary(const AppConfig& cfg, const RunResult& r);

}  // namespace ddmr::host
