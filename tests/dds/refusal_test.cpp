// Bad input from the network, through the real DDS path: each kind of refusal (seam.hpp,
// Refusal) published by a second participant, seen refused and counted with its reason, the
// sink's input calls never made. After each, a good message still passes (the reader lives on).
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "dds_test_util.hpp"

using namespace ddmr;
using dds::Entity;
using dds::InputKind;
using dds::Refusal;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Fixture {
    dds::Settings s;
    test::RecordingSink sink;
    std::unique_ptr<dds::Node> node;
    Entity pp, t_cmd, w_cmd, t_path, w_path, t_command, w_command;
    explicit Fixture(std::uint32_t domain, const std::function<void(dds::Settings&)>& tweak = {})
        : s(test::loopback(domain)) {
        if (tweak) tweak(s);
        node = std::make_unique<dds::Node>(s, &sink);
        pp = dds::create_participant(s);
        t_cmd = dds::create_topic(pp.get(), &geometry_msgs_msg_dds__TwistStamped__desc, s, "cmd_vel");
        w_cmd = dds::create_writer(pp.get(), t_cmd.get(), dds::Profile::default_10);
        t_path = dds::create_topic(pp.get(), &nav_msgs_msg_dds__Path__desc, s, "path");
        w_path = dds::create_writer(pp.get(), t_path.get(), dds::Profile::default_10);
        t_command = dds::create_topic(pp.get(), &std_msgs_msg_dds__String__desc, s, "command");
        w_command = dds::create_writer(pp.get(), t_command.get(), dds::Profile::default_10);
        EXPECT_EQ(dds::wait_matched(w_cmd.get(), true, 1, 5.0), 1);
        EXPECT_EQ(dds::wait_matched(w_path.get(), true, 1, 5.0), 1);
        EXPECT_EQ(dds::wait_matched(w_command.get(), true, 1, 5.0), 1);
    }
    // Writes `sample` on `w`, waits until the node refused one more input, and checks it was
    // `why` about `kind`, the sink's input calls unchanged; returns the refusal's text.
    std::string expect_refused(dds_entity_t w, const void* sample, InputKind kind, Refusal why) {
        const dds::InputCounters before = node->counters();
        const std::size_t accepted = sink.accepted();
        const std::size_t refused = sink.n_refused();
        EXPECT_EQ(dds_write(w, sample), DDS_RETCODE_OK);
        const auto k = static_cast<std::size_t>(kind);
        EXPECT_TRUE(test::wait_for([&] { return node->counters().refused[k] == before.refused[k] + 1; }))
            << "not refused: " << dds::to_string(why);
        const dds::InputCounters after = node->counters();
        EXPECT_EQ(after.by_reason[static_cast<std::size_t>(why)], before.by_reason[static_cast<std::size_t>(why)] + 1)
            << "last: " << after.last_refusal;
        EXPECT_EQ(after.accepted[k], before.accepted[k]);
        EXPECT_EQ(sink.accepted(), accepted);  // the sink never saw it
        EXPECT_TRUE(test::wait_for([&] { return sink.n_refused() == refused + 1; }));
        return sink.locked([&] {
            if (sink.refused.empty()) return std::string();
            EXPECT_EQ(sink.refused.back().kind, kind);
            EXPECT_EQ(sink.refused.back().why, why);
            EXPECT_EQ(after.last_refusal,
                      std::string(dds::to_string(kind)) + ": " + dds::to_string(why) + ": " + sink.refused.back().text);
            return sink.refused.back().text;
        });
    }
    void expect_accepted(dds_entity_t w, const void* sample) {
        const std::size_t n = sink.accepted();
        EXPECT_EQ(dds_write(w, sample), DDS_RETCODE_OK);
        EXPECT_TRUE(test::wait_for([&] { return sink.accepted() == n + 1; }));
    }
};

geometry_msgs_msg_dds__TwistStamped_ twist(double v, double w, std::int64_t stamp, const char* frame = "base_link") {
    geometry_msgs_msg_dds__TwistStamped_ m{};
    m.header.stamp = dds::to_time(stamp);
    m.header.frame_id = dds::c_str(frame);
    m.twist.linear.x = v;
    m.twist.angular.z = w;
    return m;
}

