// The firmware's DDS node (ddmr/dds/node.hpp): readers validated, writers filled from plain
// structs. docs/ros2.md lists the topics, types, QoS and what is refused.
#include "ddmr/dds/node.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

#include "ddmr/dds/audit.hpp"
#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"

namespace ddmr::dds {

const char* to_string(OperatorCommand c) noexcept {
    switch (c) {
        case OperatorCommand::arm: return "arm";
        case OperatorCommand::stop: return "stop";
        case OperatorCommand::estop: return "estop";
        case OperatorCommand::reset: return "reset";
    }
    return "?";
}
const char* to_string(InputKind k) noexcept {
    switch (k) {
        case InputKind::cmd_vel: return "cmd_vel";
        case InputKind::path: return "path";
        case InputKind::command: return "command";
    }
    return "?";
}
const char* to_string(Refusal r) noexcept {
    switch (r) {
        case Refusal::non_finite: return "non_finite";
        case Refusal::oversize: return "oversize";
        case Refusal::empty_path: return "empty_path";
        case Refusal::unordered_stamps: return "unordered_stamps";
        case Refusal::stamp_past: return "stamp_past";
        case Refusal::stamp_future: return "stamp_future";
        case Refusal::frame_id: return "frame_id";
        case Refusal::bad_orientation: return "bad_orientation";
        case Refusal::unknown_command: return "unknown_command";
    }
    return "?";
}

namespace {

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}
std::string quoted(const char* s) { return "'" + std::string(s != nullptr ? s : "") + "'"; }
std::size_t len(const char* s) { return s != nullptr ? std::strlen(s) : 0; }
bool finite(std::initializer_list<double> vs) {
    for (double v : vs)
        if (!std::isfinite(v)) return false;
    return true;
}

// A refusal found by a check: the reason and what exactly.
struct Verdict {
    bool ok = true;
    Refusal why = Refusal::non_finite;
    std::string text;
};
Verdict refuse(Refusal r, std::string t) { return {false, r, std::move(t)}; }

}  // namespace

struct Node::Impl {
    Settings s;
    InputSink* sink = nullptr;
    std::vector<std::string> columns;
    std::string columns_csv;

    Entity participant;
    Entity t_cmd, t_path, t_command, t_odom, t_tf, t_js, t_diag, t_rec, t_cols;
    Entity r_cmd, r_path, r_command;
    Entity w_odom, w_tf, w_js, w_diag, w_rec, w_cols;
    dds_entity_t ws = 0, guard = 0;
    std::thread th;

    mutable std::mutex m;  // counters (the thread writes, anyone reads)
    InputCounters counts;
    std::uint64_t refused_at_last_diag = 0;
    std::uint64_t bus_totals_at_last_diag = 0;  // rx_ignored + tx_dropped at the last diagnostics

    void run();
    void take(dds_entity_t reader, InputKind k);
    Verdict check_cmd_vel(const void* sample, VelocityCommand& out) const;
    Verdict check_path(const nav_msgs_msg_dds__Path_& p, PathInput& out) const;
    Verdict check_command(const std_msgs_msg_dds__String_& c, OperatorInput& out) const;
    Verdict check_stamp(std::int64_t stamp, std::int64_t now, double future_s, const char* what) const;
};

