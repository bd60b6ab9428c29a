// The command line in-process (tools/cli.hpp): every verb's options land in their structs, typed
// and ranged; bad input is exit code 2 with a message naming the option; help is generated and
// exit code 0. (The executable's exit codes and "nothing ran": cli_test.cpp.)
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ddmr/tools/cli.hpp"

using namespace ddmr;
using namespace ddmr::tools;
using namespace ddmr::host;
using namespace ddmr::study;
using namespace ddmr::bench;

namespace {

std::vector<std::string> split(const std::string& line) {
    std::istringstream in(line);
    std::vector<std::string> v;
    for (std::string w; in >> w;) v.push_back(w);
    return v;
}

const CliDefaults kDefaults{"/cfg", "/study/plot_compare.py"};

CliOutcome parse(const std::string& line, CommandLine& out) { return parse_command_line(split(line), kDefaults, out); }

CommandLine parsed(const std::string& line) {
    CommandLine cl;
    const CliOutcome r = parse(line, cl);
    EXPECT_LT(r.exit_code, 0) << line << ": " << r.text;
    return cl;
}

}  // namespace

TEST(CliParse, RunOptionsLandTyped) {
    const CommandLine d = parsed("run");
    EXPECT_EQ(d.command, Command::run);
    EXPECT_EQ(d.run.config_file, "/cfg/paper.yaml");
    EXPECT_FALSE(d.run.controller || d.run.kinematic || d.run.trajectory || d.run.duration_s || d.run.seed ||
                 d.run.out_dir);
    EXPECT_FALSE(d.run.realtime);

    const CommandLine c = parsed(
        "run --config my.yaml --controller lsm --kinematic pursuit --trajectory path.csv "
        "--duration 2.5 --seed 7 --out o --realtime");
    EXPECT_EQ(c.run.config_file, "my.yaml");
    EXPECT_EQ(c.run.controller, fw::DynamicLaw::lsm);
    EXPECT_EQ(c.run.kinematic, fw::KinematicLaw::pursuit);
    EXPECT_EQ(c.run.trajectory, "path.csv");
    EXPECT_EQ(c.run.duration_s, 2.5);
    EXPECT_EQ(c.run.seed, 7u);
    EXPECT_EQ(c.run.out_dir, "o");
    EXPECT_TRUE(c.run.realtime);

    AppConfig cfg;
    apply_overrides(c.run, cfg);
    EXPECT_EQ(cfg.dynamic_law, fw::DynamicLaw::lsm);
    EXPECT_EQ(cfg.kinematic_law, fw::KinematicLaw::pursuit);
    EXPECT_EQ(cfg.trajectory.type, TrajectoryType::waypoints);
    EXPECT_EQ(cfg.trajectory.waypoints_file, "path.csv");
    EXPECT_EQ(cfg.duration_s, 2.5);
    EXPECT_EQ(cfg.plant.seed, 7u);
    EXPECT_EQ(cfg.out_dir, "o");
    EXPECT_TRUE(cfg.realtime);
    apply_overrides(parsed("run --trajectory eight").run, cfg);
    EXPECT_EQ(cfg.trajectory.type, TrajectoryType::eight);
}

// The command line takes the law names from the configuration's table, every one of them.
TEST(CliParse, LawNamesAreTheConfigurationTable) {
    for (const NamedValue<fw::DynamicLaw>& n : kDynamicLawNames)
        EXPECT_EQ(parsed(std::string("run --controller ") + n.name).run.controller, n.value) << n.name;
    for (const NamedValue<fw::KinematicLaw>& n : kKinematicLawNames)
        EXPECT_EQ(parsed(std::string("run --kinematic ") + n.name).run.kinematic, n.value) << n.name;
    CommandLine cl;
    const CliOutcome r = parse("run --help", cl);
    EXPECT_NE(r.text.find("lsm | tsm | 2tsm | pi"), std::string::npos) << r.text;
    EXPECT_NE(r.text.find("pursuit | kanayama"), std::string::npos) << r.text;
}

