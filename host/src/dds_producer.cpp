// The DDS live producer of `ddmr run` (ddmr/host/dds_producer.hpp, docs/ros2.md "On the
// firmware side"). Runs on the node's communication thread (the InputSink calls) and on its own
// publishing thread; never on the cycle's. Both at SCHED_OTHER: made by the runner's thread
// before the cycle thread exists.
#include "ddmr/host/dds_producer.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddmr/dds/audit.hpp"
#include "ddmr/dds/node.hpp"
#include "ddmr/dds/participant.hpp"
#include "ddmr/firmware/supervisor.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/io.hpp"

namespace ddmr::host {

namespace {

// The record topic's columns: telemetry.csv's header.
std::vector<std::string> record_columns() {
    std::vector<std::string> c;
    std::stringstream ss(telemetry_csv_header());
    for (std::string s; std::getline(ss, s, ',');) c.push_back(s);
    return c;
}

std::size_t record_values(const fw::Record& r, double* out) {
    std::size_t n = 0;
    out[n++] = static_cast<double>(r.cycle);
    out[n++] = r.state;
    out[n++] = r.fault;
    out[n++] = r.flags;
#define DDMR_VALUE_FIELD(name, unit) out[n++] = r.name;
    DDMR_TELEMETRY_FIELDS(DDMR_VALUE_FIELD)
#undef DDMR_VALUE_FIELD
    return n;
}
constexpr std::size_t kRecordValues = 4
#define DDMR_COUNT_FIELD(name, unit) +1
    DDMR_TELEMETRY_FIELDS(DDMR_COUNT_FIELD)
#undef DDMR_COUNT_FIELD
    ;

fw::OperatorAction action_of(dds::OperatorCommand c) {
    switch (c) {
        case dds::OperatorCommand::arm: return fw::OperatorAction::arm;
        case dds::OperatorCommand::stop: return fw::OperatorAction::stop;
        case dds::OperatorCommand::estop: return fw::OperatorAction::estop;
        case dds::OperatorCommand::reset: return fw::OperatorAction::reset;
    }
    return fw::OperatorAction::stop;
}

class DdsProducer final : public LiveProducer, public dds::InputSink {
public:
    explicit DdsProducer(const AppConfig& cfg) : settings_(cfg.dds) {
        tap_.decimation = settings_.record_decimation;
        // Twice the state rate (a state is never older than half its period plus the writer's
        // wake-up), at most the writer's own 20 ms.
        tap_.poll_ns = std::min<std::int64_t>(20'000'000, std::llround(0.5e9 / settings_.odom_rate_hz));
    }
    ~DdsProducer() override { stop(); }

    RecordTap* record_tap() override { return &tap_; }

    void start(fw::LiveInputs& inputs, const fw::LiveConfig& cfg, double dt_s, const LiveClock& clock) override {
        in_ = &inputs;
        cfg_ = cfg;
        dt_s_ = dt_s;
        clock_ = &clock;
        {
            // The start-up line (docs/safety.md "The network"): loopback only, or INSECURE.
            const std::string line = dds_network_line(settings_);
            std::fprintf(stderr, "ddmr: %s\n", line.c_str());
            const std::lock_guard<std::mutex> l(m_);
            log_.push_back(line);
        }
        try {
            node_ = std::make_unique<dds::Node>(settings_, this, record_columns());
        } catch (const dds::DdsError& e) {
            throw std::runtime_error(std::string("dds: ") + e.what());
        }
        thread_ = std::thread([this] { publish_loop(); });
    }