struct PathMsg {
    std::vector<geometry_msgs_msg_dds__PoseStamped_> poses;
    nav_msgs_msg_dds__Path_ msg{};
    PathMsg(std::size_t n, std::int64_t t0, std::int64_t dt, const char* frame = "odom") {
        poses.resize(n);
        for (std::size_t k = 0; k < n; ++k) {
            poses[k].header.stamp = dds::to_time(t0 == 0 ? 0 : t0 + static_cast<std::int64_t>(k) * dt);
            poses[k].header.frame_id = dds::c_str(frame);
            poses[k].pose.position.x = static_cast<double>(k);
            poses[k].pose.orientation = dds::quaternion_of(0.0);
        }
        msg.header.frame_id = dds::c_str(frame);
        msg.header.stamp = dds::to_time(dds::ros_now_ns());
        sync();
    }
    void sync() {
        msg.poses = dds::seq_over<dds_sequence_geometry_msgs_msg_dds__PoseStamped_>(
            poses.data(), static_cast<std::uint32_t>(poses.size()));
    }
};

TEST(DdsRefusal, CmdVel) {
    Fixture f(121);
    const dds_entity_t w = f.w_cmd.get();
    const std::int64_t now = dds::ros_now_ns();
    auto m = twist(kNaN, 0.1, now);
    EXPECT_NE(f.expect_refused(w, &m, InputKind::cmd_vel, Refusal::non_finite).find("NaN or Inf"), std::string::npos);
    m = twist(0.1, 0.0, now);
    m.twist.angular.x = kInf;  // an unused component too: a NaN anywhere is garbage
    f.expect_refused(w, &m, InputKind::cmd_vel, Refusal::non_finite);
    m = twist(0.1, 0.2, dds::ros_now_ns() - 2000000000);  // 2 s old (dds.stamp_past_s 0.5)
    EXPECT_NE(f.expect_refused(w, &m, InputKind::cmd_vel, Refusal::stamp_past).find("in the past"), std::string::npos);
    m = twist(0.1, 0.2, dds::ros_now_ns() + 1000000000);  // 1 s ahead (dds.stamp_future_s 0.25)
    f.expect_refused(w, &m, InputKind::cmd_vel, Refusal::stamp_future);
    m = twist(0.1, 0.2, dds::ros_now_ns(), "map");
    EXPECT_NE(f.expect_refused(w, &m, InputKind::cmd_vel, Refusal::frame_id)
                  .find("'map' is not '' or dds.base_frame 'base_link'"),
              std::string::npos);
    const std::string long_frame(300, 'f');  // dds.max_string_bytes 256
    m = twist(0.1, 0.2, dds::ros_now_ns(), long_frame.c_str());
    f.expect_refused(w, &m, InputKind::cmd_vel, Refusal::oversize);
    m = twist(0.1, 0.2, dds::ros_now_ns());
    f.expect_accepted(w, &m);
    const dds::InputCounters c = f.node->counters();
    EXPECT_EQ(c.refused[0], 6u);
    EXPECT_EQ(c.accepted[0], 1u);
}

TEST(DdsRefusal, CmdVelFrameCheckOff) {
    Fixture f(122, [](dds::Settings& s) { s.check_frames = false; });
    auto m = twist(0.1, 0.2, dds::ros_now_ns(), "map");
    f.expect_accepted(f.w_cmd.get(), &m);
}

TEST(DdsRefusal, Path) {
    Fixture f(123, [](dds::Settings& s) { s.path_max_poses = 8; });
    const dds_entity_t w = f.w_path.get();
    const std::int64_t soon = dds::ros_now_ns() + 500000000, dt = 200000000;
    PathMsg empty(0, soon, dt);
    f.expect_refused(w, &empty.msg, InputKind::path, Refusal::empty_path);
    PathMsg big(9, soon, dt);  // one more than dds.path_max_poses
    EXPECT_NE(f.expect_refused(w, &big.msg, InputKind::path, Refusal::oversize).find("9 poses (dds.path_max_poses 8)"),
              std::string::npos);
    PathMsg nan(3, soon, dt);
    nan.poses[1].pose.position.y = kNaN;
    EXPECT_NE(f.expect_refused(w, &nan.msg, InputKind::path, Refusal::non_finite).find("poses[1]"), std::string::npos);
    PathMsg back(3, soon, dt);
    back.poses[2].header.stamp = back.poses[0].header.stamp;  // not after poses[1]
    EXPECT_NE(f.expect_refused(w, &back.msg, InputKind::path, Refusal::unordered_stamps)
                  .find("poses[2].header.stamp is not after"),
              std::string::npos);
    PathMsg mixed(3, soon, dt);
    mixed.poses[1].header.stamp = {};
    f.expect_refused(w, &mixed.msg, InputKind::path, Refusal::unordered_stamps);
    PathMsg old(3, dds::ros_now_ns() - 3000000000LL, dt);
    f.expect_refused(w, &old.msg, InputKind::path, Refusal::stamp_past);
    PathMsg later(3, dds::ros_now_ns() + 60000000000LL, dt);  // a minute ahead (dds.path_future_s 10)
    f.expect_refused(w, &later.msg, InputKind::path, Refusal::stamp_future);
    PathMsg map(3, soon, dt, "map");
    EXPECT_NE(f.expect_refused(w, &map.msg, InputKind::path, Refusal::frame_id).find("'map'"), std::string::npos);
    PathMsg quat(3, soon, dt);
    quat.poses[0].pose.orientation = {};  // (0, 0, 0, 0)
    EXPECT_NE(f.expect_refused(w, &quat.msg, InputKind::path, Refusal::bad_orientation).find("length 0"),
              std::string::npos);
    const std::string long_frame(257, 'o');
    PathMsg longf(2, soon, dt);
    longf.msg.header.frame_id = dds::c_str(long_frame);
    f.expect_refused(w, &longf.msg, InputKind::path, Refusal::oversize);
    PathMsg good(8, dds::ros_now_ns() + 500000000, dt);  // exactly the maximum
    f.expect_accepted(w, &good.msg);
    EXPECT_EQ(f.node->counters().refused[1], 10u);
}

