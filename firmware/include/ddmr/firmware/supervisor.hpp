// ddmr/firmware/supervisor.hpp — the safety supervisor: nothing moves that should not.
//
// States (values are the telemetry `state` column):
//
//   init(6) ──arming()──▶ arming(5) ──armed()──▶ run(0) ──request_stop()/trajectory end──▶ stopping(4)
//                                                  │                                          │ ramp done /
//                                                  ├──trip()──▶ fault(1) ──┐                  ▼ standstill held
//                                                  └──estop()─▶ estop(3) ──┴──disabled()──▶ safe(2)
//
//  - run: the controller's torque goes out (after limits).
//  - stopping: a controlled stop, one of two kinds (SupervisorConfig::stop_decelerates):
//     · decelerate: the reference decelerates along its path to rest (its source, time_scaling.hpp)
//       while the controller keeps full control; once the reference reports rest the standstill is
//       held under control for `stop_hold_s`, then safe (that cycle writes 0). A reference not at
//       rest within `stop_timeout_s` trips (stop_timeout).
//     · torque ramp: the torque is ramped linearly to 0 over `stop_ramp_s`, then safe.
//  - fault / e-stop: latched; zero torque from the cycle that tripped. Only reset() leaves them
//    (back to init: the drives must be armed again). Any trip while stopping latches too.
//  - safe: torque 0 and the drives disabled (the executive's owner calls drives.stop()).
// Every transition is logged with its reason, the wheel (−1: none) and the value that tripped it,
// in a fixed-size log (the first kLogSize transitions kept, later ones counted).
// All calls are allocation-free, O(1), noexcept: part of every cycle.
#pragma once

#include <array>
#include <cstdint>

#include "ddmr/hal/wheel_drives.hpp"

namespace ddmr::fw {

enum class SupervisorState : std::uint32_t {
    run = 0,
    fault = 1,
    safe = 2,
    estop = 3,
    stopping = 4,
    arming = 5,
    init = 6
};

enum class FaultReason : std::uint32_t {
    none = 0,
    feedback_invalid = 1,    // a wheel never reported
    feedback_stale = 2,      // value: age [s]
    drive_fault = 3,         // drive-reported error / EMCY; code = drive's error code
    link_down = 4,           // bus-off or link unusable
    non_finite = 5,          // NaN/Inf in the cycle's state
    overrun_budget = 6,      // value: overruns
    heartbeat_lost = 7,      // the drive's heartbeat stopped (driver-reported)
    drive_state = 8,         // the drive left torque control on its own
    link_error_passive = 9,  // CAN error-passive
    torque_saturated = 10,   // demand beyond the limit for longer than saturation_time_s; value: demand [Nm]
    runaway_speed = 11,      // |wheel speed| above the bound; value: speed [rad/s]
    runaway_tracking = 12,   // distance to the reference above the bound; value: distance [m]
    trajectory_end = 13,     // normal stop
    stop_request = 14,       // SIGINT/SIGTERM or an operator stop: controlled stop
    estop_request = 15,      // an e-stop from the drives or an operator
    armed = 16,              // arming succeeded (transition to run)
    arming_started = 17,
    disabled = 18,  // drives disabled (to safe)
    reset = 19,
    tx_dropped = 20,    // the driver's torque frames refused by the bus N cycles in a row (driver-reported)
    stop_timeout = 21,  // a decelerating stop did not reach rest within stop_timeout_s; value: [s]
    duration_end = 22,  // the run's duration is over: controlled stop (decelerating stops only)
};
const char* to_string(FaultReason r) noexcept;
const char* to_string(SupervisorState s) noexcept;

// The cycle period is not in here: the Supervisor takes it from its Cycle (CycleConfig::dt_s,
// the one source of dt).
struct SupervisorConfig {
    int feedback_timeout_cycles = 10;  // feedback older than N cycles trips (N·dt)
    bool trip_on_error_passive = true;
    double saturation_time_s = 2.0;       // torque demand beyond the limit for longer than this trips; 0 = off
    double max_wheel_speed_rad_s = 40.0;  // runaway: |wheel speed| above this trips; 0 = off
    double max_tracking_error_m = 1.0;    // runaway: distance to the reference (after the transient); 0 = off
    double tracking_check_after_s = 5.0;  // the tracking bound applies from this time on
    double stop_ramp_s = 0.5;             // controlled stop (torque ramp): torque ramp to 0
    bool stop_decelerates = false;        // controlled stop: the reference decelerates to rest (above)
    double stop_hold_s = 0.5;             // decelerate: standstill held under control, then safe
    double stop_timeout_s = 30.0;         // decelerate: rest not reached within this trips
};

struct Transition {
    std::uint64_t cycle = 0;
    SupervisorState from = SupervisorState::init;
    SupervisorState to = SupervisorState::init;
    FaultReason reason = FaultReason::none;
    int wheel = -1;
    double value = 0.0;
    std::uint32_t code = 0;
};

class Supervisor {
public:
    static constexpr std::size_t kLogSize = 16;

