// The `ddmr` command line on CLI11 (tools/cli.hpp). Each value is checked by a validator as it is
// read, so every error names its option ("--log-every: 2.7 is not an integer").
#include "ddmr/tools/cli.hpp"
#include "ddmr/host/paths.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <sstream>
#include <utility>

namespace ddmr::tools {

using namespace ddmr::host;
using namespace ddmr::study;
using namespace ddmr::bench;

namespace {

std::string num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

// ---- validators: each returns "" for a good value, else what is wrong with it ----

// A finite number, the whole string, in [lo, hi] (or (lo, hi] when lo_open).
CLI::Validator number_in(double lo, double hi, bool lo_open = false) {
    const std::string range = (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + "]";
    return CLI::Validator(
        [=](std::string& s) -> std::string {
            double d = 0.0;
            const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), d);
            if (s.empty() || ec != std::errc() || p != s.data() + s.size() || !std::isfinite(d))
                return "'" + s + "' is not a number";
            if (!(lo_open ? d > lo : d >= lo) || !(d <= hi)) return s + " is not in " + range;
            return {};
        },
        "in " + range);
}

// An integer, the whole string (no fraction, no exponent), in [lo, hi].
CLI::Validator integer_in(long long lo, long long hi) {
    const std::string range = hi == std::numeric_limits<long long>::max()
                                  ? ">= " + std::to_string(lo)
                                  : "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return CLI::Validator(
        [=](std::string& s) -> std::string {
            long long n = 0;
            const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), n);
            if (s.empty() || p != s.data() + s.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
                return "'" + s + "' is not an integer";
            if (ec == std::errc::result_out_of_range)
                return s + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
            if (n < lo || n > hi) return s + " is not " + range;
            return {};
        },
        range);
}

const CLI::Validator kNonEmpty(
    [](std::string& s) -> std::string { return s.empty() ? std::string("must not be empty") : std::string(); }, "");

std::string joined(const std::vector<std::string>& names, const char* sep) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "" : sep) + n;
    return s;
}

// A name out of `table`, stored as its value.
template <class E>
using Choices = std::vector<std::pair<std::string, E>>;

template <class E, std::size_t N>
Choices<E> choices_of(const NamedValue<E> (&table)[N]) {
    Choices<E> c;
    for (const NamedValue<E>& n : table) c.emplace_back(n.name, n.value);
    return c;
}

template <class E>
std::vector<std::string> names_of(const Choices<E>& c) {
    std::vector<std::string> v;
    for (const auto& [name, value] : c) v.push_back(name);
    return v;
}

template <class E>
CLI::Option* add_choice(CLI::App& app, const std::string& flag, std::optional<E>& target, const Choices<E>& choices,
                        const std::string& help) {
    const std::vector<std::string> names = names_of(choices);
    CLI::Option* o = app.add_option_function<std::string>(
        flag,
        [&target, choices](const std::string& s) {
            for (const auto& [name, value] : choices)
                if (name == s) target = value;
        },
        help + ": " + joined(names, " | "));
    o->check(CLI::Validator(
        [names](std::string& s) -> std::string {
            for (const std::string& n : names)
                if (n == s) return {};
            return "'" + s + "' is not one of " + joined(names, ", ");
        },
        ""));
    o->type_name("NAME");
    return o;
}

// The CAN protocols by name: the command line's one source of them is the protocol table
// (drivers::protocol_names(), docs/can.md "Adding a protocol").
Choices<std::string> protocol_choices() {
    Choices<std::string> c;
    for (const std::string& n : drivers::protocol_names()) c.emplace_back(n, n);
    return c;
}

bool ends_with(const std::string& s, const std::string& suf) {
    return s.size() >= suf.size() && s.compare(s.size() - suf.size(), suf.size(), suf) == 0;
}

// "S" or "S:right" / "S:left" [s]; wheel 0 = right, 1 = left.
std::string parse_drive_error_at(const std::string& v, double& at_s, int& wheel) {
    std::string t = v;
    wheel = 0;
    if (const auto c = v.find(':'); c != std::string::npos) {
        const std::string w = v.substr(c + 1);
        if (w == "right") wheel = 0;
        else if (w == "left") wheel = 1;
        else return "'" + v + "': the wheel must be right or left";
        t = v.substr(0, c);
    }
    std::string why = number_in(0.0, 86400.0)(t);
    if (!why.empty()) return why;
    at_s = std::stod(t);
    return {};
}

const char* kExitCodes =
    "exit codes: 0 done, 1 the run faulted, a backend failed or the drives did not confirm the stop, 2 bad input "
    "(nothing ran)";

// A command's one-line description (the list in `ddmr --help`) and the paragraph its own help
// ends with.
CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& line, const std::string& text,
                      const std::string& exit_codes) {
    CLI::App* c = parent.add_subcommand(name, line);
    c->footer(text + "\n\n" + exit_codes);
    return c;
}

// ---- the commands ----

// An option with a value: its placeholder in the help (FILE, S, HZ, N), its check, and its
// default shown in the help when `show_default`.
template <class T>
CLI::Option* value(CLI::App& app, const std::string& flag, T& target, const std::string& help, const char* placeholder,
                   const CLI::Validator& check = CLI::Validator(), bool show_default = false) {
    CLI::Option* o = app.add_option(flag, target, help)->type_name(placeholder)->check(check);
    if (show_default) o->capture_default_str();
    return o;
}
constexpr bool kShowDefault = true;
const CLI::Validator kAny;