Node::Node(const Settings& s, InputSink* sink, std::vector<std::string> record_columns)
    : impl_(std::make_unique<Impl>()) {
    SecurityAudit::instance().install();  // Cyclone's log sink, before the participant (audit.hpp)
    Impl& i = *impl_;
    i.s = s;
    i.sink = sink;
    i.columns = std::move(record_columns);
    for (const std::string& c : i.columns) i.columns_csv += (i.columns_csv.empty() ? "" : ",") + c;
    i.participant = create_participant(s);
    const dds_entity_t pp = i.participant.get();
    const auto& cmd_desc =
        s.cmd_vel_stamped ? geometry_msgs_msg_dds__TwistStamped__desc : geometry_msgs_msg_dds__Twist__desc;
    i.t_cmd = create_topic(pp, &cmd_desc, s, s.cmd_vel_topic);
    i.t_path = create_topic(pp, &nav_msgs_msg_dds__Path__desc, s, s.path_topic);
    i.t_command = create_topic(pp, &std_msgs_msg_dds__String__desc, s, s.command_topic);
    i.t_odom = create_topic(pp, &nav_msgs_msg_dds__Odometry__desc, s, s.odom_topic);
    i.t_js = create_topic(pp, &sensor_msgs_msg_dds__JointState__desc, s, s.joint_states_topic);
    i.t_diag = create_topic(pp, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, s, s.diagnostics_topic);
    i.r_cmd = create_reader(pp, i.t_cmd.get(), Profile::default_10);
    i.r_path = create_reader(pp, i.t_path.get(), Profile::default_10);
    i.r_command = create_reader(pp, i.t_command.get(), Profile::default_10);
    i.w_odom = create_writer(pp, i.t_odom.get(), Profile::default_10);
    if (s.publish_tf) {
        i.t_tf = create_topic(pp, &tf2_msgs_msg_dds__TFMessage__desc, s, s.tf_topic);
        i.w_tf = create_writer(pp, i.t_tf.get(), Profile::tf);
    }
    i.w_js = create_writer(pp, i.t_js.get(), Profile::default_10);
    i.w_diag = create_writer(pp, i.t_diag.get(), Profile::diagnostics);
    if (!i.columns.empty() && s.record_decimation > 0) {
        i.t_rec = create_topic(pp, &std_msgs_msg_dds__Float64MultiArray__desc, s, s.record_topic);
        i.w_rec = create_writer(pp, i.t_rec.get(), Profile::sensor_data);
        i.t_cols = create_topic(pp, &std_msgs_msg_dds__String__desc, s, s.record_topic + "/columns");
        i.w_cols = create_writer(pp, i.t_cols.get(), Profile::latched);
        std_msgs_msg_dds__String_ cols{};
        cols.data = c_str(i.columns_csv);
        check(dds_write(i.w_cols.get(), &cols), "DDS write " + s.record_topic + "/columns");
    }
    i.ws = check(dds_create_waitset(pp), "DDS waitset");
    i.guard = check(dds_create_guardcondition(pp), "DDS guard condition");
    check(dds_waitset_attach(i.ws, i.guard, 0), "DDS waitset");
    const dds_entity_t readers[] = {i.r_cmd.get(), i.r_path.get(), i.r_command.get()};
    for (int k = 0; k < 3; ++k) {
        const dds_entity_t rc = check(dds_create_readcondition(readers[k], DDS_ANY_STATE), "DDS read condition");
        check(dds_waitset_attach(i.ws, rc, static_cast<dds_attach_t>(k + 1)), "DDS waitset");
    }
    i.th = std::thread([&i] { i.run(); });
}

Node::~Node() {
    Impl& i = *impl_;
    dds_set_guardcondition(i.guard, true);
    if (i.th.joinable()) i.th.join();
    // The entities go with the participant (Entity destructors, children first is not needed:
    // deleting the participant deletes them; the members' own deletes then just fail quietly).
}

const Settings& Node::settings() const { return impl_->s; }

InputCounters Node::counters() const {
    const std::lock_guard<std::mutex> lock(impl_->m);
    return impl_->counts;
}

int Node::matched_cmd_vel_writers() const {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(impl_->r_cmd.get(), &st);
    return static_cast<int>(st.current_count);
}
int Node::matched_odom_readers() const {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(impl_->w_odom.get(), &st);
    return static_cast<int>(st.current_count);
}

void Node::Impl::run() {
    // Below the cycle whatever thread made the node: a thread inherits its creator's policy.
    sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
    dds_attach_t triggered[4];
    for (;;) {
        const dds_return_t n = dds_waitset_wait(ws, triggered, 4, DDS_INFINITY);
        bool quit = false;
        for (dds_return_t k = 0; k < n; ++k) {
            switch (triggered[k]) {
                case 0: quit = true; break;
                case 1: take(r_cmd.get(), InputKind::cmd_vel); break;
                case 2: take(r_path.get(), InputKind::path); break;
                case 3: take(r_command.get(), InputKind::command); break;
                default: break;
            }
        }
        if (quit || n < 0) return;
    }
}

