// ddmr — the firmware executable: `ddmr run` runs the cascade on the simulated robot or on CAN
// drives; `ddmr sim-node` is the simulated robot behind emulated CAN drives (HIL); `ddmr compare`
// the study; `ddmr bench` the benchmarks; `ddmr check` the preflight on the CAN drives
// (tools/src/check_main.cpp, its own signal handling while the drives are enabled). The command line: tools/cli.hpp. Exit codes: 0 done,
// 1 the run faulted, a backend failed to start, or the drives did not confirm the stop, 2 bad
// input (command line, configuration, CSV) — and on 2 nothing has run.
//
// Signals (SIGINT, SIGTERM, SIGHUP — an SSH session dropping —, SIGQUIT, handled alike): the
// first asks for the controlled stop (supervisor.stop_mode: the reference decelerates along its
// path, holds, or the torque ramps to 0; then the drives' stop()); a second cuts
// the stop short: no further cycle, the drives' stop() at once (zero torque, disable, confirmed).
// None ends the process before the drives were stopped; only SIGKILL leaves it to the drives'
// own timeouts. SIGPIPE is ignored (a dropped session's closed pipe must not kill the run: the
// write fails instead).
#include <signal.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "ddmr/drivers/can_config.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/backends.hpp"
#include "ddmr/host/board_header.hpp"
#include "ddmr/host/dds_producer.hpp"
#include "ddmr/host/io.hpp"
#include "ddmr/host/paths.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/settings/config_keys.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/study/compare.hpp"
#include "ddmr/tools/cli.hpp"
#include "ddmr/tools/sim_node_cli.hpp"

#ifdef DDMR_WITH_ALLOC_COUNTER
#include "alloc_counter.hpp"
#endif

namespace {
std::atomic<bool> g_stop{false};
std::atomic<bool> g_stop_now{false};
std::atomic<int> g_signals{0};
// Async-signal-safe: lock-free atomics only. The loop and the stop path read them.
extern "C" void on_signal(int) {
    g_stop.store(true);
    if (g_signals.fetch_add(1) >= 1) g_stop_now.store(true);  // second signal: stop at once, never skip stop()
}
void install_signal_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaction(sig, &sa, nullptr);
    struct sigaction ign {};
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    sigaction(SIGPIPE, &ign, nullptr);
}
}  // namespace

int main(int argc, char** argv) {
    const std::vector<std::string> args(argv + 1, argv + argc);
    ddmr::tools::CommandLine cl;
    const ddmr::tools::CliOutcome parsed = ddmr::tools::parse_command_line(
        args, {ddmr::host::shipped_config_dir(), ddmr::host::share_dir() + "/plot_compare.py"}, cl);
    if (parsed.exit_code >= 0) {
        std::fputs(parsed.text.c_str(), parsed.exit_code == 0 ? stdout : stderr);
        return parsed.exit_code;
    }
    switch (cl.command) {
        case ddmr::tools::Command::sim_node: return ddmr::tools::run_sim_node(cl.sim_node);
        case ddmr::tools::Command::compare: return ddmr::study::run_compare(cl.compare);
        case ddmr::tools::Command::bench: return ddmr::bench::run_bench(cl.bench);
        case ddmr::tools::Command::check: return ddmr::tools::run_check(cl.check);
        case ddmr::tools::Command::calibrate:
            return ddmr::host::run_calibrate(cl.calibrate);                            // UMBmark (calibrate.hpp)
        case ddmr::tools::Command::teleop: return ddmr::tools::run_teleop(cl.teleop);  // dds (docs/ros2.md)
        case ddmr::tools::Command::send_path: return ddmr::tools::run_send_path(cl.send_path);
        case ddmr::tools::Command::echo: return ddmr::tools::run_echo(cl.echo);
        case ddmr::tools::Command::keys: return ddmr::tools::run_keys(cl.keys);  // DDS Security keystore
        case ddmr::tools::Command::config: {
            if (!cl.config.emit_header.empty())
                return ddmr::host::emit_board_header(cl.config.config_file, cl.config.emit_header);
            ddmr::settings::KeyTable keys = ddmr::host::app_key_table();
            const ddmr::settings::KeyTable can = ddmr::drivers::can_key_table();
            for (const ddmr::settings::ConfigKey& k : can.rows()) keys.add(k);
            std::fputs(ddmr::settings::format_key_table(keys, cl.config.markdown).c_str(), stdout);
            return 0;
        }
        case ddmr::tools::Command::run: break;
    }
    const ddmr::tools::RunOptions& cmd = cl.run;

    ddmr::host::AppConfig cfg;
    try {
        cfg = ddmr::host::load_app_config(cmd.config_file);
        ddmr::tools::apply_overrides(cmd, cfg);
        ddmr::host::validate_backend_config(cfg);
        if (cfg.telemetry) ddmr::host::check_output_dir(cfg.out_dir);  // before any backend opens
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 2;
    }

    install_signal_handlers();
    ddmr::host::RunHooks hooks;
    hooks.stop = &g_stop;
    hooks.stop_now = &g_stop_now;
#ifdef DDMR_WITH_ALLOC_COUNTER
    hooks.allocations_this_thread = &ddmr::test::allocations_this_thread;
    hooks.mirror_allocations = &ddmr::test::mirror_this_thread;
#endif
    ddmr::host::install_backends(hooks);
    hooks.warn = [](const std::string& w) { std::fprintf(stderr, "ddmr: real-time: %s\n", w.c_str()); };

    // dds.enabled: the DDS node is the live producer (docs/ros2.md); made in run(), before the loop.
    std::unique_ptr<ddmr::host::LiveProducer> dds_producer;
    ddmr::host::RunResult res;
    try {
        if (cfg.dds.enabled) {
            dds_producer = ddmr::host::make_dds_producer(cfg);
            hooks.live_producer = dds_producer.get();
        }
        res = ddmr::host::run(cfg, hooks);
    } catch (const ddmr::settings::ConfigError& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 2;
    } catch (const ddmr::host::InputError& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 1;
    }
    const std::string summary = ddmr::host::format_summary(cfg, res);
    std::fputs(summary.c_str(), stdout);
    if (!res.telemetry_path.empty()) {
        const auto p = std::filesystem::path(cfg.out_dir) / "summary.txt";
        if (std::FILE* f = std::fopen(p.string().c_str(), "w")) {
            std::fputs(summary.c_str(), f);
            std::fclose(f);
        }
    }
    if (res.telemetry_io_error) return 1;
    // Drives that did not confirm the stop (torque 0 + disabled) may still hold torque: exit 1,
    // whatever the loop's end was.
    if (res.stop_ran && !res.stop.confirmed) {
        std::fprintf(stderr, "ddmr: %s\n", ddmr::host::format_stop_line(res.stop).c_str());
        return 1;
    }
    // A run that ended in a fault or an e-stop is exit code 1; a controlled stop (signal,
    // trajectory end) or the end of the duration is 0.
    return res.state == ddmr::fw::SupervisorState::fault || res.state == ddmr::fw::SupervisorState::estop ? 1 : 0;
}
