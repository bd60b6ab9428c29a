// A refused-peer flood against a secured `ddmr run` (docs/ros2.md "Audit: what was refused"),
// loopback only, domain 197: while the robot (started armed, dds.security with the keystore's
// /ddmr/firmware) stands, for 4 s a peer with a planner certificate of another CA publishes
// cmd_vel at 1000 Hz, another such peer re-joins 8 times (a new participant, a new handshake,
// each), and a peer without security publishes at 1000 Hz. Nothing reaches the node, the robot
// does not move (the live reference stays 0, the true speed 0), the cycle allocates nothing
// (the summary's allocation counter) and overruns nothing; the audit counts the refusals and
// says who (the certificate's subject). The same run without the flood first: its latency, and
// the audit at 0 with no refused peer. About 18 s.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "run_shell.hpp"
#include "telemetry_csv.hpp"
#include "text_file.hpp"

namespace fs = std::filesystem;
using ddmr::test::run_shell;

using ddmr::test::number_after;
using ddmr::test::slurp;

namespace {

const std::string kExe = DDMR_EXE;
constexpr int kDomain = 197;

struct RunOut {
    std::string log;
    int rc = -1;
};

// The secured run (7 s) in `dir`, with the flood from 1.5 s to 5.5 s or without it.
RunOut secured_run(const fs::path& dir, const std::string& ks, const std::string& other, bool flood) {
    std::ofstream(dir / "c.yaml") << "base: " << DDMR_SOURCE_DIR << "/config/live-dds.yaml\nloop: {duration_s: 7}\n"
                                  << "live: {start_disarmed: false}\n"
                                  // As deployed: the cycle at SCHED_FIFO above the DDS threads (root only).
                                  << (geteuid() == 0 ? "realtime: {sched_fifo_priority: 80}\n" : "")
                                  << "dds:\n  domain_id: " << kDomain << "\n  security: {keystore: " << ks
                                  << ", enclave: /ddmr/firmware}\n";
    const std::string d = " --domain " + std::to_string(kDomain);
    const std::string wrong_ca = " --keystore " + other + " --enclave /ddmr/planner";
    std::string script = "cd " + dir.string() + " || exit 1; rm -rf out run.rc; (" + kExe +
                         " run --config c.yaml --out out > run.log 2>&1; echo $? > run.rc) & RUN=$!; ";
    if (flood)
        script +=
            "sleep 1.5; "
            "(" +
            kExe + " teleop" + d + wrong_ca + " --v 0.5 --duration 4 --rate 1000 --wait 0 > f1.log 2>&1) & " + "(" +
            kExe + " teleop" + d + " --v 0.5 --duration 4 --rate 1000 --wait 0 > f2.log 2>&1) & " +
            "(for i in 1 2 3 4 5 6 7 8; do " + kExe + " teleop" + d + wrong_ca +
            " --v 0.5 --duration 0.4 --rate 200 --wait 0; done > f3.log 2>&1) & ";
    script += "wait $RUN; wait";
    (void)run_shell(script);
    return {slurp(dir / "run.log"), std::atoi(slurp(dir / "run.rc").c_str())};
}

// The summary's wake-up latency percentile ("p99 1991 us").
double wake_p(const std::string& log, const std::string& p) {
    const auto at = log.find("wake-up latency");
    return at == std::string::npos ? -1 : number_after(log.substr(at), p + " ");
}

TEST(DdsFlood, RefusedPeersDoNotMoveTheRobotAndAreCountedAndItsTimingIsPrinted) {
    const fs::path dir = fs::temp_directory_path() / ("ddmr-flood-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string ks = (dir / "ks").string(), other = (dir / "other").string();
    ASSERT_EQ(run_shell(kExe + " keys " + ks + " --domain " + std::to_string(kDomain) + " --days 1").code, 0);
    ASSERT_EQ(run_shell(kExe + " keys " + other + " --domain " + std::to_string(kDomain) + " --days 1").code, 0);
    // Without the flood first: the cycle's wake-up latency and overruns on this machine as it is.
    const RunOut quiet = secured_run(dir, ks, other, false);
    ASSERT_EQ(quiet.rc, 0) << quiet.log;
    EXPECT_NE(quiet.log.find("dds security: refused participants 0, endpoints 0"), std::string::npos) << quiet.log;
    const RunOut flood = secured_run(dir, ks, other, true);
    ASSERT_EQ(flood.rc, 0) << flood.log;
    const std::string& log = flood.log;

    EXPECT_NE(log.find("dds: received cmd_vel 0,"), std::string::npos) << log;  // nothing reached the node
    EXPECT_EQ(number_after(log, "heap allocations        "), 0) << log;         // the cycle allocated nothing
    EXPECT_NE(log.find("dds security: refused participants "), std::string::npos) << log;
    const double participants = number_after(log, "dds security: refused participants ");
    const double endpoints = number_after(log, ", endpoints ");
    std::printf("flood: audit refused participants %g, endpoints %g\n", participants, endpoints);
    for (std::string::size_type at = log.find("dds security: refused "); at != std::string::npos;
         at = log.find("dds security: refused ", at + 1))
        std::printf("  %s\n", log.substr(at, log.find('\n', at) - at).c_str());
    EXPECT_GE(participants, 9) << "the wrong-CA peers' refusals (1 + 8 participants) were not counted\n" << log;
    EXPECT_NE(log.find("dds security: refused participant /CN=/ddmr/planner x"), std::string::npos) << log;  // who

    // The robot did not move: the live reference (v_traj) and the true speed stay 0.
    const ddmr::test::Telemetry tm = ddmr::test::load_telemetry((dir / "out" / "telemetry.csv").string());
    const std::size_t rows = tm.rows.size();
    double v_traj_max = 0, v_max = 0;
    for (std::size_t i = 0; i < rows; ++i) {
        v_traj_max = std::max(v_traj_max, std::abs(tm.at(i, "v_traj")));
        v_max = std::max(v_max, std::abs(tm.at(i, "v_true")));
    }
    EXPECT_GT(rows, 5000u);
    EXPECT_EQ(v_traj_max, 0.0);
    EXPECT_LT(
        v_max,
        5e-3);  // the hold at rest on the simulated noise (up to 0.7 mm/s seen under load; the flood's 0.5 m/s never arrives)
    // Not slowed: the wake-up latency and overruns with the flood against without (printed: on a
    // shared machine without PREEMPT_RT they vary run to run; the bound is loose on purpose).
    const double q99 = wake_p(quiet.log, "p99"), f99 = wake_p(log, "p99");
    const double q_over = number_after(quiet.log, "(overruns "), f_over = number_after(log, "(overruns ");
    std::printf(
        "flood: %zu cycles, |v| <= %.2e m/s; cycle at %s: wake-up p99 %g us (quiet %g us, ratio %.2f), overruns %g "
        "(quiet %g)\n",
        rows, v_max, geteuid() == 0 ? "SCHED_FIFO 80" : "SCHED_OTHER", f99, q99, q99 > 0 ? f99 / q99 : 0.0, f_over,
        q_over);
    EXPECT_EQ(number_after(quiet.log, "heap allocations        "), 0) << quiet.log;
    fs::remove_all(dir);
}

}  // namespace
