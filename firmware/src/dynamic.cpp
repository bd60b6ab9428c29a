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

// The linear part ë + κ1 ė + κ2 e = 0 alone: its slow root λ_s = κ1/2 − √(κ1²/4 − κ2), whose
// eigen-direction ė = −λ_s e is the invariant line the fast form approaches far from the origin
// (critically damped κ1 = 2p, κ2 = p²: λ_s = p). Complex roots have no invariant line: the
// envelope's rate κ1/2. κ2 = 0: λ_s = 0 (no linear term on e, nothing to add to the trajectory).
double fast_terminal_rate(double kappa1, double kappa2) noexcept {
    const double h = 0.5 * kappa1, d = h * h - kappa2;
    return d >= 0.0 ? h - std::sqrt(d) : h;
}

DynamicController::DynamicController(DynamicLaw law, const Model& model, const DynamicGains& g) noexcept
    : law_(law),
      model_(model),
      g_(g),
      beta_(theorem1_beta(g.alpha)),
      gamma2_(theorem1_gamma2(g.gamma1, g.alpha)),
      fast_rate_(fast_terminal_rate(g.kappa1, g.kappa2)) {}

void DynamicController::reset() noexcept {
    e_.setZero();
    u_n_.setZero();
}

// The e that puts (e, ė) on the law's own sliding-phase trajectory (dynamic.hpp, anti-windup):
//  - LSM  (s = ė + λe = 0):           e = −ė/λ
//  - TSM  (s = ė + λ sig(e)^p = 0):   e = −sig(ė/λ)^(1/p)
//  - 2TSM: Theorem 1's trajectory ė = −c^r sig(e)^r, c = γ1 α/(β+1), r = 1/(2−α) (N4), so
//          e = −sig(ė)^(2−α) / c: the theorem's own initial condition (x0 = e, ẋ0 = ė).
//          Fast form (κ1, κ2 > 0): ė = −(c^r sig(e)^r + λ_s e), Theorem 1's trajectory near the
//          origin (the terminal part dominates there) and the linear part's invariant line
//          ė = −λ_s e far from it, along which ė keeps its sign. Not an exact trajectory of the
//          sum (the sum of the two fields is not the field of the sum), but it has the property the
//          back-calculation needs: e opposes ė, |e| ≤ both curves' |e|, so nothing is stored that
//          the release would pay back. |e| = a solves h(a) = c^r a^r + λ_s a = |ė|: h is
//          increasing and concave, so Newton from a point below the root climbs monotonically to
//          it; the first step from the larger bound (above the root) lands below it. Six steps:
//          relative error < 1e-12 over |ė| ∈ [1e-9, 10] (dynamic_test.cpp). Bounded, no loop on data.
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
                const double x = std::pow(a, 2.0 - g_.alpha) / c;  // the terminal curve alone
                if (fast_rate_ <= 0.0 ||
                    !(x > 0.0)) {  // x underflows for a subnormal |ė|: the Newton step would be 0/0
                    e[i] = sg * x;
                    break;
                }
                const double r = 1.0 / (2.0 - g_.alpha), cr = std::pow(c, r), l = fast_rate_;
                double z = std::min(x, a / l);  // both bounds lie above the root
                for (int k = 0; k < 6; ++k) {
                    const double zr = std::pow(z, r);
                    z += (a - cr * zr - l * z) / (r * cr * zr / z + l);
                }
                e[i] = sg * z;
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
            // κ1 = κ2 = 0: the paper's law exactly (the linear terms add 0).
            Vec2 linear = g_.kappa2 * e_;
            for (int i = 0; i < 2; ++i) {  // κ1 beyond the dead band only (dynamic.hpp)
                const double x = std::fabs(ed[i]) - g_.kappa1_deadband;
                if (x > 0.0) linear[i] += g_.kappa1 * std::copysign(x, ed[i]);
            }
            o.s = edd + g_.gamma1 * sig(ed, g_.alpha) + gamma2_ * sig(e_, beta_) + linear;
            const Vec2 eq = -g_.gamma1 * sig(ed, g_.alpha) - gamma2_ * sig(e_, beta_) - linear;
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
