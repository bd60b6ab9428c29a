// `ddmr teleop`, `ddmr send-path`, `ddmr echo` end to end on loopback against the node (in this
// process, its own domain per test), and their bad command-line input (exit 2, the message names
// the option); the dds.* keys' bad values.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "ddmr/dds/participant.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "dds_test_util.hpp"
#include "run_shell.hpp"

using namespace ddmr;
using test::run_shell;

namespace {

const std::string kExe = DDMR_EXE;

std::string temp_file(const std::string& name, const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() / ("ddmr-dds-test-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const auto p = dir / name;
    std::ofstream(p) << text;
    return p.string();
}

TEST(DdsTools, TeleopFixed) {
    test::RecordingSink sink;
    dds::Node node(test::loopback(161), &sink);
    const auto r = run_shell(kExe + " teleop --domain 161 --v 0.25 --omega=-0.5 --duration 0.3 --rate 20");
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() >= 5; }));
    sink.locked([&] {
        const auto& v = sink.velocities;
        EXPECT_GE(v.size(), 5u);  // 0.3 s at 20 Hz: 6, the first may go before discovery ended
        EXPECT_LE(v.size(), 8u);
        EXPECT_DOUBLE_EQ(v.front().v_m_s, 0.25);
        EXPECT_DOUBLE_EQ(v.front().omega_rad_s, -0.5);
        EXPECT_TRUE(v.front().stamp_ns.has_value());
        EXPECT_DOUBLE_EQ(v.back().v_m_s, 0.0);  // the final zero command
        EXPECT_DOUBLE_EQ(v.back().omega_rad_s, 0.0);
    });
    EXPECT_NE(r.out.find("commands on rt/cmd_vel"), std::string::npos) << r.out;
    // The start-up line: the interface, loopback only (docs/safety.md "The network").
    EXPECT_NE(r.out.find("ddmr teleop: dds: domain 161, interface lo, peers 127.0.0.1: loopback only"),
              std::string::npos)
        << r.out;
}

TEST(DdsTools, TeleopKeyboardFromInput) {
    test::RecordingSink sink;
    dds::Node node(test::loopback(162), &sink);
    // w w a: v 2 x 0.05, omega 0.1; the end of the input: that once more, then zero.
    const auto r = run_shell("printf 'wwa' | " + kExe + " teleop --keyboard --domain 162 --rate 50");
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() >= 2; }));
    sink.locked([&] {
        const auto& v = sink.velocities;
        bool seen = false;
        for (const auto& c : v)
            seen = seen || (std::fabs(c.v_m_s - 0.1) < 1e-12 && std::fabs(c.omega_rad_s - 0.1) < 1e-12);
        EXPECT_TRUE(seen);
        EXPECT_DOUBLE_EQ(v.back().v_m_s, 0.0);
    });
}

TEST(DdsTools, TeleopOperatorCommand) {
    test::RecordingSink sink;
    dds::Node node(test::loopback(169), &sink);
    for (const char* w : {"arm", "stop", "estop", "reset"}) {
        const auto r = run_shell(kExe + " teleop --domain 169 --command " + w);
        ASSERT_EQ(r.code, 0) << r.out;
        EXPECT_NE(r.out.find(std::string("'") + w + "' on rt/command"), std::string::npos) << r.out;
    }
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 4; }));
    sink.locked([&] {
        EXPECT_EQ(sink.commands[0].command, dds::OperatorCommand::arm);
        EXPECT_EQ(sink.commands[1].command, dds::OperatorCommand::stop);
        EXPECT_EQ(sink.commands[2].command, dds::OperatorCommand::estop);
        EXPECT_EQ(sink.commands[3].command, dds::OperatorCommand::reset);
    });
}

