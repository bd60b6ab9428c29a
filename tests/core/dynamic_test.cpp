// The dynamic laws' formulas (docs/paper-notes.md N7) on hand-picked inputs.
//
// Hand-computed numbers use the paper robot (RobotParams::paper(), docs/paper-notes.md N2):
// R = 0.25 m, L = 1 m, m = 80 kg, I_w = 0.03125 kg m², I = 11.7 kg m², m_c d = 10.5 kg m, so
//   A = m + 2 I_w/R² = 81,  B = I + 2 L² I_w/R² = 12.7,  C⁻¹ = (R/2)[[1, 1/L], [1, −1/L]],
//   C⁻¹M = 0.125 [[81, 12.7], [81, −12.7]] = [[10.125, 1.5875], [10.125, −1.5875]].
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "ddmr/firmware/dynamic.hpp"

using namespace ddmr::fw;

namespace {
const int kNoSat[2] = {0, 0};
// The estimate step's output with q̇ given and q̈ = 0 (the laws' tests need no estimator).
StateEstimate est(const Vec2& qd) { return StateEstimate{qd, Vec2::Zero(), Vec2::Zero()}; }
}  // namespace

TEST(DynamicLaws, LsmMatchesTheFormula) {
    const Model m(RobotParams::paper());
    DynamicGains g;
    DynamicController c(DynamicLaw::lsm, m, g);
    const Vec2 qd(1.0, 0.1), qd_r(1.1, 0.0), qdd_r(0.2, -0.1);
    const DynamicOutput o = c.update(est(qd), qd_r, qdd_r, kNoSat, 1e-3);
    const Vec2 ed = qd - qd_r, e = ed * 1e-3;
    const Vec2 s = ed + 4.0 * e;
    Vec2 a = -4.0 * ed - (g.k + g.mu) * sign(s);
    const Vec2 tau = m.C_inv * m.M * (-m.M_inv * m.V(qd) + qdd_r + a);
    EXPECT_TRUE(o.tau.isApprox(tau, 1e-12));
    EXPECT_TRUE(o.s.isApprox(s, 1e-12));
    // By hand: ė = (−0.1, 0.1), s = ė + 4·ė·dt = (−0.1004, 0.1004), a = −4ė − 1.3 sign(s) = (1.7, −1.7),
    // V = (10.5·0.1², −10.5·0.1·1) = (0.105, −1.05), M(−M⁻¹V + q̈_r + a) = (81·1.9 − 0.105, 12.7·(−1.8) + 1.05)
    // = (153.795, −21.81), τ = 0.125 (153.795 − 21.81, 153.795 + 21.81) = (16.498125, 21.950625) Nm.
    EXPECT_NEAR(o.tau[0], 16.498125, 1e-9);
    EXPECT_NEAR(o.tau[1], 21.950625, 1e-9);
    EXPECT_NEAR(o.s[0], -0.1004, 1e-15);
    EXPECT_NEAR(o.s[1], 0.1004, 1e-15);
}

TEST(DynamicLaws, TsmGuardsTheSingularityAndCountsIt) {
    const Model m(RobotParams::paper());
    DynamicGains g;
    g.tsm_e_floor = 1e-3;
    DynamicController c(DynamicLaw::tsm, m, g);
    // First cycle: e = ė·dt is tiny → the floor is used, the hit counted, output finite.
    const DynamicOutput o = c.update(est(Vec2(0.001, 0.0)), Vec2(0.0, 0.0), Vec2(0, 0), kNoSat, 1e-3);
    EXPECT_TRUE(o.guard_hit);
    EXPECT_EQ(c.guard_hits(), 1u);
    EXPECT_TRUE(std::isfinite(o.tau[0]) && std::isfinite(o.tau[1]));
    const double gain = 4.0 * 0.6 * std::pow(1e-3, -0.4);
    const Vec2 ed(0.001, 0.0);
    const Vec2 s = ed + 4.0 * sig(Vec2(1e-6, 0.0), 0.6);
    const Vec2 a = Vec2(-gain * ed[0], -gain * ed[1]) - (g.k + g.mu) * sign(s);
    const Vec2 tau = m.C_inv_M * (-m.M_inv * m.V(Vec2(0.001, 0)) + a);
    EXPECT_TRUE(o.tau.isApprox(tau, 1e-9));
}

