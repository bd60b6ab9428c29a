// The live interface's application side (host/live.hpp, docs/live.md): the commands file of
// `ddmr run --commands` (every bad row named, exit 2), a whole live run in-process through the
// scripted producer thread (armed from the disarmed wait, a path, velocity commands, a stop), the
// configuration's checks of live.enabled.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/io.hpp"
#include "ddmr/host/live.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "run_shell.hpp"

using namespace ddmr;
namespace fs = std::filesystem;

namespace {
fs::path temp(const std::string& name) {
    const fs::path p = fs::temp_directory_path() / ("ddmr_live_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}
void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
std::string error_of(const std::string& text, const std::string& dir = ".") {
    try {
        host::parse_live_script(text, "c.csv", dir);
    } catch (const host::InputError& e) {
        return e.what();
    }
    return "";
}
const std::string kLive = std::string(DDMR_SOURCE_DIR) + "/config/live.yaml";
}  // namespace

TEST(LiveScript, ParsesEveryKind) {
    const fs::path dir = temp("parse");
    write(dir / "p.csv", "x,y\n0,0\n1,0\n2,1\n");
    const auto rows = host::parse_live_script(
        "# comment\ntime_s, kind, values\n0, arm\n0.5, velocity, 0.5, -0.1  # note\n\n1, path, p.csv\n2, stop\n3, "
        "estop\n4, reset\n",
        "c.csv", dir.string());
    ASSERT_EQ(rows.size(), 6u);
    EXPECT_EQ(rows[0].kind, host::ScriptRow::Kind::op);
    EXPECT_EQ(rows[0].action, fw::OperatorAction::arm);
    EXPECT_EQ(rows[1].kind, host::ScriptRow::Kind::velocity);
    EXPECT_EQ(rows[1].v_m_s, 0.5);
    EXPECT_EQ(rows[1].w_rad_s, -0.1);
    EXPECT_EQ(rows[1].row, 4);
    EXPECT_EQ(rows[2].kind, host::ScriptRow::Kind::path);
    ASSERT_EQ(rows[2].path.size(), 3u);
    EXPECT_EQ(rows[2].path[2].y_m, 1.0);
    EXPECT_EQ(rows[5].action, fw::OperatorAction::reset);
}

TEST(LiveScript, EveryBadRowIsNamed) {
    EXPECT_NE(error_of("0, arm\nsoon, stop\n").find("c.csv: row 2: time 'soon' is not a number"), std::string::npos);
    EXPECT_NE(error_of("0, arm\n0, fly\n").find("row 2: unknown kind 'fly'"), std::string::npos);
    EXPECT_NE(error_of("1, arm\n0.5, stop\n").find("row 2: time 0.5 s is before the previous row's"),
              std::string::npos);
    EXPECT_NE(error_of("0, velocity, 1\n").find("row 1: velocity takes \"time_s, velocity, v_m_s, omega_rad_s\""),
              std::string::npos);
    EXPECT_NE(error_of("0, velocity, 1, x\n").find("row 1: omega 'x' is not a finite number"), std::string::npos);
    EXPECT_NE(error_of("0, velocity, nan, 0\n").find("row 1: v 'nan' is not a finite number"), std::string::npos);
    EXPECT_NE(error_of("0, arm, now\n").find("row 1: arm takes"), std::string::npos);
    EXPECT_NE(error_of("0\n").find("row 1: expected"), std::string::npos);
    EXPECT_NE(error_of("0, path, /nonexistent/p.csv\n").find("row 1: "), std::string::npos);
}

TEST(LiveScript, ARunOnTheScriptedProducerArmsDrivesFollowsAPathAndStops) {
    const fs::path dir = temp("run");
    write(dir / "p.csv", "x,y\n0,0\n1,0.2\n2,0.8\n");
    write(dir / "c.csv",
          "0, arm\n0.5, path, p.csv\n3, reset\n9, velocity, 0.4, 0.1\n10, velocity, 3.0, 0.1\n11, velocity, 0.4, 0.1\n"
          "14, stop\n");
    host::AppConfig cfg = host::load_app_config(kLive);
    cfg.live_commands_file = (dir / "c.csv").string();
    cfg.out_dir = (dir / "out").string();
    cfg.telemetry = false;
    cfg.duration_s = 30.0;
    const host::RunResult r = host::run(cfg);
    ASSERT_TRUE(r.live);
    EXPECT_TRUE(r.live_armed);
    EXPECT_EQ(r.state, fw::SupervisorState::safe);
    EXPECT_EQ(r.fault, fw::FaultReason::stop_request);  // the operator's stop
    EXPECT_LT(r.exec.cycles, 30000u);                   // ended by it, not by the duration
    EXPECT_GT(r.exec.cycles, 14000u);
    EXPECT_TRUE(r.stop.confirmed);
    std::string log;
    for (const std::string& l : r.live_log) log += l + "\n";
    EXPECT_NE(log.find("operator_accepted arm"), std::string::npos) << log;
    EXPECT_NE(log.find("path of 3 points posted"), std::string::npos) << log;
    EXPECT_NE(log.find("path_accepted path 1"), std::string::npos) << log;
    EXPECT_NE(log.find("path_aborted path 1 (superseded_by_velocity)"), std::string::npos)
        << log;  // the newest input wins
    EXPECT_NE(log.find("operator_refused reset (not_latched)"), std::string::npos) << log;
    EXPECT_NE(log.find("velocity_clamped"), std::string::npos) << log;
    EXPECT_NE(log.find("operator_accepted stop"), std::string::npos) << log;
    EXPECT_NE(r.live_counters.find("velocity commands 3 taken (1 clamped"), std::string::npos) << r.live_counters;
    const std::string summary = host::format_summary(cfg, r);
    EXPECT_NE(summary.find("on live inputs"), std::string::npos) << summary;
    EXPECT_NE(summary.find("live inputs             velocity commands"), std::string::npos) << summary;
}

TEST(LiveScript, WithoutAnArmTheDrivesNeverStart) {
    const fs::path dir = temp("noarm");
    write(dir / "c.csv", "0, reset\n0, velocity, 0.5, 0\n");
    host::AppConfig cfg = host::load_app_config(kLive);
    cfg.live_commands_file = (dir / "c.csv").string();
    cfg.telemetry = false;
    const host::RunResult r = host::run(cfg);
    EXPECT_FALSE(r.live_armed);
    EXPECT_FALSE(r.stop_ran);  // never started: nothing to stop
    EXPECT_EQ(r.exec.cycles, 0u);
    EXPECT_EQ(r.state, fw::SupervisorState::safe);
    ASSERT_FALSE(r.live_log.empty());
    EXPECT_NE(r.live_log[0].find("operator_refused reset (not_latched)"), std::string::npos) << r.live_log[0];
    EXPECT_NE(host::format_summary(cfg, r).find("NEVER ARMED"), std::string::npos);
}

TEST(LiveScript, ADisarmedStartArmedByALaterRowIsRefusedNotWaitedForEver) {
    // Rows after t = 0 play on the loop's clock, which starts only once armed: refused at start.
    const fs::path dir = temp("latearm");
    write(dir / "c.csv", "0, velocity, 0.2, 0\n1.5, arm\n");
    host::AppConfig cfg = host::load_app_config(kLive);
    cfg.live_commands_file = (dir / "c.csv").string();
    cfg.telemetry = false;
    try {
        (void)host::run(cfg);
        ADD_FAILURE() << "a run armed at t = 1.5 s with a disarmed start was not refused";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("c.csv: row 2: arm at t = 1.5 s"), std::string::npos) << e.what();
    }
}

TEST(LiveScript, TheConfigurationRefusesALiveReferenceWithoutLimitsOrWithATorqueRampStop) {
    const auto error = [](const std::string& yaml) {
        try {
            host::parse_app_config(YAML::Load(yaml), "l.yaml");
        } catch (const settings::ConfigError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string limits =
        "limits: {v_m_s: 1, omega_rad_s: 1, accel_m_s2: 0.5, alpha_rad_s2: 1, jerk_m_s3: 1, angular_jerk_rad_s3: 2}\n";
    EXPECT_NE(error("live: {enabled: true}\nsupervisor: {stop_mode: decelerate}\n").find("limits.v_m_s = 0"),
              std::string::npos);
    EXPECT_NE(error("live: {enabled: true}\n" + limits).find("stop_mode is torque_ramp"), std::string::npos);
    EXPECT_NE(error("live: {enabled: true, path_speed_m_s: 2}\nsupervisor: {stop_mode: decelerate}\n" + limits)
                  .find("live.path_speed_m_s"),
              std::string::npos);
    EXPECT_NE(error("live: {enabled: true, command_timeout_s: 0}\n").find("live.command_timeout_s"), std::string::npos);
    EXPECT_EQ(error("live: {enabled: true}\nsupervisor: {stop_mode: decelerate}\n" + limits), "");
}

TEST(LiveScript, TheCommandLineRefusesABadCommandsFileWithExitCode2) {
    const fs::path dir = temp("cli");
    write(dir / "bad.csv", "0, arm\n1, velocity, fast, 0\n");
    const auto r = test::run_shell(std::string(DDMR_EXE) + " run --config " + kLive + " --commands " +
                                   (dir / "bad.csv").string() + " --out " + (dir / "o").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("bad.csv: row 2: v 'fast' is not a finite number"), std::string::npos) << r.out;
    const auto r2 = test::run_shell(std::string(DDMR_EXE) + " run --commands " + (dir / "bad.csv").string() +
                                    " --out " + (dir / "o").string());
    EXPECT_EQ(r2.code, 2) << r2.out;
    EXPECT_NE(r2.out.find("needs live.enabled: true"), std::string::npos) << r2.out;
}
