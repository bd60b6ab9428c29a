#include "ddmr/host/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "ddmr/firmware/executive.hpp"
#include "ddmr/host/io.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/sim/sim_drives.hpp"

namespace ddmr::host {

using namespace ddmr::settings;

namespace {
std::unique_ptr<fw::Trajectory> make_trajectory_unchecked(const TrajectoryConfig& t) {
    switch (t.type) {
        case TrajectoryType::circle:
            return std::make_unique<fw::CircleTrajectory>(t.circle_cx_m, t.circle_cy_m, t.circle_radius_m,
                                                          t.circle_speed_m_s, t.circle_phase_rad);
        case TrajectoryType::eight:
            return std::make_unique<fw::EightTrajectory>(t.eight_cx_m, t.eight_cy_m, t.eight_size_m, t.eight_period_s);
        case TrajectoryType::line:
            return std::make_unique<fw::LineTrajectory>(t.line_x0_m, t.line_y0_m, t.line_heading_rad, t.line_speed_m_s);
        case TrajectoryType::waypoints:
            return std::make_unique<fw::WaypointTrajectory>(load_waypoints_csv(t.waypoints_file),
                                                            t.waypoints_peak_speed_m_s);
    }
    throw std::logic_error("unknown trajectory type");
}
// The generators validate at construction (no exceptions in the firmware): a bad one is bad input.
std::unique_ptr<fw::Trajectory> make_trajectory(const TrajectoryConfig& t) {
    std::unique_ptr<fw::Trajectory> traj = make_trajectory_unchecked(t);
    if (!traj->status().ok())
        throw InputError((t.type == TrajectoryType::waypoints ? t.waypoints_file + ": " : std::string("trajectory: ")) +
                         traj->status().message);
    return traj;
}
std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
    char buf[256];
    const int n = std::snprintf(buf, sizeof buf, f, a, b, c, d);
    return std::string(buf, n > 0 ? std::min(static_cast<std::size_t>(n), sizeof buf - 1) : 0);
}

// The horizon and step of the load-time check: the whole trajectory (a finite one) or the run's
// duration, at the loop period or finer than 1e6 samples.
fw::TrajectoryPeaks peaks_of(const fw::Trajectory& t, const AppConfig& cfg) {
    const double horizon = t.duration_s() > 0.0 ? t.duration_s() : (cfg.duration_s > 0.0 ? cfg.duration_s : 3600.0);
    return fw::sample_peaks(t, horizon, std::max(cfg.dt_s(), horizon / 1e6));
}

// The first limit the trajectory's peaks exceed, as "|v_r| = 1.2 m/s at t = 3.000 s exceeds limits.v_m_s = 1".
std::string first_excess(const fw::TrajectoryPeaks& p, const MotionLimits& l) {
    constexpr double kTol = 1e-9;
    if (l.v_m_s > 0.0 && p.v > l.v_m_s * (1.0 + kTol))
        return fmt("|v_r| = %.6g m/s at t = %.3f s exceeds limits.v_m_s = %g", p.v, p.t_v, l.v_m_s);
    if (l.omega_rad_s > 0.0 && p.w > l.omega_rad_s * (1.0 + kTol))
        return fmt("|omega_r| = %.6g rad/s at t = %.3f s exceeds limits.omega_rad_s = %g", p.w, p.t_w, l.omega_rad_s);
    if (l.accel_m_s2 > 0.0 && p.dv > l.accel_m_s2 * (1.0 + kTol))
        return fmt("|dv_r/dt| = %.6g m/s^2 at t = %.3f s exceeds limits.accel_m_s2 = %g", p.dv, p.t_dv, l.accel_m_s2);
    if (l.alpha_rad_s2 > 0.0 && p.dw > l.alpha_rad_s2 * (1.0 + kTol))
        return fmt("|domega_r/dt| = %.6g rad/s^2 at t = %.3f s exceeds limits.alpha_rad_s2 = %g", p.dw, p.t_dw,
                   l.alpha_rad_s2);
    return "";
}

// What is left of a limit for a ramp term after the trajectory's own peak (no limit: the ramp's own).
double ramp_room(double ramp, double limit, double own_peak) {
    return limit > 0.0 ? std::min(ramp, limit - own_peak) : ramp;
}
}  // namespace

void resolve_initial_pose(AppConfig& cfg) {
    bool* given = cfg.initial_pose_given;
    if (given[0] && given[1] && given[2]) return;
    fw::Pose d{};  // the default
    const ReferenceConfig& rc = cfg.reference;
    const TrajectoryConfig& t = cfg.trajectory;
    if (cfg.live.enabled || rc.relative_to_start) {  // the live reference starts at the robot's pose
        d = {};
    } else if (rc.max_start_offset_m > 0.0) {
        d = make_trajectory(t)->sample(0.0).pose;
    } else if (t.type == TrajectoryType::circle) {
        // P0 on the circle at the phase φ, tangent ±(−sin φ, cos φ); left of it is inside for
        // v > 0 (counter-clockwise), outside for v < 0. θ = φ ± π/2 − π/6, folded (π/3, −2π/3).
        const double c = std::cos(t.circle_phase_rad), s = std::sin(t.circle_phase_rad);
        const double dir = t.circle_speed_m_s < 0.0 ? -1.0 : 1.0;
        const double tx = -s * dir, ty = c * dir;  // unit tangent
        const double nx = -ty, ny = tx;            // unit left
        d.x_m = t.circle_cx_m + t.circle_radius_m * c - 0.5 * tx + 0.5 * nx;
        d.y_m = t.circle_cy_m + t.circle_radius_m * s - 0.5 * ty + 0.5 * ny;
        d.theta_rad = fw::wrap_angle(t.circle_phase_rad + (dir > 0.0 ? M_PI / 3.0 : -2.0 * M_PI / 3.0));
    } else {
        const fw::Pose p0 = make_trajectory(t)->sample(0.0).pose;
        const double c = std::cos(p0.theta_rad), s = std::sin(p0.theta_rad);
        d.x_m = p0.x_m - 0.5 * c - 0.5 * s;
        d.y_m = p0.y_m - 0.5 * s + 0.5 * c;
        d.theta_rad = fw::wrap_angle(p0.theta_rad - M_PI / 6.0);
    }
    fw::Pose& p = cfg.cycle.initial_pose;
    if (!given[0]) p.x_m = d.x_m;
    if (!given[1]) p.y_m = d.y_m;
    if (!given[2]) p.theta_rad = d.theta_rad;
    cfg.plant.initial_pose = p;
}

