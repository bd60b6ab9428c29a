// ddmr/firmware/dynamic.hpp — the inner loop: velocity tracking with sliding modes (paper §4.2, §5).
//
// Every law has the form (docs/paper-notes.md N7)   τ = C⁻¹ M (−M⁻¹ V + q̈_r + a)   (+ u_n for 2TSM)
// with the errors (N5)  ė = q̇ − q̇_r,  e = ∫ ė dt (reset when the loop is enabled),  ë = q̈ − q̈_r.
//  - LSM:  s = ė + λ e,                a = −λ ė − (k+μ) sign(s)       (paper prints −4e: N7)
//  - TSM:  s = ė + λ sig(e)^p (p=3/5),  a = −λ p |e|^(p−1) ė − (k+μ) sign(s)
//          |e|^(p−1) is singular at e = 0: |e| is floored at e_floor and every floored cycle is
//          counted (guard_hits). (paper prints −4e^(3/5) in u_eq: N7)
//  - 2TSM: s = ë + γ1 sig(ė)^α + κ1 dz(ė) + γ2 sig(e)^β + κ2 e,  β = α/(2−α), γ2 from Theorem 1
//          (N4), dz(ė) = sign(ė) max(|ė| − δ, 0) (δ = kappa1_deadband; δ = 0: dz(ė) = ė),
//          u_eq = C⁻¹M(−M⁻¹V + q̈_r − γ1 sig(ė)^α − κ1 dz(ė) − γ2 sig(e)^β − κ2 e)  (paper §5 prints
//          ė in the last term: N7). κ1 = κ2 = 0 is the paper's law. κ1, κ2 > 0 is the "fast terminal"
//          form (Yu & Man 2002): the sliding phase ë + γ1 sig(ė)^α + κ1 dz(ė) + γ2 sig(e)^β + κ2 e = 0
//          keeps finite-time convergence and converges exponentially (not slower) far from the
//          origin, where the powers < 1 are weaker than linear (docs/paper-notes.md N4, N7):
//          * global asymptotic stability: V = ė²/2 + γ2|e|^(β+1)/(β+1) + κ2 e²/2 is radially
//            unbounded, V̇ = −γ1|ė|^(α+1) − κ1 ė dz(ė) ≤ 0, and V̇ = 0 only on ė = 0, where ë ≠ 0 unless
//            e = 0 (LaSalle);
//          * local finite time: with weights r_e = 2−α, r_ė = 1 the terminal part is homogeneous of
//            degree k = α−1 < 0 (ė: r_e + k = r_ė; sig(ė)^α and sig(e)^β both of weight α = r_ė + k,
//            which is what β = α/(2−α) ensures), its origin finite-time stable (Theorem 1, N4);
//            κ1 ė and κ2 e have weights 1 and 2−α, both above α: higher-degree perturbations
//            (κ1 dz(ė) is even 0 for |ė| ≤ δ),
//            which keep the origin locally finite-time stable (Bhat & Bernstein, "Geometric
//            homogeneity with applications to finite-time stability", MCSS 17, 2005, §7);
//          * both together: every trajectory enters the finite-time region in finite time.
//          The dead band keeps κ1 off the encoders' velocity noise (mm/s, N9: it enters ė) near the
//          origin, where the terminal terms act alone; it does not touch κ2 e (e is integrated, smooth).
//          u̇_n = −C⁻¹M (k+μ) sign(s)   (Theorem 2 drops the minus: N7), integrated every step,
//          so τ = u_eq + u_n is continuous. Anti-windup: u_n of a wheel whose torque was clamped
//          last cycle is not integrated further into the clamp, and |u_n| ≤ un_limit.
//  - PI (baseline, not in the paper): a = −K_p ė − K_i e, the per-channel PI velocity loop with
//          the same model feed-forward, for comparison. Anti-windup: e holds while a wheel is
//          clamped (conditional integration), as any production PI loop does.
// Anti-windup of e for the sliding-mode laws. While a wheel's torque is clamped
// (`saturated`: the magnitude limit or the slew limit, last cycle) the plant does not obey the law,
// ė grows as the clamp allows, and a running ∫ė would store the whole lag, to be "paid back" by an
// overshoot of the opposite sign after the release (2TSM at 20 Nm: 24 mm RMS against PI's 0.07).
// So while clamped e is not integrated but back-calculated from ė onto the law's own sliding-phase
// trajectory (surface_e()): LSM e = −ė/λ, TSM e = −sig(ė/λ)^(1/p) (both: s = 0 exactly), 2TSM
// e = −sig(ė)^(2−α)/c, the trajectory ė = −c^r sig(e)^r of Theorem 1 (N4). Why the convergence
// argument survives: once the clamp releases, the law acts on the unclamped plant again from the
// state (e, ė) it finds, and every convergence result used here holds from any initial state —
// LSM's exponential sliding, TSM's finite-time sliding, and, for 2TSM, the reaching of s = 0 by
// u̇_n = −C⁻¹M(k+μ) sign(s) (Theorem 2) followed by ë + γ1 sig(ė)^α + γ2 sig(e)^β = 0, whose
// origin is globally finite-time stable (homogeneous of negative degree; Bhat & Bernstein,
// "Geometric homogeneity with applications to finite-time stability", MCSS 17, 2005). The
// back-calculation therefore changes only the initial condition at the release, and it chooses
// the best one: for 2TSM exactly the theorem's initial condition, x(0) = e, ẋ(0) = −c^r sig(e)^r,
// from which the sliding phase follows Theorem 1's closed-form trajectory to the origin in
// t_c(e) (eq. 21) with ė never changing sign — no payback of the lag. e stays bounded by the
// physical velocity error (|e| ≤ |ė|^(2−α)/c), so nothing winds up however long the clamp lasts.
// Unclamped cycles integrate e as before: a run that never clamps (the paper case) is unchanged.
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
// The fast form's linear rate λ_s [1/s]: the slow root of x² − κ1 x + κ2 (κ1/2 if complex; dynamic.cpp).
double fast_terminal_rate(double kappa1, double kappa2) noexcept;

