#include "ddmr/firmware/cycle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace ddmr::fw {

double RunMetrics::rms_distance() const noexcept {
    return samples_after_transient ? std::sqrt(sum_d2 / static_cast<double>(samples_after_transient)) : 0.0;
}
double ErrorStat::rms(std::uint64_t n) const noexcept { return n ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0; }
double RunMetrics::rms_ev() const noexcept {
    return samples_after_transient ? std::sqrt(sum_ev2 / static_cast<double>(samples_after_transient)) : 0.0;
}
double RunMetrics::rms_ew() const noexcept {
    return samples_after_transient ? std::sqrt(sum_ew2 / static_cast<double>(samples_after_transient)) : 0.0;
}

Cycle::Cycle(const CycleConfig& cfg, const Model& model, hal::WheelDrives& drives, ReferenceSource& reference,
             const KinematicController& kinematic, DynamicController& dynamic, TelemetryRing* ring,
             hal::Clock* clock) noexcept
    : cfg_(cfg),
      drives_(drives),
      ref_(reference),
      kin_(kinematic),
      dyn_(dynamic),
      ring_(ring),
      clock_(clock),
      truth_(drives.ground_truth()),
      odo_(model.p),
      odo_est_(model.p),
      bd_(cfg.estimator.accel_filter_hz),
      eso_(model, cfg.estimator.eso_bandwidth_v_rad_s, cfg.estimator.eso_bandwidth_w_rad_s),
      levant_(cfg.estimator.levant_l_v_m_s3, cfg.estimator.levant_l_w_rad_s3),
      sup_(cfg.dt_s, cfg.supervisor),
      period_ns_(std::llround(cfg.dt_s * 1e9)) {}

Cycle::Cycle(const CycleConfig& cfg, const Model& model, hal::WheelDrives& drives, const Trajectory& trajectory,
             const KinematicController& kinematic, DynamicController& dynamic, TelemetryRing* ring,
             hal::Clock* clock) noexcept
    : cfg_(cfg),
      drives_(drives),
      own_source_(std::in_place, trajectory),
      ref_(*own_source_),
      kin_(kinematic),
      dyn_(dynamic),
      ring_(ring),
      clock_(clock),
      truth_(drives.ground_truth()),
      odo_(model.p),
      odo_est_(model.p),
      bd_(cfg.estimator.accel_filter_hz),
      eso_(model, cfg.estimator.eso_bandwidth_v_rad_s, cfg.estimator.eso_bandwidth_w_rad_s),
      levant_(cfg.estimator.levant_l_v_m_s3, cfg.estimator.levant_l_w_rad_s3),
      sup_(cfg.dt_s, cfg.supervisor),
      period_ns_(std::llround(cfg.dt_s * 1e9)) {}

void Cycle::record_feedback(Record& r) const noexcept {
    const hal::WheelFeedback& fr = fb_.wheel[hal::kRight];
    const hal::WheelFeedback& fl = fb_.wheel[hal::kLeft];
    r.wheel_angle_r = fr.angle_rad;
    r.wheel_angle_l = fl.angle_rad;
    r.wheel_vel_r = fr.velocity_rad_s;
    r.wheel_vel_l = fl.velocity_rad_s;
    r.feedback_age_r = static_cast<double>(fr.age_ns) * 1e-9;
    r.feedback_age_l = static_cast<double>(fl.age_ns) * 1e-9;
}

bool Cycle::begin(std::int64_t now_ns) noexcept {
    const hal::LinkStatus link = drives_.read(now_ns, fb_);
    k_ = 0;
    dyn_.reset();
    bd_.reset();
    eso_.reset();
    levant_.reset();
    seen_seq_[0] = fb_.wheel[hal::kRight].sequence;
    seen_seq_[1] = fb_.wheel[hal::kLeft].sequence;
    have_prev_sample_ = false;
    have_prev_tau_ = false;
    ref_stop_sent_ = false;
    saturated_[0] = saturated_[1] = 0;
    odo_.reset(cfg_.initial_pose, fb_.wheel[hal::kRight].angle_rad, fb_.wheel[hal::kLeft].angle_rad);
    odo_est_.reset(cfg_.initial_pose, fb_.wheel[hal::kRight].angle_rad, fb_.wheel[hal::kLeft].angle_rad);
    sup_.arming(k_);
    if (!sup_.check_link(k_, link) || !sup_.check_feedback(k_, fb_)) {
        // Tripped before the first cycle (e.g. the first sample is already stale): torque 0 goes
        // out, so the backend takes its fault path (ODrive: Estop when the driver latched the
        // fault), and the trip is a telemetry row, so a run that never cycled still says why.
        cmd_ = hal::TorqueCommand{};
        drives_.write(now_ns, cmd_);
        Record& r = rec_;
        r = Record{};
        r.state = static_cast<std::uint32_t>(sup_.state());
        r.fault = static_cast<std::uint32_t>(sup_.reason());
        r.x = cfg_.initial_pose.x_m;
        r.y = cfg_.initial_pose.y_m;
        r.theta = cfg_.initial_pose.theta_rad;
        record_feedback(r);
        if (ring_ != nullptr && !ring_->push(r)) ++m_.telemetry_dropped;
        return false;
    }
    sup_.armed(k_);
    return true;
}

