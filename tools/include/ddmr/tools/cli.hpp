// ddmr/tools/cli.hpp — the `ddmr` command line: every verb, parsed by CLI11, every value checked.
//
//   ddmr run        the cascade on the simulated robot or on CAN drives (RunOptions)
//   ddmr compare    the study in simulation (CompareOptions, compare.hpp)
//   ddmr sim-node   the simulated robot behind emulated CAN drives (SimNodeOptions, sim_node_cli.hpp)
//   ddmr bench      micro | jitter | can (BenchOptions, bench.hpp)
//   ddmr check      the preflight on the CAN drives (CheckOptions, check_cli.hpp)
//   ddmr calibrate  umbmark | square: UMBmark's corrected wheel radii and track (calibrate.hpp)
//   ddmr config     the key table: `--list` (text), `--list --markdown` (docs/config.md)
//   ddmr teleop | send-path | echo   ROS 2 topics from the terminal (dds_cli.hpp, docs/ros2.md)
//   ddmr keys       a DDS Security keystore (keys_cli.hpp, docs/ros2.md "Security")
//
// One parser for all of them (tools/src/cli.cpp): subcommands, generated help (`ddmr --help`,
// `ddmr <command> --help`), options typed (an integer option refuses 2.7) and ranged, names of
// laws, trajectories and CAN protocols taken from the tables the configuration parser uses
// (app_config.hpp; the protocol table, drivers::protocol_names()). Every option of `ddmr run` also lives in
// the YAML file; the command line overrides it. Start-up only: allocates, never in the cycle.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddmr/bench/bench.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/calibrate.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/study/compare.hpp"
#include "ddmr/tools/check_cli.hpp"
#include "ddmr/tools/dds_cli.hpp"
#include "ddmr/tools/keys_cli.hpp"
#include "ddmr/tools/sim_node_cli.hpp"

namespace ddmr::tools {

// `ddmr run`: each given option overrides the configuration file.
struct RunOptions {
    std::string config_file;
    std::optional<fw::DynamicLaw> controller;
    std::optional<fw::KinematicLaw> kinematic;
    std::optional<std::string> trajectory;  // circle | eight | line | FILE.csv
    std::optional<double> duration_s;       // [s]
    std::optional<std::uint64_t> seed;
    std::optional<std::string> out_dir;
    bool realtime = false;
    std::optional<std::string> commands_file;  // --commands: the scripted live producer (docs/live.md)
};

// `ddmr config`: the key table (config_keys.hpp).
struct ConfigOptions {
    bool list = false;        // the only action today (also without the flag)
    bool markdown = false;    // docs/config.md
    std::string emit_header;  // --emit-header FILE: the parsed --config as a C++ header (board_header.hpp)
    std::string config_file;  // for --emit-header (default config/paper.yaml)
};

enum class Command { run, compare, sim_node, bench, check, config, calibrate, teleop, send_path, echo, keys };

struct CommandLine {
    Command command = Command::run;
    RunOptions run;
    study::CompareOptions compare;
    SimNodeOptions sim_node;
    bench::BenchOptions bench;
    CheckOptions check;
    ConfigOptions config;
    host::CalibrateOptions calibrate;
    TeleopOptions teleop;
    SendPathOptions send_path;
    EchoOptions echo;
    KeysOptions keys;
};

// Where the defaults live (the executable passes its shipped files' folders: host/paths.hpp).
struct CliDefaults {
    std::string config_dir;   // paper.yaml (run, compare, bench jitter), odrive-vcan.yaml (sim-node)
    std::string plot_script;  // compare's figures (study/plot_compare.py)
};

// What the parse decided: go on with `out` (exit_code < 0), or end now with `exit_code` after
// printing `text`: the help asked for (0, stdout) or what is wrong, naming the option,
// subcommand or value (2, stderr).
struct CliOutcome {
    int exit_code = -1;
    std::string text;
};

// `args` without the program name.
CliOutcome parse_command_line(const std::vector<std::string>& args, const CliDefaults& defaults, CommandLine& out);

// The options of `ddmr run` given on the command line, applied to the configuration.
void apply_overrides(const RunOptions& opt, host::AppConfig& cfg);

}  // namespace ddmr::tools
