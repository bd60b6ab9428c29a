#include "ddmr/sim/plant.hpp"

#include <algorithm>
#include <cmath>

#include "ddmr/sim/refusal.hpp"

namespace ddmr::sim {

namespace {
fw::RobotParams with_payload(fw::RobotParams p, double f) {
    p.m_c_kg *= f;
    p.mass_kg *= f;
    p.body_inertia_kgm2 *= f;
    return p;
}
}  // namespace

Plant::Plant(const PlantConfig& cfg)
    : cfg_(cfg),
      model_(cfg.true_params),
      loaded_(with_payload(cfg.true_params, cfg.payload_mass_factor)),
      h_(cfg.substep_s),
      rng_(cfg.seed * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull) {
    if (!(h_ > 0.0)) refuse(Refusal::substep_not_positive, h_);
    x_.x = cfg.initial_pose.x_m;
    x_.y = cfg.initial_pose.y_m;
    x_.theta = cfg.initial_pose.theta_rad;
}

double Plant::uniform() noexcept {
    // splitmix64
    std::uint64_t z = (rng_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

void Plant::substep(const double tau_nm[2]) noexcept {
    if (!payload_on_ && cfg_.payload_time_s >= 0.0 && t_ >= cfg_.payload_time_s) payload_on_ = true;
    const fw::Model& m = payload_on_ ? loaded_ : model_;
    for (int i = 0; i < 2; ++i) {
        const double u = std::isfinite(tau_nm[i]) ? tau_nm[i] : 0.0;
        applied_[i] = std::clamp(u, -cfg_.torque_max_nm, cfg_.torque_max_nm);
    }
    const fw::Vec2 tau(applied_[0], applied_[1]);
    rho_[0] = rho_[1] = 0.0;
    if (cfg_.disturbance.enabled && disturbance_active_) {
        const double base = cfg_.disturbance.amplitude * std::sin(cfg_.disturbance.frequency_rad_s * t_);
        rho_[0] = base + cfg_.disturbance.noise * uniform();
        rho_[1] = base + cfg_.disturbance.noise * uniform();
    }
    const fw::Vec2 rho(rho_[0], rho_[1]);
    const double Rr = m.p.right_radius_m(), Rl = m.p.left_radius_m(), L = m.p.half_track_m;  // unequal wheels too

    // State vector s = [x, y, θ, v, ω, φR, φL]; the disturbance is held over the sub-step.
    using S = Eigen::Matrix<double, 7, 1>;
    auto f = [&](const S& s) {
        S d;
        const fw::Vec2 qd(s[3], s[4]);
        const fw::Vec2 qdd = m.acceleration(qd, tau, rho);
        d[0] = s[3] * std::cos(s[2]);
        d[1] = s[3] * std::sin(s[2]);
        d[2] = s[4];
        d[3] = qdd[0];
        d[4] = qdd[1];
        d[5] = (s[3] + L * s[4]) / Rr;
        d[6] = (s[3] - L * s[4]) / Rl;
        return d;
    };
    S s;
    s << x_.x, x_.y, x_.theta, x_.v, x_.w, x_.phi_r, x_.phi_l;
    const S k1 = f(s);
    const S k2 = f(s + 0.5 * h_ * k1);
    const S k3 = f(s + 0.5 * h_ * k2);
    const S k4 = f(s + h_ * k3);
    s += (h_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    x_ = PlantState{s[0], s[1], s[2], s[3], s[4], s[5], s[6]};
    t_ = static_cast<double>(++n_) * h_;  // no drift from repeated addition
}

}  // namespace ddmr::sim