// The cycle's steps, in order (cycle.hpp: read → estimate → reference → control → limit → write
// → record). Each is bounded and allocation-free; step() is their list.

Cycle::ReadOut Cycle::read_step(std::int64_t now_ns, Record& r) noexcept {
    // read (with a clock: the I/O is timed, read + write, for CycleTiming and the record). The read
    // starts at now_ns (the wake-up, read by the executive); three clock reads per cycle in all,
    // which matters where a clock read is a system call (a kernel without a vDSO, docs/hil.md).
    ReadOut out;
    const hal::LinkStatus link = drives_.read(now_ns, fb_);
    out.t_read_end_ns = clock_ != nullptr ? clock_->now_ns() : 0;
    out.io_ns = clock_ != nullptr ? out.t_read_end_ns - now_ns : 0;
    out.fb_ok = sup_.check_link(k_, link) && sup_.check_feedback(k_, fb_);
    m_.bus_rx_ignored = link.rx_ignored;
    m_.bus_tx_dropped = link.tx_dropped;
    r.overruns = overruns_;
    r.bus_rx_ignored = link.rx_ignored;
    r.bus_tx_dropped = link.tx_dropped;
    r.bus_state = (link.ok ? 0u : 1u) | (link.error_passive ? 2u : 0u) | (link.bus_off ? 4u : 0u);
    record_feedback(r);
    return out;
}

