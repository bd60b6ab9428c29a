// ddmr/firmware/odometry.hpp — pose and body velocities from the two wheel encoders.
//
// Pose: each update integrates the wheel-angle increments as an exact circular arc
// (constant wheel speeds over the interval give the exact pose, whatever dt). Velocities:
// v, ω from the drives' wheel-velocity estimates (paper eq. 5). Allocation-free, O(1).
#pragma once

#include <cmath>

#include "ddmr/firmware/model.hpp"

namespace ddmr::fw {

class Odometry {
public:
    Odometry() = default;
    // Unequal wheels: right radius R·s_R, left R·s_L (RobotParams; 1, 1 = equal, the same arithmetic).
    Odometry(double wheel_radius_m, double half_track_m, double right_scale = 1.0, double left_scale = 1.0)
        : R_(wheel_radius_m), L_(half_track_m), sr_(right_scale), sl_(left_scale) {}
    explicit Odometry(const RobotParams& p)
        : Odometry(p.wheel_radius_m, p.half_track_m, p.right_wheel_scale, p.left_wheel_scale) {}

    // Start at `pose` with the current wheel angles as the zero.
    void reset(const Pose& pose, double angle_r_rad, double angle_l_rad) noexcept {
        pose_ = pose;
        last_r_ = angle_r_rad;
        last_l_ = angle_l_rad;
    }

    void update(double angle_r_rad, double angle_l_rad, double vel_r_rad_s, double vel_l_rad_s) noexcept {
        const double dr = angle_r_rad - last_r_;
        const double dl = angle_l_rad - last_l_;
        last_r_ = angle_r_rad;
        last_l_ = angle_l_rad;
        pose_ = arc(pose_, dr, dl);
        v_m_s_ = R_ * (sr_ * vel_r_rad_s + sl_ * vel_l_rad_s) / 2.0;
        w_rad_s_ = R_ * (sr_ * vel_r_rad_s - sl_ * vel_l_rad_s) / (2.0 * L_);
    }

    const Pose& pose() const noexcept { return pose_; }
    // The pose after further wheel-angle increments (the same exact arc), without taking them in:
    // the pose predicted from the last sample to a later instant, e.g. increments = wheel
    // velocity × the sample's age (latency compensation, cycle.hpp).
    Pose predicted(double dangle_r_rad, double dangle_l_rad) const noexcept {
        return arc(pose_, dangle_r_rad, dangle_l_rad);
    }
    double v_m_s() const noexcept { return v_m_s_; }
    double omega_rad_s() const noexcept { return w_rad_s_; }

private:
    Pose arc(const Pose& p0, double dr, double dl) const noexcept {
        const double ds = R_ * (sr_ * dr + sl_ * dl) / 2.0;          // [m]
        const double dth = R_ * (sr_ * dr - sl_ * dl) / (2.0 * L_);  // [rad]
        const double th0 = p0.theta_rad;
        Pose p = p0;
        if (std::fabs(dth) < 1e-9) {
            const double thm = th0 + dth / 2.0;
            p.x_m += ds * std::cos(thm);
            p.y_m += ds * std::sin(thm);
        } else {
            const double r = ds / dth;
            p.x_m += r * (std::sin(th0 + dth) - std::sin(th0));
            p.y_m -= r * (std::cos(th0 + dth) - std::cos(th0));
        }
        p.theta_rad = wrap_angle(th0 + dth);
        return p;
    }
    double R_ = 0.25;
    double L_ = 1.0;
    double sr_ = 1.0;
    double sl_ = 1.0;
    Pose pose_{};
    double last_r_ = 0.0;
    double last_l_ = 0.0;
    double v_m_s_ = 0.0;
    double w_rad_s_ = 0.0;
};

}  // namespace ddmr::fw