    void stop() override {
        done_ = true;
        if (thread_.joinable()) thread_.join();
        if (node_) {
            const dds::InputCounters k = node_->counters();
            node_.reset();  // no sink call after this
            char b[200];
            std::snprintf(b, sizeof b, "dds: received cmd_vel %llu, path %llu, command %llu; refused by the node %llu",
                          static_cast<unsigned long long>(k.accepted[0]),
                          static_cast<unsigned long long>(k.accepted[1]),
                          static_cast<unsigned long long>(k.accepted[2]),
                          static_cast<unsigned long long>(k.refused[0] + k.refused[1] + k.refused[2]));
            const std::lock_guard<std::mutex> l(m_);
            log_.push_back(b);
            if (!k.last_refusal.empty()) log_.push_back("dds: last refusal: " + k.last_refusal);
            // DDS Security's refusals (dds/audit.hpp: counted from Cyclone's log).
            const dds::AuditSnapshot a = dds::SecurityAudit::instance().snapshot();
            log_.push_back("dds security: refused participants " + std::to_string(a.participants) + ", endpoints " +
                           std::to_string(a.endpoints));
            for (const dds::AuditEntry& e : a.entries)
                log_.push_back(std::string("dds security: refused ") + dds::to_string(e.refusal.kind) + " " +
                               (e.refusal.who.empty() ? "?" : e.refusal.who) +
                               (e.refusal.topic.empty() ? "" : " on " + e.refusal.topic) + " x" +
                               std::to_string(e.count));
            if (a.dropped_entries > 0)
                log_.push_back("dds security: " + std::to_string(a.dropped_entries) + " more refusals not kept");
        }
    }

    std::vector<std::string> log() const override {
        const std::lock_guard<std::mutex> l(m_);
        return log_;
    }