Cycle::Estimate Cycle::estimate_step(std::int64_t now_ns, std::int64_t lateness_ns, double t, bool fb_ok,
                                     const Record& r) noexcept {
    const hal::WheelFeedback& fr = fb_.wheel[hal::kRight];
    const hal::WheelFeedback& fl = fb_.wheel[hal::kLeft];
    Estimate out;
    if (fb_ok) odo_.update(fr.angle_rad, fl.angle_rad, fr.velocity_rad_s, fl.velocity_rad_s);
    out.t_ref = t;
    out.pose = odo_.pose();
    // The sample: its time on the cycle's clock (the mean of the wheels' ages) and whether either
    // wheel has a new one since the last good read.
    const std::int64_t t_sample_ns = now_ns - (fr.age_ns + fl.age_ns) / 2;
    const bool fresh = fb_ok && (fr.sequence != seen_seq_[0] || fl.sequence != seen_seq_[1]);
    if (fb_ok) {
        seen_seq_[0] = fr.sequence;
        seen_seq_[1] = fl.sequence;
    }
    double sample_dt_s = -1.0;        // q̈ estimate: nominal dt
    if (cfg_.latency_compensation) {  // state and reference at the cycle's actual time (cycle.hpp)
        if (lateness_ns > 0) out.t_ref += static_cast<double>(lateness_ns) * 1e-9;
        if (fb_ok) {
            out.pose = odo_.predicted(fr.velocity_rad_s * r.feedback_age_r, fl.velocity_rad_s * r.feedback_age_l);
            // The samples' own interval for the q̈ estimate: 0 when neither wheel has a new one.
            if (have_prev_sample_) {
                const std::int64_t h = t_sample_ns - prev_sample_ns_;
                // in step with the schedule (lock-step, constant delay): exactly the nominal dt
                sample_dt_s = !fresh                                          ? 0.0
                              : (std::llabs(h - period_ns_) < 1000 || h <= 0) ? -1.0
                                                                              : static_cast<double>(h) * 1e-9;
            }
            if (fresh || !have_prev_sample_) prev_sample_ns_ = t_sample_ns;
            have_prev_sample_ = true;
        }
    }
    // q̇, q̈ (and the disturbance) for the laws (estimator.hpp). The kinematic law gets the same
    // q̇ as the inner loop: its q̈_r (the feed-forward of u_eq) differentiates the pose error with
    // it, so the drives' noisy velocity would bypass the observer straight into the torque.
    const Vec2 qd_drives(odo_.v_m_s(), odo_.omega_rad_s());
    if (cfg_.inner_estimator == InnerEstimator::backward_difference) {
        out.est.qd = qd_drives;
        out.est.qdd = bd_.update(qd_drives, cfg_.dt_s, sample_dt_s);
        return out;
    }
    // Both wheels at the one sample time t_sample_ns: each angle moved by its own drive's
    // velocity over the difference of its age from the mean (the drives' frames arrive per
    // wheel, so one may be a cycle newer than the other; 0 when the ages agree, as in the
    // simulation), so ψ does not carry R·φ̇·Δt/(2L) each time only one wheel is new.
    const double shift_r = static_cast<double>(fr.age_ns - (now_ns - t_sample_ns)) * 1e-9;  // [s]
    const double shift_l = static_cast<double>(fl.age_ns - (now_ns - t_sample_ns)) * 1e-9;
    const Vec2 body = eso_.model().wheels_to_body(fr.angle_rad + fr.velocity_rad_s * shift_r,
                                                  fl.angle_rad + fl.velocity_rad_s * shift_l);
    // without latency compensation no prediction past the sample's time
    const std::int64_t t_est_ns = cfg_.latency_compensation ? now_ns : t_sample_ns;
    out.est = cfg_.inner_estimator == InnerEstimator::eso
                  ? eso_.update(body, t_sample_ns, fresh, t_est_ns, qd_drives)
                  : levant_.update(body, t_sample_ns, fresh, t_est_ns, qd_drives);
    // The pose integrated from the estimator's positions (filtered and, with latency
    // compensation, predicted to now), not from the raw counts: the kinematic law sees neither
    // the encoders' quantisation steps nor the delay, and the heading that turns each arc is
    // the filtered one, so its quantisation error (a sawtooth that the filter averages over the
    // many counts of its time constant) does not accumulate into x, y.
    if (fb_ok) {
        const Vec2 w = eso_.model().body_to_wheels(out.est.pos);
        odo_est_.update(w[0], w[1], 0.0, 0.0);
    }
    out.pose = odo_est_.pose();
    return out;
}

Reference Cycle::reference_step(double t_ref) noexcept {
    // a decelerating stop that has begun is the source's to carry out: told once
    if (cfg_.supervisor.stop_decelerates && !ref_stop_sent_ && sup_.state() == SupervisorState::stopping) {
        ref_.request_stop();
        ref_stop_sent_ = true;
    }
    const Reference ref = ref_.next(t_ref);
    if (ref.finished && cfg_.stop_at_trajectory_end) sup_.request_stop(k_, FaultReason::trajectory_end);
    return ref;
}

bool Cycle::limit_step(double t, const Pose& pose, const Reference& ref, const KinematicOutput& ko,
                       const DynamicOutput& dyn) noexcept {
    const hal::WheelFeedback& fr = fb_.wheel[hal::kRight];
    const hal::WheelFeedback& fl = fb_.wheel[hal::kLeft];
    double tau[2] = {dyn.tau[0], dyn.tau[1]};
    bool finite = true;
    for (double v : {dyn.tau[0], dyn.tau[1], dyn.s[0], dyn.s[1], pose.x_m, pose.y_m, pose.theta_rad})
        finite = finite && std::isfinite(v);
    if (!finite) sup_.trip(k_, FaultReason::non_finite, -1, 0.0);
    const bool over[2] = {std::fabs(tau[0]) > cfg_.torque_limit_nm, std::fabs(tau[1]) > cfg_.torque_limit_nm};
    sup_.check_saturation(k_, over, tau);
    const double speeds[2] = {fr.velocity_rad_s, fl.velocity_rad_s};
    sup_.check_runaway(k_, t, speeds, ko.distance);
    const bool active = sup_.state() == SupervisorState::run;  // metrics: tracking phase only
    const double scale = sup_.output_scale(k_, ref.finished);  // 1 run, stop (ramp / hold), 0 otherwise
    for (int w = 0; w < 2; ++w) {
        double u = scale > 0.0 ? tau[w] : 0.0;
        saturated_[w] = 0;
        if (u > cfg_.torque_limit_nm) {
            u = cfg_.torque_limit_nm;
            saturated_[w] = 1;
        } else if (u < -cfg_.torque_limit_nm) {
            u = -cfg_.torque_limit_nm;
            saturated_[w] = -1;
        }
        if (scale > 0.0 && cfg_.slew_limit_nm_s > 0.0 && have_prev_tau_) {
            const double max_step = cfg_.slew_limit_nm_s * cfg_.dt_s;
            const double clamped = std::clamp(u, prev_tau_[w] - max_step, prev_tau_[w] + max_step);
            if (clamped != u) saturated_[w] = u > clamped ? 1 : -1;
            u = clamped;
        }
        cmd_.torque_nm[w] = u * scale;  // a fault / e-stop writes 0 in the cycle that trips
    }
    return active;
}