TEST(DdsTools, EchoRecordPathCommand) {
    // The record: a node with columns publishing at 20 Hz while `ddmr echo record` runs.
    dds::Node node(test::loopback(171), nullptr, {"t", "x"});
    std::atomic<bool> stop{false};
    std::thread pub([&] {
        const double v[2] = {1.0, 2.5};
        while (!stop) {
            node.publish_record(v, 2);
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    });
    auto r = run_shell(kExe + " echo record --domain 171 --count 1 --timeout 10");
    stop = true;
    pub.join();
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("data: [1, 2.5]"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("dim: [{label: 'columns', size: 2}]"), std::string::npos) << r.out;
    // path and command: `ddmr echo` is the subscriber that send-path and teleop --command wait for.
    const std::string f = temp_file("echo.csv", "0,0\n2,0\n");
    std::thread echo([&] {
        const auto e = run_shell(kExe + " echo path --domain 172 --count 1 --timeout 10");
        EXPECT_EQ(e.code, 0) << e.out;
        EXPECT_NE(e.out.find("position: {x: 2, y: 0, z: 0}"), std::string::npos) << e.out;
        EXPECT_NE(e.out.find("frame_id: 'odom'"), std::string::npos) << e.out;
    });
    r = run_shell(kExe + " send-path " + f + " --domain 172");
    echo.join();
    EXPECT_EQ(r.code, 0) << r.out;
    std::thread echo2([&] {
        const auto e = run_shell(kExe + " echo command --domain 173 --count 1 --timeout 10");
        EXPECT_EQ(e.code, 0) << e.out;
        EXPECT_NE(e.out.find("data: 'estop'"), std::string::npos) << e.out;
    });
    r = run_shell(kExe + " teleop --domain 173 --command estop");
    echo2.join();
    EXPECT_EQ(r.code, 0) << r.out;
}

TEST(DdsTools, SendPathBySpeed) {
    test::RecordingSink sink;
    dds::Node node(test::loopback(163), &sink);
    const std::string f = temp_file("square.csv", "x,y\n# a corner\n0,0\n1,0\n\n1,1\n");
    const std::int64_t before = dds::ros_now_ns();
    const auto r = run_shell(kExe + " send-path " + f + " --domain 163 --speed 0.5 --start-delay 1");
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 1; })) << node.counters().last_refusal;
    sink.locked([&] {
        const dds::PathInput& p = sink.paths.at(0);
        EXPECT_TRUE(p.timed);
        ASSERT_EQ(p.poses.size(), 3u);
        const std::int64_t t0 = *p.poses[0].stamp_ns;
        EXPECT_GE(t0, before + 1000000000);
        EXPECT_LE(t0, dds::ros_now_ns() + 1000000000);
        EXPECT_EQ(*p.poses[1].stamp_ns - t0, 2000000000);  // 1 m at 0.5 m/s
        EXPECT_EQ(*p.poses[2].stamp_ns - t0, 4000000000);
        EXPECT_DOUBLE_EQ(p.poses[2].x_m, 1.0);
        EXPECT_DOUBLE_EQ(p.poses[2].y_m, 1.0);
        EXPECT_NEAR(p.poses[0].yaw_rad, 0.0, 1e-12);
        EXPECT_NEAR(p.poses[1].yaw_rad, M_PI / 2, 1e-12);
        EXPECT_NEAR(p.poses[2].yaw_rad, M_PI / 2, 1e-12);
    });
}

TEST(DdsTools, SendPathTimesAndUntimed) {
    test::RecordingSink sink;
    dds::Node node(test::loopback(164), &sink);
    const std::string timed = temp_file("timed.csv", "x,y,t\n0,0,0\n2,0,1.5\n2,3,4\n");
    auto r = run_shell(kExe + " send-path " + timed + " --domain 164 --times --start-delay 0");
    ASSERT_EQ(r.code, 0) << r.out;
    const std::string plain = temp_file("plain.csv", "0,0\n0,-1\n");
    r = run_shell(kExe + " send-path " + plain + " --domain 164");
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_TRUE(test::wait_for([&] { return sink.accepted() == 2; })) << node.counters().last_refusal;
    sink.locked([&] {
        const dds::PathInput& a = sink.paths.at(0);
        EXPECT_TRUE(a.timed);
        EXPECT_EQ(*a.poses[1].stamp_ns - *a.poses[0].stamp_ns, 1500000000);
        EXPECT_EQ(*a.poses[2].stamp_ns - *a.poses[0].stamp_ns, 4000000000);
        const dds::PathInput& b = sink.paths.at(1);
        EXPECT_FALSE(b.timed);
        EXPECT_NEAR(b.poses[0].yaw_rad, -M_PI / 2, 1e-12);
    });
}

