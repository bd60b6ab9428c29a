// DDS Security end to end (docs/ros2.md "Security"), loopback only, domain 177: `ddmr run`
// (config/live-dds.yaml, started armed, dds.security with the /ddmr/firmware enclave of a
// keystore made by `ddmr keys`) and `ddmr teleop` peers as child processes. Three intruders
// publish velocity commands at the same time for 4 s — one without security, one with a planner
// certificate of another CA (its own `ddmr keys` keystore), one with the keystore's viewer enclave
// (permissions without cmd_vel) — and the robot does not move: no command reaches the node, the
// reference stays 0, the torque stays at its hold value (the telemetry). Then the keystore's
// planner drives it. About 14 s.
#include <time.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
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
constexpr int kDomain = 177;

double mono_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

TEST(DdsSecureRun, OnlyTheAuthorisedPlannerDrivesTheRobot) {
    const fs::path dir = fs::temp_directory_path() / ("ddmr-secure-run-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string ks = (dir / "ks").string(), other = (dir / "other").string();
    ASSERT_EQ(run_shell(kExe + " keys " + ks + " --domain " + std::to_string(kDomain) + " --days 1").code, 0);
    ASSERT_EQ(run_shell(kExe + " keys " + other + " --domain " + std::to_string(kDomain) + " --days 1").code, 0);
    std::ofstream(dir / "c.yaml") << "base: " << DDMR_SOURCE_DIR << "/config/live-dds.yaml\nloop: {duration_s: 12}\n"
                                  << "live: {start_disarmed: false}\n"
                                  << "dds:\n  domain_id: " << kDomain << "\n  security: {keystore: " << ks
                                  << ", enclave: /ddmr/firmware}\n";
    int run_rc = -1;
    std::thread run([&] {
        const std::string cmd = kExe + " run --config " + (dir / "c.yaml").string() + " --out " +
                                (dir / "out").string() + " > " + (dir / "run.log").string() + " 2>&1";
        run_rc = std::system(cmd.c_str());
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the run's node is up

    // The intruders, together, 4 s of 0.5 m/s each.
    const std::string dds = " --domain " + std::to_string(kDomain);
    const std::string pub = " --v 0.5 --omega 0.3 --duration 4 --rate 20 --wait 1";
    const std::vector<std::string> intruders{
        kExe + " teleop" + dds + pub,
        kExe + " teleop" + dds + " --keystore " + other + " --enclave /ddmr/planner" + pub,
        kExe + " teleop" + dds + " --keystore " + ks + " --enclave /ddmr/viewer" + pub,
    };
    std::vector<ddmr::test::ShellResult> ir(intruders.size());
    const double t_intruders = mono_s();
    {
        std::vector<std::thread> th;
        for (std::size_t i = 0; i < intruders.size(); ++i) th.emplace_back([&, i] { ir[i] = run_shell(intruders[i]); });
        for (auto& t : th) t.join();
    }
    const double t_planner = mono_s();
    const auto planner = run_shell(kExe + " teleop" + dds + " --keystore " + ks +
                                   " --enclave /ddmr/planner --v 0.3 --duration 3 --rate 20");
    run.join();
    const std::string log = slurp(dir / "run.log");
    ASSERT_EQ(run_rc, 0) << log;

    // Without security and with the other CA's certificate: nobody to publish to (the robot's
    // participant never authenticated them). The viewer: its own DDS refuses its cmd_vel writer.
    EXPECT_NE(ir[0].out.find("no subscriber of rt/cmd_vel discovered"), std::string::npos) << ir[0].out;
    EXPECT_NE(ir[1].out.find("no subscriber of rt/cmd_vel discovered"), std::string::npos) << ir[1].out;
    EXPECT_NE(ir[2].out.find("Not Allowed By Security"), std::string::npos) << ir[2].out;
    ASSERT_EQ(planner.code, 0) << planner.out;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(planner.out, m, std::regex("ddmr teleop: ([0-9]+) commands on rt/cmd_vel")))
        << planner.out;
    const double sent = std::stod(m[1].str());
    EXPECT_GE(sent, 55);
    // What reached the node: the planner's commands only (a few may go before the match).
    const double received = number_after(log, "dds: received cmd_vel ");
    EXPECT_GE(received, sent - 5) << log;
    EXPECT_LE(received, sent) << log;

    // The telemetry: t [s] from the run's t0 (CLOCK_MONOTONIC, in the summary).
    const double t0 = number_after(log, "t0 CLOCK_MONOTONIC") * 1e-9;
    ASSERT_GT(t0, 0) << log;
    const double a = t_intruders - t0, b = t_planner - t0;
    const ddmr::test::Telemetry tm = ddmr::test::load_telemetry((dir / "out" / "telemetry.csv").string());
    std::size_t rows_quiet = 0;
    double tau_max = 0, v_max_quiet = 0, v_traj_max_quiet = 0, v_max_after = 0;
    for (std::size_t i = 0; i < tm.rows.size(); ++i) {
        const double t = tm.at(i, "t"), v_traj = tm.at(i, "v_traj"), tau_r = tm.at(i, "tau_r"),
                     tau_l = tm.at(i, "tau_l"), v_true = tm.at(i, "v_true");
        if (t >= a && t <= b) {
            ++rows_quiet;
            tau_max = std::max({tau_max, std::abs(tau_r), std::abs(tau_l)});
            v_max_quiet = std::max(v_max_quiet, std::abs(v_true));
            v_traj_max_quiet = std::max(v_traj_max_quiet, std::abs(v_traj));
        } else if (t > b) {
            v_max_after = std::max(v_max_after, v_true);
        }
    }
    // The intruders' 4 s (and more) of the run's slots, and cycles enough in them to judge: the
    // executed cycles, not a rate (a loaded host skips slots; 2000 keeps room for a guest slowed
    // 3x for a second, docs/hil.md "Wall-clock bounds in the functional tests").
    EXPECT_GT(b - a, 4.0);
    EXPECT_GT(rows_quiet, 2000u);
    EXPECT_EQ(v_traj_max_quiet, 0.0);  // no command reached the live reference (v_traj)
    EXPECT_LT(
        tau_max,
        1.5);  // the hold value at rest: the controller on the simulated noise (< 0.8 Nm seen; 0.3 m/s takes 5 Nm)
    EXPECT_LT(v_max_quiet, 1e-3);  // the robot did not move
    EXPECT_GT(v_max_after, 0.25);  // the planner's 0.3 m/s: it did
    std::printf(
        "secure run: intruders %.1f s (quiet: %zu cycles, |tau| <= %.3f Nm, |v| <= %.2e m/s), planner %g sent, %g "
        "received, "
        "then v %.3f m/s\n",
        b - a, rows_quiet, tau_max, v_max_quiet, sent, received, v_max_after);
    fs::remove_all(dir);
}