TEST(DynamicLaws, TwoTsmIntegratesTheSwitchingTermWithTheRightSign) {
    const Model m(RobotParams::paper());
    DynamicGains g;
    const double dt = 1e-3;
    DynamicController c(DynamicLaw::twotsm, m, g);
    // Robot faster than asked in v: s_v > 0 → u̇_n = −C⁻¹M(k+μ)sign(s) pushes both wheels down.
    const DynamicOutput o = c.update(est(Vec2(1.0, 0.0)), Vec2(0.5, 0.0), Vec2(0, 0), kNoSat, dt);
    EXPECT_GT(o.s[0], 0.0);
    EXPECT_EQ(o.s[1], 0.0);  // no ω error: sign 0
    // By hand: u_n = −C⁻¹M (1.3, 0) dt = −(10.125, 10.125)·1.3·1e-3 = −0.0131625 Nm on both wheels.
    EXPECT_NEAR(o.u_n[0], -0.0131625, 1e-15);
    EXPECT_NEAR(o.u_n[1], -0.0131625, 1e-15);
    EXPECT_LT(o.u_n[0], 0.0);
    EXPECT_LT(o.u_n[1], 0.0);
    EXPECT_TRUE((o.tau - o.u_eq - o.u_n).norm() < 1e-12);
}

TEST(DynamicLaws, TwoTsmAntiWindupFreezesUnWhileClamped) {
    const Model m(RobotParams::paper());
    DynamicController c(DynamicLaw::twotsm, m, DynamicGains{});
    const int low[2] = {-1, -1};
    DynamicOutput o{};
    for (int i = 0; i < 100; ++i) o = c.update(est(Vec2(1.0, 0.0)), Vec2(0.5, 0.0), Vec2(0, 0), low, 1e-3);
    // Integration would push further down, into the clamp: u_n stays at 0.
    EXPECT_DOUBLE_EQ(o.u_n[0], 0.0);
    EXPECT_DOUBLE_EQ(o.u_n[1], 0.0);
}

TEST(DynamicLaws, ResetClearsIntegralStates) {
    const Model m(RobotParams::paper());
    DynamicController c(DynamicLaw::twotsm, m, DynamicGains{});
    DynamicOutput before{};
    for (int i = 0; i < 10; ++i) before = c.update(est(Vec2(1.0, 0.0)), Vec2(0.5, 0.0), Vec2(0, 0), kNoSat, 1e-3);
    EXPECT_NEAR(before.e[0], 10 * 0.5e-3, 1e-15);  // e and u_n did accumulate
    c.reset();
    // The first step after the reset is the first step of a fresh controller: e = ė dt (q̈ given 0),
    // u_n one step of u̇_n. By hand, ė = (0.1, 0.05): e = (1e-4, 5e-5), s > 0 on
    // both channels, u_n = −C⁻¹M (1.3, 1.3) dt = −((10.125 + 1.5875), (10.125 − 1.5875))·1.3e-3
    // = (−0.01522625, −0.01109875) Nm. Without the reset u_n would be ten steps' worth more.
    const DynamicOutput o = c.update(est(Vec2(0.6, 0.05)), Vec2(0.5, 0.0), Vec2(0, 0), kNoSat, 1e-3);
    EXPECT_NEAR(o.e[0], 1e-4, 1e-15);
    EXPECT_NEAR(o.e[1], 5e-5, 1e-15);
    EXPECT_EQ(o.qdd[0], 0.0);
    EXPECT_EQ(o.qdd[1], 0.0);
    EXPECT_NEAR(o.u_n[0], -0.01522625, 1e-15);
    EXPECT_NEAR(o.u_n[1], -0.01109875, 1e-15);
}

TEST(DynamicLaws, TheStepIsTheCallersDt) {
    // The controller holds no period: the integral advances by the dt of each call.
    const Model m(RobotParams::paper());
    DynamicController c(DynamicLaw::lsm, m, DynamicGains{});
    const Vec2 qd(0.6, 0.0), qd_r(0.5, 0.0);
    c.update(est(qd), qd_r, Vec2(0, 0), kNoSat, 1e-3);
    const DynamicOutput o = c.update(est(qd), qd_r, Vec2(0, 0), kNoSat, 4e-3);
    EXPECT_NEAR(o.e[0], 0.1 * 1e-3 + 0.1 * 4e-3, 1e-15);
}

