#include "ddmr/tools/cli.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace ddmr::tools {

double number_arg(const std::string& opt, const std::string& v, double lo, double hi) {
    double d = 0.0;
    auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
    if (ec != std::errc() || p != v.data() + v.size() || !std::isfinite(d))
        throw UsageError(opt + " '" + v + "': not a number");
    if (d < lo || d > hi)
        throw UsageError(opt + " " + v + ": must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return d;
}

namespace {
double parse_number(const std::string& opt, const std::string& v) {
    return number_arg(opt, v, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
}
long long parse_int(const std::string& opt, const std::string& v) {
    long long n = 0;
    auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
    if (ec != std::errc() || p != v.data() + v.size()) throw UsageError(opt + " '" + v + "': not an integer");
    return n;
}
bool ends_with(const std::string& s, const std::string& suf) {
    return s.size() >= suf.size() && s.compare(s.size() - suf.size(), suf.size(), suf) == 0;
}
}  // namespace

std::string usage_text() {
    return "usage: ddmr run [options]\n"
           "       ddmr compare [options]    (see 'ddmr compare --help')\n"
           "       ddmr bench [options]      (see 'ddmr bench --help')\n"
           "       ddmr sim-node [options]   (see 'ddmr sim-node --help')\n"
           "\n"
           "Runs the kinematic + sliding-mode cascade on the simulated robot (or CAN drives,\n"
           "`backend: can` in the configuration) and writes telemetry.csv and summary.txt.\n"
           "\n"
           "options (each overrides the configuration file):\n"
           "  --config FILE           YAML configuration (default: config/paper.yaml)\n"
           "  --controller NAME       lsm | tsm | 2tsm | pi\n"
           "  --kinematic NAME        pursuit | kanayama\n"
           "  --trajectory NAME       circle | eight | line | FILE.csv (waypoints x,y [m])\n"
           "  --duration S            run length [s], > 0\n"
           "  --realtime              real-time clock (CLOCK_MONOTONIC, absolute sleeps)\n"
           "  --seed N                disturbance noise seed, >= 0\n"
           "  --out DIR               output folder (default ./out)\n"
           "  --help                  this text\n"
           "\n"
           "exit codes: 0 done, 1 the run faulted or a backend failed, 2 bad input (nothing ran)\n";
}

CliCommand parse_cli(const std::vector<std::string>& args, const std::string& default_config) {
    CliCommand c;
    c.config_file = default_config;
    std::size_t i = 0;
    if (args.empty()) throw UsageError("missing command (try 'ddmr run')");
    if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        c.help = true;
        return c;
    }
    if (args[0] != "run") throw UsageError("unknown command '" + args[0] + "' (commands: run, compare, sim-node, bench)");
    c.verb = args[0];
    ++i;
    auto value = [&](const std::string& opt) -> std::string {
        if (i + 1 >= args.size()) throw UsageError(opt + ": missing value");
        return args[++i];
    };
    for (; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "--help" || a == "-h") c.help = true;
        else if (a == "--config") c.config_file = value(a);
        else if (a == "--controller") {
            c.controller = value(a);
            fw::DynamicLaw l;
            if (!parse_dynamic_law(*c.controller, l))
                throw UsageError("--controller '" + *c.controller + "': must be one of lsm, tsm, 2tsm, pi");
        } else if (a == "--kinematic") {
            c.kinematic = value(a);
            fw::KinematicLaw l;
            if (!parse_kinematic_law(*c.kinematic, l))
                throw UsageError("--kinematic '" + *c.kinematic + "': must be one of pursuit, kanayama");
        } else if (a == "--trajectory") {
            c.trajectory = value(a);
            const std::string& t = *c.trajectory;
            if (t != "circle" && t != "eight" && t != "line" && !ends_with(t, ".csv"))
                throw UsageError("--trajectory '" + t + "': must be circle, eight, line or a .csv waypoint file");
        } else if (a == "--duration") {
            const std::string v = value(a);
            c.duration_s = parse_number(a, v);
            if (!(*c.duration_s > 0.0) || *c.duration_s > 86400.0)
                throw UsageError("--duration " + v + ": must be in (0, 86400] s");
        } else if (a == "--seed") {
            const std::string v = value(a);
            c.seed = parse_int(a, v);
            if (*c.seed < 0) throw UsageError("--seed " + v + ": must be >= 0");
        } else if (a == "--out") {
            c.out_dir = value(a);
            if (c.out_dir->empty()) throw UsageError("--out: must not be empty");
        } else if (a == "--realtime") c.realtime = true;
        else throw UsageError("unknown option '" + a + "'");
    }
    return c;
}

void apply_overrides(const CliCommand& cmd, AppConfig& cfg) {
    if (cmd.controller) parse_dynamic_law(*cmd.controller, cfg.dynamic_law);
    if (cmd.kinematic) parse_kinematic_law(*cmd.kinematic, cfg.kinematic_law);
    if (cmd.trajectory) {
        const std::string& t = *cmd.trajectory;
        if (t == "circle") cfg.trajectory.type = TrajectoryType::circle;
        else if (t == "eight") cfg.trajectory.type = TrajectoryType::eight;
        else if (t == "line") cfg.trajectory.type = TrajectoryType::line;
        else {
            cfg.trajectory.type = TrajectoryType::waypoints;
            cfg.trajectory.waypoints_file = t;
        }
    }
    if (cmd.duration_s) cfg.duration_s = *cmd.duration_s;
    if (cmd.seed) cfg.plant.seed = static_cast<std::uint64_t>(*cmd.seed);
    if (cmd.out_dir) cfg.out_dir = *cmd.out_dir;
    if (cmd.realtime) cfg.realtime = true;
}

}  // namespace ddmr::tools