TEST(CliParse, SimNodeOptionsAndFaultSwitches) {
    const CommandLine d = parsed("sim-node");
    EXPECT_EQ(d.command, Command::sim_node);
    EXPECT_EQ(d.sim_node.config_file, "/cfg/odrive-vcan.yaml");
    EXPECT_FALSE(d.sim_node.protocol);
    EXPECT_EQ(d.sim_node.log_every, 1);
    EXPECT_TRUE(d.sim_node.faults.drop_feedback_only);

    const CommandLine c = parsed(
        "sim-node --config c.yaml --protocol cia402 --interface vcan1 --rate 500 --duration 3 --out o --log-every 4 "
        "--drop-share 0.25 --drop-any --delay-ms 5 --stop-answering-at 9 --drive-error-at 3.5:left --die-at 8 --seed "
        "42");
    const SimNodeOptions& s = c.sim_node;
    EXPECT_EQ(s.config_file, "c.yaml");
    EXPECT_EQ(s.protocol, std::optional<std::string>("cia402"));
    EXPECT_EQ(s.interface, "vcan1");
    EXPECT_EQ(s.rate_hz, 500.0);
    EXPECT_EQ(s.duration_s, 3.0);
    EXPECT_EQ(s.out_dir, "o");
    EXPECT_EQ(s.log_every, 4);
    EXPECT_EQ(s.faults.drop_share, 0.25);
    EXPECT_FALSE(s.faults.drop_feedback_only);
    EXPECT_DOUBLE_EQ(s.faults.delay_s, 0.005);
    EXPECT_EQ(s.faults.stop_answering_at_s, 9.0);
    EXPECT_EQ(s.faults.drive_error_at_s, 3.5);
    EXPECT_EQ(s.faults.drive_error_wheel, 1);
    EXPECT_EQ(s.die_at_s, 8.0);
    EXPECT_EQ(s.faults.seed, 42u);

    const CommandLine r = parsed("sim-node --protocol odrive --drive-error-at 2");
    EXPECT_EQ(r.sim_node.protocol, std::optional<std::string>("odrive"));
    EXPECT_EQ(r.sim_node.faults.drive_error_at_s, 2.0);
    EXPECT_EQ(r.sim_node.faults.drive_error_wheel, 0);  // right
}

TEST(CliParse, CompareAndBenchOptions) {
    const CommandLine c = parsed("compare --config b.yaml --out o --duration 4 --jobs 3 --no-figures");
    EXPECT_EQ(c.command, Command::compare);
    EXPECT_EQ(c.compare.config_file, "b.yaml");
    EXPECT_EQ(c.compare.out_dir, "o");
    EXPECT_EQ(c.compare.duration_s, 4.0);
    EXPECT_EQ(c.compare.jobs, 3);
    EXPECT_FALSE(c.compare.figures);
    EXPECT_EQ(c.compare.plot_script, "/study/plot_compare.py");
    EXPECT_TRUE(parsed("compare").compare.figures);

    const CommandLine j = parsed(
        "bench jitter --rate 1000,2000 --seconds 2 --slices 4 --priority 0 --cpu 1 "
        "--cyclictest /x/ct --out o");
    EXPECT_EQ(j.command, Command::bench);
    EXPECT_EQ(j.bench.which, Benchmark::jitter);
    EXPECT_EQ(j.bench.jitter.rates, (std::vector<double>{1000.0, 2000.0}));
    EXPECT_EQ(j.bench.jitter.seconds, 2.0);
    EXPECT_EQ(j.bench.jitter.slices, 4);
    EXPECT_EQ(j.bench.jitter.priority, 0);
    EXPECT_EQ(j.bench.jitter.cpu, 1);
    EXPECT_EQ(j.bench.jitter.config, "/cfg/paper.yaml");
    EXPECT_EQ(j.bench.jitter.cyclictest, "/x/ct");
    EXPECT_EQ(j.bench.jitter.out, "o");
    EXPECT_EQ(parsed("bench jitter").bench.jitter.rates, (std::vector<double>{1000.0, 2000.0, 5000.0}));

    const CommandLine k = parsed(
        "bench can --config c.yaml --seconds 5 --rate 250 --priority 60 --node-priority 90 "
        "--node-rate 1000 --no-sim-node --out o");
    EXPECT_EQ(k.bench.which, Benchmark::can);
    EXPECT_EQ(k.bench.can.config, "c.yaml");
    EXPECT_EQ(k.bench.can.seconds, 5.0);
    EXPECT_EQ(k.bench.can.rate_hz, 250.0);
    EXPECT_EQ(k.bench.can.priority, 60);
    EXPECT_EQ(k.bench.can.node_priority, 90);
    EXPECT_EQ(k.bench.can.node_rate_hz, 1000.0);
    EXPECT_FALSE(k.bench.can.sim_node);
    EXPECT_EQ(k.bench.can.out, "o");

    // micro: everything from the first argument it does not know on goes to Google Benchmark.
    const CommandLine m = parsed("bench micro --benchmark_filter=Dynamic --benchmark_repetitions=5");
    EXPECT_EQ(m.bench.which, Benchmark::micro);
    EXPECT_EQ(m.bench.micro_args,
              (std::vector<std::string>{"--benchmark_filter=Dynamic", "--benchmark_repetitions=5"}));
    EXPECT_TRUE(parsed("bench micro").bench.micro_args.empty());
}

