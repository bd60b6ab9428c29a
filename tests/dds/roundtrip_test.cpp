// Cyclone DDS round trip of every type the node reads or publishes (ddmr/dds/node.hpp): a second
// participant in the same process writes what the node reads and reads what it writes, with the
// node's ROS 2 topic names and QoS; field values checked. Loopback only (dds_test_util.hpp).
#include <cmath>
#include <string>

#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <filesystem>

#include <gtest/gtest.h>

#include "ddmr/dds/audit.hpp"
#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "dds_test_util.hpp"

using namespace ddmr;
using dds::Entity;
using dds::Profile;

namespace {

// A reader on the node's topic; take() waits for one sample.
template <class T>
struct Reader {
    Entity topic, reader;
    Reader(const Entity& pp, const dds_topic_descriptor_t* desc, const dds::Settings& s, const std::string& name,
           Profile p) {
        topic = dds::create_topic(pp.get(), desc, s, name);
        reader = dds::create_reader(pp.get(), topic.get(), p);
    }
    // Copies nothing: the callback sees the loaned sample.
    template <class F>
    bool take(F&& f, double timeout_s = 5.0) {
        const auto end = dds::mono_now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
        while (dds::mono_now_ns() < end) {
            void* buf[1] = {nullptr};
            dds_sample_info_t info[1];
            const int n = dds_take(reader.get(), buf, info, 1, 1);
            if (n > 0) {
                const bool valid = info[0].valid_data;
                if (valid) f(*static_cast<const T*>(buf[0]));
                dds_return_loan(reader.get(), buf, n);
                if (valid) return true;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        return false;
    }
};

struct Writer {
    Entity topic, writer;
    Writer(const Entity& pp, const dds_topic_descriptor_t* desc, const dds::Settings& s, const std::string& name) {
        topic = dds::create_topic(pp.get(), desc, s, name);
        writer = dds::create_writer(pp.get(), topic.get(), Profile::default_10);
    }
    bool matched() { return dds::wait_matched(writer.get(), true, 1, 5.0) >= 1; }
    void write(const void* sample) { ASSERT_EQ(dds_write(writer.get(), sample), DDS_RETCODE_OK); }
};

dds::RobotState some_state() {
    dds::RobotState st;
    st.stamp_ns = 1700000000123456789LL;
    st.x_m = 1.25;
    st.y_m = -2.5;
    st.yaw_rad = 0.75;
    st.v_m_s = 0.4;
    st.omega_rad_s = -0.3;
    for (int k = 0; k < 36; ++k) {
        st.pose_covariance[k] = 0.001 * k;
        st.twist_covariance[k] = 0.002 * k;
    }
    st.wheel_angle_rad = {10.5, -3.25};
    st.wheel_velocity_rad_s = {1.5, 2.5};
    st.wheel_torque_nm = {0.125, -0.5};
    st.supervisor_state = "fault";
    st.last_fault = "feedback_stale";
    st.last_fault_wheel = 1;
    st.bus_counters = {{"tx_frames", 1234}, {"rx_frames", 5678}};
    st.cycle_p50_us = 12.5;
    st.cycle_p99_us = 48.25;
    st.cycle_max_us = 90.0;
    st.overruns = 2;
    st.allocations = 0;
    return st;
}

TEST(DdsRoundTrip, OdomTfJointStates) {
    const dds::Settings s = test::loopback(101);
    dds::Node node(s, nullptr);
    const Entity pp = dds::create_participant(s);
    Reader<nav_msgs_msg_dds__Odometry_> odom(pp, &nav_msgs_msg_dds__Odometry__desc, s, "odom", Profile::default_10);
    Reader<tf2_msgs_msg_dds__TFMessage_> tf(pp, &tf2_msgs_msg_dds__TFMessage__desc, s, "tf", Profile::tf);
    Reader<sensor_msgs_msg_dds__JointState_> js(pp, &sensor_msgs_msg_dds__JointState__desc, s, "joint_states",
                                                Profile::default_10);
    ASSERT_EQ(dds::wait_matched(odom.reader.get(), false, 1, 5.0), 1);
    ASSERT_EQ(dds::wait_matched(tf.reader.get(), false, 1, 5.0), 1);
    ASSERT_EQ(dds::wait_matched(js.reader.get(), false, 1, 5.0), 1);
    EXPECT_EQ(node.matched_odom_readers(), 1);
    const dds::RobotState st = some_state();
    node.publish_state(st);
    ASSERT_TRUE(odom.take([&](const nav_msgs_msg_dds__Odometry_& o) {
        EXPECT_EQ(o.header.stamp.sec, 1700000000);
        EXPECT_EQ(o.header.stamp.nanosec, 123456789u);
        EXPECT_STREQ(o.header.frame_id, "odom");
        EXPECT_STREQ(o.child_frame_id, "base_link");
        EXPECT_DOUBLE_EQ(o.pose.pose.position.x, 1.25);
        EXPECT_DOUBLE_EQ(o.pose.pose.position.y, -2.5);
        EXPECT_DOUBLE_EQ(o.pose.pose.position.z, 0.0);
        EXPECT_NEAR(dds::yaw_of(o.pose.pose.orientation), 0.75, 1e-12);
        EXPECT_NEAR(o.pose.pose.orientation.z, std::sin(0.375), 1e-15);
        EXPECT_NEAR(o.pose.pose.orientation.w, std::cos(0.375), 1e-15);
        EXPECT_DOUBLE_EQ(o.pose.covariance[35], 0.035);
        EXPECT_DOUBLE_EQ(o.twist.covariance[7], 0.014);
        EXPECT_DOUBLE_EQ(o.twist.twist.linear.x, 0.4);
        EXPECT_DOUBLE_EQ(o.twist.twist.angular.z, -0.3);
        EXPECT_DOUBLE_EQ(o.twist.twist.linear.y, 0.0);
    }));
    ASSERT_TRUE(tf.take([&](const tf2_msgs_msg_dds__TFMessage_& t) {
        ASSERT_EQ(t.transforms._length, 1u);
        const auto& x = t.transforms._buffer[0];
        EXPECT_STREQ(x.header.frame_id, "odom");
        EXPECT_STREQ(x.child_frame_id, "base_link");
        EXPECT_EQ(x.header.stamp.sec, 1700000000);
        EXPECT_DOUBLE_EQ(x.transform.translation.x, 1.25);
        EXPECT_DOUBLE_EQ(x.transform.translation.y, -2.5);
        EXPECT_NEAR(dds::yaw_of(x.transform.rotation), 0.75, 1e-12);
    }));
    ASSERT_TRUE(js.take([&](const sensor_msgs_msg_dds__JointState_& j) {
        ASSERT_EQ(j.name._length, 2u);
        EXPECT_STREQ(j.name._buffer[0], "right_wheel_joint");
        EXPECT_STREQ(j.name._buffer[1], "left_wheel_joint");
        ASSERT_EQ(j.position._length, 2u);
        ASSERT_EQ(j.velocity._length, 2u);
        ASSERT_EQ(j.effort._length, 2u);
        EXPECT_DOUBLE_EQ(j.position._buffer[0], 10.5);
        EXPECT_DOUBLE_EQ(j.position._buffer[1], -3.25);
        EXPECT_DOUBLE_EQ(j.velocity._buffer[1], 2.5);
        EXPECT_DOUBLE_EQ(j.effort._buffer[0], 0.125);
        EXPECT_DOUBLE_EQ(j.effort._buffer[1], -0.5);
    }));
}

TEST(DdsRoundTrip, NamespaceFramesAndNoTf) {
    dds::Settings s = test::loopback(102);
    s.ns = "robot1";
    s.odom_frame = "robot1/odom";
    s.base_frame = "robot1/base_footprint";
    s.publish_tf = false;
    dds::Node node(s, nullptr);
    const Entity pp = dds::create_participant(s);
    // rt/robot1/odom: the reader's topic name is built the same way; check the string itself.
    EXPECT_EQ(dds::dds_topic_name(s.ns, "odom"), "rt/robot1/odom");
    EXPECT_EQ(dds::dds_topic_name("", "cmd_vel"), "rt/cmd_vel");
    Reader<nav_msgs_msg_dds__Odometry_> odom(pp, &nav_msgs_msg_dds__Odometry__desc, s, "odom", Profile::default_10);
    Reader<tf2_msgs_msg_dds__TFMessage_> tf(pp, &tf2_msgs_msg_dds__TFMessage__desc, s, "tf", Profile::tf);
    char name[256];
    ASSERT_GT(dds_get_name(odom.topic.get(), name, sizeof name), 0);
    EXPECT_STREQ(name, "rt/robot1/odom");
    ASSERT_EQ(dds::wait_matched(odom.reader.get(), false, 1, 5.0), 1);
    node.publish_state(some_state());
    ASSERT_TRUE(odom.take([&](const nav_msgs_msg_dds__Odometry_& o) {
        EXPECT_STREQ(o.header.frame_id, "robot1/odom");
        EXPECT_STREQ(o.child_frame_id, "robot1/base_footprint");
    }));
    EXPECT_EQ(dds::wait_matched(tf.reader.get(), false, 1, 0.3), 0);  // no tf writer
}

TEST(DdsRoundTrip, Diagnostics) {
    const dds::Settings s = test::loopback(103);
    dds::Node node(s, nullptr);
    const Entity pp = dds::create_participant(s);
    Reader<diagnostic_msgs_msg_dds__DiagnosticArray_> diag(pp, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, s,
                                                           "diagnostics", Profile::diagnostics);
    ASSERT_EQ(dds::wait_matched(diag.reader.get(), false, 1, 5.0), 1);
    dds::DiagnosticsReport extra;
    extra.status.push_back({dds::DiagnosticsReport::Level::warn,
                            "ddmr: live commands",
                            "arm refused: not in safe",
                            {{"refused_arm", "1"}}});
    node.publish_diagnostics(some_state(), extra);
    ASSERT_TRUE(diag.take([&](const diagnostic_msgs_msg_dds__DiagnosticArray_& a) {
        EXPECT_EQ(a.header.stamp.sec, 1700000000);
        ASSERT_EQ(a.status._length, 6u);  // supervisor, cycle, bus, dds inputs, dds security, the extra one
        const auto& sup = a.status._buffer[0];
        EXPECT_STREQ(sup.name, "ddmr: supervisor");
        EXPECT_EQ(sup.level, 2);  // ERROR: faulted
        EXPECT_STREQ(sup.message, "state fault, last fault feedback_stale (left wheel)");
        EXPECT_STREQ(sup.hardware_id, "ddmr");
        ASSERT_EQ(sup.values._length, 3u);
        EXPECT_STREQ(sup.values._buffer[2].key, "last_fault_wheel");
        EXPECT_STREQ(sup.values._buffer[2].value, "left");
        const auto& cyc = a.status._buffer[1];
        EXPECT_STREQ(cyc.name, "ddmr: cycle");
        EXPECT_EQ(cyc.level, 1);  // WARN: overruns
        EXPECT_STREQ(cyc.values._buffer[1].value, "48.250");
        const auto& bus = a.status._buffer[2];
        EXPECT_STREQ(bus.values._buffer[1].key, "rx_frames");
        EXPECT_STREQ(bus.values._buffer[1].value, "5678");
        EXPECT_STREQ(a.status._buffer[3].name, "ddmr: dds inputs");
        EXPECT_STREQ(a.status._buffer[3].message, "nothing refused");
        EXPECT_STREQ(a.status._buffer[4].name, "ddmr: dds security");
        EXPECT_STREQ(a.status._buffer[4].message, "nothing refused");
        EXPECT_EQ(a.status._buffer[4].level, 0);
        const auto& x = a.status._buffer[5];
        EXPECT_EQ(x.level, 1);
        EXPECT_STREQ(x.message, "arm refused: not in safe");
        EXPECT_STREQ(x.values._buffer[0].value, "1");
    }));
}

TEST(DdsRoundTrip, RecordAndLatchedColumns) {
    const dds::Settings s = test::loopback(104);
    dds::Node node(s, nullptr, {"t", "x", "y"});
    const Entity pp = dds::create_participant(s);
    // Created after the node wrote the columns: transient local delivers them late.
    Reader<std_msgs_msg_dds__String_> cols(pp, &std_msgs_msg_dds__String__desc, s, "ddmr/record/columns",
                                           Profile::latched);
    ASSERT_TRUE(cols.take([&](const std_msgs_msg_dds__String_& c) { EXPECT_STREQ(c.data, "t,x,y"); }));
    Reader<std_msgs_msg_dds__Float64MultiArray_> rec(pp, &std_msgs_msg_dds__Float64MultiArray__desc, s, "ddmr/record",
                                                     Profile::sensor_data);
    ASSERT_EQ(dds::wait_matched(rec.reader.get(), false, 1, 5.0), 1);
    const double v[3] = {0.001, 4.5, -1e-9};
    node.publish_record(v, 3);
    ASSERT_TRUE(rec.take([&](const std_msgs_msg_dds__Float64MultiArray_& a) {
        ASSERT_EQ(a.data._length, 3u);
        EXPECT_DOUBLE_EQ(a.data._buffer[0], 0.001);
        EXPECT_DOUBLE_EQ(a.data._buffer[1], 4.5);
        EXPECT_DOUBLE_EQ(a.data._buffer[2], -1e-9);
        ASSERT_EQ(a.layout.dim._length, 1u);
        EXPECT_EQ(a.layout.dim._buffer[0].size, 3u);
        EXPECT_STREQ(a.layout.dim._buffer[0].label, "columns");
    }));
    EXPECT_THROW(node.publish_record(v, 2), dds::DdsError);
}

TEST(DdsRoundTrip, CmdVelStamped) {
    const dds::Settings s = test::loopback(105);
    test::RecordingSink sink;
    dds::Node node(s, &sink);
    const Entity pp = dds::create_participant(s);
    Writer w(pp, &geometry_msgs_msg_dds__TwistStamped__desc, s, "cmd_vel");
    ASSERT_TRUE(w.matched());
    EXPECT_TRUE(test::wait_for([&] { return node.matched_cmd_vel_writers() == 1; }));
    geometry_msgs_msg_dds__TwistStamped_ m{};
    const std::int64_t stamp = dds::ros_now_ns();
    m.header.stamp = dds::to_time(stamp);
    m.header.frame_id = dds::c_str("base_link");
    m.twist.linear.x = 0.35;
    m.twist.angular.z = -0.7;
    const std::int64_t before = dds::mono_now_ns();
    w.write(&m);
    m.header.stamp = {};  // zero stamp = none (diff_drive_controller: the time of arrival)
    m.header.frame_id = dds::c_str("");
    m.twist.linear.x = -0.1;
    w.write(&m);
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 2; }));
    sink.locked([&] {
        const dds::VelocityCommand& a = sink.velocities[0];
        EXPECT_DOUBLE_EQ(a.v_m_s, 0.35);
        EXPECT_DOUBLE_EQ(a.omega_rad_s, -0.7);
        ASSERT_TRUE(a.stamp_ns.has_value());
        EXPECT_EQ(*a.stamp_ns, stamp);
        EXPECT_GE(a.receive_mono_ns, before);
        EXPECT_LE(a.receive_mono_ns, dds::mono_now_ns());
        EXPECT_NEAR(static_cast<double>(a.receive_ros_ns - stamp) * 1e-9, 0.0, 0.5);
        EXPECT_FALSE(sink.velocities[1].stamp_ns.has_value());
        EXPECT_DOUBLE_EQ(sink.velocities[1].v_m_s, -0.1);
    });
    const dds::InputCounters c = node.counters();
    EXPECT_EQ(c.accepted[0], 2u);
    EXPECT_EQ(c.refused[0], 0u);
    EXPECT_EQ(c.last_refusal, "");
}

