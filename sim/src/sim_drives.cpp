#include "ddmr/sim/sim_drives.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

namespace ddmr::sim {

SimRobot::SimRobot(const PlantConfig& plant, const SensorConfig& sensors) : plant_(plant), sens_(sensors) {
    if (sens_.counts_per_rev < 0) throw std::invalid_argument("encoder counts per revolution must be >= 0");
    if (sens_.feedback_delay_s < 0.0) throw std::invalid_argument("feedback delay must be >= 0");
    // The delay line holds one sample per sub-step; it must span the delay.
    const double span = static_cast<double>(kDelayLine - 2) * plant_.substep_s();
    if (sens_.feedback_delay_s > span) {
        throw std::invalid_argument("feedback delay " + std::to_string(sens_.feedback_delay_s) +
                                    " s exceeds what the simulation keeps (" + std::to_string(span) +
                                    " s at this sub-step)");
    }
    sense();
}

void SimRobot::sense() noexcept {
    const PlantState& s = plant_.state();
    const double true_angle[2] = {s.phi_r, s.phi_l};
    const double true_rate[2] = {plant_.wheel_rate_r(), plant_.wheel_rate_l()};
    const double h = plant_.substep_s();
    const std::size_t slot = line_n_ % kDelayLine;
    for (int w = 0; w < 2; ++w) {
        double angle = true_angle[w];
        double vel = true_rate[w];
        if (sens_.counts_per_rev > 0) {
            const double cpr = static_cast<double>(sens_.counts_per_rev);
            const double count = std::floor(true_angle[w] / (2.0 * 3.14159265358979323846) * cpr);
            angle = count * 2.0 * 3.14159265358979323846 / cpr;
            // PLL velocity estimator (ODrive-style): kp = 2·BW, ki = BW².
            const double bw = sens_.pll_bandwidth_rad_s;
            pll_pos_[w] += h * pll_vel_[w];
            const double err = angle - pll_pos_[w];
            pll_pos_[w] += h * 2.0 * bw * err;
            pll_vel_[w] += h * bw * bw * err;
            vel = pll_vel_[w];
        }
        line_[w][slot] = WheelSample{plant_.time_s(), angle, vel, plant_.applied_torque(w)};
    }
    ++line_n_;
}

bool SimRobot::advance_to(double t_s) noexcept {
    const double h = plant_.substep_s();
    int n = 0;
    // Whole sub-steps up to t_s (half a step of tolerance against rounding).
    while (plant_.time_s() + 0.5 * h <= t_s) {
        if (n == kMaxSubstepsPerAdvance) return false;
        if (hand_[0] != 0.0 || hand_[1] != 0.0) {
            const double t[2] = {tau_[0] + hand_[0], tau_[1] + hand_[1]};
            plant_.substep(t);
        } else {
            plant_.substep(tau_);  // bit for bit as before the hand existed
        }
        sense();
        ++n;
    }
    return true;
}

WheelSample SimRobot::sample(int wheel) const noexcept {
    const std::size_t newest = static_cast<std::size_t>((line_n_ - 1) % kDelayLine);
    if (sens_.feedback_delay_s <= 0.0) return line_[wheel][newest];
    const double now = plant_.time_s();
    const std::uint64_t avail = line_n_ < kDelayLine ? line_n_ : kDelayLine;
    // Walk back (bounded by the line length) to the newest sample at least `delay` old.
    for (std::uint64_t i = 0; i < avail; ++i) {
        const WheelSample& s = line_[wheel][(line_n_ - 1 - i) % kDelayLine];
        if (now - s.t_s >= sens_.feedback_delay_s - 1e-12) return s;
    }
    return line_[wheel][(line_n_ - avail) % kDelayLine];  // the oldest kept (start of the run)
}

hal::StartResult SimWheelDrives::start() {
    hal::StartResult r;
    r.ok = true;
    std::snprintf(r.message, sizeof r.message, "simulated drives ready");
    return r;
}

hal::LinkStatus SimWheelDrives::read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept {
    if (!have_origin_) {
        origin_ns_ = now_ns;
        have_origin_ = true;
    }
    const double t = static_cast<double>(now_ns - origin_ns_) * 1e-9;
    if (!robot_.advance_to(t)) ++truncated_;
    ++seq_;
    for (int w = 0; w < hal::kWheels; ++w) {
        const WheelSample s = robot_.sample(w);
        hal::WheelFeedback& f = out.wheel[w];
        f.angle_rad = s.angle_rad;
        f.velocity_rad_s = s.velocity_rad_s;
        f.torque_nm = s.torque_nm;
        f.torque_valid = true;
        f.valid = true;
        f.fault = false;
        f.status = 8;  // "closed loop"
        f.error = 0;
        f.age_ns = static_cast<std::int64_t>(std::llround((robot_.time_s() - s.t_s) * 1e9));
        f.sequence = seq_;
    }
    hal::LinkStatus l;
    l.rx_frames = 2;
    return l;
}

void SimWheelDrives::write(std::int64_t, const hal::TorqueCommand& cmd) noexcept {
    robot_.set_torque(cmd.torque_nm[hal::kRight], cmd.torque_nm[hal::kLeft]);
}

hal::TrueState SimWheelDrives::true_state() const noexcept {
    const PlantState& s = robot_.plant().state();
    hal::TrueState t;
    t.x_m = s.x;
    t.y_m = s.y;
    t.theta_rad = s.theta;
    t.v_m_s = s.v;
    t.omega_rad_s = s.w;
    return t;
}

hal::StopResult SimWheelDrives::stop() noexcept {
    // The simulated motors take the torque at once: zero torque is the whole stop.
    robot_.set_torque(0.0, 0.0);
    hal::StopResult r;
    r.confirmed = r.wheel_confirmed[hal::kRight] = r.wheel_confirmed[hal::kLeft] = true;
    std::snprintf(r.message, sizeof r.message, "right torque 0, left torque 0");
    return r;
}

std::int64_t LockStepClock::wait_until(std::int64_t deadline_ns) noexcept {
    if (ring_ != nullptr) {
        // Virtual time waits for the telemetry writer (bounded by the writer's progress;
        // the writer thread always drains).
        while (ring_->free_slots() < min_free_) std::this_thread::yield();
    }
    if (deadline_ns > t_) t_ = deadline_ns;
    return t_;
}

}  // namespace ddmr::sim