void add_run(CLI::App& app, RunOptions& o, const CliDefaults& d) {
    CLI::App* run =
        add_command(app, "run", "the cascade on the simulated robot or on CAN drives",
                    "Runs the kinematic + sliding-mode cascade on the simulated robot (or CAN drives, `backend: can`\n"
                    "in the configuration) and writes telemetry.csv and summary.txt. Each option overrides the\n"
                    "configuration file.",
                    kExitCodes);
    o.config_file = d.config_dir + "/paper.yaml";
    value(*run, "--config", o.config_file, "YAML configuration (default config/paper.yaml)", "FILE");
    add_choice(*run, "--controller", o.controller, choices_of(kDynamicLawNames), "dynamic controller");
    add_choice(*run, "--kinematic", o.kinematic, choices_of(kKinematicLawNames), "kinematic law");
    std::vector<std::string> shapes;
    for (const NamedValue<TrajectoryType>& t : kTrajectoryTypeNames)
        if (t.value != TrajectoryType::waypoints) shapes.emplace_back(t.name);
    const CLI::Validator shape_or_csv(
        [shapes](std::string& s) -> std::string {
            for (const std::string& n : shapes)
                if (n == s) return {};
            if (ends_with(s, ".csv")) return {};
            return "'" + s + "' is not " + joined(shapes, ", ") + " or a .csv waypoint file";
        },
        "");
    value(*run, "--trajectory", o.trajectory, joined(shapes, " | ") + " | FILE.csv (waypoints x,y [m])", "NAME",
          shape_or_csv);
    value(*run, "--duration", o.duration_s, "run length [s]", "S", number_in(0.0, 86400.0, true));
    run->add_flag("--realtime", o.realtime,
                  "real-time clock (CLOCK_MONOTONIC, absolute sleeps); needed by backend: can");
    value(*run, "--seed", o.seed, "disturbance noise seed", "N", integer_in(0, std::numeric_limits<long long>::max()));
    value(*run, "--out", o.out_dir, "output folder (default ./out)", "DIR", kNonEmpty);
    value(*run, "--commands", o.commands_file,
          "live inputs played from a CSV (rows: time_s, velocity|path|arm|stop|estop|reset, values; docs/live.md); "
          "needs live.enabled",
          "FILE.csv", kNonEmpty);
}

void add_compare(CLI::App& app, CompareOptions& o, const CliDefaults& d) {
    CLI::App* c = add_command(app, "compare", "the controllers' study in simulation (docs/results.md)",
                              "Runs {LSM, TSM, 2TSM, PI} x {pursuit, kanayama} x {circle, eight, payload, encoder} in\n"
                              "simulation, in parallel, and writes metrics.csv, metrics.md, results.md and figures.",
                              "exit codes: 0 done, 1 a case failed, 2 bad input (nothing ran)");
    o.config_file = d.config_dir + "/paper.yaml";
    o.plot_script = d.plot_script;
    value(*c, "--config", o.config_file, "base scenario (default config/paper.yaml)", "FILE");
    value(*c, "--out", o.out_dir, "output folder", "DIR", kNonEmpty, kShowDefault);
    value(*c, "--duration", o.duration_s, "run length of every case [s] (default: the config's)", "S",
          number_in(0.0, 3600.0, true));
    value(*c, "--jobs", o.jobs, "parallel cases (default: the machine's cores)", "N", integer_in(1, 256));
    c->add_flag_callback(
        "--no-figures", [&o] { o.figures = false; }, "tables only");
}

void add_sim_node(CLI::App& app, SimNodeOptions& o, const CliDefaults& d) {
    CLI::App* s =
        add_command(app, "sim-node", "the simulated robot behind emulated CAN drives (HIL)",
                    "The simulated robot (same plant, disturbance, encoders and true parameters as `ddmr run`)\n"
                    "behind emulated wheel drives on a CAN interface, advancing in real time.",
                    "exit codes: 0 stopped (--duration, SIGINT, SIGTERM), 1 the CAN bus failed, 2 bad input");
    o.config_file = d.config_dir + "/odrive-vcan.yaml";
    value(*s, "--config", o.config_file, "configuration with a can: section (default config/odrive-vcan.yaml)", "FILE");
    add_choice(*s, "--protocol", o.protocol, protocol_choices(),
               "overrides can.protocol before the can: section is parsed (it must then hold that protocol's keys)");
    const CLI::Validator if_name(
        [](std::string& v) -> std::string {
            return v.empty() || v.size() > 15 ? "'" + v + "' must be 1 to 15 characters" : std::string();
        },
        "");
    value(*s, "--interface", o.interface, "CAN interface (overrides can.interface)", "IF", if_name);
    value(*s, "--rate", o.rate_hz, "plant/drive tick rate [Hz] (default 2 x loop.rate_hz)", "HZ",
          number_in(1.0, 50000.0));
    value(*s, "--duration", o.duration_s, "stop after S seconds (default: until SIGINT/SIGTERM)", "S",
          number_in(0.001, 86400.0));
    value(*s, "--out", o.out_dir, "where sim_state.csv (true state) goes", "DIR", kNonEmpty, kShowDefault);
    value(*s, "--log-every", o.log_every, "one true-state row every N ticks", "N", integer_in(1, 1000000),
          kShowDefault);
    const char* faults = "Fault switches";
    value(*s, "--drop-share", o.faults.drop_share, "drop a share P of the drives' feedback frames", "P",
          number_in(0.0, 1.0))
        ->group(faults);
    s->add_flag_callback(
         "--drop-any", [&o] { o.faults.drop_feedback_only = false; },
         "--drop-share applies to every frame, not only feedback")
        ->group(faults);
    s->add_option_function<double>(
         "--delay-ms", [&o](const double& ms) { o.faults.delay_s = ms * 1e-3; },
         "delay every frame the drives send by D ms")
        ->type_name("D")
        ->check(number_in(0.0, 1000.0))
        ->group(faults);
    value(*s, "--stop-answering-at", o.faults.stop_answering_at_s, "from S seconds on, receive and send nothing", "S",
          number_in(0.0, 86400.0))
        ->group(faults);
    const CLI::Validator at_and_wheel(
        [](std::string& v) -> std::string {
            double at = 0.0;
            int wheel = 0;
            return parse_drive_error_at(v, at, wheel);
        },
        "");
    s->add_option_function<std::string>(
         "--drive-error-at",
         [&o](const std::string& v) { parse_drive_error_at(v, o.faults.drive_error_at_s, o.faults.drive_error_wheel); },
         "the drive (default right) reports an error from S seconds on")
        ->type_name("S[:right|left]")
        ->check(at_and_wheel)
        ->group(faults);
    value(*s, "--die-at", o.die_at_s, "kill the process (SIGKILL) at S seconds: the drives go silent", "S",
          number_in(0.0, 86400.0))
        ->group(faults);
    value(*s, "--silent-node", o.faults.silent_node,
          "node N is not there (unplugged): its frames are neither taken in nor sent", "N", integer_in(0, 127))
        ->group(faults);
    const char* hand = "A hand on the wheels (the direction test of ddmr check)";
    value(*s, "--push-torque", o.faults.push_torque_nm, "this torque on both wheels, forward (the robot's forward)",
          "NM", number_in(-100.0, 100.0))
        ->group(hand);
    value(*s, "--push-at", o.faults.push_at_s, "from S seconds on", "S", number_in(0.0, 86400.0), kShowDefault)
        ->group(hand);
    value(*s, "--push-for", o.faults.push_for_s, "for S seconds", "S", number_in(0.0, 86400.0), kShowDefault)
        ->group(hand);
    value(*s, "--seed", o.faults.seed, "seed of the drop decisions (the plant's seed is sim.seed)", "N",
          integer_in(0, std::numeric_limits<long long>::max()), kShowDefault)
        ->group(faults);
}