TEST(DdsRoundTrip, CmdVelUnstamped) {
    dds::Settings s = test::loopback(106);
    s.cmd_vel_stamped = false;
    test::RecordingSink sink;
    dds::Node node(s, &sink);
    const Entity pp = dds::create_participant(s);
    Writer w(pp, &geometry_msgs_msg_dds__Twist__desc, s, "cmd_vel");
    ASSERT_TRUE(w.matched());
    geometry_msgs_msg_dds__Twist_ m{};
    m.linear.x = 1.5;
    m.angular.z = 0.25;
    w.write(&m);
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 1; }));
    sink.locked([&] {
        EXPECT_DOUBLE_EQ(sink.velocities[0].v_m_s, 1.5);
        EXPECT_DOUBLE_EQ(sink.velocities[0].omega_rad_s, 0.25);
        EXPECT_FALSE(sink.velocities[0].stamp_ns.has_value());
    });
}

// A path of `n` poses along x, heading `yaw`, stamps from `stamp(k)` (0 = none).
struct PathMsg {
    std::vector<geometry_msgs_msg_dds__PoseStamped_> poses;
    nav_msgs_msg_dds__Path_ msg{};
    PathMsg(std::size_t n, double yaw, const std::function<std::int64_t(std::size_t)>& stamp,
            const char* frame = "odom") {
        poses.resize(n);
        for (std::size_t k = 0; k < n; ++k) {
            poses[k].header.stamp = dds::to_time(stamp(k));
            poses[k].header.frame_id = dds::c_str(frame);
            poses[k].pose.position.x = 0.5 * static_cast<double>(k);
            poses[k].pose.position.y = -0.25 * static_cast<double>(k);
            poses[k].pose.orientation = dds::quaternion_of(yaw);
        }
        msg.header.frame_id = dds::c_str(frame);
        msg.header.stamp = dds::to_time(dds::ros_now_ns());
        msg.poses = dds::seq_over<dds_sequence_geometry_msgs_msg_dds__PoseStamped_>(poses.data(),
                                                                                    static_cast<std::uint32_t>(n));
    }
};

