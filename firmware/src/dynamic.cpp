#include "ddmr/firmware/dynamic.hpp"

#include <algorithm>
#include <cmath>

namespace ddmr::fw {

double theorem1_beta(double alpha) noexcept { return alpha / (2.0 - alpha); }

double theorem1_gamma2(double gamma1, double alpha) noexcept {
    const double b = theorem1_beta(alpha);
    return std::pow(gamma1, b + 1.0) * std::pow(alpha, b) * std::pow(b + 1.0, -b) * (1.0 - alpha / 2.0);
}

double theorem1_convergence_time(double gamma1, double alpha, double x0) noexcept {
    const double b = theorem1_beta(alpha);
    const double c = gamma1 * alpha / (b + 1.0);
    return alpha / (alpha - b) * std::pow(c, -b / alpha) * std::pow(std::fabs(x0), (alpha - b) / alpha);
}

DynamicController::DynamicController(DynamicLaw law, const Model& model, const DynamicGains& g) noexcept
    : law_(law), model_(model), g_(g), beta_(theorem1_beta(g.alpha)), gamma2_(theorem1_gamma2(g.gamma1, g.alpha)) {}

void DynamicController::reset() noexcept {
    e_.setZero();
    u_n_.setZero();
}

DynamicOutput DynamicController::update(const StateEstimate& est, const Vec2& qd_r, const Vec2& qdd_r,
                                        const int saturated[2], double dt) noexcept {
    DynamicOutput o;
    const Vec2& qd = est.qd;
    const Vec2& qdd = est.qdd;

    const Vec2 ed = qd - qd_r;
    // PI anti-windup: while a wheel is clamped the integral holds (conditional integration).
    const bool hold = law_ == DynamicLaw::pi && (saturated[0] != 0 || saturated[1] != 0);
    if (!hold) e_ += ed * dt;
    const Vec2 edd = qdd - qdd_r;
    o.e = e_;
    o.ed = ed;
    o.edd = edd;
    o.qdd = qdd;

    const Vec2 ff = -model_.M_inv * model_.V(qd) + qdd_r;  // −M⁻¹V + q̈_r
    const double ks = g_.k + g_.mu;
    Vec2 a = Vec2::Zero();
    switch (law_) {
        case DynamicLaw::lsm: {
            o.s = ed + g_.lsm_lambda * e_;
            a = -g_.lsm_lambda * ed - ks * sign(o.s);
            o.u_eq = model_.C_inv_M * (ff - g_.lsm_lambda * ed);
            break;
        }
        case DynamicLaw::tsm: {
            const double p = g_.tsm_power;
            Vec2 gain;
            for (int i = 0; i < 2; ++i) {
                double ae = std::fabs(e_[i]);
                if (ae < g_.tsm_e_floor) {
                    ae = g_.tsm_e_floor;
                    o.guard_hit = true;
                }
                gain[i] = g_.tsm_lambda * p * std::pow(ae, p - 1.0);
            }
            if (o.guard_hit) ++guard_hits_;
            o.s = ed + g_.tsm_lambda * sig(e_, p);
            const Vec2 eq = -gain.cwiseProduct(ed);
            a = eq - ks * sign(o.s);
            o.u_eq = model_.C_inv_M * (ff + eq);
            break;
        }
        case DynamicLaw::twotsm: {
            o.s = edd + g_.gamma1 * sig(ed, g_.alpha) + gamma2_ * sig(e_, beta_);
            const Vec2 eq = -g_.gamma1 * sig(ed, g_.alpha) - gamma2_ * sig(e_, beta_);
            o.u_eq = model_.C_inv_M * (ff + eq);
            const Vec2 dun = -model_.C_inv_M * (ks * sign(o.s));  // u̇_n [Nm/s]
            for (int i = 0; i < 2; ++i) {
                const double step = dun[i] * dt;
                // Anti-windup: no integration further into a clamp.
                if ((saturated[i] > 0 && step > 0.0) || (saturated[i] < 0 && step < 0.0)) continue;
                u_n_[i] = std::clamp(u_n_[i] + step, -g_.un_limit_nm, g_.un_limit_nm);
            }
            o.u_n = u_n_;
            o.tau = o.u_eq + u_n_;
            return o;
        }
        case DynamicLaw::pi: {
            o.s = ed;
            a = -g_.pi_kp * ed - g_.pi_ki * e_;
            o.u_eq = model_.C_inv_M * (ff + a);
            break;
        }
    }
    o.tau = model_.C_inv_M * (ff + a);
    o.u_n = o.tau - o.u_eq;
    return o;
}

}  // namespace ddmr::fw
