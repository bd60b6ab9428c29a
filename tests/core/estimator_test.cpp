// The inner loop's estimators (estimator.hpp, docs/estimation.md) on analytic signals: each
// against the accuracy law of its literature, as a scaling (halve the step, grow the noise) and
// as a size, so a wrong gain, sign or discretisation fails.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/firmware/estimator.hpp"

using namespace ddmr::fw;

namespace {

constexpr std::int64_t kMs = 1'000'000;

// --- backward difference (moved out of DynamicController, N5) ---

TEST(BackwardDifference, ConvergesToAConstantAccelerationAndHoldsWithoutANewSample) {
    BackwardDifference bd(100.0);
    const double dt = 1e-3;
    Vec2 qdd;
    for (int k = 0; k < 200; ++k) qdd = bd.update(Vec2(0.5 * k * dt, -2.0 * k * dt), dt);
    EXPECT_NEAR(qdd[0], 0.5, 1e-9);
    EXPECT_NEAR(qdd[1], -2.0, 1e-9);
    // no new sample (sample_dt 0): the estimate holds instead of seeing a zero difference
    const Vec2 held = bd.update(Vec2(0.5 * 199 * dt, -2.0 * 199 * dt), dt, 0.0);
    EXPECT_EQ(held[0], qdd[0]);
    // a sample two periods later: the difference over its own interval, not over dt
    const Vec2 two = bd.update(Vec2(0.5 * 201 * dt, -2.0 * 201 * dt), dt, 2 * dt);
    EXPECT_NEAR(two[0], 0.5, 1e-9);
    bd.reset();
    EXPECT_EQ(bd.update(Vec2(7.0, 7.0), dt)[0], 0.0);  // first sample after a reset: no difference
}

// --- torque history ---

TEST(TorqueHistory, TheTorqueInEffectAndTheNextChange) {
    TorqueHistory h;
    EXPECT_EQ(h.at(5)[0], 0.0);  // nothing written: zero torque
    for (int k = 0; k < 40; ++k) h.push(k * kMs, Vec2(k, -k));
    EXPECT_EQ(h.size(), TorqueHistory::kCapacity);
    EXPECT_EQ(h.at(39 * kMs + 1)[0], 39.0);
    EXPECT_EQ(h.at(20 * kMs + 500)[0], 20.0);
    EXPECT_EQ(h.at(20 * kMs)[1], -20.0);
    EXPECT_EQ(h.next_change(20 * kMs), 21 * kMs);
    EXPECT_EQ(h.next_change(39 * kMs), INT64_MAX);
    EXPECT_EQ(h.at(0)[0], 8.0);  // older than kept (40 − 32 = 8): the oldest kept
}

// --- extended-state observer ---

// det(zI − X) = z³ − c₂z² + c₁z − c₀ of a 3×3 X: c₂ = trace, c₁ = sum of principal minors, c₀ = det.
struct CharPoly {
    double c2, c1, c0;
};
CharPoly char_poly(const double X[3][3]) {
    const double tr = X[0][0] + X[1][1] + X[2][2];
    const double m = (X[0][0] * X[1][1] - X[0][1] * X[1][0]) + (X[0][0] * X[2][2] - X[0][2] * X[2][0]) +
                     (X[1][1] * X[2][2] - X[1][2] * X[2][1]);
    const double det = X[0][0] * (X[1][1] * X[2][2] - X[1][2] * X[2][1]) -
                       X[0][1] * (X[1][0] * X[2][2] - X[1][2] * X[2][0]) +
                       X[0][2] * (X[1][0] * X[2][1] - X[1][1] * X[2][0]);
    return {tr, m, det};
}

TEST(ExtendedStateObserver, GainsPlaceTheErrorDynamicsTriplePoleAtExpMinusW0h) {
    for (double w0h : {0.01, 0.05, 0.3}) {
        const double h = 1e-3, w0 = w0h / h;
        double l[3];
        ExtendedStateObserver::gains(w0, h, l);
        // (I − ℓc)Φ(h), Φ = [[1, h, h²/2], [0, 1, h], [0, 0, 1]], c = (1, 0, 0)
        const double P[3][3] = {{1, h, h * h / 2}, {0, 1, h}, {0, 0, 1}};
        double X[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) X[i][j] = P[i][j] - l[i] * P[0][j];
        const CharPoly p = char_poly(X);
        const double b = std::exp(-w0h);
        EXPECT_NEAR(p.c2, 3 * b, 1e-12) << w0h;
        EXPECT_NEAR(p.c1, 3 * b * b, 1e-9) << w0h;
        EXPECT_NEAR(p.c0, b * b * b, 1e-12) << w0h;
    }
}

// The v channel of the paper robot with equal wheel torques (ω ≡ 0, so V ≡ 0): q̈ = 2τ/(R A) + d(t).
struct Channel {
    Model m{RobotParams::paper()};
    double a_tau(double tau) const { return 2.0 * tau / (m.p.wheel_radius_m * m.p.A()); }
};

struct EsoRun {
    double err_p = 0, err_v = 0, err_d = 0;  // at the end (steady state), estimate − truth
    double rms_v = 0;                        // RMS of the velocity error over the second half
};

// d(t) = D t (a ramp disturbance, |ḋ| = D), torque τ₀ held; samples every h, optionally quantised to q.
EsoRun run_eso_ramp(double w0, double D, double q, double seconds = 4.0, double h = 1e-3) {
    Channel c;
    ExtendedStateObserver eso(c.m, w0);
    const double tau0 = 2.0, a0 = c.a_tau(tau0);
    const int n = static_cast<int>(seconds / h);
    EsoRun r;
    double sum = 0;
    int cnt = 0;
    for (int k = 0; k <= n; ++k) {
        const double t = k * h;
        const double p = a0 * t * t / 2 + D * t * t * t / 6, v = a0 * t + D * t * t / 2, d = D * t;
        const double y = q > 0 ? q * std::floor(p / q) : p;
        const std::int64_t tn = k * kMs * static_cast<std::int64_t>(h / 1e-3 + 0.5);
        const StateEstimate e = eso.update(Vec2(y, 0.0), tn, true, tn, Vec2::Zero());
        eso.applied(tn, Vec2(tau0, tau0));
        r.err_p = eso.position()[0] - p;
        r.err_v = e.qd[0] - v;
        r.err_d = e.d[0] - d;
        if (k > n / 2) {
            sum += r.err_v * r.err_v;
            ++cnt;
        }
    }
    r.rms_v = std::sqrt(sum / cnt);
    return r;
}

TEST(ExtendedStateObserver, RampDisturbanceErrorsFollowTheBandwidthLaws) {
    // Continuous limit of the triple pole: p̃ = D/ω₀³, q̇̃ = 3D/ω₀², d̃ = 3D/ω₀ (lagging: estimate below).
    const double D = 0.5;
    for (double w0 : {20.0, 40.0, 80.0}) {
        const EsoRun r = run_eso_ramp(w0, D, 0.0);
        EXPECT_NEAR(r.err_d, -3 * D / w0, 0.1 * 3 * D / w0) << w0;
        EXPECT_NEAR(r.err_v, -3 * D / (w0 * w0), 0.1 * 3 * D / (w0 * w0)) << w0;
        EXPECT_NEAR(r.err_p, -D / (w0 * w0 * w0), 0.15 * D / (w0 * w0 * w0)) << w0;
    }
    // a constant disturbance (D = 0, offset in the model's torque) is estimated without error
    const EsoRun z = run_eso_ramp(40.0, 0.0, 0.0);
    EXPECT_NEAR(z.err_v, 0.0, 1e-9);
    EXPECT_NEAR(z.err_d, 0.0, 1e-7);
}

TEST(ExtendedStateObserver, QuantisationErrorScalesWithTheStepAndTheBandwidth) {
    // A linear observer: the velocity error from quantisation noise is proportional to its size,
    // and grows with the bandwidth (roughly ω₀^{3/2} for a white-noise model of the error).
    const double q = 2 * 3.14159265358979 / 4096 * 0.25 / 2;  // one count of one wheel in s [m]
    const EsoRun a = run_eso_ramp(40.0, 0.0, q), b = run_eso_ramp(40.0, 0.0, 4 * q);
    const double ratio = b.rms_v / a.rms_v;
    EXPECT_GT(ratio, 3.0);
    EXPECT_LT(ratio, 5.0);
    const EsoRun fast = run_eso_ramp(160.0, 0.0, q);
    EXPECT_GT(fast.rms_v / a.rms_v, 3.0);  // 4× the bandwidth: ≥ 3× the noise (4^{3/2} = 8 white)
    // and small in absolute terms: far below the drive PLL's ≈ 0.05 rad/s · R = 0.0125 m/s at 4096 cpr
    EXPECT_LT(a.rms_v, 1e-3);
}

TEST(ExtendedStateObserver, PredictsADelayedSampleToNowWithTheStoredTorques) {
    // Torque steps every 50 ms; samples 2 ms old. The prediction to now must remove the lag v̇·age
    // that the delayed estimate carries.
    Channel c;
    ExtendedStateObserver eso(c.m, 40.0);
    const std::int64_t age = 2 * kMs;
    double p = 0, v = 0;
    std::vector<double> vs, ps;  // truth at every ms
    double worst_pred = 0, worst_lag = 0;
    for (int k = 0; k < 3000; ++k) {
        const double tau = (k / 50) % 2 == 0 ? 8.0 : -6.0;
        ps.push_back(p);
        vs.push_back(v);
        const std::int64_t now = k * kMs;
        if (k >= 2) {
            const StateEstimate e = eso.update(Vec2(ps[k - 2], 0.0), now - age, true, now, Vec2::Zero());
            if (k > 1000) {
                worst_pred = std::max(worst_pred, std::fabs(e.qd[0] - v));
                worst_lag = std::max(worst_lag, std::fabs(vs[k - 2] - v));
            }
        }
        eso.applied(now, Vec2(tau, tau));
        const double a = c.a_tau(tau);  // exact over the ms (constant acceleration)
        p += v * 1e-3 + 0.5 * a * 1e-6;
        v += a * 1e-3;
    }
    EXPECT_GT(worst_lag, 1e-3);               // 2 ms × |a| ≈ 1.6 mm/s of lag uncompensated
    EXPECT_LT(worst_pred, 0.02 * worst_lag);  // the model prediction removes it (exact model)
}

// --- Levant's differentiator (Livne & Levant 2014 discretisation) ---

struct LevantRun {
    double e[3] = {0, 0, 0};  // max |zᵢ − f⁽ⁱ⁾| after the transient
};

// f = A sin(Ω t) (|f'''| = AΩ³ ≤ L), step τ, optional quantisation q of the samples.
LevantRun run_levant(double tau, double q, double L = 2.0, double seconds = 20.0) {
    const double A = 1.0, W = 1.0;
    double z[3] = {0.0, A * W, 0.0};
    LevantRun r;
    const int n = static_cast<int>(seconds / tau);
    for (int k = 1; k <= n; ++k) {
        const double t = k * tau;
        const double f = A * std::sin(W * t);
        LevantDifferentiator::step(z, q > 0 ? q * std::floor(f / q) : f, L, tau);
        // the step with the sample at t gives the estimate at t + τ (the next sample's time)
        const double tn = t + tau;
        if (tn > seconds / 2) {
            r.e[0] = std::max(r.e[0], std::fabs(z[0] - A * std::sin(W * tn)));
            r.e[1] = std::max(r.e[1], std::fabs(z[1] - A * W * std::cos(W * tn)));
            r.e[2] = std::max(r.e[2], std::fabs(z[2] + A * W * W * std::sin(W * tn)));
        }
    }
    return r;
}

TEST(LevantDifferentiator, WithoutNoiseTheErrorsScaleAsTauToTheThreeMinusI) {
    // |zᵢ − f⁽ⁱ⁾| ≤ μᵢ L τ^{3−i}: halving τ divides e₀ by 8, e₁ by 4, e₂ by 2.
    const LevantRun a = run_levant(0.02, 0.0), b = run_levant(0.01, 0.0);
    EXPECT_NEAR(std::log2(a.e[0] / b.e[0]), 3.0, 0.2);
    EXPECT_NEAR(std::log2(a.e[1] / b.e[1]), 2.0, 0.2);
    EXPECT_NEAR(std::log2(a.e[2] / b.e[2]), 1.0, 0.2);
    // and the sizes: μᵢ of a few units (measured ≈ 5.4, 4.9, 3.3 at L = 2, τ = 0.01)
    const double L = 2.0, t = 0.01;
    EXPECT_LT(b.e[0], 8.0 * L * t * t * t);
    EXPECT_LT(b.e[1], 8.0 * L * t * t);
    EXPECT_LT(b.e[2], 5.0 * L * t);
    EXPECT_GT(b.e[2], 1.0 * L * t);  // the discrete sliding mode's own ripple on z₂: not zero
}

TEST(LevantDifferentiator, WithQuantisationTheErrorsScaleAsEpsilonToTheThreeMinusIOverThree) {
    // |zᵢ − f⁽ⁱ⁾| ≤ νᵢ L^{i/3} ε^{(3−i)/3}: ε × 64 multiplies e₁ by 64^{2/3} = 16, e₂ by 64^{1/3} = 4.
    const double tau = 1e-4;  // fine sampling: the noise term dominates the τ term
    const LevantRun a = run_levant(tau, 1e-5, 2.0, 12.0), b = run_levant(tau, 64e-5, 2.0, 12.0);
    EXPECT_NEAR(std::log2(b.e[1] / a.e[1]), 4.0, 1.0);
    EXPECT_NEAR(std::log2(b.e[2] / a.e[2]), 2.0, 0.8);
}

TEST(LevantDifferentiator, BodyChannelsPredictTheVelocityToNow) {
    LevantDifferentiator lev(20.0, 20.0);
    // a constant acceleration in v: s = t²/2, sampled 2 ms late; the prediction z₁ + z₂·age ≈ v(now)
    StateEstimate e;
    for (int k = 2; k < 3000; ++k) {
        const double ts = (k - 2) * 1e-3;
        e = lev.update(Vec2(ts * ts / 2, 0.0), (k - 2) * kMs, true, k * kMs, Vec2::Zero());
    }
    EXPECT_NEAR(e.qdd[0], 1.0, 0.05);
    EXPECT_NEAR(e.qd[0], 2.999, 2e-3);  // v(now) = 2.999 s·1 m/s², not the sample's 2.997
    EXPECT_NEAR(e.qd[1], 0.0, 1e-9);
}

TEST(LevantDifferentiator, AMissedSampleDoesNotKickTheEstimate) {
    // A ramp s = v·t at 1 m/s sampled every 1 ms, one sample missing at 2 s. The state belongs to
    // one interval past the newest sample; the sample after the gap is 2 ms later. Compared at the
    // wrong time, z₀ would be off by v·1 ms = 1 mm and z₁, z₂ kicked by it (measured without the
    // Taylor step: 5.0 mm/s, 0.24 m/s²); compared at the right time only the one double-length step
    // of the discrete sliding mode remains (measured 0.066 mm/s, 0.044 m/s²).
    LevantDifferentiator lev(20.0, 20.0);
    double worst_v = 0.0, worst_a = 0.0;
    for (int k = 0; k < 3000; ++k) {
        if (k == 2000) continue;  // the missed sample
        const double t = k * 1e-3;
        const StateEstimate e = lev.update(Vec2(t, 0.0), k * kMs, true, k * kMs, Vec2(1.0, 0.0));
        if (k > 1000) {
            worst_v = std::max(worst_v, std::fabs(e.qd[0] - 1.0));
            worst_a = std::max(worst_a, std::fabs(e.qdd[0]));
        }
    }
    EXPECT_LT(worst_v, 5e-4);
    EXPECT_LT(worst_a, 0.1);
}

}  // namespace