// The node publishes odom, joint_states and diagnostics at 20 Hz while `ddmr echo` runs.
struct Publishing {
    dds::Node node;
    std::atomic<bool> stop{false};
    std::thread th;
    explicit Publishing(const dds::Settings& s) : node(s, nullptr) {
        th = std::thread([this] {
            dds::RobotState st;
            st.x_m = 1.5;
            st.y_m = -0.25;
            st.v_m_s = 0.3;
            st.wheel_angle_rad = {4.0, 5.0};
            st.supervisor_state = "run";
            while (!stop.load()) {
                node.publish_state(st);
                node.publish_diagnostics(st);
                std::this_thread::sleep_for(std::chrono::milliseconds(50));
            }
        });
    }
    ~Publishing() {
        stop = true;
        th.join();
    }
};

TEST(DdsTools, EchoOdomJointStatesDiagnosticsTf) {
    Publishing pub(test::loopback(165));
    auto r = run_shell(kExe + " echo odom --domain 165 --count 1 --timeout 10");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("frame_id: 'odom'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("child_frame_id: 'base_link'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("position: {x: 1.5, y: -0.25, z: 0}"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("linear: {x: 0.3, y: 0, z: 0}"), std::string::npos) << r.out;
    r = run_shell(kExe + " echo joint_states --domain 165 --count 2 --timeout 10");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("name: [right_wheel_joint, left_wheel_joint]"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("position: [4, 5]"), std::string::npos) << r.out;
    r = run_shell(kExe + " echo diagnostics --domain 165 --count 1 --timeout 10");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("name: 'ddmr: supervisor'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("message: 'state run'"), std::string::npos) << r.out;
    r = run_shell(kExe + " echo tf --domain 165 --count 1 --timeout 10");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("child_frame_id: 'base_link'"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("translation: {x: 1.5, y: -0.25, z: 0}"), std::string::npos) << r.out;
}

TEST(DdsTools, EchoCmdVelFromTeleopWithConfigNamespace) {
    // The same dds.* settings from a --config file for both tools: domain 166, namespace robot1.
    const std::string cfg = temp_file("ns.yaml", "dds:\n  domain_id: 166\n  namespace: robot1\n");
    test::RecordingSink sink;
    dds::Settings s = test::loopback(166);
    s.ns = "robot1";
    dds::Node node(s, &sink);
    std::thread echo([&] {
        const auto r = run_shell(kExe + " echo cmd_vel --config " + cfg + " --count 2 --timeout 10");
        EXPECT_EQ(r.code, 0) << r.out;
        EXPECT_NE(r.out.find("linear: {x: 0.5, y: 0, z: 0}"), std::string::npos) << r.out;
    });
    const auto r = run_shell(kExe + " teleop --config " + cfg + " --v 0.5 --duration 0.5 --rate 20");
    echo.join();
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("rt/robot1/cmd_vel"), std::string::npos) << r.out;
    EXPECT_GE(sink.accepted(), 5u);
}

TEST(DdsTools, EchoTimeoutWithoutPublisher) {
    const auto r = run_shell(kExe + " echo odom --domain 167 --count 1 --timeout 0.3");
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("0 of 1 messages on rt/odom within 0.3 s"), std::string::npos) << r.out;
}

TEST(DdsTools, SendPathWithoutSubscriberFails) {
    const std::string f = temp_file("two.csv", "0,0\n1,0\n");
    const auto r = run_shell(kExe + " send-path " + f + " --domain 168 --wait 0.3");
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("no subscriber of rt/path"), std::string::npos) << r.out;
}

struct BadCase {
    std::string args;
    std::string says;
};