void Node::Impl::take(dds_entity_t reader, InputKind kind) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    for (;;) {
        const dds_return_t n = dds_take(reader, samples, info, 1, 1);
        if (n <= 0) return;
        if (info[0].valid_data) {
            Verdict v;
            VelocityCommand vc;
            PathInput pi;
            OperatorInput oi;
            const std::int64_t mono = mono_now_ns(), ros = ros_now_ns();
            if (kind == InputKind::cmd_vel) v = check_cmd_vel(samples[0], vc);
            else if (kind == InputKind::path)
                v = check_path(*static_cast<const nav_msgs_msg_dds__Path_*>(samples[0]), pi);
            else v = check_command(*static_cast<const std_msgs_msg_dds__String_*>(samples[0]), oi);
            {
                const std::lock_guard<std::mutex> lock(m);
                const auto ki = static_cast<std::size_t>(kind);
                if (v.ok) {
                    ++counts.accepted[ki];
                } else {
                    ++counts.refused[ki];
                    ++counts.by_reason[static_cast<std::size_t>(v.why)];
                    counts.last_refusal = std::string(to_string(kind)) + ": " + to_string(v.why) + ": " + v.text;
                }
            }
            if (sink != nullptr) {
                if (!v.ok) {
                    sink->on_refused(kind, v.why, v.text);
                } else if (kind == InputKind::cmd_vel) {
                    vc.receive_mono_ns = mono;
                    vc.receive_ros_ns = ros;
                    sink->on_velocity(vc);
                } else if (kind == InputKind::path) {
                    pi.receive_mono_ns = mono;
                    pi.receive_ros_ns = ros;
                    sink->on_path(pi);
                } else {
                    oi.receive_mono_ns = mono;
                    oi.receive_ros_ns = ros;
                    sink->on_command(oi);
                }
            }
        }
        dds_return_loan(reader, samples, n);
    }
}

Verdict Node::Impl::check_stamp(std::int64_t stamp, std::int64_t now, double future_s, const char* what) const {
    if (stamp < 0)
        return refuse(Refusal::stamp_past,
                      std::string(what) + ": not a valid time (negative seconds or nanosec >= 1e9)");
    const double age_s = static_cast<double>(now - stamp) * 1e-9;
    if (age_s > s.stamp_past_s)
        return refuse(Refusal::stamp_past, std::string(what) + fmt(" %.3f s in the past", age_s) +
                                               fmt(" (dds.stamp_past_s %g)", s.stamp_past_s));
    if (-age_s > future_s)
        return refuse(Refusal::stamp_future,
                      std::string(what) + fmt(" %.3f s in the future", -age_s) + fmt(" (tolerance %g s)", future_s));
    return {};
}

Verdict Node::Impl::check_cmd_vel(const void* sample, VelocityCommand& out) const {
    const geometry_msgs_msg_dds__Twist_* tw = nullptr;
    const std_msgs_msg_dds__Header_* h = nullptr;
    if (s.cmd_vel_stamped) {
        const auto* ts = static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(sample);
        tw = &ts->twist;
        h = &ts->header;
    } else {
        tw = static_cast<const geometry_msgs_msg_dds__Twist_*>(sample);
    }
    if (h != nullptr && len(h->frame_id) > s.max_string_bytes)
        return refuse(Refusal::oversize, "header.frame_id of " + std::to_string(len(h->frame_id)) +
                                             " bytes (dds.max_string_bytes " + std::to_string(s.max_string_bytes) +
                                             ")");
    if (!finite({tw->linear.x, tw->linear.y, tw->linear.z, tw->angular.x, tw->angular.y, tw->angular.z}))
        return refuse(Refusal::non_finite, fmt("twist.linear.x %g", tw->linear.x) +
                                               fmt(", angular.z %g", tw->angular.z) + " (a component is NaN or Inf)");
    out.v_m_s = tw->linear.x;
    out.omega_rad_s = tw->angular.z;
    if (h == nullptr) return {};
    if (s.check_frames && len(h->frame_id) > 0 && s.base_frame != h->frame_id)
        return refuse(Refusal::frame_id,
                      "header.frame_id " + quoted(h->frame_id) + " is not '' or dds.base_frame '" + s.base_frame + "'");
    const std::int64_t st = from_time(h->stamp);
    if (st == 0) return {};  // no stamp (as diff_drive_controller: the time of arrival)
    if (Verdict v = check_stamp(st, ros_now_ns(), s.stamp_future_s, "header.stamp"); !v.ok) return v;
    out.stamp_ns = st;
    return {};
}

