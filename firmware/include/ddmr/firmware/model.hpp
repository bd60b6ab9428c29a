// ddmr/firmware/model.hpp — the Fukao dynamic model of the robot (paper eq. 10/12, docs/paper-notes.md N1/N2).
//
//   M q̈ = V(q̇) + C τ + ρ,   q̇ = [v, ω] [m/s, rad/s],   τ = [τ_R, τ_L] [Nm]
//   M = diag(A, B),  A = m + 2 I_w / R²,  B = I + 2 L² I_w / R²
//   V(q̇) = [m_c d ω², −m_c d ω v]      (eq. 10/12 sign; eq. 24 drops the minus: docs/paper-notes.md N1)
//   C = [[1/R, 1/R], [L/R, −L/R]],  C⁻¹ = (R/2) [[1, 1/L], [1, −1/L]]
//   (unequal wheels: R_R = R s_R in the right column, R_L = R s_L in the left; C⁻¹ by rows)
// L is HALF the track (wheel to the middle of the axle), N1.
// All functions are pure, allocation-free and cheap (a few flops).
#pragma once

#include "ddmr/firmware/types.hpp"

namespace ddmr::fw {

struct RobotParams {
    double m_c_kg = 70.0;          // body without wheels and actuators
    double m_a_kg = 5.0;           // each wheel + motor
    double m_w_kg = 1.0;           // each wheel
    double wheel_radius_m = 0.25;  // R: the mean of the two wheels' radii
    // Each wheel's radius over R (right R·s_R, left R·s_L): 1, 1 = equal wheels (exactly the paper's
    // arithmetic). Unequal wheels are a calibration result (UMBmark's E_d = s_R/s_L, docs/deploy.md);
    // the kinematics, C and the odometry use them, M keeps the mean R (the wheel-inertia term).
    double right_wheel_scale = 1.0;
    double left_wheel_scale = 1.0;
    double half_track_m = 1.0;            // L
    double d_m = 0.15;                    // CoG ahead of axle point A
    double mass_kg = 80.0;                // m (total): m_c + 2 m_a (N2, chosen)
    double wheel_inertia_kgm2 = 0.03125;  // I_w = m_w R²/2 (N2, solid disc)
    double body_inertia_kgm2 = 11.7;      // I = m_c d² + 2 m_a L² + 2 m_w R² (eq. 11 as printed, N2)

    // The paper robot (Table 1 + N2). Derived values computed, not hard-coded.
    static RobotParams paper();
    // Recompute m, I_w, I from the primary values (N2).
    void derive();
    double right_radius_m() const noexcept { return wheel_radius_m * right_wheel_scale; }  // [m]
    double left_radius_m() const noexcept { return wheel_radius_m * left_wheel_scale; }    // [m]
    double A() const noexcept { return mass_kg + 2.0 * wheel_inertia_kgm2 / (wheel_radius_m * wheel_radius_m); }
    double B() const noexcept {
        return body_inertia_kgm2 +
               2.0 * half_track_m * half_track_m * wheel_inertia_kgm2 / (wheel_radius_m * wheel_radius_m);
    }
};

// Precomputed model matrices of one parameter set (built once, used every cycle).
struct Model {
    RobotParams p;
    Mat2 M = Mat2::Identity();
    Mat2 M_inv = Mat2::Identity();
    Mat2 C = Mat2::Identity();
    Mat2 C_inv = Mat2::Identity();
    Mat2 C_inv_M = Mat2::Identity();  // C⁻¹ M, the map from acceleration space to torque

    explicit Model(const RobotParams& params = RobotParams::paper());

    // V(q̇) [N, Nm] (N1 sign).
    Vec2 V(const Vec2& qd) const noexcept {
        const double mcd = p.m_c_kg * p.d_m;
        return Vec2(mcd * qd[1] * qd[1], -mcd * qd[1] * qd[0]);
    }
    // q̈ = M⁻¹ (V + C τ + ρ).
    Vec2 acceleration(const Vec2& qd, const Vec2& tau, const Vec2& rho) const noexcept {
        return M_inv * (V(qd) + C * tau + rho);
    }
    // Wheel angular velocities [rad/s] (right, left) ↔ body velocities (paper eq. 5).
    Vec2 wheels_to_body(double wr_rad_s, double wl_rad_s) const noexcept {
        const double R = p.wheel_radius_m, L = p.half_track_m, sr = p.right_wheel_scale, sl = p.left_wheel_scale;
        return Vec2(R * (sr * wr_rad_s + sl * wl_rad_s) / 2.0, R * (sr * wr_rad_s - sl * wl_rad_s) / (2.0 * L));
    }
    Vec2 body_to_wheels(const Vec2& qd) const noexcept {
        const double L = p.half_track_m;
        return Vec2((qd[0] + L * qd[1]) / p.right_radius_m(), (qd[0] - L * qd[1]) / p.left_radius_m());
    }
};

}  // namespace ddmr::fw