// Anti-windup of e (issue 14 item 2, dynamic.hpp): while a wheel is clamped e is back-calculated
// onto the law's sliding-phase trajectory, so it cannot wind up however long the clamp lasts.
TEST(DynamicAntiWindup, ClampedEIsOnTheLawsOwnTrajectoryNotTheIntegral) {
    const Model m(RobotParams::paper());
    const DynamicGains g;
    const int sat[2] = {1, 1};
    const Vec2 qd(1.5, -0.2), qd_r(1.0, 0.0);  // ė = (0.5, −0.2)
    for (DynamicLaw law : {DynamicLaw::lsm, DynamicLaw::tsm, DynamicLaw::twotsm}) {
        DynamicController c(law, m, g);
        DynamicOutput o;
        for (int k = 0; k < 2000; ++k) o = c.update(est(qd), qd_r, Vec2::Zero(), sat, 1e-3);  // 2 s clamped
        // Without anti-windup e would be ∫ė = (1.0, −0.4) by now.
        switch (law) {
            case DynamicLaw::lsm:  // e = −ė/λ, s = 0
                EXPECT_NEAR(o.e[0], -0.125, 1e-12);
                EXPECT_NEAR(o.e[1], 0.05, 1e-12);
                EXPECT_NEAR(o.s.norm(), 0.0, 1e-12);
                break;
            case DynamicLaw::tsm:  // e = −sig(ė/λ)^(1/p): (0.125)^(5/3) = 0.03125, (0.05)^(5/3) = 0.0067860
                EXPECT_NEAR(o.e[0], -0.03125, 1e-12);
                EXPECT_NEAR(o.e[1], 0.0067860, 1e-7);
                EXPECT_NEAR(o.s.norm(), 0.0, 1e-12);
                break;
            default: {  // Theorem 1's trajectory ė = −c^r sig(e)^r, c = 1.68, r = 5/7: e = −sig(ė)^1.4 / 1.68
                EXPECT_NEAR(o.e[0], -std::pow(0.5, 1.4) / 1.68, 1e-12);
                EXPECT_NEAR(o.e[0], -0.2255531, 1e-6);  // 0.5^1.4 = 0.3789291
                EXPECT_NEAR(o.e[1], std::pow(0.2, 1.4) / 1.68, 1e-12);
                const double r = 1.0 / 1.4;
                EXPECT_NEAR(-std::pow(1.68, r) * std::copysign(std::pow(std::fabs(o.e[0]), r), o.e[0]), 0.5, 1e-12);
            }
        }
    }
    // PI keeps its conditional integration: e holds at the value before the clamp.
    DynamicController pi(DynamicLaw::pi, m, g);
    pi.update(est(qd), qd_r, Vec2::Zero(), kNoSat, 1e-3);
    const DynamicOutput o = pi.update(est(qd), qd_r, Vec2::Zero(), sat, 1e-3);
    EXPECT_NEAR(o.e[0], 0.5e-3, 1e-15);
}

namespace {
// The controllers' model as the plant (no disturbance), torque clamped to ±limit per wheel, the
// clamp reported the next cycle as the Cycle does. A velocity step of (2 m/s, 1 rad/s) from rest.
// Returns the largest velocity error of the sign opposite the step's (the "payback" of a wound-up
// integral) after the clamp released, and |ė| at the end.
struct StepResult {
    double overshoot = 0.0, final_err = 0.0, clamped_s = 0.0;
};
StepResult clamped_step(DynamicLaw law, double limit_nm) {
    const Model m(RobotParams::paper());
    DynamicGains g;
    g.pi_kp = 40.0;
    g.pi_ki = 400.0;
    DynamicController c(law, m, g);
    const double dt = 1e-3;
    Vec2 qd = Vec2::Zero();
    const Vec2 qd_r(2.0, 1.0);
    int sat[2] = {0, 0};
    StepResult r;
    bool released = false;
    BackwardDifference bd;  // q̈ as the paper scenario estimates it
    for (int k = 0; k < 10000; ++k) {
        const DynamicOutput o = c.update(StateEstimate{qd, bd.update(qd, dt)}, qd_r, Vec2::Zero(), sat, dt);
        Vec2 tau;
        for (int w = 0; w < 2; ++w) {
            tau[w] = std::clamp(o.tau[w], -limit_nm, limit_nm);
            sat[w] = o.tau[w] > limit_nm ? 1 : (o.tau[w] < -limit_nm ? -1 : 0);
        }
        if (sat[0] || sat[1]) {
            r.clamped_s += dt;
        } else if (r.clamped_s > 0.0) {
            released = true;
        }
        if (released) r.overshoot = std::max({r.overshoot, o.ed[0], o.ed[1]});  // ė > 0: beyond the step
        qd += dt * (m.M_inv * (m.V(qd) + m.C * tau));
    }
    r.final_err = (qd - qd_r).norm();
    return r;
}
}  // namespace

