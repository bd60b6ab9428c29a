#include "ddmr/firmware/live.hpp"

#include <algorithm>
#include <cmath>

namespace ddmr::fw {

const char* to_string(OperatorAction a) noexcept {
    switch (a) {
        case OperatorAction::arm: return "arm";
        case OperatorAction::stop: return "stop";
        case OperatorAction::estop: return "estop";
        case OperatorAction::reset: return "reset";
    }
    return "unknown";
}

const char* to_string(LiveEventKind k) noexcept {
    switch (k) {
        case LiveEventKind::velocity_clamped: return "velocity_clamped";
        case LiveEventKind::velocity_dropped: return "velocity_dropped";
        case LiveEventKind::velocity_timeout: return "velocity_timeout";
        case LiveEventKind::path_accepted: return "path_accepted";
        case LiveEventKind::path_refused: return "path_refused";
        case LiveEventKind::path_finished: return "path_finished";
        case LiveEventKind::path_aborted: return "path_aborted";
        case LiveEventKind::operator_accepted: return "operator_accepted";
        case LiveEventKind::operator_refused: return "operator_refused";
    }
    return "unknown";
}

const char* to_string(LiveReason r) noexcept {
    switch (r) {
        case LiveReason::none: return "none";
        case LiveReason::beyond_limits: return "beyond_limits";
        case LiveReason::non_finite: return "non_finite";
        case LiveReason::too_few_points: return "too_few_points";
        case LiveReason::too_many_points: return "too_many_points";
        case LiveReason::repeated_point: return "repeated_point";
        case LiveReason::unordered_stamps: return "unordered_stamps";
        case LiveReason::mixed_stamps: return "mixed_stamps";
        case LiveReason::bad_speed: return "bad_speed";
        case LiveReason::start_too_far: return "start_too_far";
        case LiveReason::superseded_by_velocity: return "superseded_by_velocity";
        case LiveReason::superseded_by_path: return "superseded_by_path";
        case LiveReason::stop_requested: return "stop_requested";
        case LiveReason::no_slot: return "no_slot";
        case LiveReason::already_armed: return "already_armed";
        case LiveReason::latched_reset_first: return "latched_reset_first";
        case LiveReason::session_over: return "session_over";
        case LiveReason::not_running: return "not_running";
        case LiveReason::already_stopping: return "already_stopping";
        case LiveReason::already_latched: return "already_latched";
        case LiveReason::not_latched: return "not_latched";
        case LiveReason::before_arm: return "before_arm";
        case LiveReason::too_far_out: return "too_far_out";
    }
    return "unknown";
}

// ---- shaper ----

void JerkShaper::step(double target, double h) noexcept {
    if (!(h > 0.0)) return;
    if (!std::isfinite(target)) target = 0.0;  // std::clamp keeps a NaN, which would stay in x_, a_ for good
    target = std::clamp(target, -X_, X_);
    const double jh = J_ * h;
    const double e = target - x_;
    // Dead-beat in two steps (this one to a1, the next to 0, landing on the target): taken when
    // the limits allow it; the next step then computes a1 = 0 itself, so it is self-consistent.
    double a1 = e / h - a_ / 2.0;
    if (!(std::fabs(a1) <= jh && std::fabs(a1 - a_) <= jh)) {
        // The acceleration from which braking at −J just reaches the target:
        // a|a|/(2J) + a h/2 = target − x − a_k h/2.
        const double d = target - x_ - a_ * h / 2.0;
        const double mag = J_ * (-h / 2.0 + std::sqrt(h * h / 4.0 + 2.0 * std::fabs(d) / J_));
        a1 = d >= 0.0 ? mag : -mag;
        a1 = std::clamp(a1, a_ - jh, a_ + jh);
    }
    a1 = std::clamp(a1, -A_, A_);
    x_ = std::clamp(x_ + (a_ + a1) * h / 2.0, -X_, X_);
    a_ = a1;
    // The dead-beat landing is exact up to rounding: snap the last ulps (a jerk of < 1e-9/h).
    if (std::fabs(target - x_) <= 1e-12 && std::fabs(a_) <= 1e-9) {
        x_ = target;
        a_ = 0.0;
    }
}

double JerkShaper::stop_time(double x, double a_max, double j_max) noexcept {
    x = std::fabs(x);
    if (x >= a_max * a_max / j_max) return x / a_max + a_max / j_max;
    return 2.0 * std::sqrt(x / j_max);
}

// ---- paths ----

PathStatus prepare_path(LivePath& out, std::span<const PathPoint> points, const LiveConfig& cfg, double dt_s,
                        std::int64_t receive_ns) noexcept {
    PathStatus st;
    out.n = 0;
    out.trajectory.reset();
    const std::size_t n = points.size();
    if (n < 2) {
        st.reason = LiveReason::too_few_points;
        st.index = static_cast<std::uint32_t>(n);
        return st;
    }
    if (n > kMaxLivePathPoints) {
        st.reason = LiveReason::too_many_points;
        st.index = static_cast<std::uint32_t>(std::min<std::size_t>(n, 0xFFFFFFFFu));
        return st;
    }
    const bool stamped = points[0].has_stamp;
    std::array<Eigen::Vector2d, kMaxLivePathPoints> xy;
    for (std::size_t i = 0; i < n; ++i) {
        const PathPoint& p = points[i];
        const auto idx = static_cast<std::uint32_t>(i + 1);
        if (p.has_stamp != stamped) {
            st.reason = LiveReason::mixed_stamps;
            st.index = idx;
            return st;
        }
        if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad) ||
            (stamped && !std::isfinite(p.stamp_s))) {
            st.reason = LiveReason::non_finite;
            st.index = idx;
            return st;
        }
        if (stamped && i > 0 && !(p.stamp_s > points[i - 1].stamp_s)) {
            st.reason = LiveReason::unordered_stamps;
            st.index = idx;
            return st;
        }
        if (!(std::fabs(p.x_m) <= kMaxLiveCoordinate_m && std::fabs(p.y_m) <= kMaxLiveCoordinate_m)) {
            st.reason = LiveReason::too_far_out;  // finite but huge: the spline's lengths would overflow
            st.index = idx;
            return st;
        }
        out.points[i] = p;
        xy[i] = Eigen::Vector2d(p.x_m, p.y_m);
    }
    out.n = n;
    const std::span<const Eigen::Vector2d> pts(xy.data(), n);
    double peak = cfg.path_speed_m_s;
    if (stamped) {
        // The stamps give the duration: the spline's time law scales with 1/peak speed.
        out.trajectory.emplace(pts, 1.0);
        if (!out.trajectory->status().ok()) {
            st.reason = LiveReason::repeated_point;
            st.index = out.trajectory->status().index;
            out.trajectory.reset();
            return st;
        }
        peak = out.trajectory->duration_s() / (points[n - 1].stamp_s - points[0].stamp_s);
    } else if (!(peak > 0.0) || !std::isfinite(peak)) {
        st.reason = LiveReason::bad_speed;
        return st;
    }
    out.trajectory.emplace(pts, peak);
    if (!out.trajectory->status().ok()) {
        st.reason = out.trajectory->status().error == TrajectoryError::repeated_waypoint ? LiveReason::repeated_point
                                                                                         : LiveReason::bad_speed;
        st.index = out.trajectory->status().index;
        out.trajectory.reset();
        return st;
    }
    // Against the limits: speeds in full, accelerations in path_accel_share (the rest is the
    // join's and the tracking's); slowed to fit (speeds scale with k, accelerations with k²).
    const double T = out.trajectory->duration_s();
    const double step = std::max(dt_s > 0.0 ? dt_s : 1e-3, T / 20000.0);
    if (!std::isfinite(T) || !(T > 0.0)) {
        st.reason = LiveReason::bad_speed;
        out.trajectory.reset();
        return st;
    }
    const TrajectoryPeaks pk = sample_peaks(*out.trajectory, T, step);
    if (!pk.finite) {
        st.reason = LiveReason::non_finite;
        out.trajectory.reset();
        return st;
    }
    const LiveLimits& l = cfg.limits;
    const double share = cfg.path_accel_share;
    double k = 1.0;
    if (pk.v > 0.0) k = std::min(k, l.v_m_s / pk.v);
    if (pk.w > 0.0) k = std::min(k, l.w_rad_s / pk.w);
    if (pk.dv > 0.0) k = std::min(k, std::sqrt(share * l.accel_m_s2 / pk.dv));
    if (pk.dw > 0.0) k = std::min(k, std::sqrt(share * l.alpha_rad_s2 / pk.dw));
    if (k < 1.0) {
        k *= 0.999;  // the sampled peaks are a hair below the true ones
        st.slowdown = 1.0 / k;
        if (st.slowdown > cfg.path_max_slowdown) {
            st.reason = LiveReason::beyond_limits;
            out.trajectory.reset();
            return st;
        }
        out.trajectory.emplace(pts, peak * k);
    }
    out.slowdown = st.slowdown;
    out.duration_s = st.duration_s = out.trajectory->duration_s();
    out.receive_ns = receive_ns;
    return st;
}