TEST(DdsRoundTrip, PathTimedUntimedAndNav2Style) {
    const dds::Settings s = test::loopback(107);
    test::RecordingSink sink;
    dds::Node node(s, &sink);
    const Entity pp = dds::create_participant(s);
    Writer w(pp, &nav_msgs_msg_dds__Path__desc, s, "path");
    ASSERT_TRUE(w.matched());
    const std::int64_t t0 = dds::ros_now_ns() + 1000000000;
    PathMsg timed(3, -2.0, [&](std::size_t k) { return t0 + static_cast<std::int64_t>(k) * 500000000; });
    w.write(&timed.msg);
    PathMsg untimed(
        4, 1.0, [](std::size_t) { return 0; }, "");
    w.write(&untimed.msg);
    // Nav2's planners stamp every pose with the path's stamp: untimed too.
    PathMsg nav2(2, 0.5, [](std::size_t) { return 0; });
    for (auto& p : nav2.poses) p.header.stamp = nav2.msg.header.stamp;
    w.write(&nav2.msg);
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 3; }));
    sink.locked([&] {
        const dds::PathInput& a = sink.paths[0];
        EXPECT_TRUE(a.timed);
        ASSERT_EQ(a.poses.size(), 3u);
        EXPECT_EQ(*a.poses[0].stamp_ns, t0);
        EXPECT_EQ(*a.poses[2].stamp_ns, t0 + 1000000000);
        EXPECT_DOUBLE_EQ(a.poses[2].x_m, 1.0);
        EXPECT_DOUBLE_EQ(a.poses[2].y_m, -0.5);
        EXPECT_NEAR(a.poses[1].yaw_rad, -2.0, 1e-12);
        const dds::PathInput& b = sink.paths[1];
        EXPECT_FALSE(b.timed);
        ASSERT_EQ(b.poses.size(), 4u);
        EXPECT_FALSE(b.poses[3].stamp_ns.has_value());
        EXPECT_NEAR(b.poses[3].yaw_rad, 1.0, 1e-12);
        EXPECT_DOUBLE_EQ(b.poses[3].x_m, 1.5);
        EXPECT_FALSE(sink.paths[2].timed);
    });
    EXPECT_EQ(node.counters().accepted[1], 3u);
}