// An end error "x,y" [m], both finite numbers.
const CLI::Validator kEndError(
    [](std::string& s) -> std::string {
        const auto c = s.find(',');
        const auto is_num = [](const std::string& t) {
            double d = 0.0;
            const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
            return !t.empty() && ec == std::errc() && p == t.data() + t.size() && std::isfinite(d);
        };
        if (c == std::string::npos || !is_num(s.substr(0, c)) || !is_num(s.substr(c + 1)))
            return "'" + s + "' is not an end error x,y in metres (e.g. 0.12,-0.03)";
        return {};
    },
    "X,Y");

void add_calibrate(CLI::App& app, CalibrateOptions& o, const CliDefaults& d) {
    CLI::App* c = add_command(
        app, "calibrate",
        "UMBmark (Borenstein and Feng): corrected wheel radii and track width from a square driven both ways",
        "Drive the square of `ddmr calibrate square` n times clockwise and n times counter-clockwise (n = 5 in the\n"
        "paper), measure each run's end error (x forward along the first side, y to the left, in metres), then\n"
        "  ddmr calibrate umbmark --side 4 --config my-robot.yaml --cw X,Y X,Y ... --ccw X,Y X,Y ...\n"
        "prints the corrected robot keys (docs/deploy.md, \"Calibration\").",
        "exit codes: 0 done, 2 bad input");
    c->require_subcommand(0, 1);
    CLI::App* u =
        c->add_subcommand("umbmark", "the corrected wheel radii and track width from the measured end errors");
    value(*u, "--side", o.side_m, "the square's side [m] (the one driven)", "S", number_in(0.0, 1000.0, true))
        ->required();
    u->add_option("--cw", o.cw, "the clockwise runs' end errors x,y [m], one per run")
        ->check(kEndError)
        ->type_name("X,Y")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->required();
    u->add_option("--ccw", o.ccw, "the counter-clockwise runs' end errors x,y [m], one per run")
        ->check(kEndError)
        ->type_name("X,Y")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->required();
    o.config_file = d.config_dir + "/paper.yaml";
    value(*u, "--config", o.config_file,
          "the configuration the runs were driven with (its robot: section is corrected)", "FILE");
    u->callback([&o] { o.which = CalibrateOptions::Which::umbmark; });
    CLI::App* q =
        c->add_subcommand("square", "the square as a waypoint CSV (trajectory.waypoints.file, initial_pose 0, 0, 0)");
    value(*q, "--side", o.side_m, "the square's side [m]", "S", number_in(0.0, 1000.0, true));
    q->add_flag_callback(
        "--ccw", [&o] { o.clockwise = false; }, "counter-clockwise (default clockwise)");
    value(*q, "--corner-radius", o.corner_radius_m, "the corners' rounding radius [m] (below half the side)", "M",
          number_in(0.0, 100.0, true));
    value(*q, "--out", o.out_file, "the CSV file (default: stdout)", "FILE");
    q->callback([&o] { o.which = CalibrateOptions::Which::square; });
}

void add_config(CLI::App& app, ConfigOptions& o, const CliDefaults& d) {
    CLI::App* c = add_command(
        app, "config", "the configuration keys: every key of the YAML file, its type, default, range and meaning",
        "The one table of configuration keys (host/src/app_keys.cpp, the CAN protocols' descriptors), which the\n"
        "parser checks every key against. --list --markdown generates docs/config.md:\n"
        "  build/tools/ddmr config --list --markdown > docs/config.md\n"
        "--emit-header writes a board image's scenario (boards/mps2-an500/, docs/benchmarks.md):\n"
        "  build/tools/ddmr config --emit-header ddmr_scenario.hpp --config config/paper.yaml",
        "exit codes: 0 done, 2 bad input");
    c->add_flag("--list", o.list, "print the table of every key (the default action)");
    c->add_flag("--markdown", o.markdown, "as a Markdown document (docs/config.md)");
    // The board images' scenario (boards/mps2-an500/): the parsed file as constexpr initialisers.
    o.config_file = d.config_dir + "/paper.yaml";
    value(*c, "--config", o.config_file, "with --emit-header: the YAML file (default config/paper.yaml)", "FILE");
    value(*c, "--emit-header", o.emit_header,
          "write the --config file's values, as `ddmr run` resolves them, as a C++ header of constexpr "
          "initialisers to FILE (a board image's scenario: boards/mps2-an500/)",
          "FILE");
}

