// ddmr — the firmware executable: `ddmr run` runs the cascade on the simulated robot or on CAN
// drives; `ddmr sim-node` is the simulated robot behind emulated CAN drives (HIL). Exit codes: 0 done, 1 the run faulted or a backend failed to start, 2 bad input
// (command line, configuration, CSV) — and on 2 nothing has run.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "ddmr/tools/app_config.hpp"
#include "ddmr/tools/cli.hpp"
#include "ddmr/tools/compare.hpp"
#include "ddmr/tools/io.hpp"
#include "ddmr/tools/runner.hpp"
#include "ddmr/tools/sim_node_cli.hpp"
#include "ddmr/tools/yaml_reader.hpp"

#ifdef DDMR_WITH_ALLOC_COUNTER
#include "alloc_counter.hpp"
#endif

namespace ddmr::tools {
int bench_main(const std::vector<std::string>& args, const std::string& config_dir);  // bench_main.cpp
}

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signals{0};
extern "C" void on_signal(int) {
    g_stop.store(true);
    if (g_signals.fetch_add(1) >= 1) std::_Exit(130);  // second signal forces it
}
}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    if (!args.empty() && args[0] == "sim-node") {
        ddmr::tools::SimNodeOptions opt;
        try {
            opt = ddmr::tools::parse_sim_node_cli({args.begin() + 1, args.end()}, DDMR_CONFIG_DIR "/odrive-vcan.yaml");
        } catch (const ddmr::tools::UsageError& e) {
            std::fprintf(stderr, "ddmr sim-node: %s\n(see 'ddmr sim-node --help')\n", e.what());
            return 2;
        }
        if (opt.help) {
            std::fputs(ddmr::tools::sim_node_usage().c_str(), stdout);
            return 0;
        }
        return ddmr::tools::run_sim_node(opt);
    }
    if (!args.empty() && args[0] == "bench") return ddmr::tools::bench_main({args.begin() + 1, args.end()}, DDMR_CONFIG_DIR);
    if (!args.empty() && args[0] == "compare") {
        ddmr::tools::CompareOptions opt;
        try {
            opt = ddmr::tools::parse_compare_cli({args.begin() + 1, args.end()}, DDMR_CONFIG_DIR "/paper.yaml",
                                                 DDMR_TOOLS_DIR "/plot_compare.py");
        } catch (const ddmr::tools::UsageError& e) {
            std::fprintf(stderr, "ddmr compare: %s\n(see 'ddmr compare --help')\n", e.what());
            return 2;
        }
        if (opt.help) {
            std::fputs(ddmr::tools::compare_usage().c_str(), stdout);
            return 0;
        }
        return ddmr::tools::run_compare(opt);
    }
    ddmr::tools::CliCommand cmd;
    try {
        cmd = ddmr::tools::parse_cli(args, DDMR_CONFIG_DIR "/paper.yaml");
    } catch (const ddmr::tools::UsageError& e) {
        std::fprintf(stderr, "ddmr: %s\n(see 'ddmr --help')\n", e.what());
        return 2;
    }
    if (cmd.help) {
        std::fputs(ddmr::tools::usage_text().c_str(), stdout);
        return 0;
    }

    ddmr::tools::AppConfig cfg;
    try {
        cfg = ddmr::tools::load_app_config(cmd.config_file);
        ddmr::tools::apply_overrides(cmd, cfg);
        ddmr::tools::validate_backend_config(cfg);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 2;
    }

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    ddmr::tools::RunHooks hooks;
    hooks.stop = &g_stop;
#ifdef DDMR_WITH_ALLOC_COUNTER
    hooks.allocations_this_thread = &ddmr::test::allocations_this_thread;
#endif
    ddmr::tools::install_backends(hooks);
    hooks.warn = [](const std::string& w) { std::fprintf(stderr, "ddmr: real-time: %s\n", w.c_str()); };

    ddmr::tools::RunResult res;
    try {
        res = ddmr::tools::run(cfg, hooks);
    } catch (const ddmr::tools::ConfigError& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 2;
    } catch (const ddmr::tools::InputError& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr: %s\n", e.what());
        return 1;
    }
    const std::string summary = ddmr::tools::format_summary(cfg, res);
    std::fputs(summary.c_str(), stdout);
    if (!res.telemetry_path.empty()) {
        const auto p = std::filesystem::path(cfg.out_dir) / "summary.txt";
        if (std::FILE* f = std::fopen(p.string().c_str(), "w")) {
            std::fputs(summary.c_str(), f);
            std::fclose(f);
        }
    }
    if (res.telemetry_io_error) return 1;
    // A run that ended in a fault or an e-stop is exit code 1; a controlled stop (signal,
    // trajectory end) or the end of the duration is 0.
    return res.state == ddmr::fw::SupervisorState::fault || res.state == ddmr::fw::SupervisorState::estop ? 1 : 0;
}
