#include "ddmr/firmware/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace ddmr::fw {

namespace {
// Appends text / a decimal number to a fixed buffer, always NUL-terminated, truncating.
struct Msg {
    char* buf;
    std::size_t cap;
    std::size_t n = 0;
    Msg& operator<<(const char* s) noexcept {
        while (*s != '\0' && n + 1 < cap) buf[n++] = *s++;
        buf[n] = '\0';
        return *this;
    }
    Msg& operator<<(std::uint32_t v) noexcept {
        char d[10];
        int k = 0;
        do {
            d[k++] = static_cast<char>('0' + v % 10);
            v /= 10;
        } while (v != 0);
        char s[11];
        for (int i = 0; i < k; ++i) s[i] = d[k - 1 - i];
        s[k] = '\0';
        return *this << static_cast<const char*>(s);
    }
};
}  // namespace

TrajectoryStatus TrajectoryStatus::make(TrajectoryError e, std::uint32_t index) noexcept {
    TrajectoryStatus st;
    st.error = e;
    st.index = index;
    Msg m{st.message, sizeof st.message};
    switch (e) {
        case TrajectoryError::none: break;
        case TrajectoryError::bad_radius: m << "circle radius must be > 0"; break;
        case TrajectoryError::bad_eight: m << "figure-eight size and period must be > 0"; break;
        case TrajectoryError::too_few_waypoints: m << "a waypoint path needs at least 2 points, got " << index; break;
        case TrajectoryError::too_many_waypoints:
            m << "a waypoint path holds at most " << static_cast<std::uint32_t>(kMaxWaypoints) << " points, got "
              << index;
            break;
        case TrajectoryError::non_finite_waypoint: m << "waypoint " << index << " is not finite"; break;
        case TrajectoryError::repeated_waypoint:
            m << "waypoints " << index << " and " << index + 1 << " are the same point";
            break;
        case TrajectoryError::bad_peak_speed: m << "waypoint peak speed must be > 0"; break;
    }
    return st;
}

Reference reference_from_curve(const Eigen::Vector2d& p, const Eigen::Vector2d& d1, const Eigen::Vector2d& d2,
                               const Eigen::Vector2d& d3, double u_dot, double u_ddot) noexcept {
    Reference r;
    r.pose.x_m = p.x();
    r.pose.y_m = p.y();
    const double n2 = d1.squaredNorm();
    const double n = std::sqrt(n2);
    r.pose.theta_rad = std::atan2(d1.y(), d1.x());
    if (n2 < 1e-18) return r;  // a cusp: heading held by atan2(0,0) = 0; speeds 0
    const double cross = d1.x() * d2.y() - d1.y() * d2.x();
    const double cross_d = d1.x() * d3.y() - d1.y() * d3.x();
    const double dot = d1.dot(d2);
    const double k1 = cross / n2;                                    // dθ/du
    const double k2 = cross_d / n2 - 2.0 * cross * dot / (n2 * n2);  // d²θ/du²
    r.v_m_s = n * u_dot;
    r.w_rad_s = k1 * u_dot;
    r.dv_m_s2 = (dot / n) * u_dot * u_dot + n * u_ddot;
    r.dw_rad_s2 = k2 * u_dot * u_dot + k1 * u_ddot;
    return r;
}

CircleTrajectory::CircleTrajectory(double cx_m, double cy_m, double radius_m, double speed_m_s,
                                   double phase0_rad) noexcept
    : cx_(cx_m), cy_(cy_m), r_(radius_m), v_(speed_m_s), phase0_(phase0_rad) {
    if (!(radius_m > 0.0)) status_ = TrajectoryStatus::make(TrajectoryError::bad_radius);
}

Reference CircleTrajectory::sample(double t) const noexcept {
    const double w = v_ / r_;
    const double ph = phase0_ + w * t;
    Reference ref;
    ref.pose.x_m = cx_ + r_ * std::cos(ph);
    ref.pose.y_m = cy_ + r_ * std::sin(ph);
    constexpr double kHalfPi = 1.57079632679489661923;
    ref.pose.theta_rad = wrap_angle(v_ >= 0.0 ? ph + kHalfPi : ph - kHalfPi);
    ref.v_m_s = std::fabs(v_);
    ref.w_rad_s = w;
    return ref;
}

