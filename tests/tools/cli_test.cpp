// The `ddmr` executable: bad input of every kind → a clear message, exit code 2, nothing run.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "run_shell.hpp"

namespace fs = std::filesystem;

namespace {
using Result = ddmr::test::ShellResult;
using ddmr::test::run_shell;
Result run(const std::string& args) { return run_shell(std::string(DDMR_EXE) + " " + args); }
fs::path temp(const std::string& name) {
    const fs::path p = fs::temp_directory_path() / ("ddmr_cli_" + name);
    fs::remove_all(p);
    return p;
}
void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
}  // namespace

TEST(Cli, DefaultRunIsThePaperScenarioAndPrintsTheSummary) {
    const fs::path out = temp("default");
    const Result r = run("run --duration 6 --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("2tsm + kanayama on circle"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("distance error"), std::string::npos);
    EXPECT_NE(r.out.find("torque total variation"), std::string::npos);
    EXPECT_NE(r.out.find("heap allocations        0 during 6000 cycles"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(out / "telemetry.csv"));
    EXPECT_TRUE(fs::exists(out / "summary.txt"));
}

TEST(Cli, OverridesTakeEffect) {
    const fs::path out = temp("override");
    const Result r =
        run("run --controller lsm --kinematic pursuit --trajectory eight --duration 1 --seed 5 --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("lsm + pursuit on eight"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("cycles run              1000"), std::string::npos) << r.out;
}

TEST(Cli, WaypointCsvTrajectoryRuns) {
    const fs::path dir = temp("csv");
    fs::create_directories(dir);
    write(dir / "path.csv", "x,y\n4.5,-0.5\n6,2\n4,5\n0,6\n");
    const Result r =
        run("run --trajectory " + (dir / "path.csv").string() + " --duration 5 --out " + (dir / "o").string());
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("on waypoints"), std::string::npos) << r.out;
}

struct BadInput {
    const char* name;
    std::string args;    // {dir}: the case's temp folder; {out}: where --out goes (default: at the end; {noout}: none)
    std::string config;  // written to {dir}/c.yaml if not empty
    std::string csv;     // written to {dir}/p.csv if not empty
    const char* expect;
};

class CliRejects : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliRejects, WithExitCodeTwoAndNothingRun) {
    const BadInput& c = GetParam();
    const fs::path dir = temp(c.name);
    fs::create_directories(dir);
    if (!c.config.empty()) write(dir / "c.yaml", c.config);
    if (!c.csv.empty()) write(dir / "p.csv", c.csv);
    std::string args = c.args;
    for (std::size_t p; (p = args.find("{dir}")) != std::string::npos;) args.replace(p, 5, dir.string());
    const std::string out = "--out " + (dir / "out").string();
    if (const std::size_t p = args.find("{out}"); p != std::string::npos) args.replace(p, 5, out);
    else if (const std::size_t q = args.find("{noout}"); q != std::string::npos) args.erase(q, 7);
    else args += " " + out;
    const Result r = run(args);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "out")) << "output written although the input was bad";
}

