// `ddmr teleop`, `ddmr send-path`, `ddmr echo` (ddmr/tools/dds_cli.hpp, docs/ros2.md "Tools").
#include <poll.h>
#include <signal.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "ddmr/dds/security.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/tools/dds_cli.hpp"

namespace ddmr::tools {

using namespace ddmr::settings;
using namespace ddmr::host;

namespace {

std::atomic<bool> g_quit{false};
extern "C" void on_quit(int) { g_quit.store(true); }
void install_quit_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_quit;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
}

// Bad input: exit 2 with this message.
struct Usage {
    std::string what;
};

// The dds.* settings of --config, then the options; the network settings checked, errors naming
// the option that set the value (else the key).
dds::Settings resolve(const DdsToolOptions& o, const char* cmd) {
    dds::Settings s;
    if (!o.config_file.empty()) {
        try {
            s = load_app_config(o.config_file).dds;
        } catch (const ConfigError& e) {
            throw Usage{e.what()};
        }
    }
    if (o.domain_id) s.domain_id = *o.domain_id;
    if (o.ns) s.ns = *o.ns;
    if (o.interface) s.interface = *o.interface;
    if (o.peers) s.peers = *o.peers;
    if (o.allow_insecure_network) s.allow_insecure_network = true;
    if (o.keystore) s.security.keystore = *o.keystore;
    if (o.enclave) s.security.enclave = *o.enclave;
    if (s.security.enabled()) {
        // The files checked before anything is created (docs/ros2.md "Security").
        if (const std::string why =
                dds::check_security(s.security, std::time(nullptr), s.domain_id, dds::command_topics(s));
            !why.empty())
            throw Usage{std::string("ddmr ") + cmd + ": DDS Security: " + why};
    } else if (!s.security.enclave.empty()) {
        throw Usage{std::string("ddmr ") + cmd + ": --enclave needs --keystore (or dds.security.keystore)"};
    }
    // Safe by default (docs/safety.md "The network"): off loopback only with security or the key.
    std::string why = dds_network_refusal(s);
    if (const auto at = why.find("dds.allow_insecure_network: true"); at != std::string::npos)
        why.insert(at + std::strlen("dds.allow_insecure_network: true"), " (--allow-insecure-network)");
    if (why.empty()) why = dds::check_network_settings(s);
    if (!why.empty()) {
        const auto named = [&](const char* key, const char* opt, bool given) {
            if (given && why.rfind(key, 0) == 0) why = opt + why.substr(std::strlen(key));
        };
        named("dds.interface", "--interface", o.interface.has_value());
        named("dds.peers", "--peers", o.peers.has_value());
        throw Usage{std::string("ddmr ") + cmd + ": " + why};
    }
    std::fprintf(stderr, "ddmr %s: %s\n", cmd, dds_network_line(s).c_str());
    return s;
}

void sleep_until(std::int64_t mono_ns) {
    timespec t{};
    t.tv_sec = static_cast<time_t>(mono_ns / 1000000000);
    t.tv_nsec = static_cast<long>(mono_ns % 1000000000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR && !g_quit.load()) {}
}

// ---- teleop ----

class CmdVelWriter {
public:
    CmdVelWriter(dds::Entity& pp, const dds::Settings& s) : s_(s) {
        topic_ = dds::create_topic(
            pp.get(),
            s.cmd_vel_stamped ? &geometry_msgs_msg_dds__TwistStamped__desc : &geometry_msgs_msg_dds__Twist__desc, s,
            s.cmd_vel_topic);
        writer_ = dds::create_writer(pp.get(), topic_.get(), dds::Profile::default_10);
    }
    void write(double v, double w) {
        geometry_msgs_msg_dds__TwistStamped_ m{};
        m.header.stamp = dds::to_time(dds::ros_now_ns());
        m.header.frame_id = dds::c_str(s_.base_frame);
        m.twist.linear.x = v;
        m.twist.angular.z = w;
        if (s_.cmd_vel_stamped) dds::check(dds_write(writer_.get(), &m), "DDS write cmd_vel");
        else dds::check(dds_write(writer_.get(), &m.twist), "DDS write cmd_vel");
    }
    dds_entity_t writer() const { return writer_.get(); }

private:
    const dds::Settings& s_;
    dds::Entity topic_, writer_;
};

// The terminal in raw mode while keys are read (restored on every exit).
class RawTerminal {
public:
    RawTerminal() {
        if (isatty(STDIN_FILENO) && tcgetattr(STDIN_FILENO, &old_) == 0) {
            termios raw = old_;
            raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
            raw.c_cc[VMIN] = 0;
            raw.c_cc[VTIME] = 0;
            active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
        }
    }
    ~RawTerminal() {
        if (active_) tcsetattr(STDIN_FILENO, TCSANOW, &old_);
    }

private:
    termios old_{};
    bool active_ = false;
};

int send_command(const dds::Settings& s, const std::string& word, double wait_s) {
    dds::Entity pp = dds::create_participant(s);
    dds::Entity topic = dds::create_topic(pp.get(), &std_msgs_msg_dds__String__desc, s, s.command_topic);
    dds::Entity writer = dds::create_writer(pp.get(), topic.get(), dds::Profile::default_10);
    const std::string name = dds::dds_topic_name(s.ns, s.command_topic);
    if (dds::wait_matched(writer.get(), true, 1, wait_s) < 1) {
        std::fprintf(stderr, "ddmr teleop: no subscriber of %s discovered within %g s\n", name.c_str(), wait_s);
        return 1;
    }
    std_msgs_msg_dds__String_ m{dds::c_str(word)};
    dds::check(dds_write(writer.get(), &m), "DDS write " + name);
    if (dds_wait_for_acks(writer.get(), DDS_SECS(5)) != DDS_RETCODE_OK) {
        std::fprintf(stderr, "ddmr teleop: '%s' was not acknowledged on %s within 5 s\n", word.c_str(), name.c_str());
        return 1;
    }
    std::fprintf(stderr, "ddmr teleop: '%s' on %s\n", word.c_str(), name.c_str());
    return 0;
}

int teleop(const TeleopOptions& o) {
    const dds::Settings s = resolve(o.dds, "teleop");
    if (o.command) return send_command(s, *o.command, o.dds.wait_s);
    dds::Entity pp = dds::create_participant(s);
    CmdVelWriter w(pp, s);
    const std::string topic = dds::dds_topic_name(s.ns, s.cmd_vel_topic);
    if (dds::wait_matched(w.writer(), true, 1, o.dds.wait_s) < 1)
        std::fprintf(stderr, "ddmr teleop: no subscriber of %s discovered within %g s; publishing anyway\n",
                     topic.c_str(), o.dds.wait_s);
    install_quit_handlers();
    const std::int64_t period = static_cast<std::int64_t>(1e9 / o.rate_hz);
    const std::int64_t t0 = dds::mono_now_ns();
    const double duration = o.duration_s.value_or(o.keyboard ? 1e9 : 1.0);
    const std::int64_t end = t0 + static_cast<std::int64_t>(duration * 1e9);
    double v = o.keyboard ? 0.0 : o.v_m_s, wz = o.keyboard ? 0.0 : o.omega_rad_s;
    std::uint64_t sent = 0;
    if (!o.keyboard) {
        for (std::int64_t t = t0; t < end && !g_quit.load(); t += period) {
            w.write(v, wz);
            ++sent;
            sleep_until(t + period);
        }
    } else {
        const RawTerminal raw;
        std::fprintf(stderr, "ddmr teleop: w/x faster/slower, a/d left/right, s or space stop, q quit\n");
        bool input_open = true;
        for (std::int64_t t = t0; t < end && !g_quit.load(); t += period) {
            // Keys until the next tick.
            for (std::int64_t now = dds::mono_now_ns(); input_open && now < t + period; now = dds::mono_now_ns()) {
                pollfd p{STDIN_FILENO, POLLIN, 0};
                const int left_ms = static_cast<int>((t + period - now) / 1000000);
                if (poll(&p, 1, left_ms) <= 0) break;
                char ch = 0;
                const ssize_t r = read(STDIN_FILENO, &ch, 1);
                if (r <= 0) {  // end of the input: the command so far once more, then stop
                    input_open = false;
                    break;
                }
                const double v0 = v, w0 = wz;
                switch (ch) {
                    case 'w': v += o.v_step_m_s; break;
                    case 'x': v -= o.v_step_m_s; break;
                    case 'a': wz += o.omega_step_rad_s; break;
                    case 'd': wz -= o.omega_step_rad_s; break;
                    case 's':
                    case ' ': v = wz = 0.0; break;
                    case 'q': g_quit.store(true); break;
                    default: break;
                }
                if (v != v0 || wz != w0) std::fprintf(stderr, "v %+.3f m/s  omega %+.3f rad/s\n", v, wz);
                if (g_quit.load()) break;
            }
            if (g_quit.load()) break;
            w.write(v, wz);
            ++sent;
            if (!input_open) break;
            sleep_until(t + period);
        }
    }
    w.write(0.0, 0.0);  // a teleop that ends leaves the robot a zero command, not only the timeout
    ++sent;
    dds_wait_for_acks(w.writer(), DDS_SECS(1));
    std::fprintf(stderr, "ddmr teleop: %llu commands on %s\n", static_cast<unsigned long long>(sent), topic.c_str());
    return 0;
}

// ---- send-path ----

struct Row {
    double x, y, t;
};

std::vector<Row> read_rows(const std::string& file, bool times, std::size_t max_rows) {
    std::ifstream in(file);
    if (!in) throw Usage{"ddmr send-path: " + file + ": cannot open: " + std::strerror(errno)};
    std::vector<Row> rows;
    std::string line;
    const std::size_t want = times ? 3 : 2;
    for (int n = 1; std::getline(in, line); ++n) {
        const auto b = line.find_first_not_of(" \t\r");
        if (b == std::string::npos || line[b] == '#') continue;
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
        std::vector<double> v;
        bool numeric = true;
        for (std::string& c : cells) {
            const auto cb = c.find_first_not_of(" \t\r"), ce = c.find_last_not_of(" \t\r");
            c = cb == std::string::npos ? "" : c.substr(cb, ce - cb + 1);
            char* end = nullptr;
            errno = 0;
            const double d = std::strtod(c.c_str(), &end);
            if (c.empty() || end != c.c_str() + c.size()) {
                numeric = false;
                break;
            }
            if (!std::isfinite(d) || errno == ERANGE)
                throw Usage{"ddmr send-path: " + file + ": row " + std::to_string(n) + ": '" + c +
                            "' is not a finite number"};
            v.push_back(d);
        }
        const std::string where = "ddmr send-path: " + file + ": row " + std::to_string(n) + ": ";
        if (!numeric) {
            if (rows.empty() && (line.find('x') != std::string::npos)) continue;  // the header row
            throw Usage{where + "'" + line + "' is not " + (times ? "x,y,t" : "x,y") + " numbers"};
        }
        if (v.size() != want)
            throw Usage{where + std::to_string(v.size()) + " values, expected " + std::to_string(want) +
                        (times           ? " (x,y,t with --times)"
                         : v.size() == 3 ? " (x,y; give --times to use a third column t)"
                                         : " (x,y)")};
        const Row r{v[0], v[1], times ? v[2] : 0.0};
        if (!rows.empty() && r.x == rows.back().x && r.y == rows.back().y)
            throw Usage{where + "repeats the previous waypoint"};
        if (times && ((rows.empty() && r.t < 0.0) || (!rows.empty() && !(r.t > rows.back().t))))
            throw Usage{where + "t = " + cells[2] + ": times must start >= 0 and increase"};
        if (rows.size() == max_rows)
            throw Usage{where + "more than " + std::to_string(max_rows) + " waypoints (dds.path_max_poses)"};
        rows.push_back(r);
    }
    if (rows.size() < 2)
        throw Usage{"ddmr send-path: " + file + ": needs at least 2 waypoints, found " + std::to_string(rows.size())};
    return rows;
}

int send_path(const SendPathOptions& o) {
    const dds::Settings s = resolve(o.dds, "send-path");
    const std::vector<Row> rows = read_rows(o.file, o.times, s.path_max_poses);
    dds::Entity pp = dds::create_participant(s);
    dds::Entity topic = dds::create_topic(pp.get(), &nav_msgs_msg_dds__Path__desc, s, s.path_topic);
    dds::Entity writer = dds::create_writer(pp.get(), topic.get(), dds::Profile::default_10);
    const std::string name = dds::dds_topic_name(s.ns, s.path_topic);
    if (dds::wait_matched(writer.get(), true, 1, o.dds.wait_s) < 1) {
        std::fprintf(stderr,
                     "ddmr send-path: no subscriber of %s discovered within %g s (is the robot's DDS interface on, "
                     "same domain and namespace?)\n",
                     name.c_str(), o.dds.wait_s);
        return 1;
    }
    const std::int64_t now = dds::ros_now_ns();
    const std::int64_t base = now + static_cast<std::int64_t>(o.start_delay_s * 1e9);
    std::vector<geometry_msgs_msg_dds__PoseStamped_> poses(rows.size());
    double dist = 0.0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
        if (k > 0) dist += std::hypot(rows[k].x - rows[k - 1].x, rows[k].y - rows[k - 1].y);
        const std::size_t a = k + 1 < rows.size() ? k : k - 1;  // the segment the pose heads along
        const double yaw = std::atan2(rows[a + 1].y - rows[a].y, rows[a + 1].x - rows[a].x);
        std::int64_t st = 0;
        if (o.speed_m_s) st = base + static_cast<std::int64_t>(dist / *o.speed_m_s * 1e9);
        if (o.times) st = base + static_cast<std::int64_t>(rows[k].t * 1e9);
        poses[k].header.stamp = dds::to_time(st);
        poses[k].header.frame_id = dds::c_str(s.odom_frame);
        poses[k].pose.position.x = rows[k].x;
        poses[k].pose.position.y = rows[k].y;
        poses[k].pose.orientation = dds::quaternion_of(yaw);
    }
    nav_msgs_msg_dds__Path_ path{};
    path.header.stamp = dds::to_time(now);
    path.header.frame_id = dds::c_str(s.odom_frame);
    path.poses = dds::seq_over<dds_sequence_geometry_msgs_msg_dds__PoseStamped_>(
        poses.data(), static_cast<std::uint32_t>(poses.size()));
    dds::check(dds_write(writer.get(), &path), "DDS write " + name);
    if (dds_wait_for_acks(writer.get(), DDS_SECS(5)) != DDS_RETCODE_OK) {
        std::fprintf(stderr, "ddmr send-path: the path was not acknowledged on %s within 5 s\n", name.c_str());
        return 1;
    }
    std::fprintf(stderr, "ddmr send-path: %zu poses on %s (%s)\n", rows.size(), name.c_str(),
                 o.speed_m_s ? "timed by --speed"
                 : o.times   ? "timed by the t column"
                             : "untimed");
    return 0;
}

