// `ddmr bench dds-peer` (ddmr/bench/bench.hpp): the DDS peer process of `ddmr bench jitter
// --dds-traffic` (docs/benchmarks.md, "Jitter with DDS traffic"). A process of its own, as a ROS 2
// node on the same machine is: its samples go through Cyclone's UDP loopback path to the node's
// receive thread, not through the in-process delivery two participants of one process share.
// SCHED_OTHER (as it was started). Loopback only (dds::Settings' defaults: interface lo, peer
// 127.0.0.1, no multicast).
#include <signal.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ddmr/bench/bench.hpp"
#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"

namespace ddmr::bench {

namespace {

std::atomic<bool> g_peer_stop{false};
extern "C" void on_peer_signal(int) { g_peer_stop.store(true); }

// Takes every sample a reader has; returns how many were valid.
std::uint64_t drain(dds_entity_t reader) {
    std::uint64_t n_valid = 0;
    for (;;) {
        void* buf[16] = {nullptr};
        dds_sample_info_t info[16];
        const dds_return_t n = dds_take(reader, buf, info, 16, 16);
        if (n <= 0) return n_valid;
        for (dds_return_t i = 0; i < n; ++i) n_valid += info[i].valid_data ? 1 : 0;
        dds_return_loan(reader, buf, n);
    }
}

void sleep_until_ns(std::int64_t t) {
    timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0 && !g_peer_stop.load()) {}
}

}  // namespace