Verdict Node::Impl::check_path(const nav_msgs_msg_dds__Path_& p, PathInput& out) const {
    const std::uint32_t n = p.poses._length;
    if (len(p.header.frame_id) > s.max_string_bytes)
        return refuse(Refusal::oversize, "header.frame_id of " + std::to_string(len(p.header.frame_id)) +
                                             " bytes (dds.max_string_bytes " + std::to_string(s.max_string_bytes) +
                                             ")");
    if (n > s.path_max_poses)
        return refuse(Refusal::oversize,
                      std::to_string(n) + " poses (dds.path_max_poses " + std::to_string(s.path_max_poses) + ")");
    if (n == 0) return refuse(Refusal::empty_path, "no pose");
    const char* pf = p.header.frame_id;
    if (s.check_frames && len(pf) > 0 && s.odom_frame != pf)
        return refuse(Refusal::frame_id, "header.frame_id " + quoted(pf) + " is not '' or dds.odom_frame '" +
                                             s.odom_frame + "' (the node has no transform from other frames)");
    const std::int64_t hstamp = from_time(p.header.stamp);
    bool all_zero = true, all_header = true, any_zero = false;
    out.poses.resize(n);
    for (std::uint32_t k = 0; k < n; ++k) {
        const geometry_msgs_msg_dds__PoseStamped_& ps = p.poses._buffer[k];
        const std::string at = "poses[" + std::to_string(k) + "]";
        if (len(ps.header.frame_id) > s.max_string_bytes)
            return refuse(Refusal::oversize,
                          at + ".header.frame_id of " + std::to_string(len(ps.header.frame_id)) + " bytes");
        const auto& q = ps.pose.orientation;
        const auto& x = ps.pose.position;
        if (!finite({x.x, x.y, x.z, q.x, q.y, q.z, q.w}))
            return refuse(Refusal::non_finite,
                          at + fmt(".pose: position.x %g", x.x) + fmt(", y %g", x.y) + " (a component is NaN or Inf)");
        const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
        if (std::fabs(norm - 1.0) > 0.01)
            return refuse(Refusal::bad_orientation, at + fmt(".pose.orientation has length %g, not 1", norm));
        if (s.check_frames && len(ps.header.frame_id) > 0 && s.odom_frame != ps.header.frame_id)
            return refuse(Refusal::frame_id, at + ".header.frame_id " + quoted(ps.header.frame_id) +
                                                 " is not '' or dds.odom_frame '" + s.odom_frame + "'");
        const std::int64_t st = from_time(ps.header.stamp);
        if (st < 0) return refuse(Refusal::unordered_stamps, at + ".header.stamp is not a valid time");
        all_zero = all_zero && st == 0;
        any_zero = any_zero || st == 0;
        all_header = all_header && st == hstamp;
        out.poses[k] = PathPose{st, x.x, x.y, yaw_of(q)};
    }
    // Untimed: no stamps, or every pose with the path's own stamp (as Nav2's planners publish).
    if (all_zero || all_header) {
        for (PathPose& pp : out.poses) pp.stamp_ns.reset();
        out.timed = false;
        return {};
    }
    if (any_zero) return refuse(Refusal::unordered_stamps, "some poses have a stamp and some not");
    for (std::uint32_t k = 1; k < n; ++k)
        if (!(*out.poses[k].stamp_ns > *out.poses[k - 1].stamp_ns))
            return refuse(
                Refusal::unordered_stamps,
                "poses[" + std::to_string(k) + "].header.stamp is not after poses[" + std::to_string(k - 1) + "]'s");
    if (Verdict v = check_stamp(*out.poses[0].stamp_ns, ros_now_ns(), s.path_future_s, "poses[0].header.stamp"); !v.ok)
        return v;
    out.timed = true;
    return {};
}