// ---- echo ----

std::string stamp_text(const builtin_interfaces_msg_dds__Time_& t) {
    return "stamp: {sec: " + std::to_string(t.sec) + ", nanosec: " + std::to_string(t.nanosec) + "}";
}
std::string str(const char* s) { return s != nullptr ? s : ""; }
// The shortest decimal that reads back as v (0.3, not 0.29999999999999999).
std::string g(double v) {
    char b[40];
    for (int prec = 6; prec <= 17; ++prec) {
        std::snprintf(b, sizeof b, "%.*g", prec, v);
        if (std::strtod(b, nullptr) == v) break;
    }
    return b;
}
std::string header_text(const std_msgs_msg_dds__Header_& h, const std::string& ind) {
    return ind + "header:\n" + ind + "  " + stamp_text(h.stamp) + "\n" + ind + "  frame_id: '" + str(h.frame_id) +
           "'\n";
}
std::string vec3(const char* name, double x, double y, double z, const std::string& ind) {
    return ind + name + ": {x: " + g(x) + ", y: " + g(y) + ", z: " + g(z) + "}\n";
}
std::string quat(const geometry_msgs_msg_dds__Quaternion_& q, const char* name, const std::string& ind) {
    return ind + name + ": {x: " + g(q.x) + ", y: " + g(q.y) + ", z: " + g(q.z) + ", w: " + g(q.w) + "}\n";
}
std::string twist_text(const geometry_msgs_msg_dds__Twist_& t, const std::string& ind) {
    return vec3("linear", t.linear.x, t.linear.y, t.linear.z, ind) +
           vec3("angular", t.angular.x, t.angular.y, t.angular.z, ind);
}
std::string pose_text(const geometry_msgs_msg_dds__Pose_& p, const std::string& ind) {
    return vec3("position", p.position.x, p.position.y, p.position.z, ind) + quat(p.orientation, "orientation", ind);
}
std::string doubles(const double* d, std::uint32_t n) {
    std::string o = "[";
    for (std::uint32_t k = 0; k < n; ++k) o += (k ? ", " : "") + g(d[k]);
    return o + "]";
}