int run_dds_bench_peer(const BenchDdsPeerOptions& o) {
    std::signal(SIGTERM, on_peer_signal);
    std::signal(SIGINT, on_peer_signal);
    try {
        dds::Settings s;
        s.enabled = true;
        s.domain_id = static_cast<std::uint32_t>(o.domain);
        using dds::Entity;
        using dds::Profile;
        Entity pp = dds::create_participant(s);
        const dds_entity_t p = pp.get();
        Entity t_cmd = dds::create_topic(p, &geometry_msgs_msg_dds__TwistStamped__desc, s, s.cmd_vel_topic);
        Entity t_path = dds::create_topic(p, &nav_msgs_msg_dds__Path__desc, s, s.path_topic);
        Entity t_op = dds::create_topic(p, &std_msgs_msg_dds__String__desc, s, s.command_topic);
        Entity t_odom = dds::create_topic(p, &nav_msgs_msg_dds__Odometry__desc, s, s.odom_topic);
        Entity t_tf = dds::create_topic(p, &tf2_msgs_msg_dds__TFMessage__desc, s, s.tf_topic);
        Entity t_js = dds::create_topic(p, &sensor_msgs_msg_dds__JointState__desc, s, s.joint_states_topic);
        Entity t_diag = dds::create_topic(p, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, s, s.diagnostics_topic);
        Entity t_rec = dds::create_topic(p, &std_msgs_msg_dds__Float64MultiArray__desc, s, s.record_topic);
        Entity w_cmd = dds::create_writer(p, t_cmd.get(), Profile::default_10);
        Entity w_path = dds::create_writer(p, t_path.get(), Profile::default_10);
        Entity w_op = dds::create_writer(p, t_op.get(), Profile::default_10);
        Entity r_odom = dds::create_reader(p, t_odom.get(), Profile::default_10);
        Entity r_tf = dds::create_reader(p, t_tf.get(), Profile::tf);
        Entity r_js = dds::create_reader(p, t_js.get(), Profile::default_10);
        Entity r_diag = dds::create_reader(p, t_diag.get(), Profile::diagnostics);
        Entity r_rec = dds::create_reader(p, t_rec.get(), Profile::sensor_data);
        std::printf("ready\n");
        std::fflush(stdout);

        // The node: its cmd_vel, path and command readers, its odom writer.
        if (dds::wait_matched(w_cmd.get(), true, 1, 30.0) < 1 || dds::wait_matched(w_path.get(), true, 1, 10.0) < 1 ||
            dds::wait_matched(w_op.get(), true, 1, 10.0) < 1 || dds::wait_matched(r_odom.get(), false, 1, 10.0) < 1) {
            std::printf("error: the node was not discovered within 30 s on domain %d\n", o.domain);
            return 1;
        }
        {
            std_msgs_msg_dds__String_ m{};
            m.data = dds::c_str("arm");
            dds::check(dds_write(w_op.get(), &m), "DDS write command");
        }
        std::printf("armed\n");
        std::fflush(stdout);

        // A path of 256 poses 100 m away, untimed: built and checked by the node, prepared by the
        // producer (the spline), taken by the cycle and refused there (start_too_far): the whole
        // path pipeline's work, while the reference stays the velocity commands'.
        std::vector<geometry_msgs_msg_dds__PoseStamped_> poses(256);
        for (std::size_t k = 0; k < poses.size(); ++k) {
            geometry_msgs_msg_dds__PoseStamped_& ps = poses[k];
            ps = {};
            ps.header.frame_id = dds::c_str("");
            ps.pose.position.x = 100.0 + 0.1 * static_cast<double>(k);
            ps.pose.position.y = 100.0;
            ps.pose.orientation.w = 1.0;
        }
        nav_msgs_msg_dds__Path_ path{};
        path.header.frame_id = dds::c_str("odom");
        path.poses = dds::seq_over<dds_sequence_geometry_msgs_msg_dds__PoseStamped_>(
            poses.data(), static_cast<std::uint32_t>(poses.size()));

        struct Step {
            std::int64_t mono_ns;
            double v;
        };
        std::vector<Step> steps;
        steps.reserve(static_cast<std::size_t>(o.seconds / o.hold_s) + 16);
        std::mt19937_64 rng(12345);
        std::uniform_real_distribution<double> jitter(0.0, o.hold_jitter_s);
        const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / o.cmd_hz));
        const auto path_period_ns = o.path_hz > 0.0 ? static_cast<std::int64_t>(std::llround(1e9 / o.path_hz)) : 0;
        const auto hold_ns = [&] { return static_cast<std::int64_t>(std::llround((o.hold_s + jitter(rng)) * 1e9)); };
        const std::int64_t t_start = dds::mono_now_ns(), t_end = t_start + static_cast<std::int64_t>(o.seconds * 1e9);
        std::int64_t next = t_start, next_toggle = t_start + hold_ns(), next_path = t_start + path_period_ns / 2;
        double v = 0.0;
        std::uint64_t n_cmd = 0, n_path = 0, n_odom = 0, n_tf = 0, n_js = 0, n_diag = 0, n_rec = 0, write_errors = 0;
        while (!g_peer_stop.load()) {
            sleep_until_ns(next);
            const std::int64_t now = dds::mono_now_ns();
            if (now > t_end) break;
            geometry_msgs_msg_dds__TwistStamped_ m{};
            m.header.frame_id = dds::c_str("base_link");
            if (now >= next_toggle) {
                v = v == 0.0 ? o.step_v_m_s : 0.0;
                next_toggle = now + hold_ns();
                m.twist.linear.x = v;
                m.header.stamp = dds::to_time(dds::ros_now_ns());
                const std::int64_t t_write = dds::mono_now_ns();  // the step is "written" here
                if (dds_write(w_cmd.get(), &m) == DDS_RETCODE_OK) steps.push_back({t_write, v});
                else ++write_errors;
            } else {
                m.twist.linear.x = v;
                m.header.stamp = dds::to_time(dds::ros_now_ns());
                if (dds_write(w_cmd.get(), &m) != DDS_RETCODE_OK) ++write_errors;
            }
            ++n_cmd;
            if (path_period_ns > 0 && now >= next_path) {
                path.header.stamp = dds::to_time(dds::ros_now_ns());
                if (dds_write(w_path.get(), &path) == DDS_RETCODE_OK) ++n_path;
                else ++write_errors;
                next_path += path_period_ns;
            }
            n_odom += drain(r_odom.get());
            n_tf += drain(r_tf.get());
            n_js += drain(r_js.get());
            n_diag += drain(r_diag.get());
            n_rec += drain(r_rec.get());
            next += period_ns;
            if (next < now) next = now + period_ns;  // late: no burst of catch-up writes
        }
        for (const Step& st : steps) std::printf("step %lld %.9g\n", static_cast<long long>(st.mono_ns), st.v);
        std::printf(
            "counts cmd_vel %llu path %llu odom %llu tf %llu joint_states %llu diagnostics %llu record %llu "
            "write_errors %llu\n",
            static_cast<unsigned long long>(n_cmd), static_cast<unsigned long long>(n_path),
            static_cast<unsigned long long>(n_odom), static_cast<unsigned long long>(n_tf),
            static_cast<unsigned long long>(n_js), static_cast<unsigned long long>(n_diag),
            static_cast<unsigned long long>(n_rec), static_cast<unsigned long long>(write_errors));
        std::fflush(stdout);
        return 0;
    } catch (const std::exception& e) {
        std::printf("error: %s\n", e.what());
        std::fflush(stdout);
        return 1;
    }
}

}  // namespace ddmr::bench
