// ddmr/firmware/estimator.hpp — how the inner loop learns q̇ and q̈ (the "estimate" step).
//
// The sliding-mode laws need the velocity error ė and, for 2TSM, the acceleration error ë
// (docs/paper-notes.md N5). Which estimator supplies q̇ and q̈ (and a disturbance estimate) is a
// configuration choice (`estimator.inner`), so the study can compare them side by side
// (docs/estimation.md describes the three, the choices and the literature):
//  - backward_difference: q̇ as the drives report it (their own velocity estimate, the odometry's),
//    q̈ a first-order low-pass of its backward difference (BackwardDifference). The paper's
//    assumption of ideal sensors; the default.
//  - eso: a model-based extended-state observer per body channel (ExtendedStateObserver), fed by
//    the encoder ANGLES (the body positions s = R(φR+φL)/2, ψ = R(φR−φL)/(2L)), driven by the
//    applied torque through the model, q̈ = M⁻¹(V(q̇) + Cτ) + d, with the disturbance d as an
//    extended state; the feedback delay is compensated by predicting from each sample's time to
//    the cycle's with the stored applied torques (TorqueHistory).
//  - levant: Levant's robust exact differentiator of order 2 on the body positions
//    (LevantDifferentiator), the model-free alternative, predicted to the cycle's time by z₂·age.
// Every class here is allocation-free, O(1) (bounded loops only), noexcept.
#pragma once

#include <array>
#include <cstdint>

#include "ddmr/firmware/model.hpp"
#include "ddmr/firmware/types.hpp"

