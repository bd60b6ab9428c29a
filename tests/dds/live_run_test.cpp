// `ddmr run` with dds.enabled end to end, in-process (host/dds_producer.hpp, docs/ros2.md "On
// the firmware side"): the simulated robot in real time, its DDS producer, and a Cyclone DDS
// peer in the same process on loopback (a domain of each test's own) that arms the robot, sends
// TwistStamped on rt/cmd_vel and reads rt/odom, as a ROS 2 node would. Checked against the
// telemetry's true state (x_true ... omega_true): the commanded motion, odom against the truth,
// the stop after the commands cease, an e-stop's zero torque from its cycle on, and no heap
// allocation on the cycle's thread while commands arrive.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "ddmr/firmware/live.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/dds_producer.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "dds_test_util.hpp"
#include "telemetry_csv.hpp"

using namespace ddmr;
using dds::Entity;
using dds::Profile;

namespace {

using test::load_telemetry;
using test::Telemetry;

// The ROS 2 node on the other side: cmd_vel and command out, odom in.
struct Peer {
    Entity pp, cmd_topic, cmd_writer, op_topic, op_writer, odom_topic, odom_reader;
    explicit Peer(const dds::Settings& s) {
        pp = dds::create_participant(s);
        cmd_topic = dds::create_topic(pp.get(), &geometry_msgs_msg_dds__TwistStamped__desc, s, "cmd_vel");
        cmd_writer = dds::create_writer(pp.get(), cmd_topic.get(), Profile::default_10);
        op_topic = dds::create_topic(pp.get(), &std_msgs_msg_dds__String__desc, s, "command");
        op_writer = dds::create_writer(pp.get(), op_topic.get(), Profile::default_10);
        odom_topic = dds::create_topic(pp.get(), &nav_msgs_msg_dds__Odometry__desc, s, "odom");
        odom_reader = dds::create_reader(pp.get(), odom_topic.get(), Profile::default_10);
    }
    bool matched(double timeout_s) {
        return dds::wait_matched(cmd_writer.get(), true, 1, timeout_s) >= 1 &&
               dds::wait_matched(op_writer.get(), true, 1, timeout_s) >= 1 &&
               dds::wait_matched(odom_reader.get(), false, 1, timeout_s) >= 1;
    }
    void command(const char* word) {
        std_msgs_msg_dds__String_ m{};
        m.data = dds::c_str(word);
        ASSERT_EQ(dds_write(op_writer.get(), &m), DDS_RETCODE_OK);
    }
    void twist(double v, double w) {
        geometry_msgs_msg_dds__TwistStamped_ m{};
        m.header.stamp = dds::to_time(dds::ros_now_ns());
        m.header.frame_id = dds::c_str("base_link");
        m.twist.linear.x = v;
        m.twist.angular.z = w;
        ASSERT_EQ(dds_write(cmd_writer.get(), &m), DDS_RETCODE_OK);
    }
    struct Odom {
        std::int64_t stamp_ns;
        double x, y, yaw, v, w, cov_x, cov_yaw;
    };
    std::vector<Odom> odom;
    void take_odom() {
        for (;;) {
            void* buf[1] = {nullptr};
            dds_sample_info_t info[1];
            const int n = dds_take(odom_reader.get(), buf, info, 1, 1);
            if (n <= 0) return;
            if (info[0].valid_data) {
                const auto& o = *static_cast<const nav_msgs_msg_dds__Odometry_*>(buf[0]);
                odom.push_back({dds::from_time(o.header.stamp), o.pose.pose.position.x, o.pose.pose.position.y,
                                dds::yaw_of(o.pose.pose.orientation), o.twist.twist.linear.x, o.twist.twist.angular.z,
                                o.pose.covariance[0], o.pose.covariance[35]});
            }
            dds_return_loan(odom_reader.get(), buf, n);
        }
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
// When telemetry row i's cycle had done its work, on the same clock as cycle_time_s: its slot,
// the wake-up's lateness, the I/O and the compute (a command read in it arrived before this).
double cycle_end_s(const Telemetry& tm, std::size_t i) {
    return tm.at(i, "t") + tm.at(i, "lateness") + tm.at(i, "io_time") + tm.at(i, "compute_time");
}

}  // namespace

TEST(DdsLiveRun, CmdVelDrivesTheRobotOdomAgreesWithTheTruthAndItStopsAfterTheTimeout) {
    const std::string out = fresh_dir("ddmr_dds_live_drive");
    const host::AppConfig cfg = config(190, 6.0, out);
    std::unique_ptr<host::LiveProducer> producer = host::make_dds_producer(cfg);
    host::RunHooks hooks;
    hooks.live_producer = producer.get();
    host::RunResult res;
    std::string error;
    std::thread runner([&] {
        try {
            res = host::run(cfg, hooks);
        } catch (const std::exception& e) {
            error = e.what();
        }
    });
    Peer peer(cfg.dds);
    ASSERT_TRUE(peer.matched(10.0));
    peer.command("arm");
    // 0.3 m/s, 0.2 rad/s for 3 s at 20 Hz, then nothing.
    const std::int64_t first_ns = dds::mono_now_ns();
    std::int64_t last_ns = first_ns;
    while (dds::mono_now_ns() - first_ns < 3'000'000'000LL) {
        peer.twist(0.3, 0.2);
        last_ns = dds::mono_now_ns();
        peer.take_odom();
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    // Reading odom on until the run ends, with the offset of ROS time to CLOCK_MONOTONIC.
    const std::int64_t ros_minus_mono = dds::ros_now_ns() - dds::mono_now_ns();
    while (dds::mono_now_ns() - first_ns < 7'500'000'000LL && peer.odom.size() < 1000) {
        peer.take_odom();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    runner.join();
    ASSERT_EQ(error, "");
    ASSERT_TRUE(res.live_armed);
    EXPECT_EQ(res.state, fw::SupervisorState::safe);  // ran its duration out: the decelerating stop, at rest
    const Telemetry tm = load_telemetry(out + "/telemetry.csv");
    ASSERT_GT(tm.rows.size(), 5000u);
    const double dt = cfg.dt_s();

    // The commanded motion: from 1.5 s after the first command (the shaper's ramp: 0.3 m/s at
    // 0.5 m/s² and 1 m/s³ takes 1.1 s) to the last command, the true v and ω within 0.01.
    const double t_first = cycle_time_s(first_ns, res), t_last = cycle_time_s(last_ns, res);
    std::size_t steady = 0;
    double max_ev = 0.0, max_ew = 0.0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        const double t = tm.at(i, "t");
        if (t < t_first + 1.5 || t > t_last) continue;
        ++steady;
        max_ev = std::max(max_ev, std::fabs(tm.at(i, "v_true") - 0.3));
        max_ew = std::max(max_ew, std::fabs(tm.at(i, "omega_true") - 0.2));
    }
    // Command to motion: the first cmd_vel written -> the first cycle whose reference moves.
    double t_moves = -1.0, t_moves_end = -1.0;
    for (std::size_t i = 0; i < tm.rows.size() && t_moves < 0.0; ++i)
        if (tm.at(i, "v_traj") > 0.0) {
            t_moves = tm.at(i, "t");
            t_moves_end = cycle_end_s(tm, i);
        }
    ASSERT_GE(t_moves, 0.0) << "the reference never moved";
    // Causal, and a hang guard: the latency is a benchmark's (`ddmr bench jitter --dds-traffic`);
    // 1 s = the figure (~1-10 ms) + a guest slowed 3x for a second (docs/hil.md "Wall-clock bounds").
    // Causal against the end of that cycle's work: t is its slot, and a late cycle's slot lies
    // before a command it read after waking.
    EXPECT_GT(t_moves_end, t_first) << "the reference moved in a cycle that ended before the first command";
    EXPECT_LT(t_moves - t_first, 1.0) << "first command to the first cycle that takes it";
    std::printf("[ figures  ] first cmd_vel written -> first cycle whose reference moves: %.2f ms\n",
                (t_moves - t_first) * 1e3);
    EXPECT_GT(steady, 300u);  // cycles enough to judge (1.5 s of slots; executed cycles, not a rate)
    EXPECT_LT(max_ev, 0.01) << "true v against the commanded 0.3 m/s";
    EXPECT_LT(max_ew, 0.01) << "true omega against the commanded 0.2 rad/s";

    // At rest within timeout + stopping time (+ 0.3 s for the tracking loop) after the last command.
    const fw::LiveLimits lim = host::make_live_config(cfg).limits;
    const double stop_s = std::max(fw::JerkShaper::stop_time(0.3, lim.accel_m_s2, lim.jerk_m_s3),
                                   fw::JerkShaper::stop_time(0.2, lim.alpha_rad_s2, lim.angular_jerk_rad_s3));
    const double t_rest = t_last + cfg.live.command_timeout_s + stop_s + 0.3;
    ASSERT_LT(t_rest + 0.2, tm.at(tm.rows.size() - 1, "t"));
    std::size_t at_rest = 0;
    double max_v_rest = 0.0, max_w_rest = 0.0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        if (tm.at(i, "t") < t_rest) continue;
        ++at_rest;
        max_v_rest = std::max(max_v_rest, std::fabs(tm.at(i, "v_true")));
        max_w_rest = std::max(max_w_rest, std::fabs(tm.at(i, "omega_true")));
    }
    EXPECT_LT(max_v_rest, 0.005) << "true |v| after the stop";
    EXPECT_LT(max_w_rest, 0.01) << "true |omega| after the stop";
    EXPECT_GT(at_rest, 100u);
    std::printf(
        "[ figures  ] first command at t %.3f s, last %.3f s, stop %.3f s: at rest by %.3f s (|v| %.2g m/s, |w| %.2g "
        "rad/s from then); max |v - 0.3| %.4f m/s, max |w - 0.2| %.4f rad/s\n",
        t_first, t_last, stop_s, t_rest, max_v_rest, max_w_rest, max_ev, max_ew);

    // odom: at the odom rate (50 Hz, 20 % slack), each message the record of its stamp (mapped to
    // the cycle's time), against the truth of that cycle within 1 cm, 0.01 rad, 0.02 m/s.
    ASSERT_GT(peer.odom.size(), static_cast<std::size_t>(0.8 * 50 * 5.0));
    double max_dp = 0.0, max_dth = 0.0, max_dv = 0.0, max_dt = 0.0;
    for (const Peer::Odom& o : peer.odom) {
        const double t = static_cast<double>(o.stamp_ns - ros_minus_mono - res.t0_clock_ns) * 1e-9;
        // The row of that cycle (in real time a late cycle may skip slots: by time, not by index).
        std::size_t lo = 0, hi = tm.rows.size();
        while (lo < hi) {
            const std::size_t mid = (lo + hi) / 2;
            if (tm.at(mid, "t") < t - 0.5 * dt) lo = mid + 1;
            else hi = mid;
        }
        const std::size_t i = lo;
        if (i >= tm.rows.size()) continue;
        max_dt = std::max(max_dt, std::fabs(tm.at(i, "t") - t));
        max_dp = std::max(max_dp, std::hypot(o.x - tm.at(i, "x_true"), o.y - tm.at(i, "y_true")));
        max_dth = std::max(max_dth, std::fabs(fw::wrap_angle(o.yaw - tm.at(i, "theta_true"))));
        max_dv = std::max(max_dv, std::fabs(o.v - tm.at(i, "v_true")));
        EXPECT_DOUBLE_EQ(o.cov_x, host::kOdomPoseCovarianceDiagonal[0]);
        EXPECT_DOUBLE_EQ(o.cov_yaw, host::kOdomPoseCovarianceDiagonal[5]);
    }
    EXPECT_LT(max_dt, 0.005) << "odom stamp mapped to the cycle's time (clock offset measured once)";
    EXPECT_LT(max_dp, 0.01);
    EXPECT_LT(max_dth, 0.01);
    EXPECT_LT(max_dv, 0.02);
    // And the robot moved: the last odom is on the arc (0.3 m/s for ~3 s + ramps).
    EXPECT_GT(std::hypot(peer.odom.back().x, peer.odom.back().y), 0.8);
    std::printf("[ figures  ] %zu odom messages; vs truth: position max %.4f m, heading max %.4f rad, v max %.4f m/s\n",
                peer.odom.size(), max_dp, max_dth, max_dv);
}

TEST(DdsLiveRun, AnEstopMidRunGivesZeroTorqueFromItsCycleAndTheCycleAllocatesNothing) {
    ASSERT_TRUE(test::alloc_counter_active());
    const std::string out = fresh_dir("ddmr_dds_live_estop");
    const host::AppConfig cfg = config(191, 4.0, out);
    std::unique_ptr<host::LiveProducer> producer = host::make_dds_producer(cfg);
    host::RunHooks hooks;
    hooks.live_producer = producer.get();
    hooks.allocations_this_thread = &test::allocations_this_thread;
    host::RunResult res;
    std::string error;
    std::thread runner([&] {
        try {
            res = host::run(cfg, hooks);
        } catch (const std::exception& e) {
            error = e.what();
        }
    });
    Peer peer(cfg.dds);
    ASSERT_TRUE(peer.matched(10.0));
    peer.command("arm");
    const std::int64_t first_ns = dds::mono_now_ns();
    bool sent = false;
    std::int64_t estop_ns = 0;
    while (dds::mono_now_ns() - first_ns < 5'000'000'000LL && !(sent && dds::mono_now_ns() - estop_ns > 500'000'000)) {
        peer.twist(0.3, 0.2);  // the commands go on arriving: the e-stop is latched
        if (!sent && dds::mono_now_ns() - first_ns > 2'000'000'000LL) {
            peer.command("estop");
            estop_ns = dds::mono_now_ns();
            sent = true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    runner.join();
    ASSERT_EQ(error, "");
    ASSERT_TRUE(sent);
    EXPECT_EQ(res.state, fw::SupervisorState::estop);
    EXPECT_TRUE(res.allocations_counted);
    EXPECT_EQ(res.cycle_allocations, 0u) << "heap allocations on the cycle's thread with DDS commands arriving";
    const Telemetry tm = load_telemetry(out + "/telemetry.csv");
    std::size_t k = tm.rows.size();
    for (std::size_t i = 0; i < tm.rows.size(); ++i)
        if (static_cast<fw::SupervisorState>(tm.at(i, "state")) == fw::SupervisorState::estop) {
            k = i;
            break;
        }
    ASSERT_LT(k, tm.rows.size()) << "no e-stop in the telemetry";
    ASSERT_GT(k, 0u);
    // Driving before it (a torque), zero torque on both wheels from the e-stop's cycle to the end.
    EXPECT_GT(std::fabs(tm.at(k - 1, "tau_r")) + std::fabs(tm.at(k - 1, "tau_l")), 0.0);
    EXPECT_GT(tm.at(k - 1, "v_true"), 0.2);
    for (std::size_t i = k; i < tm.rows.size(); ++i) {
        ASSERT_EQ(tm.at(i, "tau_r"), 0.0) << "t " << tm.at(i, "t");
        ASSERT_EQ(tm.at(i, "tau_l"), 0.0) << "t " << tm.at(i, "t");
    }
    const double latency_ms = (tm.at(k, "t") - cycle_time_s(estop_ns, res)) * 1e3;
    // causal, and a hang guard (the latency is a benchmark's; docs/hil.md "Wall-clock bounds"): the
    // e-stop's own guarantee, zero torque from its cycle on, is checked per cycle above
    EXPECT_GE(cycle_end_s(tm, k), cycle_time_s(estop_ns, res))
        << "the e-stop taken in a cycle that ended before it was written";
    EXPECT_LT(latency_ms, 500.0);
    std::printf(
        "[ figures  ] estop written at t %.3f s, taken in the cycle at %.3f s: %.2f ms; cycle allocations %llu\n",
        cycle_time_s(estop_ns, res), tm.at(k, "t"), latency_ms, static_cast<unsigned long long>(res.cycle_allocations));
}

TEST(DdsLiveRun, DdsNeedsLiveInputsAndRealTime) {
    const std::string dir = fresh_dir("ddmr_dds_live_config");
    std::ofstream(dir + "/no-live.yaml") << "base: " << DDMR_SOURCE_DIR << "/config/paper.yaml\ndds: {enabled: true}\n";
    try {
        (void)host::load_app_config(dir + "/no-live.yaml");
        FAIL() << "dds.enabled without live.enabled was accepted";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("dds.enabled = true needs live.enabled: true"), std::string::npos)
            << e.what();
    }
    host::AppConfig cfg = config(192, 1.0, dir);
    cfg.realtime = false;
    try {
        (void)host::run(cfg, {});
        FAIL() << "dds.enabled on the lock-step clock was accepted";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("dds.enabled needs loop.realtime: true"), std::string::npos) << e.what();
    }
}