PathStatus LiveInputs::post_path(std::span<const PathPoint> points, const LiveConfig& cfg, double dt_s,
                                 std::int64_t receive_ns) noexcept {
    LivePath* slot = paths.acquire();
    if (slot == nullptr) {
        PathStatus st;
        st.reason = LiveReason::no_slot;
        return st;
    }
    const PathStatus st = prepare_path(*slot, points, cfg, dt_s, receive_ns);
    if (st.ok()) paths.publish();
    else paths.abandon();
    return st;
}

// ---- source ----

LiveSource::LiveSource(LiveInputs& inputs, const LiveConfig& cfg) noexcept
    : in_(inputs),
      cfg_(cfg),
      v_(cfg.limits.v_m_s, cfg.limits.accel_m_s2, cfg.limits.jerk_m_s3),
      w_(cfg.limits.w_rad_s, cfg.limits.alpha_rad_s2, cfg.limits.angular_jerk_rad_s3) {
    ref_.pose = cfg.start;
}

void LiveSource::emit(LiveEventKind k, LiveReason r, double value, std::uint32_t seq) noexcept {
    LiveEvent e;
    e.kind = k;
    e.reason = r;
    e.value = value;
    e.seq = seq;
    e.cycle = k_;
    e.t_s = t_prev_;
    in_.emit(e);
}