namespace ddmr::fw {

enum class InnerEstimator : std::uint8_t { backward_difference, eso, levant };

// Gains of the estimators (`estimator:` keys, config/paper.yaml).
struct EstimatorGains {
    double accel_filter_hz = 100.0;       // backward_difference: q̈ low-pass cut-off (dynamic.accel_filter_hz)
    double eso_bandwidth_v_rad_s = 30.0;  // eso: ω₀ of the v channel, its triple pole (bandwidth parameterisation)
    double eso_bandwidth_w_rad_s = 40.0;  // eso: ω₀ of the ω channel
    double levant_l_v_m_s3 = 500.0;       // levant: L of the v channel, a bound on |d³s/dt³| [m/s³]
    double levant_l_w_rad_s3 = 500.0;     // levant: L of the ω channel, a bound on |d³ψ/dt³| [rad/s³]
};

// What the estimators give the laws, at the cycle's time.
struct StateEstimate {
    Vec2 qd = Vec2::Zero();   // q̇ = (v, ω) [m/s, rad/s]
    Vec2 qdd = Vec2::Zero();  // q̈ [m/s², rad/s²]
    Vec2 d = Vec2::Zero();    // disturbance acceleration M⁻¹ρ (eso; 0 otherwise) [m/s², rad/s²]
    Vec2 pos = Vec2::Zero();  // body positions (s, ψ) [m, rad] at the same time (eso, levant: the
                              // filtered, predicted encoder positions; backward_difference: unset)
};

// q̈ₖ = a q̈ₖ₋₁ + (1−a)(q̇ₖ − q̇ₖ₋₁)/h, a = exp(−2π f_c dt) (N5), h the samples' own interval.
// (Until #14 this lived inside DynamicController; moved here bit for bit.)
class BackwardDifference {
public:
    explicit BackwardDifference(double cutoff_hz = 100.0) noexcept : fc_(cutoff_hz) {}
    void reset() noexcept {
        qdd_.setZero();
        first_ = true;
    }
    // `dt_s` the loop period; `sample_dt_s` the interval between this velocity sample and the
    // previous one: < 0 = dt_s (in step with the cycle); 0 = no new sample (the estimate holds).
    const Vec2& update(const Vec2& qd, double dt_s, double sample_dt_s = -1.0) noexcept;
    const Vec2& qdd() const noexcept { return qdd_; }

private:
    double fc_;
    double a_dt_ = 0.0;  // [s] the dt a_ belongs to (0: none yet)
    double a_ = 0.0;
    Vec2 prev_ = Vec2::Zero();
    Vec2 qdd_ = Vec2::Zero();
    bool first_ = true;
};

// The torques applied (written) at the last cycles, each holding until the next (zero-order
// hold, as the drives apply them): the observer's input between a delayed sample and now.
class TorqueHistory {
public:
    static constexpr std::size_t kCapacity = 32;  // > supervisor.feedback_timeout_cycles (app_config.cpp refuses more)
    void reset() noexcept { n_ = 0; }
    void push(std::int64_t t_ns, const Vec2& tau) noexcept;
    // The torque in effect at t_ns (zero before the first entry; the oldest kept if older).
    Vec2 at(std::int64_t t_ns) const noexcept;
    // The first change after t_ns (INT64_MAX if none).
    std::int64_t next_change(std::int64_t t_ns) const noexcept;
    std::size_t size() const noexcept { return n_ < kCapacity ? static_cast<std::size_t>(n_) : kCapacity; }

private:
    struct Entry {
        std::int64_t t_ns;
        Vec2 tau;
    };
    std::array<Entry, kCapacity> e_{};
    std::uint64_t n_ = 0;  // entries written
};

// Linear extended-state observer per channel (Han 2009; bandwidth parameterisation, Gao 2003;
// docs/estimation.md),
// discretised exactly for the plant's zero-order-held torque and implemented as a *current*
// estimator (Miklosovic, Radke & Gao 2006, "Discrete implementation and generalization of the
// extended state observer", ACC): state x = (p, q̇, d) per channel, model
//   ṗ = q̇,  q̈ = M⁻¹(V(q̇) + Cτ) + d,  ḋ = 0,
// prediction over h with the stored torques, correction with y = p (the encoder's body position):
//   x ← x + ℓ (y − p),  ℓ = (1−β³, 3(1−β)²(1+β)/(2h), (1−β)³/h²),  β = exp(−ω₀ h),
// which places the three eigenvalues of the error dynamics (I − ℓc)Φ(h) at β (the continuous
// observer's triple pole −ω₀). It is the steady-state Kalman filter of a random-walk disturbance
// with the process/measurement noise ratio that gives those poles. Accuracy (Guo & Zhao 2011, "On
// the convergence of an extended state observer for nonlinear systems with uncertainty", Syst.
// Control Lett. 60(6); Zheng, Gao & Gao 2012, "On validation of extended state observer through
// analysis and experimentation", JDSMC 134(2)): with |ḋ| ≤ D the steady error is
// |d̃| ≲ c₃D/ω₀, |q̇̃| ≲ c₂D/ω₀², |p̃| ≲ c₁D/ω₀³; for the triple pole a ramp disturbance gives
// exactly p̃ = D/ω₀³, q̇̃ = 3D/ω₀², d̃ = 3D/ω₀ in the continuous limit. Measurement noise of size ε
// enters q̇ linearly in ε and growing with ω₀ (≈ ω₀^{3/2} for white noise). The feedback delay: the state lives at the newest
// sample's time; each cycle predicts it to the cycle's time through the model with the torques
// applied meanwhile (a Smith-predictor-like open-loop prediction, exact for the nominal model).
class ExtendedStateObserver {
public:
    // ω₀ per channel (v, ω) [rad/s]; the second form gives both channels one.
    ExtendedStateObserver(const Model& model, double w0_v_rad_s, double w0_w_rad_s) noexcept
        : model_(model), w0_{w0_v_rad_s, w0_w_rad_s} {}
    ExtendedStateObserver(const Model& model, double w0_rad_s) noexcept
        : ExtendedStateObserver(model, w0_rad_s, w0_rad_s) {}
    void reset() noexcept {
        init_ = false;
        hist_.reset();
    }
    // The torque written at t_ns (after the limits); it holds until the next.
    void applied(std::int64_t t_ns, const Vec2& tau) noexcept { hist_.push(t_ns, tau); }
    // A sample of the body positions `pos` (s [m], ψ [rad]) taken at `sample_ns` (`fresh`: a new
    // one; a repeated sample is not corrected twice); `qd0` the body velocity to start from
    // (first call only). Returns the estimate predicted to `now_ns`.
    StateEstimate update(const Vec2& pos, std::int64_t sample_ns, bool fresh, std::int64_t now_ns,
                         const Vec2& qd0) noexcept;
    // The correction gains for a sample interval h [s] (above); exposed for the tests.
    static void gains(double w0, double h, double out[3]) noexcept;
    const Model& model() const noexcept { return model_; }
    // The state at the sample time (tests).
    const Vec2& position() const noexcept { return p_; }
    const Vec2& velocity() const noexcept { return v_; }
    const Vec2& disturbance() const noexcept { return d_; }

private:
    // Advance (p, v) from t0 to t1 with the stored torques, d held.
    void propagate(Vec2& p, Vec2& v, const Vec2& d, std::int64_t t0, std::int64_t t1) const noexcept;
    Model model_;
    double w0_[2];
    TorqueHistory hist_;
    bool init_ = false;
    std::int64_t t_ns_ = 0;  // the time the state belongs to (the last corrected sample's)
    Vec2 p_ = Vec2::Zero(), v_ = Vec2::Zero(), d_ = Vec2::Zero();
    double h_cached_ = -1.0;
    double l_[2][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};  // per channel
};

// Levant's robust exact differentiator of order n = 2 (Levant 2003, "Higher-order sliding modes,
// differentiation and output-feedback control", Int. J. Control 76(9/10)), non-recursive form,
// λ = (λ₀, λ₁, λ₂) = (1.1, 2.12, 2) (Levant 2003's recursive 1.1, 1.5, 2: λ₁ = 1.5·√2), in the
// homogeneous discrete form of Livne & Levant 2014 ("Proper discretization of homogeneous
// differentiators", Automatica 50(8)), which keeps the Taylor term of z₂ in z₀ and so keeps the
// continuous differentiator's accuracy without discretisation chattering beyond it:
//   σ = z₀ − f,
//   z₀ ← z₀ + τ(−λ₂ L^{1/3}|σ|^{2/3} sign σ + z₁) + τ²/2 z₂
//   z₁ ← z₁ + τ(−λ₁ L^{2/3}|σ|^{1/3} sign σ + z₂)
//   z₂ ← z₂ − τ λ₀ L sign σ
// Accuracy (Levant 2003, Thm 7; Livne & Levant 2014): with |f⁽³⁾| ≤ L, sampling step τ and no
// noise, |zᵢ − f⁽ⁱ⁾| ≤ μᵢ L τ^{3−i}; with noise of size ε, |zᵢ − f⁽ⁱ⁾| ≤ νᵢ L^{i/3} ε^{(3−i)/3}.
// One differentiator per channel (v: f = s, ω: f = ψ).
class LevantDifferentiator {
public:
    LevantDifferentiator(double l_v, double l_w) noexcept : L_{l_v, l_w} {}
    void reset() noexcept { init_ = false; }
    // As ExtendedStateObserver::update; prediction to now: q̇ = z₁ + z₂·(now − t_z), q̈ = z₂, where
    // t_z is the time z belongs to: one sample interval after the newest sample (a step with the
    // sample fₖ gives z at tₖ₊₁, Livne & Levant 2014).
    StateEstimate update(const Vec2& pos, std::int64_t sample_ns, bool fresh, std::int64_t now_ns,
                         const Vec2& qd0) noexcept;
    // One step of a single channel of step τ > 0 (tests drive the channel directly).
    static void step(double z[3], double f, double L, double tau) noexcept;
    const double* z(int channel) const noexcept { return z_[channel]; }

private:
    double L_[2];
    bool init_ = false;
    std::int64_t t_ns_ = 0;         // the time z belongs to
    std::int64_t t_sample_ns_ = 0;  // the newest sample's
    double z_[2][3] = {{0, 0, 0}, {0, 0, 0}};
};

// The body positions (s [m], ψ [rad]) from the accumulated wheel angles (paper eq. 5 integrated).
inline Vec2 body_positions(const Model& m, double angle_r_rad, double angle_l_rad) noexcept {
    return m.wheels_to_body(angle_r_rad, angle_l_rad);
}

}  // namespace ddmr::fw