TEST(DdsTools, BadCommandLineExit2NamingTheOption) {
    const std::string good = temp_file("good.csv", "0,0\n1,0\n");
    const std::string bad_row = temp_file("bad.csv", "0,0\n1,0\n1,zz\n");
    const std::string three = temp_file("three.csv", "0,0,0\n1,0,1\n");
    const std::string back = temp_file("back.csv", "0,0,0\n1,0,2\n2,0,1\n");
    const std::string cfg = temp_file("bad.yaml", "dds:\n  domain_id: 999\n");
    const std::string cfg_topic = temp_file("badtopic.yaml", "dds:\n  topic:\n    cmd_vel: /cmd_vel\n");
    const BadCase cases[] = {
        {"teleop --rate 0", "--rate: 0 is not in [0.1, 1000]"},
        {"teleop --command go", "--command: 'go' is not one of arm, stop, estop, reset"},
        {"teleop --command arm --v 1", "excludes"},
        {"teleop --v abc", "--v: 'abc' is not a number"},
        {"teleop --v 30", "--v: 30 is not in [-20, 20]"},
        {"teleop --domain 300", "--domain: 300 is not in [0, 232]"},
        {"teleop --peers 192.0.2.1", "--peers: '192.0.2.1' is not a loopback address"},
        {"echo odom --interface nosuchif0",
         "--interface = 'nosuchif0' is not the loopback interface (lo), and DDS security is off"},
        {"echo odom --interface nosuchif0 --allow-insecure-network",
         "--interface = 'nosuchif0': no such network interface"},
        {"echo nosuch", "'nosuch' is not one of cmd_vel"},
        {"echo", "TOPIC is required"},
        {"echo odom --count 0", "--count: 0 is not in [1, 1000000000]"},
        {"send-path", "FILE is required"},
        {"send-path /nonexistent/x.csv --wait 0", "/nonexistent/x.csv: cannot open"},
        {"send-path " + good + " --speed 1 --times", "excludes"},
        {"send-path " + good + " --speed 0", "--speed: 0 is not in (0, 20]"},
        {"send-path " + bad_row, "row 3: '1,zz' is not x,y numbers"},
        {"send-path " + three, "row 1: 3 values, expected 2 (x,y; give --times to use a third column t)"},
        {"send-path " + back + " --times", "row 3: t = 1: times must start >= 0 and increase"},
        {"teleop --config " + cfg, "dds.domain_id = 999"},
        {"echo odom --config " + cfg_topic, "dds.topic.cmd_vel = '/cmd_vel': must not start or end with '/'"},
    };
    for (const BadCase& c : cases) {
        const auto r = run_shell(kExe + " " + c.args);
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.out;
        EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << "\n" << r.out;
    }
}

TEST(DdsConfig, KeysParsedAndBadValuesRefused) {
    const YAML::Node good = YAML::Load(
        "{live: {enabled: true}, supervisor: {stop_mode: decelerate}, limits: {v_m_s: 1, omega_rad_s: 1, accel_m_s2: "
        "0.5,"
        " alpha_rad_s2: 1, jerk_m_s3: 1, angular_jerk_rad_s3: 2},"  // dds.enabled needs live.enabled
        " dds: {enabled: true, domain_id: 7, namespace: robot1/base, interface: lo, peers: '127.0.0.1,127.0.0.2',"
        " topic: {cmd_vel: nav/cmd_vel, path: plan}, odom_frame: o, base_frame: b, cmd_vel_stamped: false, "
        "odom_rate_hz: 25,"
        " record_decimation: 0, stamp_past_s: 1.5, path_max_poses: 100, check_frames: false}}");
    const host::AppConfig c = host::parse_app_config(good, "t.yaml");
    EXPECT_TRUE(c.dds.enabled);
    EXPECT_EQ(c.dds.domain_id, 7u);
    EXPECT_EQ(c.dds.ns, "robot1/base");
    EXPECT_EQ(c.dds.peers, "127.0.0.1,127.0.0.2");
    EXPECT_EQ(c.dds.cmd_vel_topic, "nav/cmd_vel");
    EXPECT_EQ(c.dds.path_topic, "plan");
    EXPECT_EQ(c.dds.odom_topic, "odom");
    EXPECT_EQ(c.dds.base_frame, "b");
    EXPECT_FALSE(c.dds.cmd_vel_stamped);
    EXPECT_DOUBLE_EQ(c.dds.odom_rate_hz, 25.0);
    EXPECT_EQ(c.dds.record_decimation, 0u);
    EXPECT_DOUBLE_EQ(c.dds.stamp_past_s, 1.5);
    EXPECT_EQ(c.dds.path_max_poses, 100u);
    EXPECT_FALSE(c.dds.check_frames);
    const host::AppConfig d = host::parse_app_config(YAML::Load("{}"), "d.yaml");
    EXPECT_FALSE(d.dds.enabled);  // paper.yaml and every existing file: no DDS
    EXPECT_EQ(d.dds.interface, "lo");
    const std::pair<const char*, const char*> bad[] = {
        {"dds: {domain_id: 233}", "dds.domain_id"},
        {"dds: {namespace: /robot1}", "dds.namespace = '/robot1': must not start or end with '/'"},
        {"dds: {topic: {odom: 'od om'}}", "dds.topic.odom = 'od om': has ' '"},
        {"dds: {topic: {tf: 9tf}}", "a name token must not start with a digit"},
        {"dds: {topic: {nope: x}}", "dds.topic.nope"},
        {"dds: {interface: ''}", "dds.interface = '': must be a network interface name"},
        {"dds: {odom_frame: ''}", "dds.odom_frame: must not be empty"},
        {"dds: {odom_frame: base_link}", "dds.base_frame = 'base_link': must differ from odom_frame"},
        {"dds: {odom_rate_hz: 0}", "dds.odom_rate_hz"},
        {"dds: {stamp_past_s: 0}", "dds.stamp_past_s"},
        {"dds: {path_max_poses: 0}", "dds.path_max_poses"},
        {"dds: {enabled: maybe}", "dds.enabled"},
    };
    for (const auto& [yaml, says] : bad) {
        try {
            (void)host::parse_app_config(YAML::Load(yaml), "b.yaml");
            ADD_FAILURE() << yaml << ": accepted";
        } catch (const settings::ConfigError& e) {
            EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << yaml << ": " << e.what();
        }
    }
}