std::int64_t Cycle::write_step(std::int64_t now_ns, std::int64_t& io_ns) noexcept {
    const std::int64_t t_write0 = clock_ != nullptr ? clock_->now_ns() : 0;
    drives_.write(now_ns, cmd_);
    if (clock_ != nullptr) io_ns += clock_->now_ns() - t_write0;
    if (cfg_.inner_estimator == InnerEstimator::eso) eso_.applied(now_ns, Vec2(cmd_.torque_nm[0], cmd_.torque_nm[1]));
    return t_write0;
}

void Cycle::metrics_step(double t, bool active, const Pose& pose, const Vec2& qd, const Reference& ref,
                         const KinematicOutput& ko, const DynamicOutput& dyn, Record& r) noexcept {
    RunMetrics& m = m_;
    ++m.cycles;
    if (have_prev_tau_) {
        m.tv_nm += std::fabs(cmd_.torque_nm[0] - prev_tau_[0]) + std::fabs(cmd_.torque_nm[1] - prev_tau_[1]);
        m.tv_time_s += cfg_.dt_s;
    }
    prev_tau_[0] = cmd_.torque_nm[0];
    prev_tau_[1] = cmd_.torque_nm[1];
    have_prev_tau_ = true;
    m.peak_torque_nm = std::max({m.peak_torque_nm, std::fabs(cmd_.torque_nm[0]), std::fabs(cmd_.torque_nm[1])});
    if (std::fabs(dyn.ed[0]) > cfg_.converge_tol_v_m_s) m.last_violation_v_s = t;
    if (std::fabs(dyn.ed[1]) > cfg_.converge_tol_w_rad_s) m.last_violation_w_s = t;
    if (t >= cfg_.transient_s && active) {
        ++m.samples_after_transient;
        m.sum_d2 += ko.distance * ko.distance;
        m.max_d = std::max(m.max_d, ko.distance);
        m.sum_ev2 += dyn.ed[0] * dyn.ed[0];
        m.sum_ew2 += dyn.ed[1] * dyn.ed[1];
        m.max_ev = std::max(m.max_ev, std::fabs(dyn.ed[0]));
        m.max_ew = std::max(m.max_ew, std::fabs(dyn.ed[1]));
    }
    if (dyn.guard_hit) ++m.guard_hits;
    if (saturated_[0] != 0 || saturated_[1] != 0) ++m.saturated_cycles;
    // the robot's true state (simulation): recorded, and its metrics (cycle.hpp, RunMetrics)
    if (truth_ != nullptr) {
        const hal::TrueState ts = truth_->true_state();
        r.x_true = ts.x_m;
        r.y_true = ts.y_m;
        r.theta_true = ts.theta_rad;
        r.v_true = ts.v_m_s;
        r.omega_true = ts.omega_rad_s;
        m.truth = true;
        if (t >= cfg_.transient_s && active) {
            m.d_true.add(std::hypot(ref.pose.x_m - ts.x_m, ref.pose.y_m - ts.y_m));
            m.odo_pos.add(std::hypot(pose.x_m - ts.x_m, pose.y_m - ts.y_m));
            m.odo_theta.add(wrap_angle(pose.theta_rad - ts.theta_rad));
            m.ev_true.add(ts.v_m_s - ko.qd_r[0]);
            m.ew_true.add(ts.omega_rad_s - ko.qd_r[1]);
            m.ev_traj_true.add(ts.v_m_s - ref.v_m_s);
            m.ew_traj_true.add(ts.omega_rad_s - ref.w_rad_s);
        }
    } else {
        r.x_true = r.y_true = r.theta_true = r.v_true = r.omega_true = std::numeric_limits<double>::quiet_NaN();
    }
    if (t >= cfg_.transient_s && active) {
        m.ev_traj.add(qd[0] - ref.v_m_s);
        m.ew_traj.add(qd[1] - ref.w_rad_s);
    }
    m.max_lateness_s = std::max(m.max_lateness_s, r.lateness);
    m.sum_lateness_s += r.lateness;
}

