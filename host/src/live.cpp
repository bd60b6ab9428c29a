// The live interface's application side (ddmr/host/live.hpp, docs/live.md).
#include "ddmr/host/live.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/io.hpp"
#include "ddmr/linux/monotonic_clock.hpp"

namespace ddmr::host {

std::int64_t LiveClock::now_ns() const noexcept {
    if (realtime_) return linux_clock::monotonic_now_ns();
    return static_cast<std::int64_t>(in_.counters.cycles.load(std::memory_order_relaxed)) * period_ns_;
}

std::int64_t LiveClock::cycle_time_ns() const noexcept {
    const std::int64_t o = origin_ns_.load(std::memory_order_acquire);
    if (realtime_ && o == kNotStarted) return -1;
    return now_ns() - (realtime_ ? o : 0);
}
double LiveClock::cycle_time_s() const noexcept { return static_cast<double>(cycle_time_ns()) * 1e-9; }

fw::LiveConfig make_live_config(const AppConfig& cfg) {
    fw::LiveConfig lc;
    const MotionLimits& m = cfg.motion;
    lc.limits = {m.v_m_s, m.omega_rad_s, m.accel_m_s2, m.alpha_rad_s2, m.jerk_m_s3, m.angular_jerk_rad_s3};
    lc.command_timeout_s = cfg.live.command_timeout_s;
    lc.path_speed_m_s = cfg.live.path_speed_m_s;
    lc.path_join_max_m = cfg.live.path_join_max_m;
    lc.path_max_slowdown = cfg.live.path_max_slowdown;
    lc.start = cfg.cycle.initial_pose;
    return lc;
}

// ---- the commands file ----

namespace {
// a cell of the commands file: a whole finite number (io.hpp's CSV cell parser)
bool number(const std::string& s, double& out) { return parse_double(s, out) && std::isfinite(out); }
}  // namespace

std::vector<ScriptRow> parse_live_script(const std::string& text, const std::string& name, const std::string& dir) {
    std::vector<ScriptRow> rows;
    std::istringstream in(text);
    std::string line;
    int row = 0;
    double t_prev = -1e300;
    while (std::getline(in, line)) {
        ++row;
        std::string t = trim(line);
        if (const auto hash = t.find('#'); hash != std::string::npos) t = trim(t.substr(0, hash));
        if (t.empty()) continue;
        std::vector<std::string> col;
        std::stringstream cs(t);
        for (std::string c; std::getline(cs, c, ',');) col.push_back(trim(c));
        const std::string where = name + ": row " + std::to_string(row) + ": ";
        if (col.size() < 2) throw InputError(where + "expected \"time_s, kind[, values]\", got \"" + t + "\"");
        if (rows.empty() && col[0] == "time_s") continue;  // header
        ScriptRow r;
        r.row = row;
        if (!number(col[0], r.t_s)) throw InputError(where + "time '" + col[0] + "' is not a number");
        if (r.t_s < t_prev) throw InputError(where + "time " + col[0] + " s is before the previous row's");
        t_prev = r.t_s;
        const std::string& kind = col[1];
        const auto count = [&](std::size_t n, const char* form) {
            if (col.size() != n) throw InputError(where + kind + " takes \"" + form + "\", got \"" + t + "\"");
        };
        if (kind == "velocity") {
            count(4, "time_s, velocity, v_m_s, omega_rad_s");
            r.kind = ScriptRow::Kind::velocity;
            if (!number(col[2], r.v_m_s)) throw InputError(where + "v '" + col[2] + "' is not a finite number");
            if (!number(col[3], r.w_rad_s)) throw InputError(where + "omega '" + col[3] + "' is not a finite number");
        } else if (kind == "path") {
            count(3, "time_s, path, WAYPOINTS.csv");
            r.kind = ScriptRow::Kind::path;
            std::filesystem::path p(col[2]);
            if (p.is_relative()) p = std::filesystem::path(dir) / p;
            std::vector<Eigen::Vector2d> pts;
            try {
                pts = load_waypoints_csv(p.string());
            } catch (const std::exception& e) {
                throw InputError(where + e.what());
            }
            if (pts.size() < 2) throw InputError(where + p.string() + ": a path needs at least 2 waypoints");
            for (const Eigen::Vector2d& q : pts) {
                fw::PathPoint pp;
                pp.x_m = q.x();
                pp.y_m = q.y();
                r.path.push_back(pp);
            }
        } else if (kind == "arm" || kind == "stop" || kind == "estop" || kind == "reset") {
            count(2, "time_s, arm|stop|estop|reset");
            r.kind = ScriptRow::Kind::op;
            r.action = kind == "arm"     ? fw::OperatorAction::arm
                       : kind == "stop"  ? fw::OperatorAction::stop
                       : kind == "estop" ? fw::OperatorAction::estop
                                         : fw::OperatorAction::reset;
        } else {
            throw InputError(where + "unknown kind '" + kind + "' (velocity, path, arm, stop, estop, reset)");
        }
        rows.push_back(std::move(r));
    }
    return rows;
}

std::vector<ScriptRow> load_live_script(const std::string& file) {
    std::ifstream f(file);
    if (!f) throw InputError(file + ": cannot open the commands file");
    std::stringstream ss;
    ss << f.rdbuf();
    return parse_live_script(ss.str(), file, std::filesystem::path(file).parent_path().string());
}

// ---- the scripted producer ----

void ScriptedProducer::start(fw::LiveInputs& inputs, const fw::LiveConfig& cfg, double dt_s, const LiveClock& clock) {
    done_ = false;
    thread_ = std::thread([this, &inputs, cfg, dt_s, &clock] { run(inputs, cfg, dt_s, clock); });
}

void ScriptedProducer::stop() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
}