std::string print_sample(const std::string& topic, const dds::Settings& s, const void* m) {
    if (topic == "cmd_vel") {
        if (!s.cmd_vel_stamped) return twist_text(*static_cast<const geometry_msgs_msg_dds__Twist_*>(m), "");
        const auto& t = *static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(m);
        return header_text(t.header, "") + "twist:\n" + twist_text(t.twist, "  ");
    }
    if (topic == "odom") {
        const auto& o = *static_cast<const nav_msgs_msg_dds__Odometry_*>(m);
        return header_text(o.header, "") + "child_frame_id: '" + str(o.child_frame_id) + "'\npose:\n  pose:\n" +
               pose_text(o.pose.pose, "    ") + "  covariance: " + doubles(o.pose.covariance, 36) +
               "\ntwist:\n  twist:\n" + twist_text(o.twist.twist, "    ") +
               "  covariance: " + doubles(o.twist.covariance, 36) + "\n";
    }
    if (topic == "tf") {
        const auto& t = *static_cast<const tf2_msgs_msg_dds__TFMessage_*>(m);
        std::string o = "transforms:\n";
        for (std::uint32_t k = 0; k < t.transforms._length; ++k) {
            const auto& x = t.transforms._buffer[k];
            o += "- " + header_text(x.header, "  ").substr(2) + "  child_frame_id: '" + str(x.child_frame_id) +
                 "'\n  transform:\n" +
                 vec3("translation", x.transform.translation.x, x.transform.translation.y, x.transform.translation.z,
                      "    ") +
                 quat(x.transform.rotation, "rotation", "    ");
        }
        return o;
    }
    if (topic == "joint_states") {
        const auto& j = *static_cast<const sensor_msgs_msg_dds__JointState_*>(m);
        std::string names = "[";
        for (std::uint32_t k = 0; k < j.name._length; ++k) names += (k ? ", " : "") + str(j.name._buffer[k]);
        return header_text(j.header, "") + "name: " + names +
               "]\nposition: " + doubles(j.position._buffer, j.position._length) +
               "\nvelocity: " + doubles(j.velocity._buffer, j.velocity._length) +
               "\neffort: " + doubles(j.effort._buffer, j.effort._length) + "\n";
    }
    if (topic == "diagnostics") {
        const auto& d = *static_cast<const diagnostic_msgs_msg_dds__DiagnosticArray_*>(m);
        std::string o = header_text(d.header, "") + "status:\n";
        for (std::uint32_t k = 0; k < d.status._length; ++k) {
            const auto& st = d.status._buffer[k];
            o += "- level: " + std::to_string(st.level) + "\n  name: '" + str(st.name) + "'\n  message: '" +
                 str(st.message) + "'\n  hardware_id: '" + str(st.hardware_id) + "'\n  values:\n";
            for (std::uint32_t v = 0; v < st.values._length; ++v)
                o += "  - key: '" + str(st.values._buffer[v].key) + "'\n    value: '" +
                     str(st.values._buffer[v].value) + "'\n";
        }
        return o;
    }
    if (topic == "path") {
        const auto& p = *static_cast<const nav_msgs_msg_dds__Path_*>(m);
        std::string o = header_text(p.header, "") + "poses:\n";
        for (std::uint32_t k = 0; k < p.poses._length; ++k)
            o += "- " + header_text(p.poses._buffer[k].header, "  ").substr(2) + "  pose:\n" +
                 pose_text(p.poses._buffer[k].pose, "    ");
        return o;
    }
    if (topic == "command") return "data: '" + str(static_cast<const std_msgs_msg_dds__String_*>(m)->data) + "'\n";
    const auto& r = *static_cast<const std_msgs_msg_dds__Float64MultiArray_*>(m);  // record
    return "layout:\n  dim: [" +
           std::string(r.layout.dim._length > 0 ? "{label: '" + str(r.layout.dim._buffer[0].label) +
                                                      "', size: " + std::to_string(r.layout.dim._buffer[0].size) + "}"
                                                : "") +
           "]\n  data_offset: " + std::to_string(r.layout.data_offset) +
           "\ndata: " + doubles(r.data._buffer, r.data._length) + "\n";
}