Verdict Node::Impl::check_command(const std_msgs_msg_dds__String_& c, OperatorInput& out) const {
    if (len(c.data) > s.max_string_bytes)
        return refuse(Refusal::oversize, "data of " + std::to_string(len(c.data)) + " bytes (dds.max_string_bytes " +
                                             std::to_string(s.max_string_bytes) + ")");
    std::string w = c.data != nullptr ? c.data : "";
    const auto b = w.find_first_not_of(" \t\r\n");
    w = b == std::string::npos ? std::string() : w.substr(b, w.find_last_not_of(" \t\r\n") - b + 1);
    for (OperatorCommand oc :
         {OperatorCommand::arm, OperatorCommand::stop, OperatorCommand::estop, OperatorCommand::reset})
        if (w == to_string(oc)) {
            out.command = oc;
            return {};
        }
    std::string shown = w.substr(0, 40);
    for (char& ch : shown)
        if (!std::isprint(static_cast<unsigned char>(ch))) ch = '?';
    return refuse(Refusal::unknown_command, "'" + shown + "' is not arm, stop, estop or reset");
}

void Node::publish_state(const RobotState& st) {
    Impl& i = *impl_;
    const std::int64_t stamp = st.stamp_ns > 0 ? st.stamp_ns : ros_now_ns();
    nav_msgs_msg_dds__Odometry_ o{};
    o.header.stamp = to_time(stamp);
    o.header.frame_id = c_str(i.s.odom_frame);
    o.child_frame_id = c_str(i.s.base_frame);
    o.pose.pose.position.x = st.x_m;
    o.pose.pose.position.y = st.y_m;
    o.pose.pose.orientation = quaternion_of(st.yaw_rad);
    std::copy(st.pose_covariance.begin(), st.pose_covariance.end(), o.pose.covariance);
    o.twist.twist.linear.x = st.v_m_s;
    o.twist.twist.angular.z = st.omega_rad_s;
    std::copy(st.twist_covariance.begin(), st.twist_covariance.end(), o.twist.covariance);
    check(dds_write(i.w_odom.get(), &o), "DDS write odom");
    if (i.s.publish_tf) {
        geometry_msgs_msg_dds__TransformStamped_ t{};
        t.header = o.header;
        t.child_frame_id = o.child_frame_id;
        t.transform.translation.x = st.x_m;
        t.transform.translation.y = st.y_m;
        t.transform.rotation = o.pose.pose.orientation;
        tf2_msgs_msg_dds__TFMessage_ tf{};
        tf.transforms = seq_over<dds_sequence_geometry_msgs_msg_dds__TransformStamped_>(&t, 1);
        check(dds_write(i.w_tf.get(), &tf), "DDS write tf");
    }
    sensor_msgs_msg_dds__JointState_ js{};
    js.header.stamp = o.header.stamp;
    js.header.frame_id = c_str("");
    char* names[2] = {c_str(i.s.right_wheel_joint), c_str(i.s.left_wheel_joint)};
    double pos[2] = {st.wheel_angle_rad[0], st.wheel_angle_rad[1]};
    double vel[2] = {st.wheel_velocity_rad_s[0], st.wheel_velocity_rad_s[1]};
    double eff[2] = {st.wheel_torque_nm[0], st.wheel_torque_nm[1]};
    js.name = seq_over<dds_sequence_string>(names, 2);
    js.position = seq_over<dds_sequence_double>(pos, 2);
    js.velocity = seq_over<dds_sequence_double>(vel, 2);
    js.effort = seq_over<dds_sequence_double>(eff, 2);
    check(dds_write(i.w_js.get(), &js), "DDS write joint_states");
}