    // `dt_s` [s]: the period at which the per-cycle checks are called (the Cycle passes its own).
    explicit Supervisor(double dt_s, const SupervisorConfig& cfg = {}) noexcept : cfg_(cfg), dt_(dt_s) {}

    void arming(std::uint64_t k) noexcept;
    void armed(std::uint64_t k) noexcept;
    void request_stop(std::uint64_t k, FaultReason why = FaultReason::stop_request) noexcept;
    void estop(std::uint64_t k, int wheel = -1, std::uint32_t code = 0) noexcept;
    void disabled(std::uint64_t k) noexcept;
    // Leaves fault / e-stop / safe for init (re-arm). Returns false in any other state.
    bool reset(std::uint64_t k) noexcept;
    // Latch a fault (no effect once latched: the first reason stays).
    void trip(std::uint64_t k, FaultReason r, int wheel, double value, std::uint32_t code = 0) noexcept;

    // The per-cycle checks. Each trips and returns false on a violation.
    bool check_link(std::uint64_t k, const hal::LinkStatus& link) noexcept;
    bool check_feedback(std::uint64_t k, const hal::DriveFeedback& fb) noexcept;
    // `over_limit[w]`: the demand exceeds the torque limit this cycle.
    bool check_saturation(std::uint64_t k, const bool over_limit[2], const double demand[2]) noexcept;
    bool check_runaway(std::uint64_t k, double t_s, const double wheel_speed[2], double distance_m) noexcept;

    // Output scale for this cycle: 1 in run; in stopping the torque ramp (moves it on; reaching 0
    // goes to safe), or with stop_decelerates 1 until the reference has been at rest
    // (`reference_at_rest`) for stop_hold_s, then 0 and safe; 0 otherwise.
    double output_scale(std::uint64_t k, bool reference_at_rest = false) noexcept;

    SupervisorState state() const noexcept { return state_; }
    bool torque_allowed() const noexcept {
        return state_ == SupervisorState::run || state_ == SupervisorState::stopping;
    }
    bool latched() const noexcept { return state_ == SupervisorState::fault || state_ == SupervisorState::estop; }
    // The reason of the latest trip/stop (what the summary reports), its wheel, value and code.
    FaultReason reason() const noexcept { return reason_; }
    int wheel() const noexcept { return wheel_; }
    double value() const noexcept { return value_; }
    std::uint32_t code() const noexcept { return code_; }
    const std::array<Transition, kLogSize>& log() const noexcept { return log_; }
    std::size_t log_size() const noexcept { return n_ < kLogSize ? n_ : kLogSize; }
    std::size_t transitions() const noexcept { return n_; }
    const SupervisorConfig& config() const noexcept { return cfg_; }
    double dt_s() const noexcept { return dt_; }

private:
    void go(std::uint64_t k, SupervisorState to, FaultReason r, int wheel, double value, std::uint32_t code) noexcept;
    SupervisorConfig cfg_;
    double dt_;  // [s]
    SupervisorState state_ = SupervisorState::init;
    FaultReason reason_ = FaultReason::none;
    int wheel_ = -1;
    double value_ = 0.0;
    std::uint32_t code_ = 0;
    std::array<Transition, kLogSize> log_{};
    std::size_t n_ = 0;
    double saturated_s_[2] = {0.0, 0.0};
    double ramp_ = 1.0;
    double stop_elapsed_s_ = 0.0;  // decelerate: time in stopping before rest
    double hold_elapsed_s_ = 0.0;  // decelerate: time at rest
};

}  // namespace ddmr::fw