void ScriptedProducer::run(fw::LiveInputs& in, const fw::LiveConfig& cfg, double dt_s, const LiveClock& clock) {
    const auto drain = [&] {
        fw::LiveEvent e;
        while (in.pop_event(e)) log_.push_back(format_live_event(e));
    };
    std::size_t i = 0;
    const auto publish_due = [&] {
        const std::int64_t due =
            i < rows_.size() ? std::llround(rows_[i].t_s * 1e9) : std::numeric_limits<std::int64_t>::max();
        next_due_ns_.store(due, std::memory_order_release);
    };
    publish_due();
    while (!done_.load()) {
        // The rows due: t ≤ 0 at once (before the first cycle), later ones on the cycle's clock.
        // (in integer ns, the pacing's own comparison: no rounding can make the two disagree)
        while (i < rows_.size() &&
               (rows_[i].t_s <= 0.0 ||
                (clock.loop_started() && clock.cycle_time_ns() >= std::llround(rows_[i].t_s * 1e9)))) {
            const ScriptRow& r = rows_[i];
            const std::int64_t now = clock.now_ns();
            switch (r.kind) {
                case ScriptRow::Kind::velocity: in.post_velocity({r.v_m_s, r.w_rad_s, false, 0, now}); break;
                case ScriptRow::Kind::op:
                    if (!in.post_operator({r.action, now}))
                        log_.push_back("row " + std::to_string(r.row) + ": operator command dropped (ring full)");
                    break;
                case ScriptRow::Kind::path: {
                    fw::PathStatus st;
                    for (int tries = 0; tries < 1000; ++tries) {  // no slot free: the cycle is taking one
                        st = in.post_path(r.path, cfg, dt_s, now);
                        if (st.reason != fw::LiveReason::no_slot) break;
                        std::this_thread::sleep_for(std::chrono::microseconds(100));
                    }
                    char b[160];
                    if (st.ok())
                        std::snprintf(b, sizeof b, "row %d: path of %zu points posted (%.3f s%s)", r.row, r.path.size(),
                                      st.duration_s, st.slowdown > 1.0 ? ", slowed to fit the limits" : "");
                    else
                        std::snprintf(b, sizeof b, "row %d: path refused before posting: %s (point %u)", r.row,
                                      fw::to_string(st.reason), st.index);
                    log_.push_back(b);
                    break;
                }
            }
            ++i;
            publish_due();
        }
        if (i == rows_.size()) exhausted_ = true;
        drain();
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    drain();
}

std::int64_t LockStepPacing::wait_until(std::int64_t deadline_ns) noexcept {
    // Rows at t are played once the cycle's count reaches t (cycle_time_s() >= t): before the cycle
    // at deadline d runs, every row with t <= d must have been played.
    while (p_.hold_until_ns() <= deadline_ns && !p_.exhausted())
        std::this_thread::sleep_for(std::chrono::microseconds(50));
    return inner_.wait_until(deadline_ns);
}

std::string format_live_event(const fw::LiveEvent& e) {
    char b[200];
    const double t = e.t_s;
    int n = std::snprintf(b, sizeof b, "t %.3f s: %s", t, fw::to_string(e.kind));
    const auto more = [&](const char* f, auto... a) {
        if (n > 0 && static_cast<std::size_t>(n) < sizeof b)
            n += std::snprintf(b + n, sizeof b - static_cast<std::size_t>(n), f, a...);
    };
    switch (e.kind) {
        case fw::LiveEventKind::operator_accepted: more(" %s", fw::to_string(e.action)); break;
        case fw::LiveEventKind::operator_refused:
            more(" %s (%s)", fw::to_string(e.action), fw::to_string(e.reason));
            break;
        case fw::LiveEventKind::velocity_clamped: more(" (%.6g beyond the limit)", e.value); break;
        case fw::LiveEventKind::velocity_timeout: more(" (last command %.3f s old)", e.value); break;
        case fw::LiveEventKind::path_accepted: more(" path %u (%.3f s)", e.seq, e.value); break;
        case fw::LiveEventKind::path_refused:
            more(" path %u (%s, %.6g)", e.seq, fw::to_string(e.reason), e.value);
            break;
        case fw::LiveEventKind::path_finished: more(" path %u", e.seq); break;
        case fw::LiveEventKind::path_aborted: more(" path %u (%s)", e.seq, fw::to_string(e.reason)); break;
        case fw::LiveEventKind::velocity_dropped: more(" (%s)", fw::to_string(e.reason)); break;
    }
    return std::string(b);
}

}  // namespace ddmr::host