void add_check(CLI::App& app, CheckOptions& o, const CliDefaults& d) {
    CLI::App* c = add_command(
        app, "check", "the preflight on the CAN drives: listen, then (--enable) enable, direction, host loss",
        "First listens only (sends nothing): the node ids heard, heartbeat rates, drive states and errors,\n"
        "the bus's error state and error frames, the measured bus load against the budget, each against\n"
        "the configuration. With --enable, then, each wheel in turn (the other held disabled, confirmed; both\n"
        "together only on a drive with one shared controlword, which the output says): its drive to torque\n"
        "control at 0 Nm, the wheel-direction check (its angle printed live while you turn it forward by hand;\n"
        "forward must count positive) and the host-loss test (the host goes silent; the ODrive watchdog /\n"
        "CANopen heartbeat consumer must take the torque off within the configured time). Prints a table of what "
        "matched\n"
        "(docs/safety.md, \"Preflight: ddmr check\"). Put the robot on blocks before --enable.",
        "exit codes: 0 everything matches the configuration, 1 a mismatch (the FAIL rows) or the bus failed, "
        "2 bad input (nothing sent)");
    o.config_file = d.config_dir + "/odrive-vcan.yaml";
    value(*c, "--config", o.config_file, "configuration with a can: section (default config/odrive-vcan.yaml)", "FILE");
    const CLI::Validator if_name(
        [](std::string& v) -> std::string {
            return v.empty() || v.size() > 15 ? "'" + v + "' must be 1 to 15 characters" : std::string();
        },
        "");
    value(*c, "--interface", o.interface, "CAN interface (overrides can.interface)", "IF", if_name);
    value(*c, "--listen", o.listen_s, "length of the listen-only phase [s]", "S", number_in(0.2, 600.0), kShowDefault);
    c->add_flag(
        "--enable", o.enable,
        "after listening: enable at 0 Nm, direction check, host-loss test (the drives are powered: robot on blocks)");
    value(*c, "--rate", o.rate_hz, "zero-torque loop rate while enabled [Hz] (default loop.rate_hz)", "HZ",
          number_in(10.0, 10000.0));
    value(*c, "--hold", o.hold_s, "zero torque held after the enable [s]", "S", number_in(0.1, 60.0), kShowDefault);
    value(*c, "--turn-seconds", o.turn_s,
          "how long the wheel angles are shown for the direction check [s] (0: skip it)", "S", number_in(0.0, 600.0),
          kShowDefault);
    value(*c, "--turn-min", o.turn_min_rad, "how far forward each wheel must turn [rad]", "RAD", number_in(0.01, 100.0),
          kShowDefault);
}

// A benchmark under `ddmr bench`: chosen, it sets `o.which`.
CLI::App* add_benchmark(CLI::App& bench, BenchOptions& o, Benchmark which, const std::string& name,
                        const std::string& line, const std::string& text, const std::string& codes) {
    CLI::App* c = add_command(bench, name, line, text, codes);
    c->callback([&o, which] { o.which = which; });
    return c;
}