INSTANTIATE_TEST_SUITE_P(
    Table, CliRejects,
    ::testing::Values(
        BadInput{"nocmd", "{noout}", "", "",
                 "ddmr: a command is needed: run, compare, sim-node, bench, check, config, calibrate, teleop, "
                 "send-path, echo or keys"},
        BadInput{"option_first", "{out}", "", "", "ddmr: unknown option '--out'"},
        BadInput{"verb", "fly", "", "",
                 "ddmr: unknown command 'fly' (run, compare, sim-node, bench, check, config, calibrate, teleop, "
                 "send-path, echo or keys)"},
        BadInput{"option", "run --speed 3", "", "", "ddmr run: unknown option '--speed'"},
        BadInput{"controller", "run --controller pid", "", "", "--controller: 'pid' is not one of lsm, tsm, 2tsm, pi"},
        BadInput{"kinematic", "run --kinematic stanley", "", "",
                 "--kinematic: 'stanley' is not one of pursuit, kanayama"},
        BadInput{"duration", "run --duration -1", "", "", "--duration: -1 is not in (0, 86400]"},
        BadInput{"duration_nan", "run --duration abc", "", "", "--duration: 'abc' is not a number"},
        BadInput{"seed", "run --seed -2", "", "", "--seed: -2 is not >= 0"},
        BadInput{"seed_fraction", "run --seed 2.7", "", "", "--seed: '2.7' is not an integer"},
        BadInput{"missing_value", "run {out} --seed", "", "", "--seed: 1 required"},
        BadInput{"traj", "run --trajectory spiral", "", "",
                 "--trajectory: 'spiral' is not circle, eight, line or a .csv"},
        BadInput{"sim_node_int", "sim-node --log-every 2.7", "", "",
                 "ddmr sim-node: --log-every: '2.7' is not an integer"},
        BadInput{"sim_node_option", "sim-node --drop 0.1", "", "", "ddmr sim-node: unknown option '--drop'"},
        BadInput{"bench_none", "bench{noout}", "", "", "ddmr bench: a benchmark is needed: micro, jitter or can"},
        BadInput{"bench_rate", "bench jitter --rate 1000,3000", "", "",
                 "--rate: 3000: the period 1e6/rate must be a whole"},
        BadInput{"compare_jobs", "compare --jobs 0", "", "", "ddmr compare: --jobs: 0 is not in [1, 256]"},
        BadInput{"config_missing", "run --config {dir}/none.yaml", "", "", "none.yaml: cannot open"},
        BadInput{"unknown_key", "run --config {dir}/c.yaml", "robot: {m_c_kg: 70, colour: red}\n", "",
                 "robot.colour: unknown key"},
        BadInput{"neg_mass", "run --config {dir}/c.yaml", "robot: {m_c_kg: -70}\n", "",
                 "robot.m_c_kg = -70: must be > 0"},
        BadInput{"dt", "run --config {dir}/c.yaml", "loop: {rate_hz: 0}\n", "", "loop.rate_hz = 0"},
        // CAN drives on the lock-step clock: sample ages = minus the uptime, no timeout could fire
        BadInput{"can_lockstep", "run --config {dir}/c.yaml",
                 "base: " DDMR_SOURCE_DIR "/config/odrive-vcan.yaml\nloop: {realtime: false}\n", "",
                 "c.yaml: loop.realtime is false but backend is can"},
        BadInput{"alpha", "run --config {dir}/c.yaml", "dynamic: {alpha: 1.5}\n", "",
                 "dynamic.alpha = 1.5: must be in (0, 1)"},
        // issue 13: the firmware's torque limit above the drives' (the protocol's own setting), both named
        BadInput{"torque_above_cia402", "run --config {dir}/c.yaml",
                 "base: " DDMR_SOURCE_DIR "/config/cia402-vcan.yaml\nlimits: {torque_nm: 100.5}\n", "",
                 "c.yaml: limits.torque_nm = 100.5 Nm is above the drives' torque limit 100 Nm at the wheel "
                 "(can.cia402.max_torque_nm = 100): lower limits.torque_nm to at most 100"},
        BadInput{"torque_above_odrive", "run --config {dir}/c.yaml",
                 "base: " DDMR_SOURCE_DIR "/config/odrive-vcan.yaml\nlimits: {torque_nm: 30}\n"
                 "can: {wheels: {right: {motor_torque_limit_nm: 4, gear_ratio: 10}, left: {motor_torque_limit_nm: 2.5, "
                 "gear_ratio: 10}}}\n",
                 "",
                 "c.yaml: limits.torque_nm = 30 Nm is above the drives' torque limit 25 Nm at the wheel "
                 "(can.wheels.left.motor_torque_limit_nm = 2.5 × gear_ratio 10): lower limits.torque_nm to at most 25"},
        BadInput{"tx_drops_zero", "run --config {dir}/c.yaml",
                 "base: " DDMR_SOURCE_DIR "/config/odrive-vcan.yaml\ncan: {max_consecutive_tx_drops: 0}\n", "",
                 "c.yaml: can.max_consecutive_tx_drops = 0: must be an integer in [1, 1000]"},
        // sim-node --protocol replaces can.protocol before the section is parsed (docs/hil.md)
        BadInput{"node_protocol_keys",
                 "sim-node --config " DDMR_SOURCE_DIR "/config/odrive-vcan.yaml --protocol cia402", "", "",
                 "can.wheels: only used with protocol odrive (protocol is cia402, whose keys are can.cia402)"},
        // a robot too far from the reference's start does not arm (both poses named), nothing started
        BadInput{
            "start_offset", "run --config {dir}/c.yaml",
            "base: " DDMR_SOURCE_DIR "/config/odrive-vcan.yaml\nreference: {max_start_offset_m: 0.1}\n"
            "initial_pose: {x_m: 4.5, y_m: -0.5, theta_rad: 1.0471975511965976}\n",
            "",
            "c.yaml: refusing to arm: the robot stands at (x 4.500 m, y -0.500 m, theta 1.047 rad) (initial_pose), "
            "the reference starts at (x 5.000 m, y 0.000 m, theta 1.571 rad): 0.707 m and 0.524 rad apart"},
        // a trajectory beyond a motion limit, with the time and the value
        BadInput{"motion_limit", "run --config {dir}/c.yaml", "limits: {v_m_s: 0.5}\n", "",
                 "c.yaml: trajectory (circle): |v_r| = 1 m/s at t = 0.000 s exceeds limits.v_m_s = 0.5"},
        BadInput{"stop_mode", "run --config {dir}/c.yaml", "supervisor: {stop_mode: coast}\n", "",
                 "supervisor.stop_mode = 'coast': must be one of decelerate, torque_ramp"},
        BadInput{"csv_missing", "run --trajectory {dir}/none.csv", "", "", "none.csv: cannot open the waypoint file"},
        BadInput{"csv_row", "run --trajectory {dir}/p.csv", "", "0,0\n1,1\n2,x\n", "p.csv: row 3: not two numbers"},
        // an unknown drive protocol names the protocol table's entries, for `run` and `sim-node`
        BadInput{"can_protocol", "run --config {dir}/c.yaml",
                 "backend: can\ncan: {interface: vcan0, protocol: canopen}\n", "",
                 "c.yaml: can.protocol = 'canopen': must be one of odrive, cia402"},
        BadInput{"node_protocol", "sim-node --config {dir}/c.yaml",
                 "backend: can\ncan: {interface: vcan0, protocol: canopen}\n", "",
                 "c.yaml: can.protocol = 'canopen': must be one of odrive, cia402"},
        BadInput{"node_protocol_option", "sim-node --protocol canopen", "", "",
                 "--protocol: 'canopen' is not one of odrive, cia402"}),
    [](const ::testing::TestParamInfo<BadInput>& i) { return std::string(i.param.name); });