// The lag built up under the clamp is not paid back: after the release the velocity error goes
// to zero without crossing over (LSM, TSM: on s = 0; 2TSM: on Theorem 1's trajectory). Without
// the anti-windup ∫ė holds ~1 m·(1 s of lag) and every law overshoots by tens of cm/s.
TEST(DynamicAntiWindup, AClampedStepIsNotPaidBackByAnOvershoot) {
    for (DynamicLaw law : {DynamicLaw::lsm, DynamicLaw::tsm, DynamicLaw::twotsm, DynamicLaw::pi}) {
        // 25 Nm: LSM's and TSM's switching (±16 Nm) fits, the step (~1 s at full torque) does not;
        // 2TSM asks for less (its switching is integrated): 5 Nm clamps it.
        const StepResult r = clamped_step(law, law == DynamicLaw::twotsm ? 5.0 : 25.0);
        SCOPED_TRACE(static_cast<int>(law));
        std::printf("law %d: clamped %.3f s, overshoot %.4f, final |e| %.2e\n", static_cast<int>(law), r.clamped_s,
                    r.overshoot, r.final_err);
        EXPECT_GT(r.clamped_s, 0.3);   // the clamp really held
        EXPECT_LT(r.final_err, 5e-3);  // converged within 10 s (LSM, TSM: to their chattering)
        if (law != DynamicLaw::pi) {
            EXPECT_LT(r.overshoot, 0.02);  // no payback (< 2 % of the step)
        }
    }
}

// The fast terminal form (issue 14, dynamic.hpp, docs/paper-notes.md N4/N7) on the model plant:
// the controller's own model, no disturbance, q̈ = (C⁻¹M)⁻¹ τ − M⁻¹ V(q̇) (so the closed loop is
// ë = −γ1 sig(ė)^α − κ1 dz(ė) − γ2 sig(e)^β − κ2 e + (C⁻¹M)⁻¹ u_n exactly), explicit Euler at 1 kHz.
namespace {
struct PlantRun {
    double settle_s = -1.0;  // first time max(|ė|) and max(|e|) stay below the floor to the end (−1: never)
    double ed_at_1s = 0.0;   // max |ė| at 1 s
    double e_l1 = 0.0;       // ∫ max|e| dt: the position error the lag leaves [m s, rad s]
};
PlantRun run_model_plant(const DynamicGains& g, const Vec2& ed0, double floor, double duration_s) {
    const Model m(RobotParams::paper());
    DynamicController c(DynamicLaw::twotsm, m, g);
    const double dt = 1e-3;
    const Eigen::Matrix2d B = m.C_inv_M.inverse();
    Vec2 qd = ed0;  // q̇_r = 0: ė = q̇
    PlantRun r;
    const int n = static_cast<int>(duration_s / dt + 0.5);
    BackwardDifference bd;  // q̈ as the paper scenario estimates it
    for (int k = 0; k < n; ++k) {
        const DynamicOutput o = c.update(StateEstimate{qd, bd.update(qd, dt)}, Vec2::Zero(), Vec2::Zero(), kNoSat, dt);
        qd += dt * (B * o.tau - m.M_inv * m.V(qd));
        const double t = (k + 1) * dt;
        const bool below = o.ed.cwiseAbs().maxCoeff() < floor && o.e.cwiseAbs().maxCoeff() < floor;
        if (!below) r.settle_s = -1.0;
        else if (r.settle_s < 0.0) r.settle_s = t;
        r.e_l1 += dt * o.e.cwiseAbs().maxCoeff();
        if (k + 1 == 1000) r.ed_at_1s = o.ed.cwiseAbs().maxCoeff();
    }
    return r;
}
DynamicGains fast_gains() {
    DynamicGains g;
    g.kappa1 = 4.0;  // config/paper.yaml
    g.kappa2 = 4.0;
    g.kappa1_deadband = 0.02;
    return g;
}
}  // namespace