// ---- safe by default (docs/safety.md "The network"): off loopback only with the explicit key ----
// No test sends on another interface: the refusals stop before any participant, and the allowed
// cases name an interface that does not exist (the participant is never made: no such interface).

TEST(DdsNetwork, OffLoopbackNeedsTheExplicitKey) {
    const std::pair<const char*, const char*> refused[] = {
        {"dds: {interface: eth7}",
         "dds.interface = 'eth7' is not the loopback interface (lo), and DDS security is off"},
        {"dds: {interface: eth7, peers: '192.0.2.7'}", "dds.interface = 'eth7' is not the loopback interface (lo)"},
        {"dds: {peers: '127.0.0.1,192.0.2.7'}",
         "dds.peers: '192.0.2.7' is not a loopback address, and DDS security is off"},
        {"dds: {peers: '::1,2001:db8::1'}", "dds.peers: '2001:db8::1' is not a loopback address"},
        {"dds: {interface: eth7, allow_insecure_network: false}",
         "set dds.allow_insecure_network: true to accept that"},
    };
    for (const auto& [yaml, says] : refused) {
        try {
            (void)host::parse_app_config(YAML::Load(yaml), "n.yaml");
            ADD_FAILURE() << yaml << ": accepted";
        } catch (const settings::ConfigError& e) {
            const std::string w = e.what();
            EXPECT_NE(w.find(says), std::string::npos) << yaml << ": " << w;
            EXPECT_NE(w.find("dds.allow_insecure_network"), std::string::npos) << yaml << ": " << w;  // names both keys
        }
    }
    // With the key: accepted, and the start-up line says INSECURE.
    const host::AppConfig a = host::parse_app_config(
        YAML::Load("dds: {interface: eth7, peers: '192.0.2.7', allow_insecure_network: true}"), "a.yaml");
    EXPECT_TRUE(a.dds.allow_insecure_network);
    EXPECT_TRUE(host::dds_leaves_loopback(a.dds));
    EXPECT_EQ(host::dds_network_refusal(a.dds), "");
    const std::string line = host::dds_network_line(a.dds);
    EXPECT_NE(line.find("interface eth7, peers 192.0.2.7: INSECURE"), std::string::npos) << line;
    EXPECT_EQ(line.find("loopback only"), std::string::npos) << line;
    // The default: loopback, said so; every loopback form of a peer stays loopback.
    const host::AppConfig d =
        host::parse_app_config(YAML::Load("dds: {peers: '127.0.0.1, 127.3.4.5,::1,localhost'}"), "d.yaml");
    EXPECT_FALSE(d.dds.allow_insecure_network);
    EXPECT_FALSE(host::dds_leaves_loopback(d.dds));
    EXPECT_NE(
        host::dds_network_line(d.dds).find("interface lo, peers 127.0.0.1, 127.3.4.5,::1,localhost: loopback only"),
        std::string::npos)
        << host::dds_network_line(d.dds);
    EXPECT_EQ(host::dds_network_line(d.dds).find("INSECURE"), std::string::npos);
}

