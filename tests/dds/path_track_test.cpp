// A path sent over DDS and tracked end to end, in-process (docs/ros2.md "Tests", docs/live.md
// "Paths"): `ddmr run` on the simulated robot in real time with its DDS producer
// (config/live-dds.yaml), a Cyclone DDS peer on loopback in the same process (a domain of each
// test's own) that arms the robot and publishes a timed nav_msgs/Path on rt/path, as a planner
// would. Judged on the telemetry's TRUE pose (x_true, y_true): the distance of the robot to the
// path it was sent (RMS and max), the end at the path's last point at rest; and a second path
// sent while the first is followed replaces it, joined without a torque step.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/dds_producer.hpp"
#include "ddmr/host/runner.hpp"
#include "dds_test_util.hpp"
#include "telemetry_csv.hpp"

using namespace ddmr;
using dds::Entity;
using dds::Profile;

namespace {

// Bounds: about twice what was measured (docs/ros2.md "Tests"; the 2-core build machine, under
// other sessions' builds). The true robot to the first path: RMS (while it moves) 3.57 mm (3
// runs), max 8.7 mm, end 1.8 mm from the last point; to the second path, joined at 0.42 m/s: RMS
// 2.7 mm, max 5.2 mm, end 3.2 mm (3 runs); the largest torque change per cycle around the join
// 0.125-0.163 Nm, the per-cycle torque noise of the real-time loop at that speed (A followed: p99
// 0.167-0.178 Nm, max 0.21-0.26; single late cycles of the loaded loop reach 1.2-1.8 Nm, hence the
// join's narrow window; in lock-step the join adds nothing: tests/sim/live_closed_loop_test.cpp). B
// starts where the robot is, its time law at rest: a join that jumped to B's reference would step v
// by the robot's ~0.42 m/s in one cycle, and one that braked or chased would leave B by decimetres.
constexpr double kRmsM = 0.007, kMaxM = 0.018, kEndM = 0.004;              // the path from rest
constexpr double kRmsJoinM = 0.006, kMaxJoinM = 0.011, kEndJoinM = 0.007;  // the replacing path
constexpr double kJoinStepNm = 0.32;  // [Nm] per cycle, from 2 cycles before the join's cycle to 20 after

using test::load_telemetry;
using test::Telemetry;

struct Pt {
    double x, y;
};

// A line then an arc, as a planner's path: `straight_m` along the heading th0 from (x0, y0), then
// the curvature ramps linearly to 1 / radius over `ramp_m` (a clothoid: ω̇ = v² dκ/ds stays within
// the limits at the path's speed) and stays there for `arc_m`. Poses every `ds` metres.
std::vector<Pt> line_then_arc(double x0, double y0, double th0, double straight_m, double ramp_m, double arc_m,
                              double radius_m, double ds) {
    std::vector<Pt> p{{x0, y0}};
    const double total = straight_m + ramp_m + arc_m;
    const int n = static_cast<int>(std::lround(total / ds));
    const int sub = 20;  // integration steps per pose spacing
    double x = x0, y = y0, th = th0;
    for (int k = 1; k <= n; ++k) {
        for (int j = 0; j < sub; ++j) {
            const double s = ((k - 1) + (j + 0.5) / sub) * ds;
            const double kappa = s < straight_m            ? 0.0
                                 : s < straight_m + ramp_m ? (s - straight_m) / ramp_m / radius_m
                                                           : 1.0 / radius_m;
            const double h = ds / sub;
            x += h * std::cos(th + 0.5 * h * kappa);
            y += h * std::sin(th + 0.5 * h * kappa);
            th += h * kappa;
        }
        p.push_back({x, y});
    }
    return p;
}

double dist_to_polyline(const std::vector<Pt>& p, double x, double y) {
    double best = 1e9;
    for (std::size_t k = 0; k + 1 < p.size(); ++k) {
        const double ux = p[k + 1].x - p[k].x, uy = p[k + 1].y - p[k].y;
        const double l2 = ux * ux + uy * uy;
        const double u = std::clamp(((x - p[k].x) * ux + (y - p[k].y) * uy) / l2, 0.0, 1.0);
        best = std::min(best, std::hypot(x - p[k].x - u * ux, y - p[k].y - u * uy));
    }
    return best;
}

// The planner on the other side: command and path out, odom in.
struct Planner {
    Entity pp, op_topic, op_writer, path_topic, path_writer, odom_topic, odom_reader;
    explicit Planner(const dds::Settings& s) {
        pp = dds::create_participant(s);
        op_topic = dds::create_topic(pp.get(), &std_msgs_msg_dds__String__desc, s, "command");
        op_writer = dds::create_writer(pp.get(), op_topic.get(), Profile::default_10);
        path_topic = dds::create_topic(pp.get(), &nav_msgs_msg_dds__Path__desc, s, "path");
        path_writer = dds::create_writer(pp.get(), path_topic.get(), Profile::default_10);
        odom_topic = dds::create_topic(pp.get(), &nav_msgs_msg_dds__Odometry__desc, s, "odom");
        odom_reader = dds::create_reader(pp.get(), odom_topic.get(), Profile::default_10);
    }
    bool matched(double timeout_s) {
        return dds::wait_matched(op_writer.get(), true, 1, timeout_s) >= 1 &&
               dds::wait_matched(path_writer.get(), true, 1, timeout_s) >= 1 &&
               dds::wait_matched(odom_reader.get(), false, 1, timeout_s) >= 1;
    }
    void command(const char* word) {
        std_msgs_msg_dds__String_ m{};
        m.data = dds::c_str(word);
        ASSERT_EQ(dds_write(op_writer.get(), &m), DDS_RETCODE_OK);
    }
    // A timed path: pose k stamped now + k / (n - 1) * duration (the stamps' span is its duration).
    void path(const std::vector<Pt>& p, double duration_s) {
        const std::int64_t now = dds::ros_now_ns();
        std::vector<geometry_msgs_msg_dds__PoseStamped_> poses(p.size());
        for (std::size_t k = 0; k < p.size(); ++k) {
            const std::size_t a = k + 1 < p.size() ? k : k - 1;
            const double yaw = std::atan2(p[a + 1].y - p[a].y, p[a + 1].x - p[a].x);
            poses[k].header.stamp =
                dds::to_time(now + static_cast<std::int64_t>(duration_s * 1e9 * static_cast<double>(k) /
                                                             static_cast<double>(p.size() - 1)));
            poses[k].header.frame_id = dds::c_str("odom");
            poses[k].pose.position.x = p[k].x;
            poses[k].pose.position.y = p[k].y;
            poses[k].pose.orientation = dds::quaternion_of(yaw);
        }
        nav_msgs_msg_dds__Path_ m{};
        m.header.stamp = dds::to_time(now);
        m.header.frame_id = dds::c_str("odom");
        m.poses = dds::seq_over<dds_sequence_geometry_msgs_msg_dds__PoseStamped_>(
            poses.data(), static_cast<std::uint32_t>(poses.size()));
        ASSERT_EQ(dds_write(path_writer.get(), &m), DDS_RETCODE_OK);
    }
    // The newest odom pose (x, y, yaw), waiting up to 1 s for one.
    bool latest_odom(double& x, double& y, double& yaw) {
        bool got = false;
        const std::int64_t end = dds::mono_now_ns() + 1'000'000'000;
        while (!got && dds::mono_now_ns() < end) {
            for (;;) {
                void* buf[1] = {nullptr};
                dds_sample_info_t info[1];
                const int n = dds_take(odom_reader.get(), buf, info, 1, 1);
                if (n <= 0) break;
                if (info[0].valid_data) {
                    const auto& o = *static_cast<const nav_msgs_msg_dds__Odometry_*>(buf[0]);
                    x = o.pose.pose.position.x;
                    y = o.pose.pose.position.y;
                    yaw = dds::yaw_of(o.pose.pose.orientation);
                    got = true;
                }
                dds_return_loan(odom_reader.get(), buf, n);
            }
            if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        return got;
    }
};

host::AppConfig config(std::uint32_t domain, double duration_s, const std::string& out) {
    host::AppConfig cfg = host::load_app_config(std::string(DDMR_SOURCE_DIR) + "/config/live-dds.yaml");
    cfg.dds.domain_id = domain;
    cfg.duration_s = duration_s;
    cfg.out_dir = out;
    cfg.telemetry = true;
    return cfg;
}
std::string fresh_dir(const char* name) {
    const std::filesystem::path d = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d.string();
}
double cycle_time_s(std::int64_t mono_ns, const host::RunResult& r) {
    return static_cast<double>(mono_ns - r.t0_clock_ns) * 1e-9;
}

struct Running {
    host::AppConfig cfg;
    std::unique_ptr<host::LiveProducer> producer;
    host::RunResult res;
    std::string error;
    std::thread runner;
    explicit Running(host::AppConfig c) : cfg(std::move(c)), producer(host::make_dds_producer(cfg)) {
        runner = std::thread([this] {
            host::RunHooks hooks;
            hooks.live_producer = producer.get();
            try {
                res = host::run(cfg, hooks);
            } catch (const std::exception& e) {
                error = e.what();
            }
        });
    }
    void join() {
        if (runner.joinable()) runner.join();
    }
    ~Running() { join(); }
};

void print_log(const host::RunResult& r) {
    for (const std::string& l : r.live_log) std::printf("[ live     ] %s\n", l.c_str());
}

}  // namespace

// Line 0.7 m, a 0.5 m curvature ramp, an arc of radius 1 m for 0.8 m (2.0 m, 60° in all), 101 poses
// stamped over 8 s: the quintic time law's peak speed 1.875 * 2.0 / 8 = 0.47 m/s.
TEST(DdsPathTrack, ATimedPathIsFollowedByTheTrueRobotAndEndsAtItsLastPointAtRest) {
    const std::string out = fresh_dir("ddmr_dds_path_track");
    Running run(config(215, 11.5, out));
    Planner planner(run.cfg.dds);
    ASSERT_TRUE(planner.matched(10.0));
    const std::vector<Pt> path = line_then_arc(0.0, 0.0, 0.0, 0.7, 0.5, 0.8, 1.0, 0.02);
    ASSERT_EQ(path.size(), 101u);
    const double duration_s = 8.0;
    planner.command("arm");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the arm's cycle first: a path needs an armed robot
    const std::int64_t sent_ns = dds::mono_now_ns();
    planner.path(path, duration_s);
    run.join();
    print_log(run.res);
    ASSERT_EQ(run.error, "");
    ASSERT_TRUE(run.res.live_armed);
    const Telemetry tm = load_telemetry(out + "/telemetry.csv");
    ASSERT_GT(tm.rows.size(), 8000u);
    const double t_sent = cycle_time_s(sent_ns, run.res);
    // Motion starts with the path, not before (the commands arrived).
    double t_moves = -1.0;
    for (std::size_t i = 0; i < tm.rows.size() && t_moves < 0.0; ++i)
        if (std::hypot(tm.at(i, "x_true"), tm.at(i, "y_true")) > 0.001) t_moves = tm.at(i, "t");
    ASSERT_GE(t_moves, 0.0) << "the robot never moved";
    EXPECT_GT(t_moves, t_sent) << "moved before the path was sent";
    // and soon after it: delivery plus the path's own start from rest (0.3 s to the first mm).
    // A loose bound, not a latency target (that is `ddmr bench jitter --dds-traffic`): under the
    // sanitizers the delivery alone took 0.21 s and the robot moved 0.53 s after the send.
    EXPECT_LT(t_moves, t_sent + 2.0);
    // Distance of the true robot to the path (the polyline of its poses: 2 cm apart on a 1 m
    // radius, the chord's sagitta 0.05 mm) over the whole run.
    double sum2 = 0.0, dmax = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        const double d = dist_to_polyline(path, tm.at(i, "x_true"), tm.at(i, "y_true"));
        dmax = std::max(dmax, d);
        if (std::fabs(tm.at(i, "v_true")) < 0.01) continue;  // the RMS while it moves (not diluted by the rest)
        sum2 += d * d;
        ++n;
    }
    const double rms = std::sqrt(sum2 / static_cast<double>(n));
    // At the end: at rest at the path's last point (the path ends at t_sent + 8 s; the run at 11.5 s).
    const std::size_t last = tm.rows.size() - 1;
    const double end_err = std::hypot(tm.at(last, "x_true") - path.back().x, tm.at(last, "y_true") - path.back().y);
    double v_end = 0.0, w_end = 0.0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        if (tm.at(i, "t") < tm.at(last, "t") - 0.5) continue;
        v_end = std::max(v_end, std::fabs(tm.at(i, "v_true")));
        w_end = std::max(w_end, std::fabs(tm.at(i, "omega_true")));
    }
    double v_peak = 0.0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) v_peak = std::max(v_peak, tm.at(i, "v_true"));
    std::printf(
        "[ figures  ] path sent at t %.3f s, robot moves at %.3f s; peak v %.3f m/s; true robot to the path: RMS %.3f "
        "mm, "
        "max %.3f mm (RMS over the %zu cycles with |v| >= 0.01 m/s); end %.2f mm from the last point, last 0.5 s |v| "
        "<= %.2g m/s, |w| <= %.2g rad/s\n",
        t_sent, t_moves, v_peak, rms * 1e3, dmax * 1e3, n, end_err * 1e3, v_end, w_end);
    EXPECT_GT(v_peak, 0.4) << "the path's speed (0.47 m/s peak)";
    EXPECT_LT(rms, kRmsM);
    EXPECT_LT(dmax, kMaxM);
    EXPECT_LT(end_err, kEndM);
    EXPECT_LT(v_end, 0.005);
    EXPECT_LT(w_end, 0.01);
}