int echo(const EchoOptions& o) {
    const dds::Settings s = resolve(o.dds, "echo");
    const dds_topic_descriptor_t* desc = nullptr;
    std::string name;
    dds::Profile prof = dds::Profile::default_10;
    const std::string& t = o.topic;
    if (t == "cmd_vel") {
        desc = s.cmd_vel_stamped ? &geometry_msgs_msg_dds__TwistStamped__desc : &geometry_msgs_msg_dds__Twist__desc;
        name = s.cmd_vel_topic;
    } else if (t == "path") {
        desc = &nav_msgs_msg_dds__Path__desc;
        name = s.path_topic;
    } else if (t == "command") {
        desc = &std_msgs_msg_dds__String__desc;
        name = s.command_topic;
    } else if (t == "odom") {
        desc = &nav_msgs_msg_dds__Odometry__desc;
        name = s.odom_topic;
    } else if (t == "tf") {
        desc = &tf2_msgs_msg_dds__TFMessage__desc;
        name = s.tf_topic;
        prof = dds::Profile::tf;
    } else if (t == "joint_states") {
        desc = &sensor_msgs_msg_dds__JointState__desc;
        name = s.joint_states_topic;
    } else if (t == "diagnostics") {
        desc = &diagnostic_msgs_msg_dds__DiagnosticArray__desc;
        name = s.diagnostics_topic;
        prof = dds::Profile::diagnostics;
    } else if (t == "record") {
        desc = &std_msgs_msg_dds__Float64MultiArray__desc;
        name = s.record_topic;
        prof = dds::Profile::sensor_data;
    } else throw Usage{"ddmr echo: TOPIC '" + t + "' is unknown"};
    dds::Entity pp = dds::create_participant(s);
    dds::Entity topic = dds::create_topic(pp.get(), desc, s, name);
    dds::Entity reader = dds::create_reader(pp.get(), topic.get(), prof);
    const dds_entity_t ws = dds::check(dds_create_waitset(pp.get()), "DDS waitset");
    const dds_entity_t rc = dds::check(dds_create_readcondition(reader.get(), DDS_ANY_STATE), "DDS read condition");
    dds::check(dds_waitset_attach(ws, rc, 1), "DDS waitset");
    install_quit_handlers();
    const std::int64_t end =
        o.timeout_s ? dds::mono_now_ns() + static_cast<std::int64_t>(*o.timeout_s * 1e9) : INT64_MAX;
    const long long want = o.count.value_or(0);
    long long got = 0;
    while (!g_quit.load() && (want == 0 || got < want)) {
        const std::int64_t now = dds::mono_now_ns();
        if (now >= end) break;
        dds_waitset_wait(ws, nullptr, 0, std::min<std::int64_t>(DDS_MSECS(100), end - now));
        void* samples[1] = {nullptr};
        dds_sample_info_t info[1];
        while ((want == 0 || got < want) && dds_take(reader.get(), samples, info, 1, 1) > 0) {
            if (info[0].valid_data) {
                const std::string text = print_sample(t, s, samples[0]);
                std::fputs(text.c_str(), stdout);
                std::fputs("---\n", stdout);
                std::fflush(stdout);
                ++got;
            }
            dds_return_loan(reader.get(), samples, 1);
        }
    }
    if (g_quit.load() && o.count.value_or(1) > got && !o.timeout_s) return 0;
    if (got < (want > 0 ? want : 1)) {
        std::fprintf(stderr, "ddmr echo: %lld of %lld messages on %s within %g s\n", got, want > 0 ? want : 1LL,
                     dds::dds_topic_name(s.ns, name).c_str(), o.timeout_s.value_or(0.0));
        return 1;
    }
    return 0;
}

template <class F>
int guarded(F&& f) {
    try {
        return f();
    } catch (const Usage& u) {
        std::fprintf(stderr, "%s\n", u.what.c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 1;
    }
}

}  // namespace

int run_teleop(const TeleopOptions& o) {
    return guarded([&] { return teleop(o); });
}
int run_send_path(const SendPathOptions& o) {
    return guarded([&] { return send_path(o); });
}
int run_echo(const EchoOptions& o) {
    return guarded([&] { return echo(o); });
}

}  // namespace ddmr::tools