    // ---- InputSink: the node's communication thread ----
    void on_velocity(const dds::VelocityCommand& c) override {
        fw::VelocityCommand v;
        v.v_m_s = c.v_m_s;
        v.w_rad_s = c.omega_rad_s;
        v.has_stamp = c.stamp_ns.has_value();
        v.stamp_ns = c.stamp_ns.value_or(0);
        v.receive_ns = receive_ns(c.receive_mono_ns);
        in_->post_velocity(v);
    }
    void on_path(const dds::PathInput& p) override {
        std::vector<fw::PathPoint> pts;
        pts.reserve(p.poses.size());
        const std::int64_t first = p.timed && !p.poses.empty() ? p.poses.front().stamp_ns.value_or(0) : 0;
        for (const dds::PathPose& q : p.poses) {
            fw::PathPoint pp;
            pp.has_stamp = q.stamp_ns.has_value();
            pp.stamp_s = pp.has_stamp ? static_cast<double>(*q.stamp_ns - first) * 1e-9 : 0.0;  // differences only
            pp.x_m = q.x_m;
            pp.y_m = q.y_m;
            pp.yaw_rad = q.yaw_rad;
            pts.push_back(pp);
        }
        fw::PathStatus st;
        for (int tries = 0; tries < 200; ++tries) {  // no slot free this instant: the cycle is taking one
            st = in_->post_path(pts, cfg_, dt_s_, receive_ns(p.receive_mono_ns));
            if (st.reason != fw::LiveReason::no_slot) break;
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
        if (!st.ok()) {
            char b[160];
            std::snprintf(b, sizeof b, "path of %zu poses refused before posting: %s (point %u, slowdown %.3g)",
                          pts.size(), fw::to_string(st.reason), st.index, st.slowdown);
            refuse(std::string("path: ") + fw::to_string(st.reason), b);
        } else {
            paths_posted_.fetch_add(1, std::memory_order_relaxed);
        }
    }
    void on_command(const dds::OperatorInput& c) override {
        const fw::OperatorCommand oc{action_of(c.command), receive_ns(c.receive_mono_ns)};
        if (!in_->post_operator(oc))
            refuse("command: queue_full",
                   std::string(dds::to_string(c.command)) + " dropped: the operator command ring is full");
    }

private:
    std::int64_t receive_ns(std::int64_t mono_ns) const {
        // Real time: the LiveClock is CLOCK_MONOTONIC, the node's receive time as it is.
        return clock_->realtime() ? mono_ns : clock_->now_ns();
    }
    // A refusal of this side (producer or cycle): counted by reason, the last one's text kept.
    void refuse(const std::string& key, const std::string& text) {
        const std::lock_guard<std::mutex> l(m_);
        ++refusals_[key];
        last_refusal_ = text;
        push_log(text);
    }
    void push_log(const std::string& s) {  // m_ held
        constexpr std::size_t kMaxLog = 400;
        if (log_.size() < kMaxLog) log_.push_back(s);
        else ++log_dropped_;
    }

    dds::RobotState state_of(const fw::Record& r) const {
        dds::RobotState s;
        // The record's time on the cycle's clock, mapped onto ROS time (CLOCK_REALTIME).
        const std::int64_t age_ns = clock_->cycle_time_ns() - std::llround(r.t * 1e9);
        s.stamp_ns = dds::ros_now_ns() - std::max<std::int64_t>(age_ns, 0);
        s.x_m = r.x;
        s.y_m = r.y;
        s.yaw_rad = r.theta;
        s.v_m_s = r.v;
        s.omega_rad_s = r.omega;
        for (int i = 0; i < 6; ++i) {
            s.pose_covariance[7 * i] = kOdomPoseCovarianceDiagonal[i];
            s.twist_covariance[7 * i] = kOdomTwistCovarianceDiagonal[i];
        }
        s.wheel_angle_rad = {r.wheel_angle_r, r.wheel_angle_l};
        s.wheel_velocity_rad_s = {r.wheel_vel_r, r.wheel_vel_l};
        s.wheel_torque_nm = {r.tau_r, r.tau_l};  // the torque written (the record has no measured one)
        s.supervisor_state = fw::to_string(static_cast<fw::SupervisorState>(r.state));
        s.last_fault = fw::to_string(static_cast<fw::FaultReason>(r.fault));
        s.last_fault_wheel = (r.flags & 16u) ? 0 : (r.flags & 32u) ? 1 : -1;
        // The backend's link counters and the executive's overruns, as the cycle recorded them.
        s.bus_counters = {{"rx_ignored", r.bus_rx_ignored},
                          {"tx_dropped", r.bus_tx_dropped},
                          {"link_down", r.bus_state & 1u},
                          {"error_passive", (r.bus_state >> 1) & 1u},
                          {"bus_off", (r.bus_state >> 2) & 1u}};
        s.overruns = r.overruns;
        return s;
    }

    dds::DiagnosticsReport report() {
        using L = dds::DiagnosticsReport::Level;
        dds::DiagnosticsReport rep;
        const fw::LiveCounters& k = in_->counters;
        dds::DiagnosticsReport::Status live;
        live.name = "ddmr: live inputs";
        const std::uint32_t cycle_refused = k.paths_refused.load() + k.operator_refused.load();
        std::lock_guard<std::mutex> l(m_);
        std::uint64_t own = 0;
        for (const auto& [key, n] : refusals_) own += n;
        live.level = cycle_refused + own > 0 || k.velocity_clamped.load() > 0 ? L::warn : L::ok;
        live.message = std::to_string(k.velocity_taken.load()) + " velocity commands taken, " +
                       std::to_string(k.velocity_clamped.load()) + " clamped, " + std::to_string(k.timeouts.load()) +
                       " timeouts; " + std::to_string(cycle_refused + own) + " refused" +
                       (last_refusal_.empty() ? std::string() : ", last: " + last_refusal_);
        live.values = {{"velocity_taken", std::to_string(k.velocity_taken.load())},
                       {"velocity_clamped", std::to_string(k.velocity_clamped.load())},
                       {"velocity_dropped", std::to_string(k.velocity_dropped.load())},
                       {"timeouts", std::to_string(k.timeouts.load())},
                       {"paths_posted", std::to_string(paths_posted_.load())},
                       {"paths_accepted", std::to_string(k.paths_accepted.load())},
                       {"paths_refused", std::to_string(k.paths_refused.load())},
                       {"operator_accepted", std::to_string(k.operator_accepted.load())},
                       {"operator_refused", std::to_string(k.operator_refused.load())},
                       {"events_dropped", std::to_string(k.events_dropped.load())},
                       {"records_dropped", std::to_string(tap_.decimated_dropped.load())}};
        for (const auto& [key, n] : refusals_) live.values.emplace_back("refused " + key, std::to_string(n));
        live.values.emplace_back("last_refusal", last_refusal_.empty() ? "none" : last_refusal_);
        rep.status.push_back(std::move(live));
        return rep;
    }

    // A publish Cyclone refused: logged once per kind of failure, the loop goes on (the cycle is
    // not affected by the state going out).
    template <class F>
    void publish(F&& f) {
        try {
            f();
        } catch (const std::exception& e) {
            const std::lock_guard<std::mutex> l(m_);
            if (publish_errors_++ == 0) push_log(std::string("dds: publish failed: ") + e.what());
        }
    }

    void publish_loop() {
        using clk = std::chrono::steady_clock;
        const auto state_period =
            std::chrono::duration_cast<clk::duration>(std::chrono::duration<double>(1.0 / settings_.odom_rate_hz));
        const auto diag_period = std::chrono::duration_cast<clk::duration>(
            std::chrono::duration<double>(1.0 / settings_.diagnostics_rate_hz));
        auto next_state = clk::now(), next_diag = clk::now();
        fw::Record latest{};
        bool have = false;
        CycleStats stats{};
        std::array<double, kRecordValues> values{};
        while (!done_.load()) {
            // The cycle's events (this thread is the event ring's one consumer).
            fw::LiveEvent e;
            while (in_->pop_event(e)) {
                const std::string text = format_live_event(e);
                if (e.kind == fw::LiveEventKind::operator_refused)
                    refuse(std::string("operator: ") + fw::to_string(e.reason), text);
                else if (e.kind == fw::LiveEventKind::path_refused)
                    refuse(std::string("path: ") + fw::to_string(e.reason), text);
                else {
                    const std::lock_guard<std::mutex> l(m_);
                    push_log(text);
                }
            }
            if (tap_.latest.take(latest)) have = true;
            tap_.stats.take(stats);
            fw::Record r;
            while (tap_.decimated.pop(r)) {
                const std::size_t n = record_values(r, values.data());
                publish([&] { node_->publish_record(values.data(), n); });
            }
            const auto now = clk::now();
            if (have && now >= next_state) {
                publish([&] { node_->publish_state(state_of(latest)); });
                next_state += state_period;
                if (next_state < now) next_state = now + state_period;
            }
            if (now >= next_diag) {  // also before the first cycle (the disarmed wait: refusals show)
                dds::RobotState s;
                if (have) s = state_of(latest);
                else s.supervisor_state = "init (disarmed, waiting for arm)";
                s.cycle_p50_us = stats.lateness_p50_us;
                s.cycle_p99_us = stats.lateness_p99_us;
                s.cycle_max_us = stats.lateness_max_us;
                // Overruns: the records' (the executive's count); the cycle thread's allocations: the
                // counter's live mirror (RunHooks::mirror_allocations).
                s.allocations = tap_.cycle_allocations.load(std::memory_order_relaxed);
                s.allocations_counted = tap_.allocations_counted.load(std::memory_order_relaxed);
                publish([&] { node_->publish_diagnostics(s, report()); });
                next_diag += diag_period;
                if (next_diag < now) next_diag = now + diag_period;
            }
            std::this_thread::sleep_until(std::min({next_state, next_diag, now + std::chrono::milliseconds(5)}));
        }
    }

    dds::Settings settings_;
    RecordTap tap_;
    fw::LiveInputs* in_ = nullptr;
    fw::LiveConfig cfg_{};
    double dt_s_ = 0.001;
    const LiveClock* clock_ = nullptr;
    std::unique_ptr<dds::Node> node_;
    std::thread thread_;
    std::atomic<bool> done_{false};
    std::atomic<std::uint64_t> paths_posted_{0};
    mutable std::mutex m_;  // the refusals and the log (the node's thread and the publishing thread)
    std::map<std::string, std::uint64_t> refusals_;
    std::string last_refusal_;
    std::vector<std::string> log_;
    std::uint64_t log_dropped_ = 0;
    std::uint64_t publish_errors_ = 0;
};

}  // namespace

std::unique_ptr<LiveProducer> make_dds_producer(const AppConfig& cfg) { return std::make_unique<DdsProducer>(cfg); }

}  // namespace ddmr::host
