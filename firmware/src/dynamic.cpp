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

// The e that puts (e, ė) on the law's own sliding-phase trajectory (dynamic.hpp, anti-windup):
//  - LSM  (s = ė + λe = 0):           e = −ė/λ
//  - TSM  (s = ė + λ sig(e)^p = 0):   e = −sig(ė/λ)^(1/p)
//  - 2TSM: Theorem 1's trajectory ė = −c^r sig(e)^r, c = γ1 α/(β+1), r = 1/(2−α) (N4), so
//          e = −sig(ė)^(2−α) / c: the theorem's own initial condition (x0 = e, ẋ0 = ė).
Vec2 DynamicController::surface_e(const Vec2& ed) const noexcept {
    Vec2 e = Vec2::Zero();
    for (int i = 0; i < 2; ++i) {
        const double a = std::fabs(ed[i]);
        const double sg = ed[i] > 0.0 ? -1.0 : (ed[i] < 0.0 ? 1.0 : 0.0);  // e opposes ė
        switch (law_) {
            case DynamicLaw::lsm: e[i] = sg * a / g_.lsm_lambda; break;
            case DynamicLaw::tsm: e[i] = sg * std::pow(a / g_.tsm_lambda, 1.0 / g_.tsm_power); break;
            case DynamicLaw::twotsm: {
                const double c = g_.gamma1 * g_.alpha / (beta_ + 1.0);
                e[i] = sg * std::pow(a, 2.0 - g_.alpha) / c;
                break;
            }
            case DynamicLaw::pi: e[i] = e_[i]; break;
        }
    }
    return e;
}

DynamicOutput DynamicController::update(const StateEstimate& est, const Vec2& qd_r, const Vec2& qdd_r,
                                        const int saturated[2], double dt) noexcept {
    DynamicOutput o;
    const Vec2& qd = est.qd;
    const Vec2& qdd = est.qdd;

    const Vec2 ed = qd - qd_r;
    // Anti-windup of e = ∫ė (dynamic.hpp): last cycle's torque was clamped (magnitude or slew) on
    // either wheel. Both channels: each wheel's torque mixes v and ω (C⁻¹M), so a clamp limits both.
    const bool clamped = saturated[0] != 0 || saturated[1] != 0;
    if (!clamped) e_ += ed * dt;
    else if (law_ != DynamicLaw::pi) e_ = surface_e(ed);  // PI: e holds (conditional integration)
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