void add_bench(CLI::App& app, BenchOptions& o, const CliDefaults& d) {
    const std::string codes =
        "exit codes: 0 the measurement ran, 1 it could not (cyclictest or a backend), 2 bad input";
    CLI::App* b =
        add_command(app, "bench", "the timing benchmarks: micro, jitter, can",
                    "The timing benchmarks (docs/benchmarks.md). Benchmarks measure; they never judge.", codes);
    b->require_subcommand(0, 1);  // none: an error naming the benchmarks (parse_command_line)
    const CLI::Validator priority = integer_in(0, 99);

    CLI::App* micro =
        add_benchmark(*b, o, Benchmark::micro, "micro", "the cycle's stages in ns per call (Google Benchmark)",
                      "The cycle's stages in ns per call (odometry, reference, each kinematic and dynamic law, one\n"
                      "full cycle on the simulated robot, one cycle's CAN frames for ODrive and CiA 402), heap\n"
                      "allocations counted (must be 0). Every argument from the first one it does not know on\n"
                      "(--benchmark_filter=RE, ...) passes through to Google Benchmark.",
                      codes);
    micro->prefix_command();
    micro->callback([&o, micro] {
        o.which = Benchmark::micro;
        o.micro_args = micro->remaining();
    });

    CLI::App* j = add_benchmark(
        *b, o, Benchmark::jitter, "jitter", "the real loop's wake-up latency next to cyclictest's",
        "The real loop (real-time clock, in-process simulated robot) and cyclictest with the same period,\n"
        "priority and number of cycles, alternating; both wake-up latency distributions and their\n"
        "ratio, and the loop's compute and I/O times.",
        codes);
    BenchJitterOptions& jo = o.jitter;
    jo.config = d.config_dir + "/paper.yaml";
    const CLI::Validator whole_us(
        [](std::string& s) -> std::string {
            const double us = 1e6 / std::stod(s);
            if (std::fabs(us - std::round(us)) > 1e-9)
                return s + ": the period 1e6/rate must be a whole number of microseconds (cyclictest -i)";
            return {};
        },
        "");
    // One comma-separated list; like every option, the last --rate given counts (not their union).
    j->add_option_function<std::string>(
         "--rate",
         [&jo](const std::string& list) {
             jo.rates.clear();
             std::stringstream in(list);
             for (std::string r; std::getline(in, r, ',');) jo.rates.push_back(std::stod(r));
         },
         "loop rates [Hz] (the period must be whole us)")
        ->type_name("HZ[,HZ...]")
        ->default_str("1000,2000,5000")
        ->check(CLI::Validator(
            [number = number_in(1.0, 10000.0), whole_us](std::string& list) -> std::string {
                std::stringstream in(list);
                int n = 0;
                for (std::string r; std::getline(in, r, ','); ++n) {
                    std::string why = number(r);
                    if (why.empty()) why = whole_us(r);
                    if (!why.empty()) return why;
                }
                return n == 0 ? std::string("'" + list + "' names no rate") : std::string();
            },
            "in [1, 10000], comma-separated"));
    value(*j, "--seconds", jo.seconds, "per rate and per tool [s]", "S", number_in(0.1, 86400.0), kShowDefault);
    value(*j, "--slices", jo.slices, "alternate in N slices per rate (default: about 3 s each, at most 10)", "N",
          integer_in(1, 1000));
    value(*j, "--priority", jo.priority, "SCHED_FIFO priority of both, 0 = SCHED_OTHER", "P", priority, kShowDefault);
    value(*j, "--cpu", jo.cpu, "pin both to CPU N (default: not pinned)", "N", integer_in(0, 1023));
    value(*j, "--config", jo.config, "the loop's configuration (default config/paper.yaml)", "FILE");
    value(*j, "--cyclictest", jo.cyclictest, "the cyclictest executable (Debian rt-tests)", "PATH", kAny, kShowDefault);
    value(*j, "--out", jo.out, "jitter.txt and jitter-<rate>.csv (histograms) go here", "DIR", kNonEmpty, kShowDefault);
    // With DDS traffic (docs/benchmarks.md, "Jitter with DDS traffic"); the other --dds-* options need it.
    const char* dg = "DDS traffic (a build with the DDS interface)";
    CLI::Option* traffic = j->add_flag_callback(
        "--dds-traffic",
        [&jo] {
#if DDMR_HAVE_DDS
            jo.dds_traffic = true;
#else
            throw CLI::ValidationError("--dds-traffic",
                                       "this ddmr was built without the DDS interface (CMake option DDMR_DDS off, "
                                       "or Cyclone DDS not found): there is no DDS to load the loop with");
#endif
        },
        "also the loop without and with the DDS interface under traffic (a peer on loopback), side by\n"
        "side, and the command-to-torque latency; --config then defaults to config/live-dds.yaml");
    traffic->group(dg);
    value(*j, "--dds-cmd-rate", jo.dds_cmd_hz, "the peer's cmd_vel rate [Hz]", "HZ", number_in(1.0, 5000.0),
          kShowDefault)
        ->needs(traffic)
        ->group(dg);
    value(*j, "--dds-path-rate", jo.dds_path_hz, "the peer's path rate [Hz] (256 poses each; 0 = none)", "HZ",
          number_in(0.0, 50.0), kShowDefault)
        ->needs(traffic)
        ->group(dg);
    value(*j, "--dds-domain", jo.dds_domain, "the DDS domain id of the benchmark (loopback only)", "N",
          integer_in(0, 232), kShowDefault)
        ->needs(traffic)
        ->group(dg);
    j->callback([&o, &jo, j, d] {
        o.which = Benchmark::jitter;
        if (jo.dds_traffic && j->count("--config") == 0) jo.config = d.config_dir + "/live-dds.yaml";
    });

    // The peer process of jitter --dds-traffic (started by it; not in the help).
    CLI::App* peer =
        add_benchmark(*b, o, Benchmark::dds_peer, "dds-peer", "the DDS peer of bench jitter --dds-traffic",
                      "The DDS peer process of `ddmr bench jitter --dds-traffic` (it starts this itself).", codes);
    peer->group("");
    BenchDdsPeerOptions& po = o.dds_peer;
    value(*peer, "--domain", po.domain, "DDS domain id", "N", integer_in(0, 232), kShowDefault);
    value(*peer, "--cmd-rate", po.cmd_hz, "cmd_vel rate [Hz]", "HZ", number_in(1.0, 5000.0), kShowDefault);
    value(*peer, "--path-rate", po.path_hz, "path rate [Hz] (0 = none)", "HZ", number_in(0.0, 50.0), kShowDefault);
    value(*peer, "--step", po.step_v_m_s, "v alternates between 0 and this [m/s]", "V", number_in(0.0, 1.0, true),
          kShowDefault);
    value(*peer, "--hold", po.hold_s, "each v held this long [s]", "S", number_in(0.001, 10.0), kShowDefault);
    value(*peer, "--hold-jitter", po.hold_jitter_s, "plus up to this, uniform [s]", "S", number_in(0.0, 10.0),
          kShowDefault);
    value(*peer, "--seconds", po.seconds, "the longest it runs [s]", "S", number_in(0.1, 86400.0), kShowDefault);

    CLI::App* c = add_benchmark(
        *b, o, Benchmark::can, "can", "torque frames out to both wheels' feedback back, over CAN",
        "Over the configuration's CAN interface (vcan: run it inside tests/hil/can-run) with `ddmr sim-node`\n"
        "started on the same configuration: per cycle, the time from sending the torque frames to having\n"
        "new feedback from both wheels.",
        codes);
    BenchCanOptions& co = o.can;
    value(*c, "--config", co.config, "a CAN configuration (e.g. config/odrive-vcan.yaml, config/cia402-vcan.yaml)",
          "FILE")
        ->required();
    value(*c, "--seconds", co.seconds, "measured cycles = S x loop.rate_hz", "S", number_in(0.01, 86400.0),
          kShowDefault);
    value(*c, "--rate", co.rate_hz, "loop rate [Hz] (default loop.rate_hz; ODrive: also the drives' encoder rate)",
          "HZ", number_in(1.0, 10000.0));
    value(*c, "--priority", co.priority, "SCHED_FIFO priority of the measuring thread", "P", priority, kShowDefault);
    value(*c, "--node-priority", co.node_priority, "SCHED_FIFO priority of the sim-node", "P", priority, kShowDefault);
    value(*c, "--node-rate", co.node_rate_hz,
          "the sim-node's tick rate [Hz] (default 2 x the loop rate): a simulated drive answers on its\n"
          "tick, so this bounds the answer time from below",
          "HZ", number_in(1.0, 50000.0));
    c->add_flag_callback(
        "--no-sim-node", [&co] { co.sim_node = false; }, "do not start sim-node (drives already on the bus)");
    value(*c, "--out", co.out, "can.txt, can.csv and the sim-node's output", "DIR", kNonEmpty, kShowDefault);
}

