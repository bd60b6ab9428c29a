#include "ddmr/firmware/estimator.hpp"

#include <cmath>
#include <limits>

namespace ddmr::fw {

const Vec2& BackwardDifference::update(const Vec2& qd, double dt, double sample_dt_s) noexcept {
    if (dt != a_dt_) {
        a_ = std::exp(-2.0 * 3.14159265358979323846 * fc_ * dt);
        a_dt_ = dt;
    }
    if (first_) {
        prev_ = qd;
        first_ = false;
    }
    if (sample_dt_s != 0.0) {  // 0: no new sample, hold
        const double h = sample_dt_s > 0.0 ? sample_dt_s : dt;
        const Vec2 diff = (qd - prev_) / h;
        prev_ = qd;
        qdd_ = a_ * qdd_ + (1.0 - a_) * diff;
    }
    return qdd_;
}

void TorqueHistory::push(std::int64_t t_ns, const Vec2& tau) noexcept {
    e_[n_ % kCapacity] = Entry{t_ns, tau};
    ++n_;
}

Vec2 TorqueHistory::at(std::int64_t t_ns) const noexcept {
    const std::size_t n = size();
    if (n == 0) return Vec2::Zero();
    // Newest first; bounded by the capacity.
    for (std::size_t i = 0; i < n; ++i) {
        const Entry& e = e_[(n_ - 1 - i) % kCapacity];
        if (e.t_ns <= t_ns) return e.tau;
    }
    return n_ > kCapacity ? e_[(n_ - n) % kCapacity].tau : Vec2::Zero();  // older than kept / before the first
}

std::int64_t TorqueHistory::next_change(std::int64_t t_ns) const noexcept {
    const std::size_t n = size();
    std::int64_t next = std::numeric_limits<std::int64_t>::max();
    for (std::size_t i = 0; i < n; ++i) {
        const Entry& e = e_[(n_ - 1 - i) % kCapacity];
        if (e.t_ns <= t_ns) break;
        next = e.t_ns;
    }
    return next;
}

void ExtendedStateObserver::gains(double w0, double h, double out[3]) noexcept {
    const double b = std::exp(-w0 * h);
    const double c = 1.0 - b;
    out[0] = 1.0 - b * b * b;
    out[1] = 1.5 * c * c * (1.0 + b) / h;
    out[2] = c * c * c / (h * h);
}

void ExtendedStateObserver::propagate(Vec2& p, Vec2& v, const Vec2& d, std::int64_t t0,
                                      std::int64_t t1) const noexcept {
    // Piecewise: one segment per torque held over [t0, t1] (at most the history's length + 1).
    std::int64_t t = t0;
    for (std::size_t guard = 0; t < t1 && guard <= TorqueHistory::kCapacity; ++guard) {
        std::int64_t te = hist_.next_change(t);
        if (te > t1) te = t1;
        const double tau = static_cast<double>(te - t) * 1e-9;
        const Vec2 a = model_.acceleration(v, hist_.at(t), Vec2::Zero()) + d;  // V frozen over the segment
        p += v * tau + 0.5 * tau * tau * a;
        v += tau * a;
        t = te;
    }
}

StateEstimate ExtendedStateObserver::update(const Vec2& pos, std::int64_t sample_ns, bool fresh, std::int64_t now_ns,
                                            const Vec2& qd0) noexcept {
    if (!init_) {
        p_ = pos;
        v_ = qd0;
        d_.setZero();
        t_ns_ = sample_ns;
        init_ = true;
    } else if (fresh && sample_ns > t_ns_) {
        // predict to the sample, then correct with it (current estimator)
        const double h = static_cast<double>(sample_ns - t_ns_) * 1e-9;
        if (h != h_cached_) {
            gains(w0_[0], h, l_[0]);
            gains(w0_[1], h, l_[1]);
            h_cached_ = h;
        }
        propagate(p_, v_, d_, t_ns_, sample_ns);
        const Vec2 r = pos - p_;
        for (int i = 0; i < 2; ++i) {
            p_[i] += l_[i][0] * r[i];
            v_[i] += l_[i][1] * r[i];
            d_[i] += l_[i][2] * r[i];
        }
        t_ns_ = sample_ns;
    }
    // predict from the sample's time to now (the delay), without taking it into the state
    StateEstimate o;
    Vec2 p = p_;
    o.qd = v_;
    if (now_ns > t_ns_) propagate(p, o.qd, d_, t_ns_, now_ns);
    o.pos = p;
    o.d = d_;
    o.qdd = model_.acceleration(o.qd, hist_.at(now_ns), Vec2::Zero()) + d_;
    return o;
}

void LevantDifferentiator::step(double z[3], double f, double L, double tau) noexcept {
    constexpr double l0 = 1.1, l1 = 2.12, l2 = 2.0;  // Levant 2003, n = 2 (non-recursive form)
    const double s = z[0] - f;
    const double as = std::fabs(s);
    const double sg = s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0);
    const double c = std::cbrt(as);  // |σ|^{1/3}
    const double z0 = z[0] + tau * (-l2 * std::cbrt(L) * c * c * sg + z[1]) + 0.5 * tau * tau * z[2];
    const double z1 = z[1] + tau * (-l1 * std::cbrt(L * L) * c * sg + z[2]);
    const double z2 = z[2] - tau * l0 * L * sg;
    z[0] = z0;
    z[1] = z1;
    z[2] = z2;
}

StateEstimate LevantDifferentiator::update(const Vec2& pos, std::int64_t sample_ns, bool fresh, std::int64_t now_ns,
                                           const Vec2& qd0) noexcept {
    if (!init_) {
        for (int c = 0; c < 2; ++c) {
            z_[c][0] = pos[c];
            z_[c][1] = qd0[c];
            z_[c][2] = 0.0;
        }
        t_ns_ = t_sample_ns_ = sample_ns;
        init_ = true;
    } else if (fresh && sample_ns > t_sample_ns_) {
        // The step with the sample at tₖ gives z at tₖ + τ (the next sample's time, τ the last
        // interval): the state is one interval ahead of the newest sample.
        const std::int64_t h = sample_ns - t_sample_ns_;
        const double tau = static_cast<double>(h) * 1e-9;
        // The state is at t_ns_ (the time the last interval predicted); this sample is at
        // sample_ns. Any difference (a missed sample, receive-time jitter) is taken out by the
        // state's own Taylor step first, so the correction compares z₀ and f at the same time
        // (0 in step with the schedule: the lock-step figures are unchanged).
        const double shift = static_cast<double>(sample_ns - t_ns_) * 1e-9;
        for (int c = 0; c < 2; ++c) {
            z_[c][0] += z_[c][1] * shift + 0.5 * z_[c][2] * shift * shift;
            z_[c][1] += z_[c][2] * shift;
            step(z_[c], pos[c], L_[c], tau);
        }
        t_sample_ns_ = sample_ns;
        t_ns_ = sample_ns + h;
    }
    StateEstimate o;
    const double age = static_cast<double>(now_ns - t_ns_) * 1e-9;  // < 0: now is before the state's time
    for (int c = 0; c < 2; ++c) {
        o.pos[c] = z_[c][0] + z_[c][1] * age + 0.5 * z_[c][2] * age * age;
        o.qd[c] = z_[c][1] + z_[c][2] * age;
        o.qdd[c] = z_[c][2];
    }
    return o;
}

}  // namespace ddmr::fw