// A simulated run configured as a real robot's: from rest, the duration's end a stop along the
// path, the standstill held, then safe (exit 0), the summary saying so.
TEST(Cli, AStartFromRestAndADeceleratingStopAtTheDurationsEnd) {
    const fs::path dir = temp("decel");
    fs::create_directories(dir);
    write(dir / "c.yaml", "base: " DDMR_SOURCE_DIR
                          "/config/paper.yaml\ninitial_pose: {x_m: 0, y_m: 0, theta_rad: 0}\n"
                          "trajectory: {type: line, line: {speed_m_s: 0.5}}\n"
                          "reference: {start_from_rest: true, max_start_offset_m: 0.1}\n"
                          "supervisor: {stop_mode: decelerate, stop_hold_s: 0.3}\n");
    const Result r = run("run --config " + (dir / "c.yaml").string() + " --duration 6 --out " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("state                   safe at the end of the loop, reason duration_end"), std::string::npos)
        << r.out;
    // A = 0.5 m/s² / 0.5 m/s = 1/s, J = 1 m/s³ / 0.5 m/s = 2/s²: each ramp 1/A + A/J = 1.5 s
    EXPECT_NE(
        r.out.find("  reference               starts from rest (1.500 s ramp), stops along its path (1.500 s from "
                   "full speed, 0.750 s of path time), then 0.300 s held"),
        std::string::npos)
        << r.out;
    // 6 s, then the 1.5 s stop and the 0.3 s hold
    const std::size_t at = r.out.find("cycles run              ");
    ASSERT_NE(at, std::string::npos) << r.out;
    EXPECT_NEAR(std::stod(r.out.substr(at + 24)), 6000 + 1500 + 301, 1) << r.out;
    EXPECT_NE(r.out.find("heap allocations        0 during"), std::string::npos) << r.out;
}