// ---- the DDS tools (dds_cli.hpp, docs/ros2.md): the same dds settings from --config or options ----

// A ROS namespace as dds.namespace takes it (the topic names, and `ddmr keys`' grants, are built from it).
const CLI::Validator kRosNamespace(
    [](std::string& v) -> std::string {
        for (char ch : v)
            if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '/'))
                return "'" + v + "' may hold only letters, digits, '_' and '/'";
        if (!v.empty() && (v.front() == '/' || v.back() == '/')) return "'" + v + "' must not start or end with '/'";
        if (v.find("//") != std::string::npos) return "'" + v + "' must not hold '//'";
        return {};
    },
    "");

void add_dds_options(CLI::App& c, DdsToolOptions& o) {
    const char* g = "DDS settings (override the --config file's dds.* keys)";
    value(c, "--config", o.config_file, "a configuration whose dds.* keys are used (default: their defaults)", "FILE")
        ->group(g);
    value(c, "--domain", o.domain_id, "DDS domain id (dds.domain_id, ROS_DOMAIN_ID)", "N", integer_in(0, 232))
        ->group(g);
    value(c, "--namespace", o.ns, "ROS namespace (dds.namespace; \"\" = none)", "NS", kRosNamespace)->group(g);
    const CLI::Validator if_name(
        [](std::string& v) -> std::string {
            return v.empty() || v.size() > 15 ? "'" + v + "' must be 1 to 15 characters" : std::string();
        },
        "");
    value(c, "--interface", o.interface, "network interface (dds.interface; default lo)", "IF", if_name)->group(g);
    value(c, "--peers", o.peers, "discovery peers, comma-separated (dds.peers)", "ADDR[,ADDR]", kNonEmpty)->group(g);
    value(c, "--keystore", o.keystore, "DDS Security: the SROS2 keystore (dds.security.keystore; `ddmr keys`)", "DIR",
          kNonEmpty)
        ->group(g);
    value(c, "--enclave", o.enclave, "DDS Security: this tool's enclave (dds.security.enclave), e.g. /ddmr/operator",
          "PATH", kNonEmpty)
        ->group(g);
    c.add_flag(
         "--allow-insecure-network", o.allow_insecure_network,
         "accept an interface other than lo or a non-loopback peer without DDS security (dds.allow_insecure_network:\n"
         "anyone on that network can command the robot)")
        ->group(g);
    value(c, "--wait", o.wait_s, "wait this long for the other side to be discovered [s]", "S", number_in(0.0, 600.0),
          kShowDefault)
        ->group(g);
}

const char* kDdsExitCodes =
    "exit codes: 0 done, 1 DDS failed or nothing was discovered / received in time, 2 bad input (nothing sent)";

void add_teleop(CLI::App& app, TeleopOptions& o) {
    CLI::App* c = add_command(
        app, "teleop", "publish velocity commands on cmd_vel: fixed v and omega, or from the keyboard",
        "Publishes geometry_msgs/TwistStamped (Twist when dds.cmd_vel_stamped is false) on cmd_vel at --rate:\n"
        "--v and --omega for --duration, then one zero command. --keyboard: w/x faster/slower, a/d more left/right,\n"
        "s or space stop, q quit (stdin; a terminal is put in raw mode). --command arm (stop, estop, reset): the\n"
        "operator command instead, once, acknowledged.",
        kDdsExitCodes);
    add_dds_options(*c, o.dds);
    value(*c, "--v", o.v_m_s, "linear velocity [m/s]", "M/S", number_in(-20.0, 20.0), kShowDefault);
    value(*c, "--omega", o.omega_rad_s, "angular velocity [rad/s]", "RAD/S", number_in(-50.0, 50.0), kShowDefault);
    value(*c, "--duration", o.duration_s, "how long [s] (default 1; --keyboard: until q or the end of the input)", "S",
          number_in(0.0, 86400.0));
    value(*c, "--rate", o.rate_hz, "publishing rate [Hz]", "HZ", number_in(0.1, 1000.0), kShowDefault);
    c->add_flag("--keyboard", o.keyboard, "keys change v and omega (see above)");
    value(*c, "--v-step", o.v_step_m_s, "keyboard: v step [m/s]", "M/S", number_in(0.0, 5.0, true), kShowDefault);
    value(*c, "--omega-step", o.omega_step_rad_s, "keyboard: omega step [rad/s]", "RAD/S", number_in(0.0, 10.0, true),
          kShowDefault);
    const std::vector<std::string> words{"arm", "stop", "estop", "reset"};
    CLI::Option* cmd =
        c->add_option(
             "--command", o.command,
             "instead of velocities: send this operator command once on the command topic (std_msgs/String): " +
                 joined(words, " | "))
            ->type_name("WORD")
            ->check(CLI::Validator(
                [words](std::string& s) -> std::string {
                    for (const std::string& w : words)
                        if (w == s) return {};
                    return "'" + s + "' is not one of " + joined(words, ", ");
                },
                ""));
    cmd->excludes("--keyboard")->excludes("--v")->excludes("--omega");
}