// Path A: a straight line of 1.2 m along x over 5 s. 2.2 s after it, on A near its peak speed
// (~0.45 m/s), from the robot's odometry, path B: from there a line of 0.5 m on its heading, the
// curvature ramp, an arc to the left (1.4 m, 6 s). B replaces A at a cycle boundary
// (superseded_by_path in the cycle that accepts B); the joined reference is continuous, so the
// torque has no step: the largest change of the commanded torque from one cycle to the next in the
// second after the join is bounded, and no larger than the largest while A was followed. Then the
// true robot on B and at rest at B's end, not A's.
// B's time law starts at rest at its first point; the moving reference joins it where the
// tracking law asks for the reference's own speed (docs/live.md "Joining"), so the reference
// never backs up nor chases B (before that fix: 0.3-1.0 m off B at up to 1 m/s, docs/ros2.md).
TEST(DdsPathTrack, ASecondPathReplacesTheFirstMidWayJoinedWithoutATorqueStep) {
    const std::string out = fresh_dir("ddmr_dds_path_replace");
    Running run(config(216, 13.5, out));
    Planner planner(run.cfg.dds);
    ASSERT_TRUE(planner.matched(10.0));
    const std::vector<Pt> a = line_then_arc(0.0, 0.0, 0.0, 1.2, 0.0, 0.0, 1.0, 0.05);
    planner.command("arm");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::int64_t a_ns = dds::mono_now_ns();
    planner.path(a, 5.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(2200));  // A near its peak speed
    double x = 0.0, y = 0.0, yaw = 0.0;
    ASSERT_TRUE(planner.latest_odom(x, y, yaw));
    const std::vector<Pt> b = line_then_arc(x, y, yaw, 0.5, 0.5, 0.4, 1.0, 0.02);
    const std::int64_t b_ns = dds::mono_now_ns();
    planner.path(b, 6.0);
    run.join();
    print_log(run.res);
    ASSERT_EQ(run.error, "");
    ASSERT_TRUE(run.res.live_armed);
    bool superseded = false;
    for (const std::string& l : run.res.live_log)
        superseded = superseded || l.find("superseded_by_path") != std::string::npos;
    EXPECT_TRUE(superseded) << "the live log names no path superseded by the second";
    // ... in the cycle that accepted B: both events carry that cycle's time
    std::string t_abort, t_accept;
    for (const std::string& l : run.res.live_log) {
        if (l.find("superseded_by_path") != std::string::npos) t_abort = l.substr(0, l.find(':'));
        if (l.find("path_accepted path 2") != std::string::npos) t_accept = l.substr(0, l.find(':'));
    }
    EXPECT_FALSE(t_accept.empty());
    EXPECT_EQ(t_abort, t_accept) << "A ended and B began in one cycle";
    const Telemetry tm = load_telemetry(out + "/telemetry.csv");
    ASSERT_GT(tm.rows.size(), 8000u);
    const double t_a = cycle_time_s(a_ns, run.res), t_b = cycle_time_s(b_ns, run.res);
    // The largest torque change between consecutive cycles: around the join (from 2 cycles before
    // the cycle that took B, as the live log stamps it, to 20 cycles after), and while A was
    // followed (from 0.5 s after its start, past the start from rest, to B's arrival: its p99 and
    // max; its max comes from single late cycles of the real-time loop on the loaded machine).
    const double t_join = t_accept.empty() ? -1.0 : std::stod(t_accept.substr(t_accept.find('t') + 1));
    double step_join = 0.0, t_step_join = 0.0;
    std::vector<double> steps_a;
    for (std::size_t i = 1; i < tm.rows.size(); ++i) {
        const double t = tm.at(i, "t");
        const double d = std::max(std::fabs(tm.at(i, "tau_r") - tm.at(i - 1, "tau_r")),
                                  std::fabs(tm.at(i, "tau_l") - tm.at(i - 1, "tau_l")));
        if (t > t_a + 0.5 && t < t_b) steps_a.push_back(d);
        // A cycle woken a period late, or after skipped slots, held its torque on the plant for
        // longer: its step measures the host, not the join (docs/hil.md "Wall-clock bounds"), so
        // the join's bound takes the on-time cycles only.
        const bool on_time = tm.at(i, "cycle") == tm.at(i - 1, "cycle") + 1 && tm.at(i, "lateness") < run.cfg.dt_s() &&
                             tm.at(i - 1, "lateness") < run.cfg.dt_s();
        if (on_time && t >= t_join - 2.5 * run.cfg.dt_s() && t <= t_join + 20.5 * run.cfg.dt_s() && d > step_join) {
            step_join = d;
            t_step_join = t;
        }
    }
    ASSERT_GT(steps_a.size(), 300u);  // cycles enough to judge (executed cycles, not a rate)
    std::sort(steps_a.begin(), steps_a.end());
    const double step_a = steps_a.back(), step_a99 = steps_a[steps_a.size() * 99 / 100];
    // Where the robot went: B's end, not A's, at rest; on B once joined (from 2 s after it).
    const std::size_t last = tm.rows.size() - 1;
    const double end_b = std::hypot(tm.at(last, "x_true") - b.back().x, tm.at(last, "y_true") - b.back().y);
    const double end_a = std::hypot(tm.at(last, "x_true") - a.back().x, tm.at(last, "y_true") - a.back().y);
    double sum2 = 0.0, dmax = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        if (tm.at(i, "t") < t_b) continue;
        const double d = dist_to_polyline(b, tm.at(i, "x_true"), tm.at(i, "y_true"));
        dmax = std::max(dmax, d);
        if (std::fabs(tm.at(i, "v_true")) < 0.01) continue;
        sum2 += d * d;
        ++n;
    }
    const double rms_b = std::sqrt(sum2 / static_cast<double>(std::max<std::size_t>(n, 1)));
    double v_end = 0.0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i)
        if (tm.at(i, "t") >= tm.at(last, "t") - 0.5) v_end = std::max(v_end, std::fabs(tm.at(i, "v_true")));
    // The live reference's v (v_traj) from B's arrival through the join, 3 s (B's end is later):
    // never backwards, no chase beyond the paths' own speeds (~0.45 m/s).
    double v_b = -1.0, v_min_b = 1e9, v_max_b = 0.0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        if (tm.at(i, "t") < t_b || tm.at(i, "t") > t_b + 3.0) continue;
        if (v_b < 0.0) v_b = tm.at(i, "v_true");
        v_min_b = std::min(v_min_b, tm.at(i, "v_traj"));
        v_max_b = std::max(v_max_b, tm.at(i, "v_traj"));
    }
    std::printf(
        "[ figures  ] true v when B was sent %.3f m/s; the reference's v from there for 3 s in [%.4f, %.4f] m/s\n", v_b,
        v_min_b, v_max_b);
    EXPECT_GT(v_b, 0.35) << "B was meant to join at speed";
    EXPECT_GE(v_min_b, -1e-6) << "the reference reversed at the join";
    EXPECT_LT(v_max_b, 0.6) << "the reference chased B";
    std::printf(
        "[ figures  ] A at t %.3f s, B at %.3f s (odom pose %.3f, %.3f, %.3f rad); largest torque step per cycle: "
        "following A p99 %.4f Nm, max %.4f Nm; join cycle (t %.3f s) -2..+20 cycles %.4f Nm (at %.3f s); on B from its "
        "arrival RMS %.3f mm, max %.3f "
        "mm; end %.2f mm from B's end (%.0f mm from A's), last 0.5 s |v| <= %.2g m/s\n",
        t_a, t_b, x, y, yaw, step_a99, step_a, t_join, step_join, t_step_join, rms_b * 1e3, dmax * 1e3, end_b * 1e3,
        end_a * 1e3, v_end);
    EXPECT_GT(step_a, 0.0);
    EXPECT_LT(step_join, kJoinStepNm) << "a torque step at the join";
    EXPECT_GE(t_join, t_b) << "the join's cycle from the live log";
    EXPECT_GT(n, 2000u);
    EXPECT_LT(rms_b, kRmsJoinM);
    EXPECT_LT(dmax, kMaxJoinM);
    EXPECT_LT(end_b, kEndJoinM);
    EXPECT_GT(end_a, 0.5);
    EXPECT_LT(v_end, 0.005);
}
