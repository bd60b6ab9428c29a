// Interoperability with a second, independent DDS implementation: a peer on eProsima Fast DDS 2.9
// (rmw_fastrtps' middleware) whose types fastddsgen generated from the SAME IDL files
// (dds/idl) — Fast DDS's own CDR serializer (Fast CDR), not Cyclone's. Over UDP on
// loopback only: builtin transports off, one UDPv4 transport whitelisted to 127.0.0.1, unicast
// discovery with 127.0.0.1 as the initial peer (the ports of participant indices 0..9, where the
// Cyclone node's participant index lies), no multicast locator.
//   - the Fast DDS peer publishes geometry_msgs::msg::dds_::TwistStamped_ on rt/cmd_vel, as a ROS
//     2 node on rmw_fastrtps does; the Cyclone node's InputSink receives the values;
//   - the Cyclone node publishes nav_msgs::msg::dds_::Odometry_ on rt/odom; the Fast DDS peer
//     receives it with the values;
//   - both sides' type names are ROS 2's, and each side's view of the other's endpoint says so.
// Encoding: Fast DDS 2.9 with Fast CDR 1 writes plain CDR (XCDR1, encapsulation CDR_LE), and both
// sides ask for XCDR1 in their data representation QoS; Cyclone 0.10 writes XCDR1 for final types.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "dds_test_util.hpp"
#include "fastdds/geometry_msgsPubSubTypes.h"
#include "fastdds/nav_msgsPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
namespace cdds = ddmr::dds;
namespace test = ddmr::test;

namespace {

constexpr std::uint32_t kDomain = 151;
constexpr std::uint32_t kFastParticipantId = 7;  // fixed, so that its ports are known

// The well-known RTPS ports (PB 7400, DG 250, PG 2, d1 10, d3 11).
std::uint32_t metatraffic_unicast_port(std::uint32_t domain, std::uint32_t pid) {
    return 7400 + 250 * domain + 10 + 2 * pid;
}
std::uint32_t user_unicast_port(std::uint32_t domain, std::uint32_t pid) { return 7400 + 250 * domain + 11 + 2 * pid; }

Locator_t loopback_locator(std::uint32_t port) {
    Locator_t l;
    l.kind = LOCATOR_KIND_UDPv4;
    IPLocator::setIPv4(l, 127, 0, 0, 1);
    l.port = port;
    return l;
}

struct FastPeer {
    std::uint32_t domain = kDomain;
    fdds::DomainParticipant* participant = nullptr;
    fdds::Publisher* publisher = nullptr;
    fdds::Subscriber* subscriber = nullptr;
    fdds::TypeSupport twist_type{new geometry_msgs::msg::dds_::TwistStamped_PubSubType()};
    fdds::TypeSupport odom_type{new nav_msgs::msg::dds_::Odometry_PubSubType()};
    fdds::Topic* cmd_topic = nullptr;
    fdds::Topic* odom_topic = nullptr;
    fdds::DataWriter* writer = nullptr;
    fdds::DataReader* reader = nullptr;