TEST(Cli, HelpExitsZeroAndListsTheCommands) {
    const Result r = run("--help");
    EXPECT_EQ(r.code, 0) << r.out;
    for (const char* c : {"run", "compare", "sim-node", "bench", "exit codes"})
        EXPECT_NE(r.out.find(c), std::string::npos) << c;
    const Result rh = run("run --help");
    EXPECT_EQ(rh.code, 0) << rh.out;
    for (const char* o : {"--config", "--controller", "--kinematic", "--trajectory", "--duration", "--realtime",
                          "--seed", "--out", "--help"})
        EXPECT_NE(rh.out.find(o), std::string::npos) << o;
}

TEST(CliSignals, SigintIsAControlledStopWithExitZeroAndEveryRecordOnDisk) {
    const fs::path out = temp("sigint");
    const std::string script = std::string("sh -c '") + DDMR_EXE + " run --realtime --duration 30 --out " +
                               out.string() + " & pid=$!; sleep 1.5; kill -INT $pid; wait $pid; echo EXIT=$?'";
    const Result r = run_shell(script);
    EXPECT_NE(r.out.find("EXIT=0"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("safe at the end of the loop, reason stop_request"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("run->stopping (stop_request"), std::string::npos) << r.out;
    // Every record the cycle produced is in the file: rows = cycles run.
    const auto p = r.out.find("cycles run");
    ASSERT_NE(p, std::string::npos);
    const long cycles = std::stol(r.out.substr(p + 10));
    std::ifstream f(out / "telemetry.csv");
    long rows = -1;  // header
    for (std::string line; std::getline(f, line);) ++rows;
    EXPECT_EQ(rows, cycles);
    // the signal came while the loop ran (not at start-up): some cycles, not a rate (docs/hil.md
    // "Wall-clock bounds in the functional tests")
    EXPECT_GT(cycles, 100);
}

// SIGHUP (an SSH session dropping) is a controlled stop like SIGINT: ramp, drives stopped.
TEST(CliSignals, SighupIsAControlledStopAndTheDrivesAreStopped) {
    const fs::path out = temp("sighup");
    const std::string script = std::string("sh -c '") + DDMR_EXE + " run --realtime --duration 30 --out " +
                               out.string() + " & pid=$!; sleep 1.5; kill -HUP $pid; wait $pid; echo EXIT=$?'";
    const Result r = run_shell(script);
    EXPECT_NE(r.out.find("EXIT=0"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("safe at the end of the loop, reason stop_request"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("drives stop: CONFIRMED (right torque 0, left torque 0)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("stopping->safe (disabled"), std::string::npos) << r.out;
}

// A second signal no longer _Exit()s past the drives: it cuts the ramp short (no further cycle)
// and the drives' stop() runs at once. SIGINT twice, and SIGTERM then SIGQUIT (handled alike);
// 0.1 s apart (two pending SIGINTs are one), inside the 0.5 s ramp.
TEST(CliSignals, ASecondSignalCutsTheRampShortButNeverSkipsTheDrivesStop) {
    for (const char* sigs : {"-INT $pid; sleep 0.1; kill -INT $pid", "-TERM $pid; sleep 0.1; kill -QUIT $pid"}) {
        const fs::path out = temp("sigint2");
        const std::string script = std::string("sh -c '") + DDMR_EXE + " run --realtime --duration 30 --out " +
                                   out.string() + " & pid=$!; sleep 1.5; kill " + sigs + "; wait $pid; echo EXIT=$?'";
        const Result r = run_shell(script);
        EXPECT_NE(r.out.find("EXIT=0"), std::string::npos) << sigs << "\n" << r.out;
        EXPECT_NE(r.out.find("stopping at the end of the loop, reason stop_request"), std::string::npos) << sigs << "\n"
                                                                                                         << r.out;
        EXPECT_NE(r.out.find("drives stop: CONFIRMED (right torque 0, left torque 0)"), std::string::npos)
            << sigs << "\n"
            << r.out;
        EXPECT_NE(r.out.find("stopping->safe (disabled"), std::string::npos) << sigs << "\n" << r.out;
        EXPECT_TRUE(fs::exists(out / "summary.txt"));
    }
}

// The can0 first-motion examples, their drive side swapped for the simulated robot: they arm,
// creep along the line under the torque limit, stop along it at the duration's end and go safe.
TEST(CliExamples, TheCan0FirstMotionExamplesRunOnTheSimulatedRobot) {
    for (const char* name : {"odrive-can0.yaml", "cia402-zlac-can0.yaml"}) {
        const fs::path dir = temp(std::string("first-motion-") + name);
        fs::create_directories(dir);
        {
            std::ofstream f(dir / "c.yaml");
            f << "base: " DDMR_SOURCE_DIR "/config/" << name << "\nbackend: sim\nloop: {realtime: false}\n";
        }
        const Result r = run_shell(std::string(DDMR_EXE) + " run --config " + (dir / "c.yaml").string() + " --out " +
                                   (dir / "out").string() + "; echo EXIT=$?");
        EXPECT_NE(r.out.find("EXIT=0"), std::string::npos) << name << "\n" << r.out;
        EXPECT_NE(r.out.find("safe at the end of the loop, reason duration_end"), std::string::npos) << name << "\n"
                                                                                                     << r.out;
        EXPECT_NE(r.out.find("starts from rest"), std::string::npos) << name << "\n" << r.out;
        EXPECT_NE(r.out.find("saturated cycles        0"), std::string::npos) << name << "\n" << r.out;
        const auto p = r.out.find("peak torque");
        ASSERT_NE(p, std::string::npos) << r.out;
        EXPECT_LT(std::stod(r.out.substr(p + 11)), 4.0) << name << "\n" << r.out;
    }
}

// ... and as they are, on the robot: every start-up check of the configuration passes (the drives'
// torque limit, the bus budget, the motion limits, the start offset: exit 2 otherwise); only the
// interface is missing on this machine (exit 1 naming it).
TEST(CliExamples, TheCan0FirstMotionExamplesPassEveryStartUpCheck) {
    for (const char* name : {"odrive-can0.yaml", "cia402-zlac-can0.yaml"}) {
        const fs::path dir = temp(std::string("first-motion-can-") + name);
        fs::create_directories(dir);
        {
            std::ofstream f(dir / "c.yaml");
            f << "base: " DDMR_SOURCE_DIR "/config/" << name << "\ncan: {interface: nocan0}\n";
        }
        const Result r = run_shell(std::string(DDMR_EXE) + " run --config " + (dir / "c.yaml").string() + " --out " +
                                   (dir / "out").string() + " 2>&1; echo EXIT=$?");
        EXPECT_NE(r.out.find("nocan0: no such CAN interface"), std::string::npos) << name << "\n" << r.out;
        EXPECT_NE(r.out.find("EXIT=1"), std::string::npos) << name << "\n" << r.out;
    }
}
