// ddmr/sim/sim_robot.hpp — the plant plus what a wheel drive measures of it.
//
// SimRobot owns a Plant and, per wheel, the drive's sensing: an encoder quantised to
// `counts_per_rev` (0 = ideal), a velocity estimate from the quantised angle by a PLL like the
// drives' own (bandwidth `pll_bandwidth_rad_s`; ideal encoders give the true rate), and a
// feedback delay (the newest sample at least `feedback_delay_s` old is reported).
// advance_to() runs the plant up to a time in whole sub-steps, holding the last torque
// command (zero-order hold), with a bound on the sub-steps per call. Used in-process by
// SimWheelDrives and, in a separate process, by the simulated CAN drives (sim-node).
// Allocation-free after construction.
#pragma once

#include <array>
#include <cstdint>

#include "ddmr/sim/plant.hpp"

namespace ddmr::sim {

struct SensorConfig {
    std::int64_t counts_per_rev = 0;      // 0 = ideal encoder
    double pll_bandwidth_rad_s = 1000.0;  // velocity estimator of a quantised encoder
    double feedback_delay_s = 0.0;        // [s]
};

struct WheelSample {
    double t_s = 0.0;
    double angle_rad = 0.0;
    double velocity_rad_s = 0.0;
    double torque_nm = 0.0;
};

class SimRobot {
public:
    static constexpr int kMaxSubstepsPerAdvance = 200000;  // bound on one advance_to()
    static constexpr std::size_t kDelayLine = 1024;        // samples kept for the feedback delay

    SimRobot(const PlantConfig& plant, const SensorConfig& sensors);

    void set_torque(double tau_r_nm, double tau_l_nm) noexcept {
        tau_[0] = tau_r_nm;
        tau_[1] = tau_l_nm;
    }
    // An external torque at each wheel [Nm] (a hand turning it), added to the drives' torque.
    void set_hand_torque(double right_nm, double left_nm) noexcept {
        hand_[0] = right_nm;
        hand_[1] = left_nm;
    }
    // Run the plant to `t_s` (whole sub-steps). Returns false if the bound cut it short.
    bool advance_to(double t_s) noexcept;
    // What the drive of `wheel` reports now (after the configured delay).
    WheelSample sample(int wheel) const noexcept;

    const Plant& plant() const noexcept { return plant_; }
    void set_disturbance_active(bool on) noexcept { plant_.set_disturbance_active(on); }
    double torque_command(int wheel) const noexcept { return tau_[wheel]; }
    double time_s() const noexcept { return plant_.time_s(); }

private:
    void sense() noexcept;
    Plant plant_;
    SensorConfig sens_;
    double tau_[2] = {0.0, 0.0};
    double hand_[2] = {0.0, 0.0};
    // PLL state per wheel
    double pll_pos_[2] = {0.0, 0.0};
    double pll_vel_[2] = {0.0, 0.0};
    std::array<WheelSample, kDelayLine> line_[2]{};
    std::uint64_t line_n_ = 0;  // samples written
};

}  // namespace ddmr::sim