void Cycle::record_step(const Pose& pose, const Vec2& qd, const Reference& ref, const KinematicOutput& ko,
                        const DynamicOutput& dyn, Record& r) noexcept {
    r.state = static_cast<std::uint32_t>(sup_.state());
    r.fault = static_cast<std::uint32_t>(sup_.reason());
    r.flags = (dyn.guard_hit ? 1u : 0u) | (saturated_[0] ? 2u : 0u) | (saturated_[1] ? 4u : 0u) |
              (truth_ != nullptr ? 8u : 0u) |
              (sup_.wheel() == 0   ? 16u
               : sup_.wheel() == 1 ? 32u
                                   : 0u);
    r.x_ref = ref.pose.x_m;
    r.y_ref = ref.pose.y_m;
    r.theta_ref = ref.pose.theta_rad;
    r.x = pose.x_m;
    r.y = pose.y_m;
    r.theta = pose.theta_rad;
    r.v = qd[0];
    r.omega = qd[1];
    r.v_traj = ref.v_m_s;
    r.omega_traj = ref.w_rad_s;
    r.v_ref = ko.qd_r[0];
    r.omega_ref = ko.qd_r[1];
    r.dv_ref = ko.qdd_r[0];
    r.domega_ref = ko.qdd_r[1];
    r.distance = ko.distance;
    r.theta_e = ko.theta_e;
    r.e_v = dyn.e[0];
    r.e_omega = dyn.e[1];
    r.ed_v = dyn.ed[0];
    r.ed_omega = dyn.ed[1];
    r.edd_v = dyn.edd[0];
    r.edd_omega = dyn.edd[1];
    r.s_v = dyn.s[0];
    r.s_omega = dyn.s[1];
    r.u_eq_r = dyn.u_eq[0];
    r.u_eq_l = dyn.u_eq[1];
    r.u_n_r = dyn.u_n[0];
    r.u_n_l = dyn.u_n[1];
    r.tau_demand_r = dyn.tau[0];
    r.tau_demand_l = dyn.tau[1];
    r.tau_r = cmd_.torque_nm[0];
    r.tau_l = cmd_.torque_nm[1];
}

SupervisorState Cycle::step(std::int64_t now_ns, std::int64_t lateness_ns) noexcept {
    if (hook_ != nullptr) hook_->before_step(*this);  // operator commands (live.hpp)
    const double t = static_cast<double>(k_) * cfg_.dt_s;
    Record& r = rec_;
    r = Record{};
    r.cycle = k_;
    r.t = t;
    r.lateness = static_cast<double>(lateness_ns) * 1e-9;

    ReadOut io = read_step(now_ns, r);
    const Estimate e = estimate_step(now_ns, lateness_ns, t, io.fb_ok, r);
    const Reference ref = reference_step(e.t_ref);
    const KinematicOutput ko = kin_.update(e.pose, e.est.qd[0], e.est.qd[1], ref);  // control
    const DynamicOutput dyn = dyn_.update(e.est, ko.qd_r, ko.qdd_r, saturated_, cfg_.dt_s);
    const bool active = limit_step(t, e.pose, ref, ko, dyn);
    const std::int64_t t_write0 = write_step(now_ns, io.io_ns);
    metrics_step(t, active, e.pose, e.est.qd, ref, ko, dyn, r);
    record_step(e.pose, e.est.qd, ref, ko, dyn, r);
    if (clock_ != nullptr) {  // compute = end of the read to the start of the write
        r.compute_time = static_cast<double>(t_write0 - io.t_read_end_ns) * 1e-9;
        r.io_time = static_cast<double>(io.io_ns) * 1e-9;
    }
    if (ring_ != nullptr && k_ % cfg_.telemetry_every == 0 && !ring_->push(r)) ++m_.telemetry_dropped;
    ++k_;
    return sup_.state();
}

}  // namespace ddmr::fw