void LiveSource::end_path(LiveReason why) noexcept {
    if (path_ == nullptr) return;
    emit(why == LiveReason::none ? LiveEventKind::path_finished : LiveEventKind::path_aborted, why, 0.0, path_seq_);
    in_.paths.release(path_);
    path_ = nullptr;
}

// The path's speed and turn demand on the reference (Kanayama's law on the reference unicycle:
// the path's timed reference rp tracked through the shapers, its errors in the reference's frame).
namespace {
struct Demand {
    double v = 0.0, w = 0.0;
};
Demand tracking_demand(const Reference& rp, const Pose& ref, const LiveConfig& cfg) noexcept {
    const double c0 = std::cos(ref.theta_rad), s0 = std::sin(ref.theta_rad);
    const double dx = rp.pose.x_m - ref.x_m, dy = rp.pose.y_m - ref.y_m;
    const double ex = c0 * dx + s0 * dy, ey = -s0 * dx + c0 * dy;
    const double eth = wrap_angle(rp.pose.theta_rad - ref.theta_rad);
    Demand d;
    d.v = rp.v_m_s * std::cos(eth) + cfg.tracker_kx * ex;
    d.w = rp.w_rad_s + rp.v_m_s * (cfg.tracker_ky * ey + cfg.tracker_ktheta * std::sin(eth));
    return d;
}
constexpr int kJoinScanSamples = 32;  // on [0, T/2]: the path's accelerating half
constexpr int kJoinBisections = 16;   // the crossing to (T/2)/32/2^16 (2 µs of an 8 s path)
}  // namespace

