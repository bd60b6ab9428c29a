// ddmr/firmware/kinematic.hpp — the outer loop: pose error → reference velocities q̇_r and q̈_r.
//
// Two laws (docs/paper-notes.md N6):
//  - pursuit (paper eq. 23): x_e = x_r − x, y_e = y_r − y, d_e = |(x_e, y_e)|,
//    θ_r = atan2(y_e, x_e), θ_e = wrap(θ_r − θ), ω_ref = K_w θ_e, v_ref = K_v d_e.
//    On a reference moving at v_r it settles v_r/K_v behind it: its distance error never
//    vanishes. Kept as the paper's law.
//  - kanayama (Kanayama et al. 1990): robot-frame errors [x_e', y_e'] = Rot(−θ)[x_r − x, y_r − y],
//    θ_e = wrap(θ_r − θ): v_ref = v_r cos θ_e + K_x x_e', ω_ref = ω_r + v_r (K_y y_e' + K_θ sin θ_e).
// q̈_r (needed by the dynamic laws, N5) is the analytic time derivative of the law's output,
// using the measured v, ω for the robot's motion and the reference's v̇_r, ω̇_r:
//   kanayama: ẋ_e' = ω y_e' − v + v_r cos θ_e,  ẏ_e' = −ω x_e' + v_r sin θ_e,  θ̇_e = ω_r − ω
//   pursuit:  ẋ_e = ẋ_r − v cos θ, ẏ_e = ẏ_r − v sin θ, ḋ_e = (x_e ẋ_e + y_e ẏ_e)/d_e,
//             θ̇_r = (x_e ẏ_e − y_e ẋ_e)/d_e²  (guarded below d_min: the law is singular at d_e = 0)
// O(1), allocation-free.
#pragma once

#include <cstdint>

#include "ddmr/firmware/trajectory.hpp"
#include "ddmr/firmware/types.hpp"

namespace ddmr::fw {

enum class KinematicLaw : std::uint8_t { pursuit, kanayama };

struct KinematicGains {
    double K_v = 2.0;                      // [1/s] pursuit
    double K_w = 4.0;                      // [1/s] pursuit
    double K_x = 2.0;                      // [1/s] kanayama
    double K_y = 4.0;                      // [1/m²] kanayama
    double K_theta = 4.0;                  // [1/m] kanayama
    double pursuit_min_distance_m = 1e-3;  // below this the pursuit heading is held (singular at 0)
};

struct KinematicOutput {
    Vec2 qd_r = Vec2::Zero();   // [v_ref m/s, ω_ref rad/s]
    Vec2 qdd_r = Vec2::Zero();  // [m/s², rad/s²]
    double x_e = 0.0;           // [m] world frame x_r − x
    double y_e = 0.0;           // [m]
    double x_e_robot = 0.0;     // [m] robot frame (kanayama)
    double y_e_robot = 0.0;     // [m]
    double theta_e = 0.0;       // [rad] the law's heading error
    double distance = 0.0;      // [m] |p_r − p|
};

class KinematicController {
public:
    KinematicController(KinematicLaw law = KinematicLaw::kanayama, const KinematicGains& g = {}) : law_(law), g_(g) {}
    KinematicOutput update(const Pose& pose, double v_m_s, double w_rad_s, const Reference& ref) const noexcept;
    KinematicLaw law() const noexcept { return law_; }

private:
    KinematicLaw law_;
    KinematicGains g_;
};

}  // namespace ddmr::fw
