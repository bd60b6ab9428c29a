// ddmr/firmware/dynamic.hpp — the inner loop: velocity tracking with sliding modes (paper §4.2, §5).
//
// Every law has the form (docs/paper-notes.md N7)   τ = C⁻¹ M (−M⁻¹ V + q̈_r + a)   (+ u_n for 2TSM)
// with the errors (N5)  ė = q̇ − q̇_r,  e = ∫ ė dt (reset when the loop is enabled),  ë = q̈ − q̈_r.
//  - LSM:  s = ė + λ e,                a = −λ ė − (k+μ) sign(s)       (paper prints −4e: N7)
//  - TSM:  s = ė + λ sig(e)^p (p=3/5),  a = −λ p |e|^(p−1) ė − (k+μ) sign(s)
//          |e|^(p−1) is singular at e = 0: |e| is floored at e_floor and every floored cycle is
//          counted (guard_hits). (paper prints −4e^(3/5) in u_eq: N7)
//  - 2TSM: s = ë + γ1 sig(ė)^α + γ2 sig(e)^β,  β = α/(2−α), γ2 from Theorem 1 (N4),
//          u_eq = C⁻¹M(−M⁻¹V + q̈_r − γ1 sig(ė)^α − γ2 sig(e)^β)  (paper §5 prints ė in the last term: N7)
//          u̇_n = −C⁻¹M (k+μ) sign(s)   (Theorem 2 drops the minus: N7), integrated every step,
//          so τ = u_eq + u_n is continuous. Anti-windup: u_n of a wheel whose torque was clamped
//          last cycle is not integrated further into the clamp, and |u_n| ≤ un_limit.
//  - PI (baseline, not in the paper): a = −K_p ė − K_i e, the per-channel PI velocity loop with
//          the same model feed-forward, for comparison. Anti-windup: e holds while a wheel is
//          clamped (conditional integration), as any production PI loop does.
// q̇ and q̈ are not measured: the Cycle's estimate step supplies them (estimator.hpp: the backward
// difference of N5, the extended-state observer or Levant's differentiator, `estimator.inner`).
// The step dt is an argument of update() (the Cycle passes CycleConfig::dt_s, the one source of
// dt): the controller holds no period of its own that could disagree with its loop's.
// update() is O(1), allocation-free, noexcept.
#pragma once

#include <cstdint>

#include "ddmr/firmware/estimator.hpp"
#include "ddmr/firmware/model.hpp"
#include "ddmr/firmware/types.hpp"

namespace ddmr::fw {

enum class DynamicLaw : std::uint8_t { lsm, tsm, twotsm, pi };

// Theorem 1 (docs/paper-notes.md N4): β = α/(2−α) and γ2 = γ1^(β+1) α^β (β+1)^(−β) (1 − α/2).
double theorem1_beta(double alpha) noexcept;
double theorem1_gamma2(double gamma1, double alpha) noexcept;
// Convergence time of ẍ + γ1 sig(ẋ)^α + γ2 sig(x)^β = 0 from x0 on the closed-form trajectory (N4, eq. 21).
double theorem1_convergence_time(double gamma1, double alpha, double x0) noexcept;

struct DynamicGains {
    double k = 0.8;             // disturbance bound (N7: ‖M⁻¹ρ‖ for LSM/TSM, ‖M⁻¹ρ̇‖ for 2TSM)
    double mu = 0.5;            // μ > 0
    double lsm_lambda = 4.0;
    double tsm_lambda = 4.0;
    double tsm_power = 0.6;     // 3/5
    double tsm_e_floor = 1e-4;  // singularity guard on |e|
    double gamma1 = 4.0;
    double alpha = 0.6;         // 3/5; β and γ2 derived (N4)
    double pi_kp = 20.0;        // [1/s]
    double pi_ki = 100.0;       // [1/s²]
    double un_limit_nm = 100.0;      // |u_n| bound per wheel (2TSM anti-windup)
};

struct DynamicOutput {
    Vec2 tau = Vec2::Zero();    // [Nm] (right, left) before limits
    Vec2 s = Vec2::Zero();      // sliding variable per channel
    Vec2 e = Vec2::Zero();      // ∫ velocity error [m, rad]
    Vec2 ed = Vec2::Zero();     // velocity error [m/s, rad/s]
    Vec2 edd = Vec2::Zero();    // acceleration error [m/s², rad/s²]
    Vec2 qdd = Vec2::Zero();    // estimated q̈
    Vec2 u_eq = Vec2::Zero();   // [Nm]
    Vec2 u_n = Vec2::Zero();    // [Nm]
    bool guard_hit = false;     // TSM singularity guard active this cycle
};

class DynamicController {
public:
    DynamicController(DynamicLaw law, const Model& model, const DynamicGains& g) noexcept;

    // Clear e and u_n (the loop is (re-)enabled).
    void reset() noexcept;

    // One step of `dt_s` [s] (the loop period; > 0) with the estimated state `est` (q̇, q̈ and the
    // disturbance estimate, estimator.hpp). `saturated` tells, per wheel, whether last cycle's
    // torque was clamped, and in which direction (+1 clamped high, −1 clamped low, 0 not clamped).
    DynamicOutput update(const StateEstimate& est, const Vec2& qd_r, const Vec2& qdd_r, const int saturated[2],
                         double dt_s) noexcept;

    DynamicLaw law() const noexcept { return law_; }
    double beta() const noexcept { return beta_; }
    double gamma2() const noexcept { return gamma2_; }
    std::uint64_t guard_hits() const noexcept { return guard_hits_; }

private:
    DynamicLaw law_;
    const Model& model_;
    DynamicGains g_;
    double beta_;
    double gamma2_;
    Vec2 e_ = Vec2::Zero();
    Vec2 u_n_ = Vec2::Zero();
    std::uint64_t guard_hits_ = 0;
};

}  // namespace ddmr::fw