TEST(DynamicFastTerminal, ConvergesFromALargeErrorWhereThePaperFormIsSlow) {
    // Kanayama's law 2 m off the path asks for ω_r ≈ 8 rad/s at once (docs/results.md): ė_ω = 8.
    const Vec2 ed0(0.0, 8.0);
    const PlantRun paper = run_model_plant(DynamicGains{}, ed0, 1e-3, 10.0);
    const PlantRun fast = run_model_plant(fast_gains(), ed0, 1e-3, 10.0);
    std::printf(
        "settle to 1e-3: paper %.3f s, fast %.3f s; |ė| at 1 s: paper %.4g, fast %.4g; ∫|e|: paper %.4g, fast %.4g\n",
        paper.settle_s, fast.settle_s, paper.ed_at_1s, fast.ed_at_1s, paper.e_l1, fast.e_l1);
    ASSERT_GT(fast.settle_s, 0.0);
    ASSERT_GT(paper.settle_s, 0.0);
    // Measured: settle 3.88 s vs 4.46 s, |ė| at 1 s 0.59 vs 0.77, ∫|e| 1.08 vs 2.94. ∫|e| is the lag
    // the outer loop sees as position error (the 2 m off-path case: 0.065 mm vs 2.8 mm RMS).
    EXPECT_LT(fast.settle_s, 0.9 * paper.settle_s);
    EXPECT_LT(fast.ed_at_1s, 0.8 * paper.ed_at_1s);
    EXPECT_LT(fast.e_l1, 0.4 * paper.e_l1);
}

TEST(DynamicFastTerminal, NearTheOriginTheTerminalTermsDominateFiniteTimeNotAnExponentialTail) {
    // Exponential convergence at rate λ costs the same time per decade of the floor (ln 10 / λ;
    // the linear part alone: λ_s = 2 1/s, 1.15 s per decade). Finite time: the time to reach a floor
    // tends to the convergence time as the floor → 0, the last decades cost (almost) nothing.
    const Vec2 ed0(0.01, -0.01);
    double t[4];
    const double floors[4] = {1e-3, 1e-4, 1e-5, 1e-6};  // 1e-7: below the 1 kHz discretisation's floor
    for (int i = 0; i < 4; ++i) t[i] = run_model_plant(fast_gains(), ed0, floors[i], 5.0).settle_s;
    std::printf("time to |e|, |ė| < 1e-3..1e-6: %.3f %.3f %.3f %.3f s\n", t[0], t[1], t[2], t[3]);
    for (double x : t) ASSERT_GT(x, 0.0);
    EXPECT_LT(t[3] - t[1], 0.1 * 2.0 * std::log(10.0) / fast_terminal_rate(4.0, 4.0));
    EXPECT_LT(t[3] - t[2], t[2] - t[1]);  // each decade cheaper than the last (measured 0.04 s, 0.02 s)
}

TEST(DynamicFastTerminal, AntiWindupSolvesTheFastTrajectory) {
    // Clamped: e = −sig(a) with c^r a^r + λ_s a = |ė| (dynamic.cpp, surface_e()); κ = 4, 4: λ_s = 2.
    EXPECT_DOUBLE_EQ(fast_terminal_rate(4.0, 4.0), 2.0);
    EXPECT_NEAR(fast_terminal_rate(10.0, 16.0), 2.0, 1e-12);  // roots 2 and 8: the slow one
    EXPECT_DOUBLE_EQ(fast_terminal_rate(2.0, 4.0), 1.0);      // complex: κ1/2
    const Model m(RobotParams::paper());
    const int sat[2] = {1, -1};
    const double c = 1.68, r = 1.0 / 1.4, cr = std::pow(c, r);
    for (double a : {1e-9, 1e-4, 0.02, 0.5, 8.0}) {
        DynamicController ctl(DynamicLaw::twotsm, m, fast_gains());
        const DynamicOutput o = ctl.update(est(Vec2(a, -a)), Vec2::Zero(), Vec2::Zero(), sat, 1e-3);
        const double z = -o.e[0];
        EXPECT_GT(z, 0.0);
        EXPECT_DOUBLE_EQ(o.e[1], z);  // odd in ė
        EXPECT_NEAR(cr * std::pow(z, r) + 2.0 * z, a, 1e-12 * a) << a;
        EXPECT_LT(z, std::pow(a, 1.4) / c);  // inside the paper curve's |e|
    }
}