TEST(CliParse, BenchJitterDdsTraffic) {
    // The --dds-* options need --dds-traffic, are range-checked, and a build without the DDS
    // interface refuses --dds-traffic itself.
    CommandLine cl;
    const CliOutcome lone = parse("bench jitter --dds-domain 7", cl);
    EXPECT_EQ(lone.exit_code, 2);
    EXPECT_NE(lone.text.find("--dds-domain requires --dds-traffic"), std::string::npos) << lone.text;
#if DDMR_HAVE_DDS
    const CommandLine j = parsed("bench jitter --dds-traffic --dds-cmd-rate 500 --dds-path-rate 0 --dds-domain 7");
    EXPECT_TRUE(j.bench.jitter.dds_traffic);
    EXPECT_EQ(j.bench.jitter.dds_cmd_hz, 500.0);
    EXPECT_EQ(j.bench.jitter.dds_path_hz, 0.0);
    EXPECT_EQ(j.bench.jitter.dds_domain, 7);
    EXPECT_EQ(j.bench.jitter.config, "/cfg/live-dds.yaml") << "the live configuration unless --config";
    EXPECT_EQ(parsed("bench jitter --dds-traffic --config x.yaml").bench.jitter.config, "x.yaml");
    EXPECT_FALSE(parsed("bench jitter").bench.jitter.dds_traffic);
    for (const char* bad :
         {"bench jitter --dds-traffic --dds-domain 233", "bench jitter --dds-traffic --dds-cmd-rate 0",
          "bench jitter --dds-traffic --dds-path-rate 51"}) {
        const CliOutcome r = parse(bad, cl);
        EXPECT_EQ(r.exit_code, 2) << bad;
        EXPECT_NE(r.text.find("is not in"), std::string::npos) << r.text;
    }
#else
    const CliOutcome r = parse("bench jitter --dds-traffic", cl);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.text.find("built without the DDS interface"), std::string::npos) << r.text;
#endif
}

TEST(CliParse, ARepeatedOptionTakesTheLastValue) {
    EXPECT_EQ(parsed("run --seed 1 --seed 2").run.seed, 2u);
    EXPECT_EQ(parsed("sim-node --rate 100 --rate 200").sim_node.rate_hz, 200.0);
    // a list option too: the last list, not the union of both
    EXPECT_EQ(parsed("bench jitter --rate 1000 --rate 2000,5000").bench.jitter.rates,
              (std::vector<double>{2000.0, 5000.0}));
}

