#include "ddmr/firmware/time_scaling.hpp"

#include <cmath>

namespace ddmr::fw {

PathState JerkProfile::advance(const PathState& x, double h, double j) noexcept {
    PathState y;
    y.s = x.s + x.sd * h + x.sdd * h * h / 2.0 + j * h * h * h / 6.0;
    y.sd = x.sd + x.sdd * h + j * h * h / 2.0;
    y.sdd = x.sdd + j * h;
    return y;
}

void JerkProfile::reset(double t0_s, const PathState& x0) noexcept {
    n_ = 0;
    t0_ = t_end_ = t0_s;
    x0_ = x0;
    x_end_ = x0;
}

void JerkProfile::add(double duration_s, double jerk) noexcept {
    if (n_ >= kMaxSegments || !(duration_s > 0.0)) return;
    Segment& g = seg_[static_cast<std::size_t>(n_)];
    g.t0 = t_end_;
    g.duration = duration_s;
    g.jerk = jerk;
    g.x0 = x_end_;
    x_end_ = advance(x_end_, duration_s, jerk);
    t_end_ += duration_s;
    ++n_;
}

void JerkProfile::finish(double final_sd) noexcept {
    // The segments' sum reaches final_sd up to rounding: the cruise after them is exact.
    x_end_.sd = final_sd;
    x_end_.sdd = 0.0;
}

PathState JerkProfile::at(double t_s) const noexcept {
    if (t_s <= t0_) {
        if (n_ == 0) {  // cruise from the start state (also before it: s extrapolated)
            PathState x = x_end_;
            x.s = x0_.s + x_end_.sd * (t_s - t0_);
            return x;
        }
        return x0_;
    }
    for (int i = 0; i < n_; ++i) {
        const Segment& g = seg_[static_cast<std::size_t>(i)];
        if (t_s < g.t0 + g.duration) return advance(g.x0, t_s - g.t0, g.jerk);
    }
    PathState x = x_end_;
    x.s = x_end_.s + x_end_.sd * (t_s - t_end_);
    return x;
}

void plan_rate_change(JerkProfile& p, double delta_sd, double A, double J) noexcept {
    const double d = std::fabs(delta_sd);
    if (!(d > 0.0) || !(A > 0.0) || !(J > 0.0)) return;
    const double sg = delta_sd > 0.0 ? 1.0 : -1.0;
    if (A * A / J >= d) {  // triangular: the peak of s̈ stays below A
        const double tj = std::sqrt(d / J);
        p.add(tj, sg * J);
        p.add(tj, -sg * J);
    } else {  // trapezoidal: jerk to A, hold, jerk back to 0
        const double tj = A / J;
        p.add(tj, sg * J);
        p.add(d / A - tj, 0.0);
        p.add(tj, -sg * J);
    }
}

double path_rate_bound(double limit_a, double peak_a, double limit_b, double peak_b, double fallback) noexcept {
    constexpr double kTiny = 1e-12;
    double b = -1.0;
    if (limit_a > 0.0 && peak_a > kTiny) b = limit_a / peak_a;
    if (limit_b > 0.0 && peak_b > kTiny) {
        const double bb = limit_b / peak_b;
        b = b < 0.0 || bb < b ? bb : b;
    }
    return b < 0.0 ? fallback : b;
}

TimeScaledSource::TimeScaledSource(const Trajectory& trajectory, const TimeScaling& cfg) noexcept
    : traj_(&trajectory), cfg_(cfg) {
    if (cfg_.start_from_rest) {
        start_.reset(0.0, PathState{0.0, 0.0, 0.0});
        plan_rate_change(start_, 1.0, cfg_.start_sdd_max, cfg_.start_sddd_max);
    } else {
        start_.reset(0.0, PathState{0.0, 1.0, 0.0});
    }
    start_.finish(1.0);
}

PathState TimeScaledSource::path(double t_s) const noexcept { return stop_planned_ ? stop_.at(t_s) : start_.at(t_s); }

double TimeScaledSource::stop_distance() const noexcept {
    JerkProfile p;
    p.reset(0.0, PathState{0.0, 1.0, 0.0});
    plan_rate_change(p, -1.0, cfg_.stop_sdd_max, cfg_.stop_sddd_max);
    p.finish(0.0);
    return p.at(p.end_s()).s;
}

Pose TimeScaledSource::to_world(const Pose& p) const noexcept {
    if (!cfg_.relative) return p;
    const Pose& f = cfg_.frame;
    const double c = std::cos(f.theta_rad), s = std::sin(f.theta_rad);
    return Pose{f.x_m + c * p.x_m - s * p.y_m, f.y_m + s * p.x_m + c * p.y_m, wrap_angle(f.theta_rad + p.theta_rad)};
}

Reference TimeScaledSource::next(double t_s) noexcept {
    if (stop_requested_ && !stop_planned_) {
        const PathState x = start_.at(t_s);
        stop_.reset(t_s, x);
        double sd1 = x.sd;
        if (x.sdd > 0.0 && cfg_.start_sddd_max > 0.0) {  // still accelerating: unwind at the start's jerk
            const double h = x.sdd / cfg_.start_sddd_max;
            stop_.add(h, -cfg_.start_sddd_max);
            sd1 = x.sd + x.sdd * x.sdd / (2.0 * cfg_.start_sddd_max);
        }
        plan_rate_change(stop_, -sd1, cfg_.stop_sdd_max, cfg_.stop_sddd_max);
        stop_.finish(0.0);
        stop_planned_ = true;
    }
    const PathState x = path(t_s);
    const Reference r = traj_->sample(x.s);
    Reference out;
    out.pose = to_world(r.pose);
    out.v_m_s = r.v_m_s * x.sd;
    out.w_rad_s = r.w_rad_s * x.sd;
    out.dv_m_s2 = r.dv_m_s2 * x.sd * x.sd + r.v_m_s * x.sdd;
    out.dw_rad_s2 = r.dw_rad_s2 * x.sd * x.sd + r.w_rad_s * x.sdd;
    out.finished = r.finished || (stop_planned_ && t_s >= stop_.end_s());
    return out;
}

TrajectoryPeaks sample_peaks(const Trajectory& trajectory, double horizon_s, double step_s) noexcept {
    TrajectoryPeaks p;
    if (!(step_s > 0.0) || !(horizon_s >= 0.0)) return p;
    const auto n = static_cast<std::uint64_t>(std::floor(horizon_s / step_s)) + 1;
    for (std::uint64_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) * step_s;
        const Reference r = trajectory.sample(t);
        const double v = std::fabs(r.v_m_s), w = std::fabs(r.w_rad_s);
        const double dv = std::fabs(r.dv_m_s2), dw = std::fabs(r.dw_rad_s2);
        if (!std::isfinite(v + w + dv + dw + r.pose.x_m + r.pose.y_m + r.pose.theta_rad)) {
            p.finite = false;
            p.t_v = t;
            return p;
        }
        if (v > p.v) {
            p.v = v;
            p.t_v = t;
        }
        if (w > p.w) {
            p.w = w;
            p.t_w = t;
        }
        if (dv > p.dv) {
            p.dv = dv;
            p.t_dv = t;
        }
        if (dw > p.dw) {
            p.dw = dw;
            p.t_dw = t;
        }
    }
    return p;
}

}  // namespace ddmr::fw