// Where the path's clock starts (τ0, [s] into its time law) when it is taken with the reference
// moving forward at v0 > 0. The path's time law starts at rest at its first point; started at
// τ0 = 0 the law's demand on a reference at v0 is ~0 there (or negative once it passes the first
// point), so the reference braked hard, backed up, then chased the path at up to 1 m/s.
// Chosen: the first τ0 on the path's accelerating half (0 ≤ τ0 ≤ T/2, where its speed rises
// from 0 to its peak; the quintic time law, trajectory.hpp) at which the tracking law's own speed
// demand v_d(τ0) = v_r cos e_θ + k_x e_x (above) equals v0: the join asks the reference for no
// change of speed, so it neither brakes nor surges; e_x then decays at ~k_x (the path's reference
// a little ahead, ≈ (v0 − v_r(τ0)) / k_x, at a speed of its own ramp) and v_r joins the path's.
// Not the speed alone (v_r(τ0) = v0: the path's reference would be S σ(τ0) ahead, up to half the
// path, and the law would surge after it) nor the position alone (nearest to the reference: at the
// first point that is τ0 = 0, today's stop). v_d grows with τ on the ramp when the path leaves along
// the reference's heading (v_r and e_x both grow); the scan takes the first sample at or above v0
// and bisects between it and the one before. None reaches v0 (a path turning away, or too short
// and slow for v0): τ0 = 0, the path from its start as from rest. At rest (v0 = 0 exactly: the
// shaper lands dead-beat) or reversing: τ0 = 0, as before. The path followed from τ0 is part of
// the one prepare_path() checked against the limits. Bounded: 32 + 16 samples of the spline
// (O(log n) each), once per accepted path; no allocation.
double LiveSource::join_clock_s(const LivePath& p) const noexcept {
    const double v0 = v_.x();
    if (!(v0 > 0.0) || !p.trajectory) return 0.0;
    const WaypointTrajectory& tr = *p.trajectory;
    const double half = 0.5 * p.duration_s;
    auto demand = [&](double tau) noexcept { return tracking_demand(tr.sample(tau), ref_.pose, cfg_).v; };
    if (demand(0.0) >= v0) return 0.0;  // the path's start far enough ahead: the law asks for v0 or more from τ0 = 0
    double lo = 0.0, hi = -1.0;
    for (int i = 1; i <= kJoinScanSamples && hi < 0.0; ++i) {
        const double tau = half * static_cast<double>(i) / kJoinScanSamples;
        if (demand(tau) >= v0) hi = tau;
        else lo = tau;
    }
    if (hi < 0.0) return 0.0;
    for (int i = 0; i < kJoinBisections; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (demand(mid) >= v0) hi = mid;
        else lo = mid;
    }
    return hi;
}