ReferencePlan plan_reference(const AppConfig& given) {
    AppConfig resolved = given;
    resolve_initial_pose(resolved);
    const AppConfig& cfg = resolved;
    ReferencePlan plan;
    plan.trajectory = make_trajectory(cfg.trajectory);
    const MotionLimits& lim = cfg.motion;
    const ReferenceConfig& rc = cfg.reference;
    const bool ramps = rc.start_from_rest || cfg.cycle.supervisor.stop_decelerates;
    const std::string where = cfg.source + ": trajectory (" + std::string(to_string(cfg.trajectory.type)) + "): ";
    plan.peaks = peaks_of(*plan.trajectory, cfg);
    if (!plan.peaks.finite) throw ConfigError(where + fmt("a non-finite reference at t = %.3f s", plan.peaks.t_v));
    std::string excess = first_excess(plan.peaks, lim);
    if (!excess.empty() && cfg.trajectory.type == TrajectoryType::waypoints) {
        // A waypoint path is re-timed to fit: speeds scale with its peak speed, accelerations with
        // its square. With ramps, half of an acceleration limit is kept for them.
        const fw::TrajectoryPeaks& p = plan.peaks;
        const double share = ramps ? 0.5 : 1.0;
        double k = 1.0;
        if (lim.v_m_s > 0.0 && p.v > 0.0) k = std::min(k, lim.v_m_s / p.v);
        if (lim.omega_rad_s > 0.0 && p.w > 0.0) k = std::min(k, lim.omega_rad_s / p.w);
        if (lim.accel_m_s2 > 0.0 && p.dv > 0.0) k = std::min(k, std::sqrt(share * lim.accel_m_s2 / p.dv));
        if (lim.alpha_rad_s2 > 0.0 && p.dw > 0.0) k = std::min(k, std::sqrt(share * lim.alpha_rad_s2 / p.dw));
        k *= 0.999;  // the sampled peaks are a hair below the true ones
        TrajectoryConfig slower = cfg.trajectory;
        slower.waypoints_peak_speed_m_s *= k;
        plan.trajectory = make_trajectory(slower);
        plan.peaks = peaks_of(*plan.trajectory, cfg);
        excess = first_excess(plan.peaks, lim);
        plan.note = fmt("waypoints slowed to fit the limits: peak speed %.6g m/s (configured %.6g), %.3f s long",
                        slower.waypoints_peak_speed_m_s, cfg.trajectory.waypoints_peak_speed_m_s,
                        plan.trajectory->duration_s());
    }
    if (!excess.empty()) throw ConfigError(where + excess);

    plan.time_scaled = ramps || rc.relative_to_start;
    fw::TimeScaling& ts = plan.scaling;
    ts.start_from_rest = rc.start_from_rest;
    ts.relative = rc.relative_to_start;
    ts.frame = cfg.cycle.initial_pose;
    if (ramps) {
        const fw::TrajectoryPeaks& p = plan.peaks;
        // Path-time bounds that keep v·s̈ (ω·s̈) within what the trajectory leaves of a limit.
        const auto bounds = [&](const RampConfig& r, const char* key, double& sdd, double& sddd) {
            const double a = ramp_room(r.accel_m_s2, lim.accel_m_s2, p.dv);
            const double al = ramp_room(r.alpha_rad_s2, lim.alpha_rad_s2, p.dw);
            if ((p.v > 1e-12 && a <= 0.0) || (p.w > 1e-12 && al <= 0.0))
                throw ConfigError(where + "its own acceleration (" + fmt("%.6g m/s^2, %.6g rad/s^2", p.dv, p.dw) +
                                  ") leaves nothing of limits.accel_m_s2 / alpha_rad_s2 for the " + key +
                                  " ramp: raise the limit or slow the trajectory");
            sdd = fw::path_rate_bound(a, p.v, al, p.w, 1.0);
            sddd = fw::path_rate_bound(lim.jerk_m_s3 > 0.0 ? std::min(r.jerk_m_s3, lim.jerk_m_s3) : r.jerk_m_s3, p.v,
                                       lim.angular_jerk_rad_s3 > 0.0
                                           ? std::min(r.angular_jerk_rad_s3, lim.angular_jerk_rad_s3)
                                           : r.angular_jerk_rad_s3,
                                       p.w, 1.0);
        };
        bounds(rc.start, "start", ts.start_sdd_max, ts.start_sddd_max);
        bounds(rc.stop, "stop", ts.stop_sdd_max, ts.stop_sddd_max);
    }

    if (ramps &&
        (lim.accel_m_s2 > 0.0 || lim.alpha_rad_s2 > 0.0 || lim.jerk_m_s3 > 0.0 || lim.angular_jerk_rad_s3 > 0.0)) {
        // The bounds above are exact for a constant-speed path; on one whose own speed changes the
        // chain rule's cross terms add to the jerk. So the time-scaled reference itself is checked:
        // the start ramp, and stops begun at the start ramp's middle and end and where the
        // trajectory peaks, each sampled every period to rest.
        const fw::TimeScaledSource probe(*plan.trajectory, ts);
        const double ramp = probe.start_ramp_s(), lag = ramp / 2.0;  // the path time lags by ~ramp/2
        const double stops[] = {-1.0,
                                ramp / 2.0,
                                ramp,
                                plan.peaks.t_v + lag,
                                plan.peaks.t_w + lag,
                                plan.peaks.t_dv + lag,
                                plan.peaks.t_dw + lag};
        const double h = cfg.dt_s();
        for (double t_stop : stops) {
            fw::TimeScaledSource src(*plan.trajectory, ts);
            const double t_end =
                t_stop < 0.0 ? ramp + 10.0 * h : t_stop + 2.0 * probe.stop_distance() + ramp + 10.0 * h;
            const char* phase = t_stop < 0.0 ? "the start ramp" : "a stop";
            fw::Reference prev{};
            // Before its stop the source is a pure function of t: sampling starts just before it.
            const double t_begin = t_stop < 0.0 ? 0.0 : std::max(0.0, t_stop - 2.0 * h);
            const auto n = static_cast<std::uint64_t>(std::ceil((t_end - t_begin) / h));
            for (std::uint64_t i = 0; i <= n; ++i) {
                const double t = t_begin + static_cast<double>(i) * h;
                if (t_stop >= 0.0 && t >= t_stop) src.request_stop();
                const fw::Reference r = src.next(t);
                const auto beyond = [&](double value, double limit, const char* what, const char* key,
                                        const char* unit) {
                    if (limit > 0.0 && std::fabs(value) > limit * (1.0 + 1e-6) + 1e-9)
                        throw ConfigError(where + "in " + phase +
                                          (t_stop >= 0.0 ? fmt(" (begun at t = %.3f s)", t_stop) : std::string()) +
                                          ": " + what + fmt(" = %.6g ", std::fabs(value)) + unit +
                                          fmt(" at t = %.3f s", t) + " exceeds limits." + key + fmt(" = %g", limit) +
                                          " (the trajectory's own speed changes add to the ramp's): lower "
                                          "reference.start / reference.stop or slow the trajectory");
                };
                beyond(r.dv_m_s2, lim.accel_m_s2, "|dv_r/dt|", "accel_m_s2", "m/s^2");
                beyond(r.dw_rad_s2, lim.alpha_rad_s2, "|domega_r/dt|", "alpha_rad_s2", "rad/s^2");
                if (i > 0) {
                    beyond((r.dv_m_s2 - prev.dv_m_s2) / h, lim.jerk_m_s3, "|jerk|", "jerk_m_s3", "m/s^3");
                    beyond((r.dw_rad_s2 - prev.dw_rad_s2) / h, lim.angular_jerk_rad_s3, "|angular jerk|",
                           "angular_jerk_rad_s3", "rad/s^3");
                }
                prev = r;
            }
        }
    }

    // Arming: the robot (the odometry starts at initial_pose) against the reference's start.
    const fw::Pose robot = cfg.cycle.initial_pose;
    fw::Pose start = plan.trajectory->sample(0.0).pose;
    if (plan.time_scaled) start = fw::TimeScaledSource(*plan.trajectory, ts).next(0.0).pose;
    const double d = std::hypot(start.x_m - robot.x_m, start.y_m - robot.y_m);
    const double dth = std::fabs(fw::wrap_angle(start.theta_rad - robot.theta_rad));
    if ((rc.max_start_offset_m > 0.0 && d > rc.max_start_offset_m) ||
        (rc.max_start_offset_rad > 0.0 && dth > rc.max_start_offset_rad))
        throw ConfigError(
            cfg.source + ": refusing to arm: the robot stands at " +
            fmt("(x %.3f m, y %.3f m, theta %.3f rad)", robot.x_m, robot.y_m, robot.theta_rad) +
            " (initial_pose), the reference starts at " +
            fmt("(x %.3f m, y %.3f m, theta %.3f rad)", start.x_m, start.y_m, start.theta_rad) + ": " +
            fmt("%.3f m and %.3f rad apart, beyond reference.max_start_offset_m = %g / max_start_offset_rad = %g", d,
                dth, rc.max_start_offset_m, rc.max_start_offset_rad) +
            " (place the robot on the start, or set reference.relative_to_start)");
    if (plan.time_scaled) {
        const fw::TimeScaledSource probe(*plan.trajectory, ts);
        // The longest stop (from full speed, or during the start ramp: its acceleration unwound
        // first) must end before the supervisor's bound, or every such stop would trip.
        const double longest_stop_s = 2.0 * probe.stop_distance() + ts.start_sdd_max / ts.start_sddd_max;
        if (cfg.cycle.supervisor.stop_decelerates && longest_stop_s >= cfg.cycle.supervisor.stop_timeout_s)
            throw ConfigError(
                cfg.source + ": " +
                fmt("the decelerating stop takes up to %.3f s, not less than supervisor.stop_timeout_s = %g",
                    longest_stop_s, cfg.cycle.supervisor.stop_timeout_s) +
                ": raise reference.stop.decel_m_s2 / jerk_m_s3 or the timeout");
        std::string n = rc.start_from_rest ? fmt("starts from rest (%.3f s ramp)", probe.start_ramp_s())
                                           : std::string("starts at full speed");
        if (cfg.cycle.supervisor.stop_decelerates)
            n += fmt(", stops along its path (%.3f s from full speed, %.3f s of path time), then %.3f s held",
                     2.0 * probe.stop_distance(), probe.stop_distance(), cfg.cycle.supervisor.stop_hold_s);
        if (rc.relative_to_start) n += ", relative to the start pose";
        plan.note = plan.note.empty() ? n : plan.note + "; " + n;
    }
    return plan;
}