EightTrajectory::EightTrajectory(double cx_m, double cy_m, double size_m, double period_s) noexcept
    : cx_(cx_m), cy_(cy_m), a_(size_m), w_(2.0 * 3.14159265358979323846 / period_s) {
    if (!(size_m > 0.0) || !(period_s > 0.0)) status_ = TrajectoryStatus::make(TrajectoryError::bad_eight);
}

Reference EightTrajectory::sample(double t) const noexcept {
    // Parameter u = t (u̇ = 1, ü = 0): x = a sin(Ωt), y = (a/2) sin(2Ωt).
    const double s1 = std::sin(w_ * t), c1 = std::cos(w_ * t);
    const double s2 = std::sin(2 * w_ * t), c2 = std::cos(2 * w_ * t);
    const double a = a_, w = w_;
    const Eigen::Vector2d p(cx_ + a * s1, cy_ + 0.5 * a * s2);
    const Eigen::Vector2d d1(a * w * c1, a * w * c2);
    const Eigen::Vector2d d2(-a * w * w * s1, -2.0 * a * w * w * s2);
    const Eigen::Vector2d d3(-a * w * w * w * c1, -4.0 * a * w * w * w * c2);
    return reference_from_curve(p, d1, d2, d3, 1.0, 0.0);
}

LineTrajectory::LineTrajectory(double x0_m, double y0_m, double heading_rad, double speed_m_s) noexcept
    : x0_(x0_m), y0_(y0_m), th_(heading_rad), v_(speed_m_s) {}

Reference LineTrajectory::sample(double t) const noexcept {
    Reference r;
    r.pose.x_m = x0_ + v_ * t * std::cos(th_);
    r.pose.y_m = y0_ + v_ * t * std::sin(th_);
    r.pose.theta_rad = wrap_angle(th_);
    r.v_m_s = v_;
    return r;
}

WaypointTrajectory::WaypointTrajectory(std::span<const Eigen::Vector2d> points, double peak_speed_m_s) noexcept {
    const std::size_t n = points.size();
    const auto count = static_cast<std::uint32_t>(std::min<std::size_t>(n, 0xFFFFFFFFu));
    if (n < 2) {
        status_ = TrajectoryStatus::make(TrajectoryError::too_few_waypoints, count);
        return;
    }
    if (n > kMaxWaypoints) {
        status_ = TrajectoryStatus::make(TrajectoryError::too_many_waypoints, count);
        return;
    }
    if (!(peak_speed_m_s > 0.0)) {
        status_ = TrajectoryStatus::make(TrajectoryError::bad_peak_speed);
        return;
    }
    knots_[0] = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        pts_[i] = points[i];
        if (!pts_[i].allFinite()) {
            status_ = TrajectoryStatus::make(TrajectoryError::non_finite_waypoint, static_cast<std::uint32_t>(i + 1));
            return;
        }
        if (i == 0) continue;
        const double h = (pts_[i] - pts_[i - 1]).norm();
        if (!(h > 1e-9)) {
            status_ = TrajectoryStatus::make(TrajectoryError::repeated_waypoint, static_cast<std::uint32_t>(i));
            return;
        }
        knots_[i] = knots_[i - 1] + h;
    }
    S_ = knots_[n - 1];
    // Natural cubic spline, both coordinates at once: tridiagonal system for the second
    // derivatives (Thomas algorithm), zero at both ends. The forward sweep's right-hand sides
    // d_i live in second_ (overwritten in place by the back substitution); c_i on the stack.
    for (std::size_t i = 0; i < n; ++i) second_[i] = Eigen::Vector2d::Zero();
    if (n > 2) {
        std::array<double, kMaxWaypoints> c{};
        for (std::size_t i = 1; i + 1 < n; ++i) {
            const double h0 = knots_[i] - knots_[i - 1], h1 = knots_[i + 1] - knots_[i];
            const double a = h0, b = 2.0 * (h0 + h1), cc = h1;
            const Eigen::Vector2d rhs = 6.0 * ((pts_[i + 1] - pts_[i]) / h1 - (pts_[i] - pts_[i - 1]) / h0);
            const double denom = b - a * c[i - 1];
            c[i] = cc / denom;
            second_[i] = (rhs - a * second_[i - 1]) / denom;
        }
        for (std::size_t i = n - 2; i >= 1; --i) {
            second_[i] = second_[i] - c[i] * second_[i + 1];
            if (i == 1) break;
        }
    }
    n_ = n;
    // The duration that makes the reference's highest speed peak_speed_m_s. The speed is
    // |p'(u)| u̇ with u̇ = S σ'(τ)/T, and the spline's |p'(u)| (chord-length parameter) exceeds 1
    // between the knots, so the nominal T0 = 15 S/(8 v) gives a higher peak (≈ 17 % on a square);
    // for any T the speed profile is v0(τ)·T0/T, so T = T0 · (peak at T0)/v is exact. The peak at
    // T0 is found on a fixed grid (kPeakSamplesPerSegment per segment, at most ~16k evaluations,
    // construction only), refined by the parabola through the best sample and its neighbours.
    const double T0 = 15.0 * S_ / (8.0 * peak_speed_m_s);
    const std::size_t m = kPeakSamplesPerSegment * (n - 1);
    const auto speed_at = [&](double tau) {
        const double t2 = tau * tau, t3 = t2 * tau;
        const double sigma = 10 * t3 - 15 * t3 * tau + 6 * t3 * t2;
        const double dsigma = (30 * t2 - 60 * t3 + 30 * t3 * tau) / T0;
        Eigen::Vector2d p, d1, d2, d3;
        eval(S_ * sigma, p, d1, d2, d3);
        return d1.norm() * S_ * dsigma;
    };
    double best = 0.0;
    std::size_t best_k = 0;
    for (std::size_t k = 1; k < m; ++k) {
        const double v = speed_at(static_cast<double>(k) / static_cast<double>(m));
        if (v > best) {
            best = v;
            best_k = k;
        }
    }
    if (best_k > 0) {
        const double h = 1.0 / static_cast<double>(m);
        const double tk = static_cast<double>(best_k) * h;
        const double a = speed_at(tk - h), c = speed_at(tk + h);
        const double curv = a - 2.0 * best + c;
        if (curv < 0.0) {
            const double off = std::clamp(0.5 * (a - c) / curv, -1.0, 1.0);
            best = std::max(best, speed_at(tk + off * h));
        }
    }
    T_ = best > 0.0 ? T0 * best / peak_speed_m_s : T0;
}