    explicit FastPeer(std::uint32_t d = kDomain) : domain(d) {
        fdds::DomainParticipantQos pq = fdds::PARTICIPANT_QOS_DEFAULT;
        pq.name("ddmr_fastdds_peer");
        pq.transport().use_builtin_transports = false;
        auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
        udp->interfaceWhiteList.emplace_back("127.0.0.1");
        pq.transport().user_transports.push_back(udp);
        auto& b = pq.wire_protocol().builtin;
        pq.wire_protocol().participant_id = static_cast<int32_t>(kFastParticipantId);
        b.metatrafficUnicastLocatorList.clear();
        b.metatrafficUnicastLocatorList.push_back(
            loopback_locator(metatraffic_unicast_port(domain, kFastParticipantId)));
        b.metatrafficMulticastLocatorList.clear();  // with a unicast list given: no multicast
        pq.wire_protocol().default_unicast_locator_list.clear();
        pq.wire_protocol().default_unicast_locator_list.push_back(
            loopback_locator(user_unicast_port(domain, kFastParticipantId)));
        pq.wire_protocol().default_multicast_locator_list.clear();
        for (std::uint32_t pid = 0; pid < 10; ++pid)
            if (pid != kFastParticipantId)
                b.initialPeersList.push_back(loopback_locator(metatraffic_unicast_port(domain, pid)));
        participant = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, pq);
        if (participant == nullptr) return;
        twist_type.register_type(participant);
        odom_type.register_type(participant);
        cmd_topic = participant->create_topic("rt/cmd_vel", twist_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
        odom_topic = participant->create_topic("rt/odom", odom_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
        publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
        subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
        // ROS 2's default QoS: reliable, keep last 10, volatile; plain CDR.
        fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
        wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
        wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
        wq.history().depth = 10;
        wq.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
        wq.representation().m_value = {fdds::XCDR_DATA_REPRESENTATION};
        writer = publisher->create_datawriter(cmd_topic, wq);
        fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
        rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
        rq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
        rq.history().depth = 10;
        rq.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
        rq.type_consistency().representation.m_value = {fdds::XCDR_DATA_REPRESENTATION};
        reader = subscriber->create_datareader(odom_topic, rq);
    }
    ~FastPeer() {
        if (participant == nullptr) return;
        participant->delete_contained_entities();
        fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
    int writer_matched() const {
        fdds::PublicationMatchedStatus st;
        writer->get_publication_matched_status(st);
        return st.current_count;
    }
    int reader_matched() const {
        fdds::SubscriptionMatchedStatus st;
        reader->get_subscription_matched_status(st);
        return st.current_count;
    }
};

TEST(FastDdsInterop, TypeNamesAreRos2s) {
    fdds::TypeSupport t(new geometry_msgs::msg::dds_::TwistStamped_PubSubType());
    fdds::TypeSupport o(new nav_msgs::msg::dds_::Odometry_PubSubType());
    EXPECT_EQ(t.get_type_name(), "geometry_msgs::msg::dds_::TwistStamped_");
    EXPECT_EQ(o.get_type_name(), "nav_msgs::msg::dds_::Odometry_");
}

TEST(FastDdsInterop, CmdVelInOdomOut) {
    const cdds::Settings s = test::loopback(kDomain);
    test::RecordingSink sink;
    const auto t0 = std::chrono::steady_clock::now();
    cdds::Node node(s, &sink);
    FastPeer peer;
    ASSERT_NE(peer.participant, nullptr);
    ASSERT_NE(peer.writer, nullptr);
    ASSERT_NE(peer.reader, nullptr);
    // Discovery both ways (Fast DDS matches only an equal type name: a match proves it).
    ASSERT_TRUE(test::wait_for([&] { return peer.writer_matched() == 1 && node.matched_cmd_vel_writers() == 1; }, 10.0))
        << "cmd_vel: fast writer matched " << peer.writer_matched() << ", cyclone reader "
        << node.matched_cmd_vel_writers();
    ASSERT_TRUE(test::wait_for([&] { return peer.reader_matched() == 1 && node.matched_odom_readers() == 1; }, 10.0))
        << "odom: fast reader matched " << peer.reader_matched() << ", cyclone writer " << node.matched_odom_readers();
    const double discovery_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("Fast DDS <-> Cyclone discovery on loopback: %.0f ms\n", discovery_ms);

    // Fast DDS -> Cyclone: TwistStamped on rt/cmd_vel.
    geometry_msgs::msg::dds_::TwistStamped_ m;
    const std::int64_t stamp = cdds::ros_now_ns();
    m.header().stamp().sec(static_cast<int32_t>(stamp / 1000000000));
    m.header().stamp().nanosec(static_cast<uint32_t>(stamp % 1000000000));
    m.header().frame_id("base_link");
    m.twist().linear().x(0.4375);
    m.twist().angular().z(-1.25);
    const auto w0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(peer.writer->write(&m));
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 1; }, 5.0)) << node.counters().last_refusal;
    const double one_way_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    sink.locked([&] {
        const cdds::VelocityCommand& v = sink.velocities.at(0);
        EXPECT_DOUBLE_EQ(v.v_m_s, 0.4375);
        EXPECT_DOUBLE_EQ(v.omega_rad_s, -1.25);
        ASSERT_TRUE(v.stamp_ns.has_value());
        EXPECT_EQ(*v.stamp_ns, stamp);
    });