TEST(CliParse, HelpAsACommandIsTheHelpOfTheCommandAfterIt) {
    CommandLine cl;
    const CliOutcome all = parse("help", cl);
    EXPECT_EQ(all.exit_code, 0);
    EXPECT_NE(all.text.find("sim-node"), std::string::npos) << all.text;
    const CliOutcome run = parse("help run", cl);
    EXPECT_EQ(run.exit_code, 0);
    EXPECT_NE(run.text.find("--controller"), std::string::npos) << run.text;
}

struct Refused {
    const char* line;
    const char* expect;  // in the message
};

class CliParseRefuses : public ::testing::TestWithParam<Refused> {};

TEST_P(CliParseRefuses, WithExitCodeTwoNamingIt) {
    CommandLine cl;
    const CliOutcome r = parse(GetParam().line, cl);
    EXPECT_EQ(r.exit_code, 2) << r.text;
    EXPECT_NE(r.text.find(GetParam().expect), std::string::npos) << r.text;
}

INSTANTIATE_TEST_SUITE_P(
    IntegerGivenAFraction, CliParseRefuses,
    ::testing::Values(Refused{"sim-node --log-every 2.7", "ddmr sim-node: --log-every: '2.7' is not an integer"},
                      Refused{"sim-node --seed 2.7", "--seed: '2.7' is not an integer"},
                      Refused{"run --seed 1e3", "--seed: '1e3' is not an integer"},
                      Refused{"compare --jobs 2.7", "ddmr compare: --jobs: '2.7' is not an integer"},
                      Refused{"bench jitter --slices 2.7", "ddmr bench jitter: --slices: '2.7' is not an integer"},
                      Refused{"bench jitter --priority 2.7", "--priority: '2.7' is not an integer"},
                      Refused{"bench jitter --cpu 2.7", "--cpu: '2.7' is not an integer"},
                      Refused{"bench can --config c --priority 2.7",
                              "ddmr bench can: --priority: '2.7' is not an integer"},
                      Refused{"bench can --config c --node-priority 2.7", "--node-priority: '2.7' is not an integer"}));

INSTANTIATE_TEST_SUITE_P(
    OutOfRange, CliParseRefuses,
    ::testing::Values(
        Refused{"run --duration 0", "--duration: 0 is not in (0, 86400]"},
        Refused{"run --duration 86401", "--duration: 86401 is not in (0, 86400]"},
        Refused{"run --duration nan", "--duration: 'nan' is not a number"},
        Refused{"run --duration inf", "--duration: 'inf' is not a number"},
        Refused{"run --seed 99999999999999999999",
                "--seed: 99999999999999999999 is out of range [0, 9223372036854775807]"},
        Refused{"sim-node --log-every 0", "--log-every: 0 is not in [1, 1000000]"},
        Refused{"sim-node --rate 0.5", "--rate: 0.5 is not in [1, 50000]"},
        Refused{"sim-node --drop-share 1.5", "--drop-share: 1.5 is not in [0, 1]"},
        Refused{"sim-node --delay-ms -1", "--delay-ms: -1 is not in [0, 1000]"},
        Refused{"sim-node --die-at -1", "--die-at: -1 is not in [0, 86400]"},
        Refused{"sim-node --drive-error-at -1:left", "--drive-error-at: -1 is not in [0, 86400]"},
        Refused{"sim-node --drive-error-at 3:middle", "--drive-error-at: '3:middle': the wheel must be right or left"},
        Refused{"sim-node --interface abcdefghijklmnop", "--interface: 'abcdefghijklmnop' must be 1 to 15 characters"},
        Refused{"sim-node --protocol canopen", "--protocol: 'canopen' is not one of odrive, cia402"},
        Refused{"compare --jobs 257", "--jobs: 257 is not in [1, 256]"},
        Refused{"compare --duration 3601", "--duration: 3601 is not in (0, 3600]"},
        Refused{"bench jitter --rate 20000", "--rate: 20000 is not in [1, 10000]"},
        Refused{"bench jitter --rate 1000,3000", "--rate: 3000: the period 1e6/rate must be a whole number"},
        Refused{"bench jitter --priority 100", "--priority: 100 is not in [0, 99]"},
        Refused{"bench can --config c --seconds 0", "--seconds: 0 is not in [0.01, 86400]"},
        Refused{"bench can --config c --node-rate 60000", "--node-rate: 60000 is not in [1, 50000]"}));