TEST(DdsRoundTrip, OperatorCommands) {
    const dds::Settings s = test::loopback(108);
    test::RecordingSink sink;
    dds::Node node(s, &sink);
    const Entity pp = dds::create_participant(s);
    Writer w(pp, &std_msgs_msg_dds__String__desc, s, "command");
    ASSERT_TRUE(w.matched());
    for (const char* word : {"arm", " stop\n", "estop", "reset"}) {
        std_msgs_msg_dds__String_ m{dds::c_str(word)};
        w.write(&m);
    }
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 4; }));
    sink.locked([&] {
        EXPECT_EQ(sink.commands[0].command, dds::OperatorCommand::arm);
        EXPECT_EQ(sink.commands[1].command, dds::OperatorCommand::stop);
        EXPECT_EQ(sink.commands[2].command, dds::OperatorCommand::estop);
        EXPECT_EQ(sink.commands[3].command, dds::OperatorCommand::reset);
    });
}

TEST(DdsRoundTrip, TypeNamesAreRos2s) {
    EXPECT_STREQ(geometry_msgs_msg_dds__TwistStamped__desc.m_typename, "geometry_msgs::msg::dds_::TwistStamped_");
    EXPECT_STREQ(geometry_msgs_msg_dds__Twist__desc.m_typename, "geometry_msgs::msg::dds_::Twist_");
    EXPECT_STREQ(nav_msgs_msg_dds__Odometry__desc.m_typename, "nav_msgs::msg::dds_::Odometry_");
    EXPECT_STREQ(nav_msgs_msg_dds__Path__desc.m_typename, "nav_msgs::msg::dds_::Path_");
    EXPECT_STREQ(tf2_msgs_msg_dds__TFMessage__desc.m_typename, "tf2_msgs::msg::dds_::TFMessage_");
    EXPECT_STREQ(sensor_msgs_msg_dds__JointState__desc.m_typename, "sensor_msgs::msg::dds_::JointState_");
    EXPECT_STREQ(diagnostic_msgs_msg_dds__DiagnosticArray__desc.m_typename,
                 "diagnostic_msgs::msg::dds_::DiagnosticArray_");
    EXPECT_STREQ(std_msgs_msg_dds__String__desc.m_typename, "std_msgs::msg::dds_::String_");
    EXPECT_STREQ(std_msgs_msg_dds__Float64MultiArray__desc.m_typename, "std_msgs::msg::dds_::Float64MultiArray_");
    // Final types, no key: plain CDR (XCDR1), as ROS 2 writes.
    EXPECT_EQ(nav_msgs_msg_dds__Odometry__desc.m_nkeys, 0u);
}