    // Cyclone -> Fast DDS: Odometry on rt/odom.
    cdds::RobotState st;
    st.stamp_ns = stamp;
    st.x_m = 3.5;
    st.y_m = -1.75;
    st.yaw_rad = -2.5;
    st.v_m_s = 0.4375;
    st.omega_rad_s = -1.25;
    st.pose_covariance[0] = 1e-4;
    st.pose_covariance[35] = 4e-4;
    st.twist_covariance[7] = 2e-3;
    const auto p0 = std::chrono::steady_clock::now();
    node.publish_state(st);
    ASSERT_TRUE(peer.reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(5, 0)));
    nav_msgs::msg::dds_::Odometry_ o;
    fdds::SampleInfo info;
    ASSERT_EQ(peer.reader->take_next_sample(&o, &info), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    const double odom_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - p0).count();
    ASSERT_TRUE(info.valid_data);
    EXPECT_EQ(o.header().frame_id(), "odom");
    EXPECT_EQ(o.child_frame_id(), "base_link");
    EXPECT_EQ(o.header().stamp().sec(), static_cast<int32_t>(stamp / 1000000000));
    EXPECT_EQ(o.header().stamp().nanosec(), static_cast<uint32_t>(stamp % 1000000000));
    EXPECT_DOUBLE_EQ(o.pose().pose().position().x(), 3.5);
    EXPECT_DOUBLE_EQ(o.pose().pose().position().y(), -1.75);
    EXPECT_NEAR(o.pose().pose().orientation().z(), std::sin(-1.25), 1e-15);
    EXPECT_NEAR(o.pose().pose().orientation().w(), std::cos(-1.25), 1e-15);
    EXPECT_DOUBLE_EQ(o.pose().covariance()[0], 1e-4);
    EXPECT_DOUBLE_EQ(o.pose().covariance()[35], 4e-4);
    EXPECT_DOUBLE_EQ(o.twist().covariance()[7], 2e-3);
    EXPECT_DOUBLE_EQ(o.twist().twist().linear().x(), 0.4375);
    EXPECT_DOUBLE_EQ(o.twist().twist().angular().z(), -1.25);
    std::printf("Fast DDS -> Cyclone cmd_vel delivery %.2f ms, Cyclone -> Fast DDS odom %.2f ms\n", one_way_ms,
                odom_ms);

    // The Cyclone side's view of the Fast DDS writer: its type name as sent in discovery.
    // (The node's reader is not exposed; a second Cyclone reader on rt/cmd_vel sees the same writer.)
    cdds::Entity pp = cdds::create_participant(s);
    cdds::Entity t = cdds::create_topic(pp.get(), &geometry_msgs_msg_dds__TwistStamped__desc, s, "cmd_vel");
    cdds::Entity r = cdds::create_reader(pp.get(), t.get(), cdds::Profile::default_10);
    ASSERT_EQ(cdds::wait_matched(r.get(), false, 1, 5.0), 1);
    dds_instance_handle_t h[4];
    const dds_return_t n = dds_get_matched_publications(r.get(), h, 4);
    ASSERT_GE(n, 1);
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(r.get(), h[0]);
    ASSERT_NE(ep, nullptr);
    EXPECT_STREQ(ep->topic_name, "rt/cmd_vel");
    EXPECT_STREQ(ep->type_name, "geometry_msgs::msg::dds_::TwistStamped_");
    dds_builtintopic_free_endpoint(ep);
}

// Round trip through both implementations over UDP on loopback: the Fast DDS peer writes
// cmd_vel, the node's sink answers from the communication thread with odom carrying the command's
// v, the peer takes it. 200 round trips, p50 / p99 printed (docs/ros2.md "Figures"); the bound
// (p99 below 50 ms) only catches a broken path (a lost sample waiting for a retransmission).
struct EchoSink : test::RecordingSink {
    cdds::Node* node = nullptr;
    void on_velocity(const cdds::VelocityCommand& c) override {
        cdds::RobotState st;
        st.v_m_s = c.v_m_s;
        node->publish_state(st);
    }
};

TEST(FastDdsInterop, RoundTripLatency) {
    const cdds::Settings s = test::loopback(kDomain + 1);
    // The Fast DDS peer's ports follow its domain: a peer of its own on kDomain + 1.
    EchoSink sink;
    cdds::Node node(s, &sink);
    sink.node = &node;
    FastPeer peer(kDomain + 1);
    ASSERT_NE(peer.reader, nullptr);
    ASSERT_TRUE(test::wait_for(
        [&] {
            return peer.writer_matched() == 1 && peer.reader_matched() == 1 && node.matched_cmd_vel_writers() == 1 &&
                   node.matched_odom_readers() == 1;
        },
        10.0));
    std::vector<double> us;
    for (int k = 0; k < 200; ++k) {
        geometry_msgs::msg::dds_::TwistStamped_ m;
        m.header().frame_id("base_link");
        m.twist().linear().x(0.001 * (k + 1));
        const auto t0 = std::chrono::steady_clock::now();
        ASSERT_TRUE(peer.writer->write(&m));
        nav_msgs::msg::dds_::Odometry_ o;
        fdds::SampleInfo info;
        bool got = false;
        while (!got && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2)) {
            if (!peer.reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100000000))) continue;
            got = peer.reader->take_next_sample(&o, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
                  info.valid_data;
        }
        ASSERT_TRUE(got) << "round trip " << k;
        EXPECT_DOUBLE_EQ(o.twist().twist().linear().x(), 0.001 * (k + 1));
        us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(us.begin(), us.end());
    const double p50 = us[us.size() / 2], p99 = us[us.size() * 99 / 100], mx = us.back();
    std::printf(
        "Fast DDS -> Cyclone node -> Fast DDS round trip (cmd_vel in, odom out), 200 runs: p50 %.0f us, p99 %.0f us, "
        "max %.0f us\n",
        p50, p99, mx);
    EXPECT_LT(p99, 50000.0);
}

}  // namespace

