// ddmr/sim/plant.hpp — the simulated robot: Fukao dynamics (paper eq. 10, docs/paper-notes.md N1) + kinematics.
//
// State: pose (x, y, θ), body velocities (v, ω), wheel angles (φ_R, φ_L). Input: wheel torques,
// clamped to the motors' limit (torque saturation). Disturbance ρ(t) = A sin(Ω t) + n(t) in each
// channel of M q̈ = V + Cτ + ρ (N8), n uniform in [−n_max, n_max] from a seeded generator, drawn
// once per sub-step and held over it. Integrated with classic RK4 at a fixed sub-step.
// The plant has its OWN parameter set ("true" robot), separate from the controller's model, and
// an optional payload change: from `payload_time_s` on, m, m_c and I are multiplied by
// `payload_mass_factor` (the controller's model is unchanged: model mismatch).
// step() is allocation-free; the random generator is a self-contained splitmix64, so a seed
// gives the same sequence on every platform.
#pragma once

#include <cstdint>

#include "ddmr/firmware/model.hpp"

namespace ddmr::sim {

struct DisturbanceConfig {
    double amplitude = 1.0;         // A [N | Nm] of sin term
    double frequency_rad_s = 10.0;  // Ω
    double noise = 0.1;             // n_max
    bool enabled = true;
};

struct PlantConfig {
    fw::RobotParams true_params = fw::RobotParams::paper();
    double torque_max_nm = 100.0;  // per wheel, motor saturation
    double substep_s = 1e-4;       // RK4 step
    DisturbanceConfig disturbance{};
    std::uint64_t seed = 1;
    double payload_time_s = -1.0;  // < 0: never
    double payload_mass_factor = 1.0;
    fw::Pose initial_pose{};
};

struct PlantState {
    double x = 0.0, y = 0.0, theta = 0.0;  // [m, m, rad]
    double v = 0.0, w = 0.0;               // [m/s, rad/s]
    double phi_r = 0.0, phi_l = 0.0;       // [rad]
};

class Plant {
public:
    explicit Plant(const PlantConfig& cfg);

    // Advance by exactly one sub-step with the given wheel torques (held, clamped).
    void substep(const double tau_nm[2]) noexcept;

    const PlantState& state() const noexcept { return x_; }
    double time_s() const noexcept { return t_; }
    double substep_s() const noexcept { return h_; }
    double wheel_rate_r() const noexcept { return (x_.v + model_.p.half_track_m * x_.w) / model_.p.right_radius_m(); }
    double wheel_rate_l() const noexcept { return (x_.v - model_.p.half_track_m * x_.w) / model_.p.left_radius_m(); }
    const fw::Model& true_model() const noexcept { return payload_on_ ? loaded_ : model_; }
    double applied_torque(int wheel) const noexcept { return applied_[wheel]; }
    const double* last_disturbance() const noexcept { return rho_; }
    // The disturbance acts on a robot being driven; a robot whose drives are all disabled
    // stands still (sim-node: before the firmware enables the drives).
    void set_disturbance_active(bool on) noexcept { disturbance_active_ = on; }

private:
    double uniform() noexcept;  // in [−1, 1)
    PlantConfig cfg_;
    fw::Model model_;
    fw::Model loaded_;
    bool payload_on_ = false;
    bool disturbance_active_ = true;
    PlantState x_{};
    double t_ = 0.0;
    std::uint64_t n_ = 0;
    double h_;
    std::uint64_t rng_;
    double rho_[2] = {0.0, 0.0};
    double applied_[2] = {0.0, 0.0};
};

}  // namespace ddmr::sim