namespace {

// A real backend stamps its samples on CLOCK_MONOTONIC and compares them with the cycle's now
// (hal/clock.hpp): on the lock-step clock (time from 0) every sample age would be minus the
// uptime and no feedback timeout could ever fire. DDS peers keep wall-clock time; the lock-step
// clock runs as fast as it can (docs/ros2.md). Both refused before anything is made.
void check_clock_choice(const AppConfig& cfg) {
    if (cfg.backend != "sim" && !cfg.realtime)
        throw ConfigError(cfg.source + ": loop.realtime is false but backend is " + cfg.backend +
                          ": real drives keep real time, set loop.realtime: true (or --realtime)");
    if (cfg.dds.enabled && !cfg.realtime)
        throw ConfigError(cfg.source +
                          ": dds.enabled needs loop.realtime: true (or --realtime): commands and odometry "
                          "on the wire are on the wall clock, the lock-step clock runs faster");
}

// The live inputs (docs/live.md): every mailbox and path slot, made before the first cycle; the
// producer (the script of --commands, or the hook's: DDS) fills them from its thread.
struct LiveParts {
    std::unique_ptr<fw::LiveInputs> in;
    std::optional<fw::LiveSource> src;
    std::optional<fw::LiveOperatorHook> hook;
    std::unique_ptr<LiveClock> clock;
    std::unique_ptr<ScriptedProducer> script;
    LiveProducer* producer = nullptr;
    fw::LiveConfig cfg;
};

// Rows after t = 0 play on the loop's clock, and the loop starts only once armed: a disarmed
// start armed by a later row would wait for ever.
void check_script_arms_at_start(const AppConfig& cfg, const std::vector<ScriptRow>& rows) {
    if (!cfg.live.start_disarmed) return;
    bool armed_at_start = false;
    for (const ScriptRow& r : rows) {
        if (r.kind != ScriptRow::Kind::op || r.action != fw::OperatorAction::arm) continue;
        if (r.t_s <= 0.0) armed_at_start = true;
        else if (!armed_at_start)
            throw ConfigError("--commands " + cfg.live_commands_file + ": row " + std::to_string(r.row) +
                              ": arm at t = " + fmt("%g", r.t_s) +
                              " s: with live.start_disarmed the loop starts only once armed, so the arm "
                              "must be at t <= 0 (rows after it play on the loop's clock)");
    }
}

void make_live_parts(const AppConfig& cfg, const RunHooks& hooks, LiveParts& live, RunResult& res) {
    if (!cfg.live.enabled) {
        if (!cfg.live_commands_file.empty())
            throw ConfigError("--commands " + cfg.live_commands_file +
                              ": needs live.enabled: true in the configuration");
        return;
    }
    std::vector<ScriptRow> rows;
    if (!cfg.live_commands_file.empty()) rows = load_live_script(cfg.live_commands_file);  // bad row: exit 2
    if (!cfg.live_commands_file.empty() && hooks.live_producer != nullptr)
        throw ConfigError("--commands " + cfg.live_commands_file +
                          ": the live inputs already have a producer (one per run: the mailboxes are single-producer)");
    live.in = std::make_unique<fw::LiveInputs>();
    live.cfg = make_live_config(cfg);
    live.src.emplace(*live.in, live.cfg);
    live.hook.emplace(*live.in);
    live.clock = std::make_unique<LiveClock>(cfg.realtime, std::llround(cfg.dt_s() * 1e9), *live.in);
    if (!cfg.live_commands_file.empty()) {
        check_script_arms_at_start(cfg, rows);
        live.script = std::make_unique<ScriptedProducer>(std::move(rows));
        live.producer = live.script.get();
    } else {
        live.producer = hooks.live_producer;
    }
    res.live = true;
    res.reference_note =
        fmt("live: starts at rest at (%.3f m, %.3f m, %.3f rad), command timeout %.3g s", cfg.cycle.initial_pose.x_m,
            cfg.cycle.initial_pose.y_m, cfg.cycle.initial_pose.theta_rad, cfg.live.command_timeout_s) +
        (cfg.live.start_disarmed ? ", started disarmed (waits for arm)" : "");
}

// The backend's drives: the simulated robot in-process, or the executable's CAN backend.
std::unique_ptr<hal::WheelDrives> make_drives(const AppConfig& cfg, const RunHooks& hooks,
                                              std::unique_ptr<sim::SimRobot>& robot) {
    if (cfg.backend == "sim") {
        robot = std::make_unique<sim::SimRobot>(cfg.plant, cfg.sensors);
        return std::make_unique<sim::SimWheelDrives>(*robot);
    }
    if (!hooks.make_can_backend) throw std::runtime_error("backend 'can' is not built into this executable");
    return hooks.make_can_backend(cfg);
}

// The telemetry writer thread, with telemetry on or a producer's tap (the DDS state out, which
// takes the records from the writer thread also with telemetry off: no file then). Null: neither.
std::unique_ptr<TelemetryWriter> start_telemetry(const AppConfig& cfg, fw::TelemetryRing& ring, RecordTap* tap,
                                                 RunResult& res) {
    if (!cfg.telemetry && tap == nullptr) return nullptr;
    if (cfg.telemetry) {
        std::filesystem::create_directories(cfg.out_dir);
        res.telemetry_path = (std::filesystem::path(cfg.out_dir) / "telemetry.csv").string();
    }
    auto writer = std::make_unique<TelemetryWriter>(ring, res.telemetry_path);
    writer->set_tap(tap);
    writer->start();
    return writer;
}

void emit_verdict(fw::LiveInputs& in, const fw::OperatorCommand& c, fw::LiveReason r) {
    fw::LiveEvent e;
    e.kind = r == fw::LiveReason::none ? fw::LiveEventKind::operator_accepted : fw::LiveEventKind::operator_refused;
    e.reason = r;
    e.action = c.action;
    in.emit(e);
    (r == fw::LiveReason::none ? in.counters.operator_accepted : in.counters.operator_refused)
        .fetch_add(1, std::memory_order_relaxed);
}

// Live, started disarmed (docs/safety.md, "Live commands"): waits, the drives not started (no
// enable, no torque, nothing read), until an operator arm (true); stop / e-stop (or a signal, or
// a script with nothing more to send) end the run without the drives ever started (false).
bool wait_armed(const AppConfig& cfg, const RunHooks& hooks, LiveParts& live, fw::Cycle& cycle) {
    if (!cfg.live.enabled || !cfg.live.start_disarmed) return true;
    for (;;) {
        if (hooks.stop != nullptr && hooks.stop->load()) {
            cycle.request_stop(fw::FaultReason::stop_request);  // init → safe
            return false;
        }
        fw::OperatorCommand c;
        while (live.in->operator_commands.pop(c)) {
            const fw::LiveReason r = fw::operator_verdict(cycle.state(), c.action);
            emit_verdict(*live.in, c, r);
            if (r != fw::LiveReason::none) continue;
            if (c.action == fw::OperatorAction::arm) {
                // what was sent while it waited disarmed is refused, never driven at the arm
                if (live.src) live.src->set_accept_after_ns(c.receive_ns);
                return true;
            }
            if (c.action == fw::OperatorAction::stop) cycle.request_stop(fw::FaultReason::stop_request);
            if (c.action == fw::OperatorAction::estop) cycle.request_estop();
            return false;
        }
        if (live.producer != nullptr && live.producer->exhausted() && live.in->operator_commands.size() == 0) {
            cycle.request_stop(fw::FaultReason::stop_request);  // nothing will arm it
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
}

// The live inputs' end of the run: the producer's log, the events, the counters.
void collect_live(LiveParts& live, RunResult& res) {
    if (live.producer != nullptr) res.live_log = live.producer->log();
    if (!live.in) return;
    fw::LiveEvent e;
    while (live.in->pop_event(e)) res.live_log.push_back(format_live_event(e));
    const fw::LiveCounters& k = live.in->counters;
    char b[400];
    std::snprintf(b, sizeof b,
                  "velocity commands %u taken (%u clamped, %u dropped), %u timeouts; paths %u accepted, %u refused; "
                  "operator commands %u accepted, %u refused; %u events dropped",
                  k.velocity_taken.load(), k.velocity_clamped.load(), k.velocity_dropped.load(), k.timeouts.load(),
                  k.paths_accepted.load(), k.paths_refused.load(), k.operator_accepted.load(),
                  k.operator_refused.load(), k.events_dropped.load());
    res.live_counters = b;
}

struct ProducerGuard {  // the producer stops on every way out
    LiveProducer* p = nullptr;
    ~ProducerGuard() {
        if (p != nullptr) p->stop();
    }
};

}  // namespace

RunResult run(const AppConfig& given, const RunHooks& hooks) {
    AppConfig resolved = given;
    resolve_initial_pose(resolved);  // the start pose the configuration left to the trajectory
    const AppConfig& cfg = resolved;
    check_clock_choice(cfg);
    RunResult res;
    // --- initialisation: every object the cycle touches, before the first cycle ---
    const fw::Model model(cfg.model);
    ReferencePlan plan;
    if (!cfg.live.enabled) plan = plan_reference(cfg);  // checked against the limits and the start pose
    const std::unique_ptr<fw::Trajectory> traj = std::move(plan.trajectory);
    res.reference_note = plan.note;
    std::optional<fw::TimeScaledSource> scaled;
    if (plan.time_scaled) scaled.emplace(*traj, plan.scaling);
    LiveParts live;
    make_live_parts(cfg, hooks, live, res);
    LiveProducer* const producer = live.producer;
    const fw::KinematicController kin(cfg.kinematic_law, cfg.kinematic);
    fw::DynamicController dyn(cfg.dynamic_law, model, cfg.dynamic);
    res.gamma2 = dyn.gamma2();
    res.beta = dyn.beta();

    std::unique_ptr<sim::SimRobot> robot;
    const std::unique_ptr<hal::WheelDrives> drives = make_drives(cfg, hooks, robot);
    auto ring = std::make_unique<fw::TelemetryRing>();
    RecordTap* tap = producer != nullptr ? producer->record_tap() : nullptr;
    const std::unique_ptr<TelemetryWriter> writer = start_telemetry(cfg, *ring, tap, res);
    fw::TelemetryRing* ring_ptr = writer ? ring.get() : nullptr;

    sim::LockStepClock lockstep(ring_ptr, 1);
    linux_clock::MonotonicClock monotonic;
    std::optional<LockStepPacing> paced;  // lock-step with a pacing producer: the script's times exactly
    if (!cfg.realtime && producer != nullptr) paced.emplace(lockstep, *producer);
    hal::Clock& clock = cfg.realtime ? static_cast<hal::Clock&>(monotonic)
                        : paced      ? static_cast<hal::Clock&>(*paced)
                                     : static_cast<hal::Clock&>(lockstep);
    hal::Clock* const io_clock = cfg.realtime ? &clock : nullptr;
    std::optional<fw::Cycle> cycle_store;  // on the live source, the time-scaled one, or the trajectory itself
    if (live.src)
        cycle_store.emplace(cfg.cycle, model, *drives, static_cast<fw::ReferenceSource&>(*live.src), kin, dyn, ring_ptr,
                            io_clock);
    else if (scaled)
        cycle_store.emplace(cfg.cycle, model, *drives, static_cast<fw::ReferenceSource&>(*scaled), kin, dyn, ring_ptr,
                            io_clock);
    else cycle_store.emplace(cfg.cycle, model, *drives, *traj, kin, dyn, ring_ptr, io_clock);
    fw::Cycle& cycle = *cycle_store;
    if (live.hook) cycle.set_step_hook(&*live.hook);

    fw::ExecutiveConfig ec;  // the period is the cycle's (cfg.cycle.dt_s)
    ec.max_cycles = static_cast<std::uint64_t>(std::llround(cfg.duration_s * cfg.rate_hz));
    ec.stop = hooks.stop;
    ec.stop_now = hooks.stop_now;
    ec.overrun_budget = cfg.overrun_budget;
    std::shared_ptr<fw::CycleTiming> timing;
    if (cfg.realtime) timing = std::make_shared<fw::CycleTiming>();  // 240 KB, before the drives start
    ec.timing = timing.get();

    // Drive start-up, then the first cycle at once: a CAN backend queues the drives' frames from
    // start() on, so nothing slow (allocation, thread set-up, page faults) may sit in between.
    bool started = false;
    auto start_drives = [&] {
        cycle.arming();
        const hal::StartResult sr = drives->start();
        res.backend_message = sr.message;
        if (!sr.ok) throw std::runtime_error(std::string("backend start-up failed: ") + sr.message);
        started = true;
    };
    ProducerGuard producer_guard;
    if (producer != nullptr) {
        producer->start(*live.in, live.cfg, cfg.dt_s(), *live.clock);
        producer_guard.p = producer;
    }

    // --- the loop: no allocation from here to the end of run_fixed_rate ---
    auto loop = [&] {
        const std::uint64_t alloc0 = hooks.allocations_this_thread ? hooks.allocations_this_thread() : 0;
        // The live count for the diagnostics (no cost per cycle: the counter adds to it only when
        // this thread allocates).
        const bool mirrored = hooks.mirror_allocations != nullptr && tap != nullptr;
        if (mirrored) {
            tap->cycle_allocations.store(0, std::memory_order_relaxed);
            tap->allocations_counted.store(true, std::memory_order_relaxed);
            hooks.mirror_allocations(&tap->cycle_allocations);
        }
        // begin() first (its read takes time: 0.2-0.4 ms inside UML), then t0: slot 0 of the schedule
        // is exactly the summary's "t0 CLOCK_MONOTONIC", and begin() cannot make cycle 0 late.
        const bool armed = cycle.begin(clock.now_ns());
        res.t0_clock_ns = clock.now_ns();
        ec.start_ns = res.t0_clock_ns;
        if (live.src) {  // receive times are on the cycle's clock from here (t = 0: t0)
            live.src->set_time_origin_ns(res.t0_clock_ns);
            live.clock->set_origin_ns(res.t0_clock_ns);
        }
        if (armed) res.exec = fw::run_fixed_rate(clock, cycle, ec);
        if (mirrored) hooks.mirror_allocations(nullptr);
        const std::uint64_t alloc1 = hooks.allocations_this_thread ? hooks.allocations_this_thread() : 0;
        res.allocations_counted = hooks.allocations_this_thread != nullptr;
        res.cycle_allocations = alloc1 - alloc0;
    };
    if (cfg.realtime) {
        // Real time: the loop on its own thread with the `realtime:` settings (realtime.hpp).
        RtSystem& sys = hooks.rt_system != nullptr ? *hooks.rt_system : linux_rt_system();
        // The thread is set up first (settings, pre-faulted stack); it starts the drives itself.
        const auto body = [&] {
            if (!wait_armed(cfg, hooks, live, cycle)) return;  // never armed: the drives never started
            res.live_armed = res.live;
            start_drives();
            loop();
        };
        CycleThreadResult ct = run_on_cycle_thread(cfg.rt, sys, body, [&](const RealtimeReport& rep) {
            // Said once: as a warning when the run goes on; when required, the start-up error says it.
            if (rep.any_refused() && hooks.warn && !cfg.rt.required)
                hooks.warn("running on without: " + rep.refusals());
        });
        res.realtime = ct.report;
        if (!ct.ran) {
            std::string stop_note;
            if (started) {
                const hal::StopResult sr = drives->stop();
                if (!sr.confirmed) stop_note = "; " + format_stop_line(sr);
            }
            if (writer) writer->stop();
            throw std::runtime_error(ct.error + stop_note);
        }
        res.timing = timing;
    } else {
        const bool armed = wait_armed(cfg, hooks, live, cycle);
        res.live_armed = res.live && armed;
        if (armed) {
            try {
                start_drives();
            } catch (...) {
                if (writer) writer->stop();
                throw;
            }
            loop();  // lock-step: virtual time, as fast as possible, on the calling thread
        }
    }

    res.state = cycle.state();
    // Every way out of the loop (its end, a fault, a signal) comes here: zero torque and disable,
    // retried and confirmed by the drives within the backend's stop timeout. Only a confirmed
    // stop marks the supervisor safe; an unconfirmed one is the summary's NOT CONFIRMED (exit 1).
    // A live run that was never armed never started its drives: nothing to stop.
    if (started) {
        res.stop = drives->stop();
        res.stop_ran = true;
        if (res.stop.confirmed) cycle.drives_disabled();
    }
    if (producer != nullptr) {
        producer->stop();
        producer_guard.p = nullptr;
    }
    collect_live(live, res);
    if (writer) {
        writer->stop();
        res.telemetry_written = writer->written();
        res.telemetry_io_error = writer->io_error();
    }
    res.metrics = cycle.metrics();
    res.supervisor = cycle.supervisor();
    res.fault = cycle.fault();
    res.fault_wheel = cycle.fault_wheel();
    res.fault_code = cycle.fault_code();
    return res;
}

std::string format_timing_stats(const fw::TimingHistogram& h) {
    char b[256];
    const int n = std::snprintf(
        b, sizeof b, "min %.1f us, mean %.1f us, p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.1f us",
        static_cast<double>(h.min_ns()) * 1e-3, h.mean_ns() * 1e-3, static_cast<double>(h.percentile_ns(0.5)) * 1e-3,
        static_cast<double>(h.percentile_ns(0.99)) * 1e-3, static_cast<double>(h.percentile_ns(0.999)) * 1e-3,
        static_cast<double>(h.max_ns()) * 1e-3);
    std::string s(b, n > 0 ? static_cast<std::size_t>(n) : 0);
    if (h.overflow() > 0)
        s += ", " + std::to_string(h.overflow()) + " >= " + std::to_string(fw::TimingHistogram::kBins / 1000) + " ms";
    return s;
}

std::string format_stop_line(const hal::StopResult& s) {
    char b[512];
    const long long ms = static_cast<long long>((s.elapsed_ns + 500'000) / 1'000'000);
    int n = 0;
    if (s.confirmed) n = std::snprintf(b, sizeof b, "drives stop: CONFIRMED (%s) in %lld ms", s.message, ms);
    else
        n = std::snprintf(b, sizeof b, "drives stop: NOT CONFIRMED: %s after %lld ms",
                          s.message[0] ? s.message : "no answer", ms);
    std::string line(b, n > 0 ? std::min(static_cast<std::size_t>(n), sizeof b - 1) : 0);
    if (s.frames_refused > 0) {
        std::snprintf(b, sizeof b, "; %u frame send%s refused by the bus (TX queue full), retried", s.frames_refused,
                      s.frames_refused == 1 ? "" : "s");
        line += b;
    }
    if (s.frames_given_up > 0) {
        std::snprintf(b, sizeof b, "; %u stop frame%s NEVER SENT", s.frames_given_up,
                      s.frames_given_up == 1 ? "" : "s");
        line += b;
    }
    return line;
}

std::string format_summary(const AppConfig& cfg, const RunResult& r) {
    const fw::RunMetrics& m = r.metrics;
    char b[4096];
    std::ostringstream o;
    std::snprintf(b, sizeof b, "ddmr run: %s + %s on %s, backend %s, %.0f Hz, %s\n", to_string(cfg.dynamic_law),
                  to_string(cfg.kinematic_law), cfg.live.enabled ? "live inputs" : to_string(cfg.trajectory.type),
                  cfg.backend.c_str(), cfg.rate_hz, cfg.realtime ? "real time" : "lock-step (as fast as possible)");
    o << b;
    std::snprintf(b, sizeof b, "  cycles run              %llu (overruns %llu, skipped slots %llu)\n",
                  static_cast<unsigned long long>(r.exec.cycles), static_cast<unsigned long long>(r.exec.overruns),
                  static_cast<unsigned long long>(r.exec.skipped_slots));
    o << b;
    std::snprintf(b, sizeof b, "  state                   %s at the end of the loop%s%s\n", fw::to_string(r.state),
                  r.fault != fw::FaultReason::none ? ", reason " : "",
                  r.fault != fw::FaultReason::none ? fw::to_string(r.fault) : "");
    o << b;
    if (r.state == fw::SupervisorState::fault || r.state == fw::SupervisorState::estop) {
        std::snprintf(b, sizeof b, "  fault detail            wheel %d, value %.6g, code %u (0x%X)\n", r.fault_wheel,
                      r.supervisor.value(), r.fault_code, r.fault_code);
        o << b;
        if (r.stop_ran && r.stop.tx_dropped > m.bus_tx_dropped) {
            std::snprintf(
                b, sizeof b,
                "  trip's last frames      %u refused by the bus after the trip (zero torque / e-stop); the drives' "
                "stop below resent torque 0 and disable\n",
                r.stop.tx_dropped - m.bus_tx_dropped);
            o << b;
        }
    }
    o << "  supervisor transitions ";
    for (std::size_t i = 0; i < r.supervisor.log_size(); ++i) {
        const fw::Transition& t = r.supervisor.log()[i];
        std::snprintf(b, sizeof b, "%s%s->%s (%s, cycle %llu)", i ? ", " : " ", fw::to_string(t.from),
                      fw::to_string(t.to), fw::to_string(t.reason), static_cast<unsigned long long>(t.cycle));
        o << b;
    }
    if (r.supervisor.transitions() > r.supervisor.log_size())
        o << " (+" << (r.supervisor.transitions() - r.supervisor.log_size()) << " more)";
    o << "\n";
    if (!r.reference_note.empty()) o << "  reference               " << r.reference_note << "\n";
    if (r.live) {  // docs/live.md
        if (!r.live_armed) o << "  live                    NEVER ARMED: the drives were not started\n";
        o << "  live inputs             " << r.live_counters << "\n";
        constexpr std::size_t kShown = 40;
        for (std::size_t i = 0; i < r.live_log.size() && i < kShown; ++i) o << "    " << r.live_log[i] << "\n";
        if (r.live_log.size() > kShown) o << "    (+" << r.live_log.size() - kShown << " more)\n";
    }
    // The robot's figures where the backend knows its true state (the simulated robot), else the
    // firmware's estimates; each line says which (cycle.hpp, RunMetrics).
    std::snprintf(b, sizeof b, "  distance error (t>%.1fs) RMS %.6f m, max %.6f m (%s)\n", cfg.cycle.transient_s,
                  m.best_rms_distance(), m.best_max_distance(),
                  m.truth ? "true pose to the reference" : "odometry's pose: this backend has no true state");
    o << b;
    if (m.truth) {
        std::snprintf(b, sizeof b, "  distance, odometry's    RMS %.6f m, max %.6f m (the firmware's estimated pose)\n",
                      m.rms_distance(), m.max_d);
        o << b;
        std::snprintf(b, sizeof b,
                      "  odometry error          position RMS %.3g m, max %.3g m; heading RMS %.3g rad, max %.3g rad "
                      "(estimated - true)\n",
                      m.rms(m.odo_pos), m.odo_pos.max, m.rms(m.odo_theta), m.odo_theta.max);
        o << b;
        std::snprintf(b, sizeof b,
                      "  velocity errors RMS     v %.6f m/s, omega %.6f rad/s (true - kinematic command)\n",
                      m.rms(m.ev_true), m.rms(m.ew_true));
        o << b;
        std::snprintf(
            b, sizeof b,
            "  measured velocity errs  v %.6f m/s, omega %.6f rad/s (estimated by %s - command: what the loop sees)\n",
            m.rms_ev(), m.rms_ew(), to_string(cfg.cycle.inner_estimator));
        o << b;
        std::snprintf(b, sizeof b,
                      "  vs trajectory velocity  v %.6f m/s, omega %.6f rad/s RMS (true - the trajectory's)\n",
                      m.rms(m.ev_traj_true), m.rms(m.ew_traj_true));
        o << b;
    } else {
        std::snprintf(b, sizeof b,
                      "  velocity errors RMS     v %.6f m/s, omega %.6f rad/s (estimated by %s - kinematic command)\n",
                      m.rms_ev(), m.rms_ew(), to_string(cfg.cycle.inner_estimator));
        o << b;
        std::snprintf(
            b, sizeof b,
            "  vs trajectory velocity  v %.6f m/s, omega %.6f rad/s RMS (estimated by %s - the trajectory's)\n",
            m.rms(m.ev_traj), m.rms(m.ew_traj), to_string(cfg.cycle.inner_estimator));
        o << b;
    }
    std::snprintf(b, sizeof b, "  torque total variation  %.3f Nm/s (sum of both wheels)\n", m.tv_per_s());
    o << b;
    std::snprintf(b, sizeof b, "  peak torque             %.3f Nm\n", m.peak_torque_nm);
    o << b;
    std::snprintf(b, sizeof b, "  convergence (|e_v|<%.3g, |e_w|<%.3g) v %.3f s, omega %.3f s\n",
                  cfg.cycle.converge_tol_v_m_s, cfg.cycle.converge_tol_w_rad_s, m.last_violation_v_s,
                  m.last_violation_w_s);
    o << b;
    if (cfg.dynamic_law == fw::DynamicLaw::tsm) {
        std::snprintf(b, sizeof b, "  TSM singularity guard   %llu cycles\n",
                      static_cast<unsigned long long>(m.guard_hits));
        o << b;
    }
    if (cfg.dynamic_law == fw::DynamicLaw::twotsm) {
        std::snprintf(b, sizeof b,
                      "  2TSM gains              gamma1 %.4f, gamma2 %.4f (Theorem 1), alpha %.4f, beta %.4f\n",
                      cfg.dynamic.gamma1, r.gamma2, cfg.dynamic.alpha, r.beta);
        o << b;
        if (cfg.dynamic.kappa1 > 0.0 || cfg.dynamic.kappa2 > 0.0) {  // fast terminal form (docs/paper-notes.md N7)
            std::snprintf(b, sizeof b,
                          "  2TSM fast terminal      kappa1 %.4g 1/s (dead band %.4g), kappa2 %.4g 1/s^2\n",
                          cfg.dynamic.kappa1, cfg.dynamic.kappa1_deadband, cfg.dynamic.kappa2);
            o << b;
        }
    }
    if (cfg.backend == "can") {
        // The stop's total includes what the last cycle (a fault's zero torque) could not send.
        const std::uint32_t dropped =
            r.stop_ran && r.stop.tx_dropped > m.bus_tx_dropped ? r.stop.tx_dropped : m.bus_tx_dropped;
        std::snprintf(b, sizeof b, "  bus                     rx ignored %u (bad id / DLC / value), tx dropped %u\n",
                      m.bus_rx_ignored, dropped);
        o << b;
    }
    if (r.stop_ran) o << "  " << format_stop_line(r.stop) << "\n";
    std::snprintf(b, sizeof b, "  saturated cycles        %llu\n", static_cast<unsigned long long>(m.saturated_cycles));
    o << b;
    if (cfg.realtime) {
        std::snprintf(b, sizeof b, "  lateness                mean %.1f us, max %.1f us\n",
                      m.cycles ? m.sum_lateness_s / static_cast<double>(m.cycles) * 1e6 : 0.0, m.max_lateness_s * 1e6);
        o << b;
    }
    if (r.timing) {
        o << "  wake-up latency         " << format_timing_stats(r.timing->wake_latency) << "\n";
        o << "  compute time            " << format_timing_stats(r.timing->compute) << "\n";
        o << "  I/O time (read+write)   " << format_timing_stats(r.timing->io) << "\n";
    }
    if (cfg.overrun_budget >= 0) {
        std::snprintf(b, sizeof b, "  overrun budget          %lld overruns allowed, %s\n",
                      static_cast<long long>(cfg.overrun_budget),
                      r.exec.overrun_budget_tripped ? "EXCEEDED (fault)" : "kept");
        o << b;
    }
    if (cfg.realtime) o << r.realtime.format("  ");
    else if (cfg.rt.any())
        o << "  real-time settings      not applied: lock-step run (they apply with loop.realtime)\n";
    if (r.allocations_counted) {
        std::snprintf(b, sizeof b, "  heap allocations        %llu during %llu cycles (counter built in)\n",
                      static_cast<unsigned long long>(r.cycle_allocations), static_cast<unsigned long long>(m.cycles));
        o << b;
    }
    if (cfg.realtime) {
        // For comparing telemetry (t = 0 at the first cycle) with other processes' logs.
        std::snprintf(b, sizeof b, "  t0 CLOCK_MONOTONIC      %lld ns\n", static_cast<long long>(r.t0_clock_ns));
        o << b;
    }
    if (!r.telemetry_path.empty()) {
        std::snprintf(b, sizeof b, "  telemetry               %llu records -> %s (%llu dropped)%s\n",
                      static_cast<unsigned long long>(r.telemetry_written), r.telemetry_path.c_str(),
                      static_cast<unsigned long long>(m.telemetry_dropped), r.telemetry_io_error ? " WRITE ERROR" : "");
        o << b;
    }
    return o.str();
}

}  // namespace ddmr::host