// The Fast DDS peer drives the simulated robot through `ddmr run` (another process, its
// config/live-dds.yaml, started armed here: the peer has no command topic) and reads its
// odometry: while it publishes 0.3 m/s, 0.2 rad/s, the odom it reads, once the ramp is done
// (1.5 s after the first command), says so within 0.01, and the robot has moved.
TEST(FastDdsInterop, DrivesTheSimulatedRobotThroughDdmrRunAndReadsItsOdometry) {
    constexpr std::uint32_t kRunDomain = 193;
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ddmr_fastdds_run";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "c.yaml") << "base: " << DDMR_SOURCE_DIR << "/config/live-dds.yaml\nloop: {duration_s: 8}\n"
                                  << "live: {start_disarmed: false}\ndds: {domain_id: " << kRunDomain << "}\n";
    int rc = -1;
    std::thread run([&] {
        const std::string cmd = std::string(DDMR_EXE) + " run --config " + (dir / "c.yaml").string() + " --out " +
                                (dir / "out").string() + " > " + (dir / "run.log").string() + " 2>&1";
        rc = std::system(cmd.c_str());
    });
    FastPeer peer(kRunDomain);
    ASSERT_NE(peer.participant, nullptr);
    const bool matched = test::wait_for([&] { return peer.writer_matched() == 1 && peer.reader_matched() == 1; }, 10.0);
    if (!matched) {
        run.join();
        FAIL() << "ddmr run's node not matched (writer " << peer.writer_matched() << ", reader "
               << peer.reader_matched() << ")";
    }
    const auto t0 = std::chrono::steady_clock::now();
    // The odometry's twist from 1.3 s after the robot began to move (the ramp to 0.3 m/s takes
    // 1.1 s; when the first commands arrive depends on discovery finishing on the node's side)
    // to the end of the commands.
    std::vector<double> v, w;
    double x_last = 0.0, y_last = 0.0;
    std::optional<std::chrono::steady_clock::time_point> moving;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(4500)) {
        geometry_msgs::msg::dds_::TwistStamped_ m;
        const std::int64_t stamp = cdds::ros_now_ns();
        m.header().stamp().sec(static_cast<int32_t>(stamp / 1000000000));
        m.header().stamp().nanosec(static_cast<uint32_t>(stamp % 1000000000));
        m.header().frame_id("base_link");
        m.twist().linear().x(0.3);
        m.twist().angular().z(0.2);
        ASSERT_TRUE(peer.writer->write(&m));
        nav_msgs::msg::dds_::Odometry_ o;
        fdds::SampleInfo info;
        const auto now = std::chrono::steady_clock::now();
        const bool steady = moving && now - *moving > std::chrono::milliseconds(1300);
        while (peer.reader->take_next_sample(&o, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
            if (info.valid_data) {
                if (!moving && o.twist().twist().linear().x() > 0.01) moving = now;
                if (steady) {
                    v.push_back(o.twist().twist().linear().x());
                    w.push_back(o.twist().twist().angular().z());
                }
                x_last = o.pose().pose().position().x();
                y_last = o.pose().pose().position().y();
            }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    run.join();
    std::ifstream log(dir / "run.log");
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    ASSERT_EQ(rc, 0) << text;
    ASSERT_TRUE(moving) << "the robot never moved";
    ASSERT_GT(v.size(), 40u) << "odom messages read at steady speed (50 Hz)";
    for (std::size_t i = 0; i < v.size(); ++i) {
        EXPECT_NEAR(v[i], 0.3, 0.01);
        EXPECT_NEAR(w[i], 0.2, 0.01);
    }
    EXPECT_GT(std::hypot(x_last, y_last), 0.3);
    EXPECT_NE(text.find("velocity commands "), std::string::npos) << text;
    std::printf(
        "Fast DDS peer drove ddmr run: moving %.0f ms after the match, %zu odom messages read at steady speed, at "
        "(%.3f m, %.3f m)\n",
        std::chrono::duration<double, std::milli>(*moving - t0).count(), v.size(), x_last, y_last);
}