// `ddmr run` and the tools: refused with exit 2 before anything starts; with the key, the
// configuration passes and the (non-existent) interface is what stops it, before any participant.
TEST(DdsNetwork, RunAndToolsRefuseAnotherInterfaceWithoutTheKey) {
    const std::string src = DDMR_SOURCE_DIR;
    const auto dir = std::filesystem::temp_directory_path() / ("ddmr-dds-net-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    const std::string base = "base: " + src + "/config/live-dds.yaml\nloop: {duration_s: 2}\n";
    const std::string refused = temp_file("net-refused.yaml", base + "dds: {domain_id: 190, interface: nosuchif0}\n");
    const std::string allowed = temp_file(
        "net-allowed.yaml", base + "dds: {domain_id: 190, interface: nosuchif0, allow_insecure_network: true}\n");
    {
        const auto r = run_shell(kExe + " run --config " + refused + " --out " + (dir / "refused").string());
        EXPECT_EQ(r.code, 2) << r.out;
        EXPECT_NE(r.out.find("dds.interface = 'nosuchif0' is not the loopback interface (lo)"), std::string::npos)
            << r.out;
        EXPECT_NE(r.out.find("dds.allow_insecure_network: true"), std::string::npos) << r.out;
        EXPECT_EQ(r.out.find("dds: domain"), std::string::npos) << r.out;  // no start-up line: nothing started
        EXPECT_FALSE(std::filesystem::exists(dir / "refused")) << "a refused run wrote its output folder";
    }
    {
        const auto r = run_shell(kExe + " run --config " + allowed + " --out " + (dir / "allowed").string());
        EXPECT_NE(r.code, 0) << r.out;
        EXPECT_EQ(r.out.find("is not the loopback interface"), std::string::npos) << r.out;  // the key let it through
        EXPECT_NE(r.out.find("dds: domain 190, interface nosuchif0, peers 127.0.0.1: INSECURE"), std::string::npos)
            << r.out;
        EXPECT_NE(r.out.find("dds.interface = 'nosuchif0': no such network interface"), std::string::npos) << r.out;
    }
    const std::string path = temp_file("net-path.csv", "0,0\n1,0\n");
    for (const std::string& tool :
         {std::string("teleop --v 0.1 --duration 0.1"), "send-path " + path, std::string("echo odom --count 1")}) {
        const auto r = run_shell(kExe + " " + tool + " --domain 190 --interface nosuchif0 --wait 0");
        EXPECT_EQ(r.code, 2) << tool << "\n" << r.out;
        EXPECT_NE(r.out.find("--interface = 'nosuchif0' is not the loopback interface (lo), and DDS security is off"),
                  std::string::npos)
            << tool << "\n"
            << r.out;
        EXPECT_NE(r.out.find("dds.allow_insecure_network: true (--allow-insecure-network)"), std::string::npos)
            << tool << "\n"
            << r.out;
    }
    {
        const auto r = run_shell(kExe + " teleop --v 0.1 --duration 0.1 --config " + refused + " --wait 0");
        EXPECT_EQ(r.code, 2) << r.out;
        EXPECT_NE(r.out.find("dds.interface = 'nosuchif0' is not the loopback interface"), std::string::npos) << r.out;
    }
    {
        const auto r = run_shell(
            kExe +
            " teleop --v 0.1 --duration 0.1 --domain 190 --interface nosuchif0 --allow-insecure-network --wait 0");
        EXPECT_EQ(r.code, 2) << r.out;
        EXPECT_NE(r.out.find("--interface = 'nosuchif0': no such network interface"), std::string::npos) << r.out;
    }
    std::filesystem::remove_all(dir);
}

}  // namespace