void WaypointTrajectory::eval(double u, Eigen::Vector2d& p, Eigen::Vector2d& d1, Eigen::Vector2d& d2,
                              Eigen::Vector2d& d3) const noexcept {
    u = std::clamp(u, 0.0, S_);
    const double* const first = knots_.data();
    const double* const it = std::upper_bound(first, first + n_, u);
    std::size_t i = static_cast<std::size_t>(it - first);
    i = std::clamp<std::size_t>(i, 1, n_ - 1) - 1;  // segment [i, i+1]
    const double h = knots_[i + 1] - knots_[i];
    const double a = (knots_[i + 1] - u) / h, b = (u - knots_[i]) / h;
    const Eigen::Vector2d& y0 = pts_[i];
    const Eigen::Vector2d& y1 = pts_[i + 1];
    const Eigen::Vector2d& m0 = second_[i];
    const Eigen::Vector2d& m1 = second_[i + 1];
    p = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0);
    d1 = (y1 - y0) / h - (3.0 * a * a - 1.0) * h / 6.0 * m0 + (3.0 * b * b - 1.0) * h / 6.0 * m1;
    d2 = a * m0 + b * m1;
    d3 = (m1 - m0) / h;
}

Reference WaypointTrajectory::sample(double t) const noexcept {
    if (n_ < 2) {  // invalid (status()): hold the origin, finished
        Reference r;
        r.finished = true;
        return r;
    }
    double tau = T_ > 0.0 ? t / T_ : 1.0;
    const bool done = tau >= 1.0;
    tau = std::clamp(tau, 0.0, 1.0);
    const double t2 = tau * tau, t3 = t2 * tau;
    const double sigma = 10 * t3 - 15 * t3 * tau + 6 * t3 * t2;
    const double dsigma = (30 * t2 - 60 * t3 + 30 * t3 * tau) / T_;
    const double ddsigma = (60 * tau - 180 * t2 + 120 * t3) / (T_ * T_);
    Eigen::Vector2d p, d1, d2, d3;
    eval(S_ * sigma, p, d1, d2, d3);
    Reference r = reference_from_curve(p, d1, d2, d3, S_ * dsigma, S_ * ddsigma);
    r.finished = done;
    return r;
}

}  // namespace ddmr::fw