void add_send_path(CLI::App& app, SendPathOptions& o) {
    CLI::App* c = add_command(
        app, "send-path", "publish a waypoint CSV as a nav_msgs/Path (timed by a speed or a column of times)",
        "Reads FILE.csv (rows x,y [m], as `ddmr run --trajectory FILE.csv`; with --times rows x,y,t [s]) and\n"
        "publishes it once as nav_msgs/Path on the path topic, in the odom frame, each pose heading to the next.\n"
        "Stamps: --speed: now + --start-delay + distance / speed; --times: now + --start-delay + t; neither: none\n"
        "(the robot uses its configured speed).",
        kDdsExitCodes);
    add_dds_options(*c, o.dds);
    c->add_option("FILE", o.file, "the waypoint CSV")->required()->type_name("FILE.csv")->check(kNonEmpty);
    CLI::Option* sp = value(*c, "--speed", o.speed_m_s, "stamps at this speed along the path [m/s]", "M/S",
                            number_in(0.0, 20.0, true));
    CLI::Option* tm = c->add_flag("--times", o.times, "stamps from the CSV's third column t [s] (increasing, from 0)");
    sp->excludes(tm);
    value(*c, "--start-delay", o.start_delay_s, "the first pose's stamp is now + this [s]", "S", number_in(0.0, 3600.0),
          kShowDefault);
}

void add_echo(CLI::App& app, EchoOptions& o) {
    CLI::App* c = add_command(
        app, "echo", "print a ROS 2 topic of the robot (cmd_vel, odom, tf, joint_states, diagnostics, ...)",
        "Subscribes to TOPIC (the configured name of that topic, under dds.namespace) with its\n"
        "ROS 2 QoS and prints each message as YAML, like `ros2 topic echo`.",
        "exit codes: 0 done (--count reached, or SIGINT), 1 DDS failed or --timeout passed first, 2 bad input");
    add_dds_options(*c, o.dds);
    std::vector<std::string> names(std::begin(kEchoTopics), std::end(kEchoTopics));
    c->add_option("TOPIC", o.topic, "one of " + joined(names, ", "))
        ->required()
        ->type_name("TOPIC")
        ->check(CLI::Validator(
            [names](std::string& s) -> std::string {
                for (const std::string& n : names)
                    if (n == s) return {};
                return "'" + s + "' is not one of " + joined(names, ", ");
            },
            ""));
    value(*c, "--count", o.count, "exit after N messages", "N", integer_in(1, 1000000000));
    value(*c, "--timeout", o.timeout_s, "exit 1 if --count messages (or one) have not arrived within S [s]", "S",
          number_in(0.0, 86400.0, true));
}

void add_keys(CLI::App& app, KeysOptions& o) {
    CLI::App* c = add_command(
        app, "keys", "create a DDS Security keystore (SROS2 layout): CAs, enclaves, governance, permissions",
        "Creates DIR (it must not exist; nothing is ever overwritten): public/identity_ca.cert.pem and\n"
        "permissions_ca.cert.pem (two CAs, ECDSA P-256; their keys in private/), enclaves/governance.p7s\n"
        "(authentication required, access control on every topic, everything encrypted), and the enclaves\n"
        "/ddmr/firmware (publishes the state topics, subscribes to the commands), /ddmr/operator (cmd_vel,\n"
        "path, command), /ddmr/planner (cmd_vel, path), /ddmr/viewer (nothing), everyone reading the state\n"
        "topics: each cert.pem, key.pem, permissions.p7s. Topic names, namespace and domain from --config\n"
        "(its dds.* keys) or the options. Use with dds.security.keystore / --keystore (docs/ros2.md, Security).",
        "exit codes: 0 created, 2 bad input or DIR exists (nothing written)");
    c->add_option("DIR", o.dir, "the keystore folder to create")->required()->type_name("DIR")->check(kNonEmpty);
    value(*c, "--config", o.config_file, "a configuration whose dds.* keys (domain, namespace, topics) are used",
          "FILE");
    value(*c, "--domain", o.domain_id, "DDS domain id the governance and permissions name (dds.domain_id)", "N",
          integer_in(0, 232));
    value(*c, "--namespace", o.ns, "ROS namespace of the topics (dds.namespace)", "NS", kRosNamespace);
    value(*c, "--days", o.days, "validity of the certificates and permissions from now [days]", "DAYS",
          number_in(0.001, 36500.0), kShowDefault);
}

// The chain of subcommands the parse went into: `ddmr`, `ddmr bench`, `ddmr bench jitter`.
std::vector<const CLI::App*> parsed_chain(const CLI::App& app) {
    std::vector<const CLI::App*> chain{&app};
    for (;;) {
        const std::vector<const CLI::App*> subs =
            chain.back()->get_subcommands([](const CLI::App* s) { return s->parsed(); });
        if (subs.empty()) return chain;
        chain.push_back(subs.front());
    }
}
const CLI::App* deepest_parsed(const CLI::App& app) { return parsed_chain(app).back(); }
std::size_t depth_of(const CLI::App& app) { return parsed_chain(app).size() - 1; }
std::string command_path(const CLI::App& app) {
    std::string p = "ddmr";
    for (const CLI::App* a : parsed_chain(app))
        if (a != &app) p += " " + a->get_name();
    return p;
}