TEST(DdsRoundTrip, LoopbackConfigAndNetworkChecks) {
    dds::Settings s = test::loopback(109);
    const std::string x = dds::cyclone_config_xml(s);
    EXPECT_NE(x.find("<Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"), std::string::npos) << x;
    EXPECT_NE(x.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
    EXPECT_NE(x.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
    EXPECT_NE(x.find("<MaxSampleSize>" + std::to_string(dds::max_sample_bytes(s)) + "B</MaxSampleSize>"),
              std::string::npos);
    EXPECT_EQ(dds::max_sample_bytes(s), 65536u + 256u * (96u + 256u) + 1024u);
    EXPECT_EQ(dds::check_network_settings(s), "");
    s.peers = "192.0.2.7";  // not loopback while the interface is lo: refused before anything is sent
    EXPECT_NE(dds::check_network_settings(s).find("dds.peers: '192.0.2.7' is not a loopback address"),
              std::string::npos);
    EXPECT_THROW(dds::create_participant(s), dds::DdsError);
    s.peers = "127.0.0.1";
    s.interface = "nosuchif0";
    EXPECT_NE(dds::check_network_settings(s).find("dds.interface = 'nosuchif0': no such network interface"),
              std::string::npos);
    s.interface = "lo";
    s.peers = "not an address";
    EXPECT_NE(dds::check_network_settings(s).find("is not an IPv4 or IPv6 address"), std::string::npos);
}

// Loopback means loopback on the receiving side too (docs/safety.md "The network"): Cyclone binds
// its receiving sockets to any address; create_participant restricts them to lo. Read back here
// from the sockets themselves (/proc/self/fd): every UDP socket on the domain's ports is bound to
// the device lo or to a 127/8 address, and there are some (discovery and data, unicast).
TEST(DdsNetwork, ReceivingSocketsBoundToLoopback) {
    const std::uint32_t domain = 191;
    const dds::Entity pp = dds::create_participant(test::loopback(domain));
    const unsigned first = 7400 + 250 * domain, last = first + 249;
    int found = 0;
    for (const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) {
        const int fd = std::atoi(e.path().filename().c_str());
        int type = 0;
        socklen_t len = sizeof type;
        if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0 || type != SOCK_DGRAM) continue;
        sockaddr_in a{};
        socklen_t alen = sizeof a;
        if (getsockname(fd, reinterpret_cast<sockaddr*>(&a), &alen) != 0 || a.sin_family != AF_INET) continue;
        const unsigned port = ntohs(a.sin_port);
        if (port < first || port > last) continue;
        ++found;
        char dev[IFNAMSIZ] = {};
        socklen_t dlen = sizeof dev;
        ASSERT_EQ(getsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, dev, &dlen), 0);
        const bool on_lo = dlen > 0 && std::string(dev) == "lo";
        const bool to_127 = (ntohl(a.sin_addr.s_addr) >> 24) == 127;
        EXPECT_TRUE(on_lo || to_127) << "UDP port " << port << " bound to any address on device '" << dev << "'";
    }
    EXPECT_GE(found, 2) << "no receiving socket of domain " << domain << " found (ports " << first << ".." << last
                        << ")";
    EXPECT_GE(dds::pin_domain_sockets_to_loopback(domain), 2);  // idempotent: already on lo
}