Reference LiveSource::next(double t_s) noexcept {
    const double h = have_t_ ? t_s - t_prev_ : 0.0;
    if (have_t_ && h <= 0.0) return ref_;  // same instant (or earlier): the same reference
    have_t_ = true;
    t_prev_ = t_s;
    in_.counters.cycles.fetch_add(1, std::memory_order_relaxed);

    // What has arrived. A path first (refused now or followed from now), then the velocity
    // command: the newer of the two by receive time decides the mode.
    if (LivePath* p = stop_requested_ ? nullptr : in_.paths.take(); p != nullptr) {
        const std::uint32_t seq = in_.paths.sequence_of(p);
        const double d = std::hypot(p->points[0].x_m - ref_.pose.x_m, p->points[0].y_m - ref_.pose.y_m);
        if (p->receive_ns < accept_after_ns_) {
            emit(LiveEventKind::path_refused, LiveReason::before_arm, 0.0, seq);
            in_.counters.paths_refused.fetch_add(1, std::memory_order_relaxed);
            in_.paths.release(p);
        } else if (!(d <= cfg_.path_join_max_m)) {
            emit(LiveEventKind::path_refused, LiveReason::start_too_far, d, seq);
            in_.counters.paths_refused.fetch_add(1, std::memory_order_relaxed);
            in_.paths.release(p);
        } else {
            end_path(LiveReason::superseded_by_path);
            path_ = p;
            path_seq_ = seq;
            path_t0_s_ = t_s - join_clock_s(*p);
            path_recv_s_ = static_cast<double>(p->receive_ns - origin_ns_) * 1e-9;
            mode_ = LiveMode::path;
            emit(LiveEventKind::path_accepted, LiveReason::none, p->duration_s, seq);
            in_.counters.paths_accepted.fetch_add(1, std::memory_order_relaxed);
        }
    }
    VelocityCommand c;
    if (in_.velocity.take(c)) {
        in_.counters.velocity_taken.fetch_add(1, std::memory_order_relaxed);
        if (c.receive_ns < accept_after_ns_) {
            in_.counters.velocity_dropped.fetch_add(1, std::memory_order_relaxed);
            emit(LiveEventKind::velocity_dropped, LiveReason::before_arm, 0.0);
        } else if (!std::isfinite(c.v_m_s) || !std::isfinite(c.w_rad_s)) {
            in_.counters.velocity_dropped.fetch_add(1, std::memory_order_relaxed);
            emit(LiveEventKind::velocity_dropped, LiveReason::non_finite, 0.0);
        } else {
            const LiveLimits& l = cfg_.limits;
            const bool over = std::fabs(c.v_m_s) > l.v_m_s || std::fabs(c.w_rad_s) > l.w_rad_s;
            if (over) {
                in_.counters.velocity_clamped.fetch_add(1, std::memory_order_relaxed);
                if (!clamping_)
                    emit(LiveEventKind::velocity_clamped, LiveReason::beyond_limits,
                         std::fabs(c.v_m_s) > l.v_m_s ? c.v_m_s : c.w_rad_s);
                c.v_m_s = std::clamp(c.v_m_s, -l.v_m_s, l.v_m_s);
                c.w_rad_s = std::clamp(c.w_rad_s, -l.w_rad_s, l.w_rad_s);
            }
            clamping_ = over;
            cmd_ = c;
            have_cmd_ = true;
            timed_out_ = false;
            // a receive time after now (a producer's clock error) would never time out: now at the latest
            cmd_recv_s_ = std::min(static_cast<double>(c.receive_ns - origin_ns_) * 1e-9, t_s);
            if (!stop_requested_ && (mode_ != LiveMode::path || cmd_recv_s_ > path_recv_s_)) {
                end_path(LiveReason::superseded_by_velocity);
                mode_ = LiveMode::velocity;
            }
        }
    }
    if (stop_requested_ && mode_ != LiveMode::stopping) {
        end_path(LiveReason::stop_requested);
        mode_ = LiveMode::stopping;
    }

    // The target of the shapers.
    double vc = 0.0, wc = 0.0;
    switch (mode_) {
        case LiveMode::velocity:
            if (have_cmd_ && t_s - cmd_recv_s_ <= cfg_.command_timeout_s) {
                vc = cmd_.v_m_s;
                wc = cmd_.w_rad_s;
            } else if (!timed_out_) {
                timed_out_ = true;
                in_.counters.timeouts.fetch_add(1, std::memory_order_relaxed);
                emit(LiveEventKind::velocity_timeout, LiveReason::none, t_s - cmd_recv_s_);
            }
            break;
        case LiveMode::path: {
            const double tau = t_s - path_t0_s_;
            const Reference rp = path_->trajectory->sample(tau);
            const Demand d = tracking_demand(rp, ref_.pose, cfg_);
            vc = d.v;
            wc = d.w;
            // A forward path never drives the reference backwards while the path moves: ahead of
            // the path's reference it waits (v → 0) for it. At the path's end (v_r = 0) the
            // settling on the last point may still back up the last millimetres.
            if (rp.v_m_s > 0.0) vc = std::max(vc, 0.0);
            if (tau >= path_->duration_s + cfg_.path_settle_s) {
                end_path(LiveReason::none);
                mode_ = LiveMode::hold;
                vc = wc = 0.0;
            }
            break;
        }
        case LiveMode::hold:
        case LiveMode::stopping: break;
    }

    // Shape, then integrate the pose over the step (trapezoid in v and ω, midpoint heading).
    const double v0 = v_.x(), w0 = w_.x();
    v_.step(vc, h);
    w_.step(wc, h);
    const double va = (v0 + v_.x()) / 2.0, wa = (w0 + w_.x()) / 2.0;
    const double th_mid = ref_.pose.theta_rad + wa * h / 2.0;
    ref_.pose.x_m += va * h * std::cos(th_mid);
    ref_.pose.y_m += va * h * std::sin(th_mid);
    ref_.pose.theta_rad = wrap_angle(ref_.pose.theta_rad + wa * h);
    ref_.v_m_s = v_.x();
    ref_.w_rad_s = w_.x();
    ref_.dv_m_s2 = v_.a();
    ref_.dw_rad_s2 = w_.a();
    ref_.finished = mode_ == LiveMode::stopping && v_.at_rest() && w_.at_rest();
    ++k_;
    return ref_;
}