// ---- the DDS Security audit on diagnostics (audit.hpp; docs/ros2.md "Audit: what was refused") ----
// One status, "ddmr: dds security": the refused participants and endpoints counted from
// Cyclone's log, the kept entries (who, which topic, how often). Warn when any.
static void append_security_audit(DiagnosticsReport& r) {
    const AuditSnapshot a = SecurityAudit::instance().snapshot();
    DiagnosticsReport::Status s;
    s.name = "ddmr: dds security";
    s.level = a.participants + a.endpoints > 0 ? DiagnosticsReport::Level::warn : DiagnosticsReport::Level::ok;
    s.message = a.participants + a.endpoints == 0 ? std::string("nothing refused")
                                                  : std::to_string(a.participants) + " participants, " +
                                                        std::to_string(a.endpoints) + " endpoints refused";
    s.values = {{"refused_participants", std::to_string(a.participants)},
                {"refused_endpoints", std::to_string(a.endpoints)},
                {"refused_not_kept", std::to_string(a.dropped_entries)}};
    for (const AuditEntry& e : a.entries)
        s.values.emplace_back(std::string("refused_") + to_string(e.refusal.kind),
                              (e.refusal.who.empty() ? std::string("?") : e.refusal.who) +
                                  (e.refusal.topic.empty() ? std::string() : " " + e.refusal.topic) + " x" +
                                  std::to_string(e.count));
    r.status.push_back(std::move(s));
}