// The DDS Security audit (dds/audit.hpp): Cyclone 0.10.2's warnings, as its format strings make
// them (PGUIDFMT "%x:%x:%x:%x"; the sink's message carries a header before), classified.
TEST(DdsAudit, ClassifiesCycloneSecurityWarnings) {
    using K = dds::SecurityRefusalKind;
    const std::string hdr = "1702847000.123456 [191]    dq.builtin: ";
    struct Case {
        std::string line;
        K kind;
        std::string who, topic;
    };
    const Case cases[] = {
        {hdr + "Access control does not allow remote writer 1a2b3c4d:5e6f7081:92a3b4c5:103\n", K::writer,
         "1a2b3c4d:5e6f7081:92a3b4c5", ""},
        {hdr + "Access control does not allow remote reader 10f:2:3:4 on rt/cmd_vel\n", K::reader, "10f:2:3",
         "rt/cmd_vel"},
        {hdr + "Access control does not allow remote topic rt/command\n", K::topic, "", "rt/command"},
        {hdr + "Non secure remote writer 1:2:3:c03 is not allowed.", K::writer, "1:2:3", ""},
        {hdr + "Non secure remote reader ab:cd:ef:4 is not allowed.", K::reader, "ab:cd:ef", ""},
        {hdr + "FSM: handshake failed (lguid=1:2:3:1c1 rguid=aa:bb:cc:1c1)\n", K::participant, "aa:bb:cc", ""},
        {hdr + "Begin handshake reply failed\n", K::participant, "", ""},
        {hdr + "Begin handshake reply failed: Certificate not valid: error: unable to get local issuer certificate; "
               "subject: "
               "/CN=\\/ddmr\\/planner(code: 200)",
         K::participant, "/CN=/ddmr/planner", ""},
        {hdr + "validate_remote_identity: Certificate verification failed (code 134)\n", K::participant, "", ""},
    };
    for (const Case& c : cases) {
        const auto r = dds::classify_security_log(c.line);
        ASSERT_TRUE(r.has_value()) << c.line;
        EXPECT_EQ(r->kind, c.kind) << c.line;
        EXPECT_EQ(r->who, c.who) << c.line;
        EXPECT_EQ(r->topic, c.topic) << c.line;
    }
    for (const char* other : {"FSM: handshake succeeded (lguid=1:2:3:1c1 rguid=aa:bb:cc:1c1)\n",
                              "ddsi_udp_create_conn: failed to bind to ANY:7410: address in use\n",
                              "Access control does allow remote writer 1:2:3:4\n", ""})
        EXPECT_FALSE(dds::classify_security_log(other).has_value()) << other;
}