// ---- operator commands ----

LiveReason operator_verdict(SupervisorState s, OperatorAction a) noexcept {
    using S = SupervisorState;
    switch (a) {
        case OperatorAction::arm:
            if (s == S::init) return LiveReason::none;
            if (s == S::fault || s == S::estop) return LiveReason::latched_reset_first;
            if (s == S::safe) return LiveReason::session_over;
            return LiveReason::already_armed;
        case OperatorAction::stop:
            if (s == S::run || s == S::init || s == S::arming) return LiveReason::none;
            if (s == S::stopping) return LiveReason::already_stopping;
            if (s == S::safe) return LiveReason::session_over;
            return LiveReason::not_running;
        case OperatorAction::estop:
            if (s == S::fault || s == S::estop) return LiveReason::already_latched;
            if (s == S::safe) return LiveReason::session_over;
            return LiveReason::none;
        case OperatorAction::reset:
            if (s == S::fault || s == S::estop) return LiveReason::none;
            if (s == S::safe) return LiveReason::session_over;
            return LiveReason::not_latched;
    }
    return LiveReason::not_running;
}

void LiveOperatorHook::before_step(Cycle& cycle) noexcept {
    OperatorCommand c;
    for (std::size_t i = 0; i < LiveInputs::kOperatorCapacity && in_.operator_commands.pop(c); ++i) {
        LiveReason r = operator_verdict(cycle.state(), c.action);
        // arm is the runner's, before the loop (the drives start then): inside it nothing is in init
        if (c.action == OperatorAction::arm && r == LiveReason::none) r = LiveReason::already_armed;
        if (r == LiveReason::none) {
            switch (c.action) {
                case OperatorAction::stop: cycle.request_stop(FaultReason::stop_request); break;
                case OperatorAction::estop: cycle.request_estop(); break;
                case OperatorAction::reset: cycle.reset_fault(); break;
                case OperatorAction::arm: break;
            }
        }
        LiveEvent e;
        e.kind = r == LiveReason::none ? LiveEventKind::operator_accepted : LiveEventKind::operator_refused;
        e.reason = r;
        e.action = c.action;
        e.cycle = cycle.cycle_index();
        e.t_s = static_cast<double>(e.cycle) * cycle.dt_s();
        in_.emit(e);
        (r == LiveReason::none ? in_.counters.operator_accepted : in_.counters.operator_refused)
            .fetch_add(1, std::memory_order_relaxed);
    }
}

}  // namespace ddmr::fw
