#include "ddmr/firmware/supervisor.hpp"

#include <cmath>

namespace ddmr::fw {

const char* to_string(FaultReason r) noexcept {
    switch (r) {
        case FaultReason::none: return "none";
        case FaultReason::feedback_invalid: return "feedback_invalid";
        case FaultReason::feedback_stale: return "feedback_stale";
        case FaultReason::drive_fault: return "drive_fault";
        case FaultReason::link_down: return "link_down";
        case FaultReason::non_finite: return "non_finite";
        case FaultReason::overrun_budget: return "overrun_budget";
        case FaultReason::heartbeat_lost: return "heartbeat_lost";
        case FaultReason::drive_state: return "drive_state";
        case FaultReason::link_error_passive: return "link_error_passive";
        case FaultReason::torque_saturated: return "torque_saturated";
        case FaultReason::runaway_speed: return "runaway_speed";
        case FaultReason::runaway_tracking: return "runaway_tracking";
        case FaultReason::trajectory_end: return "trajectory_end";
        case FaultReason::stop_request: return "stop_request";
        case FaultReason::estop_request: return "estop_request";
        case FaultReason::armed: return "armed";
        case FaultReason::arming_started: return "arming_started";
        case FaultReason::disabled: return "disabled";
        case FaultReason::reset: return "reset";
        case FaultReason::tx_dropped: return "tx_dropped";
        case FaultReason::stop_timeout: return "stop_timeout";
        case FaultReason::duration_end: return "duration_end";
    }
    return "unknown";
}

const char* to_string(SupervisorState s) noexcept {
    switch (s) {
        case SupervisorState::init: return "init";
        case SupervisorState::arming: return "arming";
        case SupervisorState::run: return "run";
        case SupervisorState::stopping: return "stopping";
        case SupervisorState::fault: return "fault";
        case SupervisorState::estop: return "estop";
        case SupervisorState::safe: return "safe";
    }
    return "unknown";
}

void Supervisor::go(std::uint64_t k, SupervisorState to, FaultReason r, int wheel, double value,
                    std::uint32_t code) noexcept {
    if (n_ < kLogSize) log_[n_] = Transition{k, state_, to, r, wheel, value, code};
    ++n_;
    state_ = to;
    if (r != FaultReason::armed && r != FaultReason::arming_started && r != FaultReason::disabled &&
        r != FaultReason::reset) {
        reason_ = r;
        wheel_ = wheel;
        value_ = value;
        code_ = code;
    }
}

void Supervisor::arming(std::uint64_t k) noexcept {
    if (state_ == SupervisorState::init) go(k, SupervisorState::arming, FaultReason::arming_started, -1, 0.0, 0);
}

void Supervisor::armed(std::uint64_t k) noexcept {
    if (state_ == SupervisorState::init || state_ == SupervisorState::arming) {
        saturated_s_[0] = saturated_s_[1] = 0.0;
        ramp_ = 1.0;
        go(k, SupervisorState::run, FaultReason::armed, -1, 0.0, 0);
    }
}

void Supervisor::request_stop(std::uint64_t k, FaultReason why) noexcept {
    if (state_ == SupervisorState::run) {
        ramp_ = 1.0;
        stop_elapsed_s_ = hold_elapsed_s_ = 0.0;
        go(k, SupervisorState::stopping, why, -1, 0.0, 0);
    } else if (state_ == SupervisorState::init || state_ == SupervisorState::arming) {
        go(k, SupervisorState::safe, why, -1, 0.0, 0);
    }
}

void Supervisor::estop(std::uint64_t k, int wheel, std::uint32_t code) noexcept {
    if (latched() || state_ == SupervisorState::safe) return;
    go(k, SupervisorState::estop, FaultReason::estop_request, wheel, 0.0, code);
}

void Supervisor::trip(std::uint64_t k, FaultReason r, int wheel, double value, std::uint32_t code) noexcept {
    if (latched() || state_ == SupervisorState::safe) return;
    go(k, SupervisorState::fault, r, wheel, value, code);
}

void Supervisor::disabled(std::uint64_t k) noexcept {
    if (state_ != SupervisorState::safe) go(k, SupervisorState::safe, FaultReason::disabled, -1, 0.0, 0);
}

bool Supervisor::reset(std::uint64_t k) noexcept {
    if (!latched() && state_ != SupervisorState::safe) return false;
    go(k, SupervisorState::init, FaultReason::reset, -1, 0.0, 0);
    reason_ = FaultReason::none;
    wheel_ = -1;
    value_ = 0.0;
    code_ = 0;
    return true;
}

bool Supervisor::check_link(std::uint64_t k, const hal::LinkStatus& link) noexcept {
    if (!link.ok || link.bus_off) {
        trip(k, FaultReason::link_down, -1, link.bus_off ? 1.0 : 0.0);
        return false;
    }
    if (cfg_.trip_on_error_passive && link.error_passive) {
        trip(k, FaultReason::link_error_passive, -1, 1.0);
        return false;
    }
    return true;
}

bool Supervisor::check_feedback(std::uint64_t k, const hal::DriveFeedback& fb) noexcept {
    const double timeout_s = cfg_.feedback_timeout_cycles * dt_;
    for (int w = 0; w < hal::kWheels; ++w) {
        const hal::WheelFeedback& f = fb.wheel[w];
        if (!f.valid) {
            trip(k, FaultReason::feedback_invalid, w, 0.0);
            return false;
        }
        if (f.fault) {
            FaultReason r = FaultReason::drive_fault;
            switch (f.fault_kind) {
                case hal::DriveFault::heartbeat_lost: r = FaultReason::heartbeat_lost; break;
                case hal::DriveFault::feedback_lost: r = FaultReason::feedback_stale; break;
                case hal::DriveFault::state_lost: r = FaultReason::drive_state; break;
                case hal::DriveFault::tx_lost: r = FaultReason::tx_dropped; break;
                case hal::DriveFault::estop: estop(k, w, f.error); return false;
                default: break;
            }
            trip(k, r, w, static_cast<double>(f.error), f.error);
            return false;
        }
        const double age_s = static_cast<double>(f.age_ns) * 1e-9;
        if (age_s > timeout_s) {
            trip(k, FaultReason::feedback_stale, w, age_s);
            return false;
        }
        if (!std::isfinite(f.angle_rad) || !std::isfinite(f.velocity_rad_s)) {
            trip(k, FaultReason::non_finite, w, 0.0);
            return false;
        }
    }
    return true;
}

bool Supervisor::check_saturation(std::uint64_t k, const bool over_limit[2], const double demand[2]) noexcept {
    if (cfg_.saturation_time_s <= 0.0) return true;
    for (int w = 0; w < 2; ++w) {
        saturated_s_[w] = over_limit[w] ? saturated_s_[w] + dt_ : 0.0;
        if (saturated_s_[w] > cfg_.saturation_time_s + 1e-12) {
            trip(k, FaultReason::torque_saturated, w, demand[w]);
            return false;
        }
    }
    return true;
}

bool Supervisor::check_runaway(std::uint64_t k, double t_s, const double wheel_speed[2], double distance_m) noexcept {
    if (cfg_.max_wheel_speed_rad_s > 0.0)
        for (int w = 0; w < 2; ++w)
            if (std::fabs(wheel_speed[w]) > cfg_.max_wheel_speed_rad_s) {
                trip(k, FaultReason::runaway_speed, w, wheel_speed[w]);
                return false;
            }
    if (cfg_.max_tracking_error_m > 0.0 && t_s >= cfg_.tracking_check_after_s &&
        distance_m > cfg_.max_tracking_error_m) {
        trip(k, FaultReason::runaway_tracking, -1, distance_m);
        return false;
    }
    return true;
}

double Supervisor::output_scale(std::uint64_t k, bool reference_at_rest) noexcept {
    if (state_ == SupervisorState::run) return 1.0;
    if (state_ != SupervisorState::stopping) return 0.0;
    if (cfg_.stop_decelerates) {
        // Full control while the reference decelerates and while its standstill is held; the
        // cycle after hold_s at rest writes zero torque and is the first in safe.
        if (!reference_at_rest) {
            hold_elapsed_s_ = 0.0;
            stop_elapsed_s_ += dt_;
            if (stop_elapsed_s_ > cfg_.stop_timeout_s + 1e-12) {
                trip(k, FaultReason::stop_timeout, -1, stop_elapsed_s_);
                return 0.0;
            }
            return 1.0;
        }
        if (hold_elapsed_s_ >= cfg_.stop_hold_s - 1e-12) {
            go(k, SupervisorState::safe, FaultReason::disabled, -1, hold_elapsed_s_, 0);
            return 0.0;
        }
        hold_elapsed_s_ += dt_;
        return 1.0;
    }
    // N = stop_ramp_s / dt cycles: scales 1 − 1/N, 1 − 2/N, …, 0; the cycle that reaches 0 writes
    // zero torque and is the first in safe.
    ramp_ -= cfg_.stop_ramp_s > 0.0 ? dt_ / cfg_.stop_ramp_s : 1.0;
    if (ramp_ <= 1e-9) {
        ramp_ = 0.0;
        go(k, SupervisorState::safe, FaultReason::disabled, -1, 0.0, 0);
    }
    return ramp_;
}

}  // namespace ddmr::fw
