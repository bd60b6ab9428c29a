// `ddmr check`'s command line: options land in CheckOptions, bad ones are exit 2 naming the
// option, and bad configurations are exit 2 before any socket is opened.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/tools/cli.hpp"
#include "run_shell.hpp"

using namespace ddmr::tools;

namespace {

CliOutcome parse(const std::string& line, CommandLine& out) {
    std::istringstream in(line);
    std::vector<std::string> v;
    for (std::string w; in >> w;) v.push_back(w);
    return parse_command_line(v, {"/cfg", "/study/plot_compare.py"}, out);
}

using Result = ddmr::test::ShellResult;
Result run(const std::string& args) { return ddmr::test::run_shell(std::string(DDMR_EXE) + " " + args); }

}  // namespace

TEST(CheckCli, OptionsLandTyped) {
    CommandLine cl;
    ASSERT_LT(parse("check", cl).exit_code, 0);
    EXPECT_EQ(cl.command, Command::check);
    EXPECT_EQ(cl.check.config_file, "/cfg/odrive-vcan.yaml");
    EXPECT_FALSE(cl.check.enable);
    EXPECT_DOUBLE_EQ(cl.check.listen_s, 2.0);
    EXPECT_DOUBLE_EQ(cl.check.turn_s, 10.0);
    ASSERT_LT(parse("check --config r.yaml --interface can1 --listen 5 --enable --rate 250 --hold 1 --turn-seconds 0 "
                    "--turn-min 0.25",
                    cl)
                  .exit_code,
              0);
    EXPECT_EQ(cl.check.config_file, "r.yaml");
    EXPECT_EQ(*cl.check.interface, "can1");
    EXPECT_DOUBLE_EQ(cl.check.listen_s, 5.0);
    EXPECT_TRUE(cl.check.enable);
    EXPECT_DOUBLE_EQ(cl.check.rate_hz, 250.0);
    EXPECT_DOUBLE_EQ(cl.check.hold_s, 1.0);
    EXPECT_DOUBLE_EQ(cl.check.turn_s, 0.0);
    EXPECT_DOUBLE_EQ(cl.check.turn_min_rad, 0.25);
}

TEST(CheckCli, BadOptionsAreExit2NamingThem) {
    for (const auto& [line, name] : std::vector<std::pair<std::string, std::string>>{
             {"check --listen 0.1", "--listen"},
             {"check --listen x", "--listen"},
             {"check --turn-seconds -1", "--turn-seconds"},
             {"check --turn-min 0", "--turn-min"},
             {"check --rate 5", "--rate"},
             {"check --interface abcdefghijklmnopq", "--interface"},
             {"check --bogus", "--bogus"},
         }) {
        CommandLine cl;
        const CliOutcome r = parse(line, cl);
        EXPECT_EQ(r.exit_code, 2) << line;
        EXPECT_NE(r.text.find(name), std::string::npos) << line << ": " << r.text;
    }
}

TEST(CheckCli, HelpNamesThePhasesAndExitCodes) {
    CommandLine cl;
    const CliOutcome r = parse("check --help", cl);
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_NE(r.text.find("--enable"), std::string::npos);
    EXPECT_NE(r.text.find("listens only"), std::string::npos);
    EXPECT_NE(r.text.find("2 bad input"), std::string::npos);
}

TEST(CheckExe, BadConfigurationIsExit2BeforeAnySocket) {
    const Result missing = run("check --config /nonexistent/robot.yaml");
    EXPECT_EQ(missing.code, 2) << missing.out;
    EXPECT_NE(missing.out.find("/nonexistent/robot.yaml"), std::string::npos) << missing.out;
    // paper.yaml has no can: section
    const Result nocan = run(std::string("check --config ") + DDMR_SOURCE_DIR + "/config/paper.yaml");
    EXPECT_EQ(nocan.code, 2) << nocan.out;
    EXPECT_NE(nocan.out.find("can: missing"), std::string::npos) << nocan.out;
    // a key of the can: section out of range
    const auto dir = std::filesystem::temp_directory_path() / "ddmr_check_cli";
    std::filesystem::create_directories(dir);
    const auto bad = dir / "bad.yaml";
    std::ofstream(bad) << "base: " << DDMR_SOURCE_DIR
                       << "/config/odrive-vcan.yaml\ncan:\n  wheels:\n    right: {node_id: 99}\n";
    const Result range = run("check --config " + bad.string());
    EXPECT_EQ(range.code, 2) << range.out;
    EXPECT_NE(range.out.find("node_id"), std::string::npos) << range.out;
    EXPECT_EQ(range.out.find("listening"), std::string::npos) << range.out;  // nothing opened
}
