// ddmr/hal/ground_truth.hpp — the robot's true state, where a backend knows it (simulation).
//
// A real robot has no oracle: what the firmware knows of its pose and velocities is what it
// estimates from the drives' encoders (odometry, PLL velocities). A simulated backend owns the
// plant and can say what the robot really does, so the study and the summary measure the robot,
// not the estimate of it ("honest metrics"). Optional: WheelDrives::ground_truth()
// returns null for every backend without one (the CAN drives, the simulated robot behind CAN).
// true_state() is on the cycle's path: noexcept, allocation-free, O(1), no system call.
#pragma once

namespace ddmr::hal {

// The true state at the backend's current time (after the cycle's read(): the instant the cycle
// acts at), in the firmware's frame (SI, right-handed, θ in rad, v and ω the body velocities).
struct TrueState {
    double x_m = 0.0;
    double y_m = 0.0;
    double theta_rad = 0.0;  // not wrapped
    double v_m_s = 0.0;
    double omega_rad_s = 0.0;
};

class GroundTruth {
public:
    virtual ~GroundTruth() = default;
    virtual TrueState true_state() const noexcept = 0;
};

}  // namespace ddmr::hal