void Node::publish_diagnostics(const RobotState& st, const DiagnosticsReport& extra) {
    Impl& i = *impl_;
    using L = DiagnosticsReport::Level;
    DiagnosticsReport r;
    const auto num = [](double v) { return fmt("%.3f", v); };
    {
        DiagnosticsReport::Status sup;
        sup.name = "ddmr: supervisor";
        const bool faulted = st.supervisor_state == "fault" || st.supervisor_state == "estop";
        const bool fault_known = !st.last_fault.empty() && st.last_fault != "none";
        sup.level = faulted ? L::error : L::ok;
        const char* wheel = st.last_fault_wheel == 0 ? "right" : st.last_fault_wheel == 1 ? "left" : "";
        sup.message =
            "state " + st.supervisor_state +
            (fault_known ? ", last fault " + st.last_fault + (*wheel != 0 ? " (" + std::string(wheel) + " wheel)" : "")
                         : "");
        sup.values = {{"state", st.supervisor_state},
                      {"last_fault", fault_known ? st.last_fault : "none"},
                      {"last_fault_wheel", *wheel != 0 ? wheel : "none"}};
        r.status.push_back(sup);
    }
    {
        DiagnosticsReport::Status c;
        c.name = "ddmr: cycle";
        c.level = st.allocations > 0 || st.overruns > 0 ? L::warn : L::ok;
        const std::string allocs = st.allocations_counted ? std::to_string(st.allocations) : std::string("not counted");
        c.message = "latency p50 " + num(st.cycle_p50_us) + " us, p99 " + num(st.cycle_p99_us) + " us, " +
                    std::to_string(st.overruns) + " overruns, " + allocs + " allocations";
        c.values = {{"latency_p50_us", num(st.cycle_p50_us)},
                    {"latency_p99_us", num(st.cycle_p99_us)},
                    {"latency_max_us", num(st.cycle_max_us)},
                    {"overruns", std::to_string(st.overruns)},
                    {"allocations", allocs}};
        r.status.push_back(c);
    }
    if (!st.bus_counters.empty()) {
        DiagnosticsReport::Status b;
        b.name = "ddmr: bus";
        // Bus off or the link down: the robot cannot be driven (error). Otherwise a warning only
        // while a counter rises (rx_ignored and tx_dropped are totals: one old foreign frame must
        // not leave the status warning for the rest of the run).
        bool down = false, passive = false;
        std::uint64_t totals = 0;
        for (const auto& [k, v] : st.bus_counters) {
            b.values.emplace_back(k, std::to_string(v));
            b.message += (b.message.empty() ? "" : ", ") + k + " " + std::to_string(v);
            if ((k == "bus_off" || k == "link_down") && v != 0) down = true;
            else if (k == "error_passive" && v != 0) passive = true;
            else if (k == "rx_ignored" || k == "tx_dropped") totals += v;
        }
        b.level = down ? L::error : (passive || totals > i.bus_totals_at_last_diag) ? L::warn : L::ok;
        i.bus_totals_at_last_diag = totals;
        r.status.push_back(b);
    }
    {
        const InputCounters ic = counters();
        std::uint64_t refused = 0;
        for (std::uint64_t v : ic.refused) refused += v;
        DiagnosticsReport::Status d;
        d.name = "ddmr: dds inputs";
        d.level = refused > i.refused_at_last_diag ? L::warn : L::ok;
        i.refused_at_last_diag = refused;
        d.message = refused == 0 ? std::string("nothing refused") : "last refused: " + ic.last_refusal;
        for (std::size_t k = 0; k < kInputKinds; ++k) {
            const char* kn = to_string(static_cast<InputKind>(k));
            d.values.emplace_back(std::string(kn) + "_accepted", std::to_string(ic.accepted[k]));
            d.values.emplace_back(std::string(kn) + "_refused", std::to_string(ic.refused[k]));
        }
        for (std::size_t k = 0; k < kRefusalKinds; ++k)
            if (ic.by_reason[k] > 0)
                d.values.emplace_back(std::string("refused_") + to_string(static_cast<Refusal>(k)),
                                      std::to_string(ic.by_reason[k]));
        d.values.emplace_back("last_refusal", ic.last_refusal);
        r.status.push_back(d);
    }
    append_security_audit(r);
    r.status.insert(r.status.end(), extra.status.begin(), extra.status.end());

    static const std::string hw = "ddmr";
    std::vector<diagnostic_msgs_msg_dds__DiagnosticStatus_> cs(r.status.size());
    std::vector<std::vector<diagnostic_msgs_msg_dds__KeyValue_>> kvs(r.status.size());
    for (std::size_t k = 0; k < r.status.size(); ++k) {
        const DiagnosticsReport::Status& s = r.status[k];
        for (const auto& [key, val] : s.values) kvs[k].push_back({c_str(key), c_str(val)});
        cs[k].level = static_cast<std::uint8_t>(s.level);
        cs[k].name = c_str(s.name);
        cs[k].message = c_str(s.message);
        cs[k].hardware_id = c_str(hw);
        cs[k].values = seq_over<dds_sequence_diagnostic_msgs_msg_dds__KeyValue_>(
            kvs[k].data(), static_cast<std::uint32_t>(kvs[k].size()));
    }
    diagnostic_msgs_msg_dds__DiagnosticArray_ a{};
    a.header.stamp = to_time(st.stamp_ns > 0 ? st.stamp_ns : ros_now_ns());
    a.header.frame_id = c_str("");
    a.status = seq_over<dds_sequence_diagnostic_msgs_msg_dds__DiagnosticStatus_>(cs.data(),
                                                                                 static_cast<std::uint32_t>(cs.size()));
    check(dds_write(i.w_diag.get(), &a), "DDS write diagnostics");
}

void Node::publish_record(const double* values, std::size_t n) {
    Impl& i = *impl_;
    if (i.w_rec.get() <= 0)
        throw DdsError("publish_record: the node has no record topic (no columns, or dds.record_decimation 0)");
    if (n != i.columns.size())
        throw DdsError("publish_record: " + std::to_string(n) + " values for " + std::to_string(i.columns.size()) +
                       " columns");
    static const std::string label = "columns";
    std_msgs_msg_dds__MultiArrayDimension_ dim{c_str(label), static_cast<std::uint32_t>(n),
                                               static_cast<std::uint32_t>(n)};
    std_msgs_msg_dds__Float64MultiArray_ a{};
    a.layout.dim = seq_over<dds_sequence_std_msgs_msg_dds__MultiArrayDimension_>(&dim, 1);
    a.layout.data_offset = 0;
    a.data = seq_over<dds_sequence_double>(const_cast<double*>(values), static_cast<std::uint32_t>(n));
    check(dds_write(i.w_rec.get(), &a), "DDS write " + i.s.record_topic);
}

}  // namespace ddmr::dds