INSTANTIATE_TEST_SUITE_P(
    UnknownOrMissing, CliParseRefuses,
    ::testing::Values(Refused{"",
                              "ddmr: a command is needed: run, compare, sim-node, bench, check, config, calibrate, "
                              "teleop, send-path, echo or keys"},
                      Refused{"fly",
                              "ddmr: unknown command 'fly' (run, compare, sim-node, bench, check, config, calibrate, "
                              "teleop, send-path, echo or keys)"},
                      Refused{"bench", "ddmr bench: a benchmark is needed: micro, jitter or can"},
                      Refused{"bench fly", "ddmr bench: unknown command 'fly' (micro, jitter or can)"},
                      Refused{"run --speed 3", "ddmr run: unknown option '--speed'"},
                      Refused{"sim-node --drop 0.1", "ddmr sim-node: unknown option '--drop'"},
                      Refused{"compare --figures", "ddmr compare: unknown option '--figures'"},
                      Refused{"bench jitter --config", "ddmr bench jitter: --config: 1 required FILE missing"},
                      Refused{"bench can", "ddmr bench can: --config is required"},
                      Refused{"run --controller", "--controller: 1 required NAME missing"},
                      Refused{"run extra", "ddmr run: unexpected argument 'extra'"},
                      Refused{"bench jitter --rate 1000,,2000", "--rate: '' is not a number"},
                      Refused{"run --out", "--out: 1 required DIR missing"}));

// Help is generated from the options themselves: each command's lists every option it has.
TEST(CliParse, HelpIsGeneratedForEveryCommand) {
    const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
        {"--help", {"Subcommands:", "run", "compare", "sim-node", "bench", "exit codes"}},
        {"run --help",
         {"Usage: ddmr run", "--config", "--controller", "--kinematic", "--trajectory", "--duration", "--realtime",
          "--seed", "--out", "(0, 86400]"}},
        {"compare -h", {"Usage: ddmr compare", "--config", "--out", "--duration", "--jobs", "--no-figures"}},
        {"sim-node --help",
         {"Usage: ddmr sim-node", "--config", "--protocol", "odrive | cia402", "--interface", "--rate", "--duration",
          "--out", "--log-every", "Fault switches", "--drop-share", "--drop-any", "--delay-ms", "--stop-answering-at",
          "--drive-error-at", "--die-at", "--seed"}},
        {"bench --help", {"Usage: ddmr bench", "micro", "jitter", "can"}},
        {"bench jitter --help",
         {"Usage: ddmr bench jitter", "--rate", "--seconds", "--slices", "--priority", "--cpu", "--config",
          "--cyclictest", "--out", "=1000,2000,5000"}},
        {"bench can --help",
         {"Usage: ddmr bench can", "--config", "REQUIRED", "--seconds", "--rate", "--priority", "--node-priority",
          "--node-rate", "--no-sim-node", "--out"}},
        {"bench micro --help", {"Usage: ddmr bench micro", "Google Benchmark"}},
    };
    for (const auto& [line, expect] : cases) {
        CommandLine cl;
        const CliOutcome r = parse(line, cl);
        EXPECT_EQ(r.exit_code, 0) << line << ": " << r.text;
        for (const std::string& e : expect)
            EXPECT_NE(r.text.find(e), std::string::npos) << line << ": " << e << "\n" << r.text;
    }
}