// Counted, in bounded storage, and on diagnostics (status "ddmr: dds security").
TEST(DdsAudit, CountsInBoundedStorageAndOnDiagnostics) {
    dds::SecurityAudit& audit = dds::SecurityAudit::instance();
    const dds::AuditSnapshot before = audit.snapshot();
    const std::size_t room = dds::SecurityAudit::kEntries - before.entries.size();
    for (std::size_t k = 0; k < room + 4; ++k)
        audit.record({dds::SecurityRefusalKind::writer, "ab:cd:" + std::to_string(k), "rt/cmd_vel"});
    audit.record({dds::SecurityRefusalKind::writer, "ab:cd:0", "rt/cmd_vel"});  // the same again: one entry, count 2
    audit.record({dds::SecurityRefusalKind::participant, std::string(500, 'f'), ""});
    const dds::AuditSnapshot a = audit.snapshot();
    EXPECT_EQ(a.endpoints - before.endpoints, room + 5);
    EXPECT_EQ(a.participants - before.participants, 1u);
    EXPECT_EQ(a.entries.size(), dds::SecurityAudit::kEntries);
    EXPECT_EQ(a.dropped_entries - before.dropped_entries, room > 0 ? 5u : room + 5);  // 4 new ones + the participant
    for (const dds::AuditEntry& e : a.entries) EXPECT_LE(e.refusal.who.size(), dds::SecurityAudit::kFieldChars);

    const dds::Settings s = test::loopback(196);
    dds::Node node(s, nullptr);
    const Entity pp = dds::create_participant(s);
    Reader<diagnostic_msgs_msg_dds__DiagnosticArray_> diag(pp, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, s,
                                                           "diagnostics", Profile::diagnostics);
    ASSERT_EQ(dds::wait_matched(diag.reader.get(), false, 1, 5.0), 1);
    node.publish_diagnostics(some_state(), {});
    ASSERT_TRUE(diag.take([&](const diagnostic_msgs_msg_dds__DiagnosticArray_& m) {
        const diagnostic_msgs_msg_dds__DiagnosticStatus_* sec = nullptr;
        for (std::uint32_t k = 0; k < m.status._length; ++k)
            if (std::string(m.status._buffer[k].name) == "ddmr: dds security") sec = &m.status._buffer[k];
        ASSERT_NE(sec, nullptr);
        EXPECT_EQ(sec->level, 1);  // WARN: refusals
        EXPECT_STREQ(sec->values._buffer[0].key, "refused_participants");
        EXPECT_EQ(std::string(sec->values._buffer[0].value), std::to_string(a.participants));
        EXPECT_EQ(std::string(sec->values._buffer[1].value), std::to_string(a.endpoints));
        bool seen = false;
        for (std::uint32_t k = 3; k < sec->values._length; ++k)
            seen = seen || std::string(sec->values._buffer[k].value) == "ab:cd:0 rt/cmd_vel x2";
        EXPECT_TRUE(seen) << "the entry ab:cd:0 on rt/cmd_vel, twice";
    }));
}

}  // namespace
