// `ddmr config --emit-header` (host/src/board_header.cpp): the header the board images bake in.
//
// The header of config/paper.yaml is generated at build time by this build's ddmr (as the board
// build does) and included here: a run made from its values alone, the way boards/mps2-an500/
// main.cpp makes it, must give bit for bit the figures of host::run() on the parsed file — any
// field emitted wrong (or left out) would show. And what a board does not build is refused.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/host/board_header.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/sim/sim_drives.hpp"
#include "ddmr_scenario.hpp"

namespace {

using namespace ddmr;
namespace sc = ddmr::scenario;

const std::string kPaper = std::string(DDMR_SOURCE_DIR) + "/config/paper.yaml";

std::uint64_t bits(double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

TEST(BoardHeader, ARunFromTheHeaderAloneIsTheHostRunBitForBit) {
    // As boards/mps2-an500/main.cpp: every value from ddmr_scenario.hpp.
    const fw::Model model(sc::kModel);
    ASSERT_EQ(sc::kTrajectory, sc::Trajectory::circle);
    const fw::CircleTrajectory traj(sc::kCircle[0], sc::kCircle[1], sc::kCircle[2], sc::kCircle[3], sc::kCircle[4]);
    const fw::KinematicController kin(sc::kKinematicLaw, sc::kKinematicGains);
    fw::DynamicController dyn(sc::kDynamicLaw, model, sc::kDynamicGains);
    sim::SimRobot robot(sc::kPlant, sc::kSensors);
    sim::SimWheelDrives drives(robot);
    sim::LockStepClock clock;
    fw::Cycle cycle(sc::kCycle, model, drives, traj, kin, dyn, nullptr, nullptr);
    fw::ExecutiveConfig ec;
    ec.max_cycles = sc::kCycles;
    ec.overrun_budget = sc::kOverrunBudget;
    cycle.arming();
    ASSERT_TRUE(drives.start().ok);
    ASSERT_TRUE(cycle.begin(clock.now_ns()));
    ec.start_ns = clock.now_ns();
    const fw::ExecutiveStats st = fw::run_fixed_rate(clock, cycle, ec);

    host::AppConfig cfg = host::load_app_config(kPaper);
    cfg.telemetry = false;
    const host::RunResult host = host::run(cfg);
    const fw::RunMetrics& a = cycle.metrics();
    const fw::RunMetrics& b = host.metrics;
    EXPECT_EQ(st.cycles, host.exec.cycles);
    EXPECT_EQ(st.cycles, 40000u);
    EXPECT_EQ(cycle.state(), host.state);
    EXPECT_EQ(bits(a.best_rms_distance()), bits(b.best_rms_distance()));
    EXPECT_EQ(bits(a.best_max_distance()), bits(b.best_max_distance()));
    EXPECT_EQ(bits(a.tv_per_s()), bits(b.tv_per_s()));
    EXPECT_EQ(bits(a.peak_torque_nm), bits(b.peak_torque_nm));
    EXPECT_EQ(bits(a.rms(a.ev_true)), bits(b.rms(b.ev_true)));
    EXPECT_EQ(a.saturated_cycles, b.saturated_cycles);
    // The resolved start pose (initial_pose left out of paper.yaml), exactly.
    EXPECT_EQ(bits(sc::kCycle.initial_pose.theta_rad), bits(M_PI / 3.0));
    EXPECT_EQ(bits(sc::kPlant.initial_pose.x_m), bits(4.5));
}

host::AppConfig paper() { return host::load_app_config(kPaper); }

void expect_refused(const host::AppConfig& cfg, const char* naming) {
    try {
        (void)host::format_board_header(cfg);
        ADD_FAILURE() << "not refused (expected a message naming " << naming << ")";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find(naming), std::string::npos) << e.what();
    }
}

TEST(BoardHeader, RefusesWhatABoardDoesNotBuild) {
    host::AppConfig c = paper();
    c.backend = "can";
    expect_refused(c, "backend");
    c = paper();
    c.trajectory.type = host::TrajectoryType::waypoints;
    expect_refused(c, "waypoints");
    c = paper();
    c.reference.start_from_rest = true;
    expect_refused(c, "start_from_rest");
    c = paper();
    c.sensors.feedback_delay_s = 1.0;  // the plant's own refusal, with the host's message
    try {
        (void)host::format_board_header(c);
        ADD_FAILURE() << "a delay beyond the delay line was not refused";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("feedback delay"), std::string::npos) << e.what();
    }
}

TEST(BoardHeader, EmitWritesTheFileWholeOrNotAtAll) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ddmr_board_header_test";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string out = (dir / "scenario.hpp").string();
    EXPECT_EQ(host::emit_board_header(kPaper, out), 0);
    std::ifstream f(out);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("inline constexpr std::uint64_t kCycles = 40000ull;"), std::string::npos);
    EXPECT_NE(text.find(".theta_rad = 1.0471975511965976"), std::string::npos);
    // Bad input: exit code 2, nothing written.
    const std::string bad = (dir / "bad.hpp").string();
    EXPECT_EQ(host::emit_board_header((dir / "missing.yaml").string(), bad), 2);
    EXPECT_FALSE(std::filesystem::exists(bad));
    EXPECT_EQ(host::emit_board_header(kPaper, (dir / "no" / "such" / "dir.hpp").string()), 2);
    std::filesystem::remove_all(dir);
}

}  // namespace
