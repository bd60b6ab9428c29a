// SimRobot (sim_robot.hpp): portable, built for the host and for boards/ (no exception, no heap).
#include "ddmr/sim/sim_robot.hpp"

#include <cmath>

#include "ddmr/sim/refusal.hpp"

namespace ddmr::sim {

SimRobot::SimRobot(const PlantConfig& plant, const SensorConfig& sensors) : plant_(plant), sens_(sensors) {
    if (sens_.counts_per_rev < 0) refuse(Refusal::negative_counts, static_cast<double>(sens_.counts_per_rev));
    if (sens_.feedback_delay_s < 0.0) refuse(Refusal::negative_delay, sens_.feedback_delay_s);
    // The delay line holds one sample per sub-step; it must span the delay.
    const double span = static_cast<double>(kDelayLine - 2) * plant_.substep_s();
    if (sens_.feedback_delay_s > span) refuse(Refusal::delay_beyond_line, sens_.feedback_delay_s, span);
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

}  // namespace ddmr::sim