std::string subcommand_names(const CLI::App& app, const char* last_sep) {
    std::vector<std::string> n;
    for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
        if (!s->get_group().empty()) n.push_back(s->get_name());  // a hidden one (group "") is not offered
    std::string out;
    for (std::size_t i = 0; i < n.size(); ++i) out += (i == 0 ? "" : i + 1 == n.size() ? last_sep : ", ") + n[i];
    return out;
}

}  // namespace

CliOutcome parse_command_line(const std::vector<std::string>& args, const CliDefaults& defaults, CommandLine& out) {
    out = CommandLine{};
    CLI::App app(
        "The firmware core of a differential-drive robot (kinematic + 2TSM torque controller) on the\n"
        "simulated robot or on CAN wheel drives, and its tools. `ddmr <command> --help` for each.",
        "ddmr");
    app.footer(kExitCodes);
    app.set_version_flag("--version", version_string(), "the version and the git revision it was built from");
    app.require_subcommand(0, 1);  // none: an error naming the commands, below
    app.option_defaults()->multi_option_policy(
        CLI::MultiOptionPolicy::TakeLast);  // the last of a repeated option counts
    add_run(app, out.run, defaults);
    add_compare(app, out.compare, defaults);
    add_sim_node(app, out.sim_node, defaults);
    add_bench(app, out.bench, defaults);
    add_check(app, out.check, defaults);
    add_config(app, out.config, defaults);
    add_calibrate(app, out.calibrate, defaults);
    add_teleop(app, out.teleop);
    add_send_path(app, out.send_path);
    add_echo(app, out.echo);
    add_keys(app, out.keys);

    std::vector<std::string> given = args;
    if (!given.empty() && given.front() == "help") {  // `ddmr help [command]` = `ddmr [command] --help`
        given.erase(given.begin());
        given.push_back("--help");
    }
    std::vector<std::string> reversed(given.rbegin(), given.rend());  // CLI11 takes them last first
    try {
        app.parse(reversed);
    } catch (const CLI::CallForHelp&) {
        return {0, app.help()};
    } catch (const CLI::CallForAllHelp&) {
        return {0, app.help("", CLI::AppFormatMode::All)};
    } catch (const CLI::CallForVersion& v) {
        return {0, std::string(v.what()) + "\n"};
    } catch (const CLI::ParseError& e) {
        const std::string path = command_path(app);
        std::string what = e.what();
        // `ddmr fly`, `ddmr bench fly`: the word where a command belongs. Only `ddmr` and
        // `ddmr bench` have subcommands and neither has options, so it is args[depth].
        const CLI::App* deepest = deepest_parsed(app);
        const std::size_t depth = depth_of(app);
        if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr) {
            if (depth < given.size() && !given[depth].empty() && given[depth][0] != '-' &&
                !deepest->get_subcommands([](const CLI::App*) { return true; }).empty()) {
                what = "unknown command '" + given[depth] + "' (" + subcommand_names(*deepest, " or ") + ")";
            } else {
                // The first argument, in the order given, that no option took (CLI11's own text
                // lists them in its internal, reversed order).
                const std::vector<std::string> left = deepest->remaining(true);
                for (std::size_t i = depth; i < given.size(); ++i) {
                    if (std::find(left.begin(), left.end(), given[i]) == left.end()) continue;
                    what =
                        (given[i].rfind('-', 0) == 0 ? "unknown option '" : "unexpected argument '") + given[i] + "'";
                    break;
                }
            }
        }
        return {2, path + ": " + what + "\n(see '" + path + " --help')\n"};
    }
    const std::vector<CLI::App*> chosen = app.get_subcommands();
    if (chosen.empty())
        return {2, "ddmr: a command is needed: " + subcommand_names(app, " or ") + "\n(see 'ddmr --help')\n"};
    const std::string name = chosen.front()->get_name();
    if (name == "run") out.command = Command::run;
    else if (name == "compare") out.command = Command::compare;
    else if (name == "sim-node") out.command = Command::sim_node;
    else if (name == "check") out.command = Command::check;
    else if (name == "config") out.command = Command::config;
    else if (name == "calibrate") {
        out.command = Command::calibrate;
        if (out.calibrate.which == CalibrateOptions::Which::none)
            return {2, "ddmr calibrate: a calibration is needed: " + subcommand_names(*chosen.front(), " or ") +
                           "\n(see 'ddmr calibrate --help')\n"};
    } else if (name == "teleop") out.command = Command::teleop;
    else if (name == "send-path") out.command = Command::send_path;
    else if (name == "echo") out.command = Command::echo;
    else if (name == "keys") out.command = Command::keys;
    else {
        out.command = Command::bench;
        if (chosen.front()->get_subcommands().empty())
            return {2, "ddmr bench: a benchmark is needed: " + subcommand_names(*chosen.front(), " or ") +
                           "\n(see 'ddmr bench --help')\n"};
    }
    return {};
}

void apply_overrides(const RunOptions& o, AppConfig& cfg) {
    if (o.controller) cfg.dynamic_law = *o.controller;
    if (o.kinematic) cfg.kinematic_law = *o.kinematic;
    if (o.trajectory) {
        TrajectoryType t = TrajectoryType::waypoints;
        if (value_in(kTrajectoryTypeNames, *o.trajectory, t) && t != TrajectoryType::waypoints) {
            cfg.trajectory.type = t;
        } else {  // a .csv file (the validator let nothing else through)
            cfg.trajectory.type = TrajectoryType::waypoints;
            cfg.trajectory.waypoints_file = *o.trajectory;
        }
    }
    if (o.duration_s) cfg.duration_s = *o.duration_s;
    if (o.seed) cfg.plant.seed = *o.seed;
    if (o.out_dir) cfg.out_dir = *o.out_dir;
    if (o.realtime) cfg.realtime = true;
    if (o.commands_file) cfg.live_commands_file = *o.commands_file;
}

}  // namespace ddmr::tools