TEST(DdsRefusal, Command) {
    Fixture f(124);
    const dds_entity_t w = f.w_command.get();
    std_msgs_msg_dds__String_ m{dds::c_str("ARM!")};
    EXPECT_NE(f.expect_refused(w, &m, InputKind::command, Refusal::unknown_command)
                  .find("'ARM!' is not arm, stop, estop or reset"),
              std::string::npos);
    std_msgs_msg_dds__String_ empty{dds::c_str("")};
    f.expect_refused(w, &empty, InputKind::command, Refusal::unknown_command);
    const std::string huge(100000, 'a');
    std_msgs_msg_dds__String_ big{dds::c_str(huge)};
    f.expect_refused(w, &big, InputKind::command, Refusal::oversize);
    // Beyond Cyclone's Internal/MaxSampleSize (dds::max_sample_bytes): dropped before decoding.
    const std::string giant(dds::max_sample_bytes(f.s) + 1000, 'a');
    std_msgs_msg_dds__String_ too_big{dds::c_str(giant)};
    const dds::InputCounters before = f.node->counters();
    (void)dds_write(w, &too_big);  // (this process shares the limit: its writer may drop it already)
    EXPECT_FALSE(test::wait_for(
        [&] { return f.node->counters().refused[2] != before.refused[2] || f.sink.accepted() != 0; }, 0.5));
    std_msgs_msg_dds__String_ ok{dds::c_str("estop")};
    f.expect_accepted(w, &ok);
    EXPECT_EQ(f.node->counters().by_reason[static_cast<std::size_t>(Refusal::unknown_command)], 2u);
}

// The refusals reach diagnostics: the coordinator's reason strings are the node's counters.
TEST(DdsRefusal, OnDiagnostics) {
    Fixture f(125);
    auto m = twist(kNaN, 0.0, dds::ros_now_ns());
    f.expect_refused(f.w_cmd.get(), &m, InputKind::cmd_vel, Refusal::non_finite);
    Entity t = dds::create_topic(f.pp.get(), &diagnostic_msgs_msg_dds__DiagnosticArray__desc, f.s, "diagnostics");
    Entity r = dds::create_reader(f.pp.get(), t.get(), dds::Profile::diagnostics);
    ASSERT_EQ(dds::wait_matched(r.get(), false, 1, 5.0), 1);
    dds::RobotState st;
    st.supervisor_state = "safe";
    f.node->publish_diagnostics(st);
    ASSERT_TRUE(test::wait_for([&] {
        void* buf[1] = {nullptr};
        dds_sample_info_t info[1];
        if (dds_take(r.get(), buf, info, 1, 1) <= 0) return false;
        const auto& a = *static_cast<const diagnostic_msgs_msg_dds__DiagnosticArray_*>(buf[0]);
        bool found = false;
        for (std::uint32_t k = 0; k < a.status._length; ++k) {
            const auto& s = a.status._buffer[k];
            if (std::string(s.name) != "ddmr: dds inputs") continue;
            found = true;
            EXPECT_EQ(s.level, 1);  // WARN: refusals since the last report
            EXPECT_NE(std::string(s.message).find("cmd_vel: non_finite"), std::string::npos) << s.message;
            bool counted = false;
            for (std::uint32_t v = 0; v < s.values._length; ++v)
                if (std::string(s.values._buffer[v].key) == "refused_non_finite")
                    counted = std::string(s.values._buffer[v].value) == "1";
            EXPECT_TRUE(counted);
        }
        EXPECT_TRUE(found);
        dds_return_loan(r.get(), buf, 1);
        return true;
    }));
}

}  // namespace
