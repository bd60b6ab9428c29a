// What the DDS traffic of `ddmr run` shows to anyone who can read the network: tcpdump on lo, on
// the ports of this test's domain only, while an operator tool drives the simulated robot; the
// capture is searched for the command payloads as they are serialized (CDR, little-endian):
// the cmd_vel value 0.2345 m/s (its 8 bytes) and the command word "stop" (std_msgs/String: the
// length 5, then "stop\0"). Without DDS security both are found in clear text (which shows the
// search can find them); with it, in a run driven the same way, neither is. tcpdump needs CAP_NET_RAW: not root, or no
// tcpdump, and the test is skipped (exit 77, ctest SKIP_RETURN_CODE), never passed.
// Loopback only (tcpdump -i lo; the run's dds.interface lo).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "run_shell.hpp"
#include "text_file.hpp"

using ddmr::test::slurp;

namespace {

constexpr unsigned kDomain = 194;  // this test's own (ports 7400 + 250 x 194 + [0, 250))

std::string bytes_of(double v) {
    std::string b(sizeof v, '\0');
    std::memcpy(b.data(), &v, sizeof v);  // x86-64 and the CDR stream: little-endian
    return b;
}

struct Capture {
    std::string pcap, run_log, tool_log;
    int run_code = -1;
};

// tcpdump on lo for the domain's ports while `ddmr run` (config/live-dds.yaml, started armed, on
// kDomain, `extra` YAML appended) is driven by `ddmr teleop` (`tool_opts` appended): 0.2345 m/s
// for 1 s, then the operator command stop.
Capture capture_run(const std::string& name, const std::string& extra_yaml, const std::string& tool_opts) {
    const auto dir = std::filesystem::temp_directory_path() / ("ddmr-capture-" + name + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "c.yaml") << "base: " << DDMR_SOURCE_DIR << "/config/live-dds.yaml\nloop: {duration_s: 6}\n"
                                  << "live: {start_disarmed: false}\ndds: {domain_id: " << kDomain << "}\n"
                                  << extra_yaml;
    const unsigned first = 7400 + 250 * kDomain;
    const std::string d = dir.string(), exe = DDMR_EXE;
    const std::string script =
        "cd " + d + " || exit 1; tcpdump -i lo -U -n -w cap.pcap 'udp portrange " + std::to_string(first) + "-" +
        std::to_string(first + 249) + "' 2> tcpdump.err & echo $! > tcpdump.pid; " +
        "for i in $(seq 50); do grep -q 'listening on' tcpdump.err && break; sleep 0.1; done; " + "(" + exe +
        " run --config c.yaml --out out > run.log 2>&1; echo $? > run.rc) & RUN=$!; " + "sleep 1.5; " + exe +
        " teleop --domain " + std::to_string(kDomain) + " --v 0.2345 --omega 0 --duration 1 --rate 20 " + tool_opts +
        " > tool.log 2>&1; " + exe + " teleop --domain " + std::to_string(kDomain) + " --command stop " + tool_opts +
        " >> tool.log 2>&1; wait $RUN; sleep 0.3; kill $(cat tcpdump.pid); wait";
    (void)ddmr::test::run_shell(script);
    Capture c;
    c.pcap = slurp(dir / "cap.pcap");
    c.run_log = slurp(dir / "run.log");
    c.tool_log = slurp(dir / "tool.log");
    const std::string rc = slurp(dir / "run.rc");
    c.run_code = rc.empty() ? -1 : std::atoi(rc.c_str());
    std::filesystem::remove_all(dir);
    return c;
}

const std::string kCmdVel = bytes_of(0.2345);
const std::string kStop = std::string("\x05\0\0\0stop\0", 9);

TEST(DdsCapture, InsecureRunShowsTheCommandsInClearText) {
    const Capture c = capture_run("insecure", "", "");
    ASSERT_EQ(c.run_code, 0) << c.run_log << c.tool_log;
    ASSERT_GT(c.pcap.size(), 10000u) << "the capture holds (almost) nothing: tcpdump did not see the run";
    EXPECT_NE(c.tool_log.find("ddmr teleop: 'stop' on "), std::string::npos) << c.tool_log;
    // The robot was driven (the run saw the commands), and the capture shows them in clear text.
    EXPECT_NE(c.run_log.find("received cmd_vel"), std::string::npos) << c.run_log;
    EXPECT_EQ(c.run_log.find("received cmd_vel 0,"), std::string::npos) << c.run_log;
    EXPECT_NE(c.pcap.find(kCmdVel), std::string::npos) << "cmd_vel 0.2345 not found in the capture";
    EXPECT_NE(c.pcap.find(kStop), std::string::npos) << "the command word 'stop' not found in the capture";
    EXPECT_EQ(c.pcap.find(bytes_of(0.2346)), std::string::npos);  // the search finds what was sent, not anything
}

// With DDS Security (`ddmr keys`' keystore: governance encrypting every topic; the robot as
// /ddmr/firmware, teleop as /ddmr/operator): the same run is driven (the commands arrived), and
// the capture holds neither payload.
TEST(DdsCapture, SecuredRunShowsNoCommandPayload) {
    const auto ks = std::filesystem::temp_directory_path() / ("ddmr-capture-keys-" + std::to_string(getpid()));
    std::filesystem::remove_all(ks);
    const auto k = ddmr::test::run_shell(std::string(DDMR_EXE) + " keys " + ks.string() + " --domain " +
                                         std::to_string(kDomain) + " --days 1");
    ASSERT_EQ(k.code, 0) << k.out;
    const Capture c =
        capture_run("secured", "dds: {security: {keystore: " + ks.string() + ", enclave: /ddmr/firmware}}\n",
                    "--keystore " + ks.string() + " --enclave /ddmr/operator");
    std::filesystem::remove_all(ks);
    ASSERT_EQ(c.run_code, 0) << c.run_log << c.tool_log;
    EXPECT_NE(c.run_log.find("DDS security on"), std::string::npos) << c.run_log;
    // Only authorised peers: the audit stays at 0 (dds/audit.hpp).
    EXPECT_NE(c.run_log.find("dds security: refused participants 0, endpoints 0"), std::string::npos) << c.run_log;
    ASSERT_GT(c.pcap.size(), 10000u) << "the capture holds (almost) nothing: tcpdump did not see the run";
    EXPECT_NE(c.tool_log.find("ddmr teleop: 'stop' on "), std::string::npos) << c.tool_log;
    EXPECT_NE(c.run_log.find("received cmd_vel"), std::string::npos) << c.run_log;
    EXPECT_EQ(c.run_log.find("received cmd_vel 0,"), std::string::npos) << "the secured commands did not arrive\n"
                                                                        << c.run_log;
    EXPECT_EQ(c.pcap.find(kCmdVel), std::string::npos)
        << "cmd_vel 0.2345 in clear text in the capture of a secured run";
    EXPECT_EQ(c.pcap.find(kStop), std::string::npos)
        << "the command word 'stop' in clear text in the capture of a secured run";
    // Not a secret under DDS Security: the topic names (each side's permissions document, which
    // names them, is sent in the authentication handshake unencrypted, as the standard has it).
    const bool topic = c.pcap.find("rt/cmd_vel") != std::string::npos,
               grant = c.pcap.find("<grant") != std::string::npos;
    std::printf(
        "secured capture: %zu bytes; in clear: the topic name rt/cmd_vel %s, a permissions <grant> %s; the payloads "
        "not\n",
        c.pcap.size(), topic ? "yes" : "no", grant ? "yes" : "no");
}

}  // namespace

int main(int argc, char** argv) {
    ::testing::InitGoogleTest(&argc, argv);
    if (geteuid() != 0) {
        std::printf("SKIPPED: tcpdump needs CAP_NET_RAW (run as root)\n");
        return 77;
    }
    if (std::system("command -v tcpdump > /dev/null 2>&1") != 0) {
        std::printf("SKIPPED: tcpdump not installed (tools/setup)\n");
        return 77;
    }
    return RUN_ALL_TESTS();
}