// The PI baseline's one default (`ddmr run`, `ddmr compare`, dynamic.pi_kp / pi_ki): K_p = 2p,
// K_i = p², a critically damped double pole at −p on ë + K_p ė + K_i e = M⁻¹ρ, with p = 20 rad/s.
// That is the p of the study's sweep (p = 5 … 80, study/src/compare.cpp) with the lowest RMS
// distance error with 4096-count encoders and 2 ms delay, the realistic case: a higher p tracks
// the ideal-sensor circle better but amplifies the quantisation noise; 20 rad/s is also well below
// the 100 Hz q̈ filter and the 1 kHz loop. (Before: 20 / 100 here, p = 10, while the study used its
// sweep's p = 20: a user's `ddmr run --controller pi` then got another PI than the study's.)
struct DynamicGains {
    double k = 0.8;   // disturbance bound (N7: ‖M⁻¹ρ‖ for LSM/TSM, ‖M⁻¹ρ̇‖ for 2TSM)
    double mu = 0.5;  // μ > 0
    double lsm_lambda = 4.0;
    double tsm_lambda = 4.0;
    double tsm_power = 0.6;     // 3/5
    double tsm_e_floor = 1e-4;  // singularity guard on |e|
    double gamma1 = 4.0;
    double alpha = 0.6;            // 3/5; β and γ2 derived (N4)
    double pi_kp = 40.0;           // [1/s] K_p = 2p, K_i = p² at p = 20 rad/s (below, docs/results.md)
    double pi_ki = 400.0;          // [1/s²]
    double kappa1 = 0.0;           // [1/s]  2TSM fast-terminal linear gain on ė (0 = the paper's form; N7)
    double kappa2 = 0.0;           // [1/s²] 2TSM fast-terminal linear gain on e
    double kappa1_deadband = 0.0;  // [m/s, rad/s] κ1 acts on |ė| beyond this only
    double un_limit_nm = 100.0;    // |u_n| bound per wheel (2TSM anti-windup)
};

struct DynamicOutput {
    Vec2 tau = Vec2::Zero();   // [Nm] (right, left) before limits
    Vec2 s = Vec2::Zero();     // sliding variable per channel
    Vec2 e = Vec2::Zero();     // ∫ velocity error [m, rad]
    Vec2 ed = Vec2::Zero();    // velocity error [m/s, rad/s]
    Vec2 edd = Vec2::Zero();   // acceleration error [m/s², rad/s²]
    Vec2 qdd = Vec2::Zero();   // estimated q̈
    Vec2 u_eq = Vec2::Zero();  // [Nm]
    Vec2 u_n = Vec2::Zero();   // [Nm]
    bool guard_hit = false;    // TSM singularity guard active this cycle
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
    // The 2TSM's anti-windup trajectory's linear rate [1/s] (surface_e(); 0 for the paper's form).
    double fast_rate() const noexcept { return fast_rate_; }
    std::uint64_t guard_hits() const noexcept { return guard_hits_; }

private:
    Vec2 surface_e(const Vec2& ed) const noexcept;  // anti-windup back-calculation (above)
    DynamicLaw law_;
    const Model& model_;
    DynamicGains g_;
    double beta_;
    double gamma2_;
    double fast_rate_;  // λ_s: slow root of x² − κ1 x + κ2 (κ1/2 if complex)
    Vec2 e_ = Vec2::Zero();
    Vec2 u_n_ = Vec2::Zero();
    std::uint64_t guard_hits_ = 0;
};

}  // namespace ddmr::fw
