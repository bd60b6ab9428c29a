// `ddmr sim-node`: the simulated robot behind emulated wheel drives on a CAN interface, in real
// time from its own clock (CLOCK_MONOTONIC, absolute sleeps), logging the plant's true state.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>

#include "ddmr/drivers/can_config.hpp"
#include "ddmr/drivers/protocol.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/io.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/sim/can_emulators.hpp"
#include "ddmr/sim/sim_node.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"
#include "ddmr/tools/sim_node_cli.hpp"

namespace ddmr::tools {

using namespace ddmr::settings;
using namespace ddmr::host;

namespace {
std::atomic<bool> g_node_stop{false};
extern "C" void on_node_signal(int) { g_node_stop.store(true); }
}  // namespace

int run_sim_node(const SimNodeOptions& opt) {
    AppConfig cfg;
    drivers::CanBackendConfig can_cfg;
    try {
        cfg = load_app_config(opt.config_file);
        resolve_initial_pose(cfg);  // the plant starts where `ddmr run` on this file puts the robot
        if (!cfg.can.IsDefined() || cfg.can.IsNull()) throw ConfigError(opt.config_file + ": can: missing");
        if (opt.protocol) cfg.can["protocol"] = *opt.protocol;  // before parsing: the protocol parses its own keys
        YamlMap section(cfg.can, cfg.source, "can");
        can_cfg = drivers::parse_can_config(section);
        if (opt.interface) can_cfg.interface = *opt.interface;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr sim-node: %s\n", e.what());
        return 2;
    }
    sim::FaultSwitches faults = opt.faults;
    if (faults.silent_node >= 0) {
        const drivers::ProtocolDescriptor& p = drivers::protocol_of(can_cfg);
        if (p.preflight == nullptr) {
            std::fprintf(stderr, "ddmr sim-node: --silent-node: protocol %s does not say which node a frame is of\n",
                         p.name);
            return 2;
        }
        faults.frame_node = p.preflight->node_of;
    }
    const double rate = opt.rate_hz > 0.0 ? opt.rate_hz : 2.0 * cfg.rate_hz;
    std::unique_ptr<sim::SimRobot> robot;
    std::unique_ptr<sim::DriveEmulator> emu;
    try {
        robot = std::make_unique<sim::SimRobot>(cfg.plant, cfg.sensors);
        emu = sim::make_drive_emulator(can_cfg);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr sim-node: %s\n", e.what());
        return 2;
    }
    std::unique_ptr<socketcan::SocketCanBus> bus;
    try {
        const std::vector<std::uint32_t> ids = emu->rx_ids();
        // The emulated drives never look at receive times: no kernel stamps, no clock reads for them.
        bus = std::make_unique<socketcan::SocketCanBus>(can_cfg.interface, ids, socketcan::RxTimestamps::none);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr sim-node: %s\n", e.what());
        return 1;
    }
    std::filesystem::create_directories(opt.out_dir);
    const std::string log_path = (std::filesystem::path(opt.out_dir) / "sim_state.csv").string();
    std::FILE* log = std::fopen(log_path.c_str(), "w");
    if (log == nullptr) {
        std::fprintf(stderr, "ddmr sim-node: %s: %s\n", log_path.c_str(), std::strerror(errno));
        return 1;
    }
    static char logbuf[1 << 16];  // 64 KB: a larger flush holds a UML guest for milliseconds
    std::setvbuf(log, logbuf, _IOFBF, sizeof logbuf);
    std::fputs(
        "t_mono_ns,t[s],x[m],y[m],theta[rad],v[m/s],omega[rad/s],phi_r[rad],phi_l[rad],"
        "tau_r[Nm],tau_l[Nm],state_r,state_l,error_r,error_l,enabled_r,enabled_l\n",
        log);

    sim::SimNode node(*robot, *emu, *bus, faults);
    std::signal(SIGINT, on_node_signal);
    std::signal(SIGTERM, on_node_signal);
    linux_clock::MonotonicClock clock;
    const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate));
    const std::int64_t t0 = clock.now_ns();
    std::printf("sim-node: ready on %s (%s), %.0f Hz, true state -> %s\n", can_cfg.interface.c_str(), emu->protocol(),
                rate, log_path.c_str());
    std::fflush(stdout);
    std::uint64_t k = 0;
    std::uint64_t overruns = 0;
    std::int64_t lead_ns = 0;  // [ns] sample → send latency, estimated (below)
    std::int64_t last_sample_ns = t0;
    while (!g_node_stop.load()) {
        const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * period_ns;
        linux_clock::sleep_until_ns(deadline);
        node.receive();  // first: then the clock read, the samples at it and their send are back to back
        const std::int64_t now = clock.now_ns();
        if (now - deadline >= period_ns) {  // re-phase, never burst
            const std::int64_t missed = (now - deadline) / period_ns;
            k += static_cast<std::uint64_t>(missed);
            overruns += 1;
        }
        // A drive samples and transmits at once; here the frames leave after the plant step and a
        // system call (0.05-0.15 ms inside User-Mode Linux), so they would carry a receive stamp
        // later than their sample and the firmware would take them for fresher than they are
        // (a 0.1 mm along-track bias at 1 m/s). So the drives sample at now + lead, lead being
        // half the measured span from this clock read to the end of the send (the stamp lies
        // within it), averaged over the ticks; a stalled tick (> 2 ms) does not count.
        const std::int64_t t_sample = std::max(now + lead_ns, last_sample_ns);
        last_sample_ns = t_sample;
        const double t = static_cast<double>(t_sample - t0) * 1e-9;
        if (opt.duration_s > 0.0 && t >= opt.duration_s) break;
        if (opt.die_at_s >= 0.0 && t >= opt.die_at_s) {
            std::fflush(log);
            std::printf("sim-node: dying at %.3f s (--die-at)\n", t);
            std::fflush(stdout);
            std::raise(SIGKILL);
        }
        node.advance(t);
        const std::int64_t span = clock.now_ns() - now;
        if (span >= 0 && span < 2'000'000) lead_ns += (span / 2 - lead_ns) / 16;
        if (k % static_cast<std::uint64_t>(opt.log_every) == 0) {
            const sim::PlantState& s = robot->plant().state();
            const sim::EmulatorStatus& st = emu->status();
            std::fprintf(log, "%lld,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%u,%u,%u,%d,%d\n",
                         static_cast<long long>(t_sample), t, s.x, s.y, s.theta, s.v, s.w, s.phi_r, s.phi_l,
                         robot->plant().applied_torque(0), robot->plant().applied_torque(1), st.state[0], st.state[1],
                         st.error[0], st.error[1], st.torque_enabled[0] ? 1 : 0, st.torque_enabled[1] ? 1 : 0);
        }
        ++k;
    }
    std::fclose(log);
    const sim::SimNodeCounters& c = node.counters();
    const sim::EmulatorStatus& st = emu->status();
    std::printf("sim-node: sampled %.1f us ahead of the clock read (its measured sample -> send latency)\n",
                static_cast<double>(lead_ns) * 1e-3);
    std::printf(
        "sim-node: %llu steps (%llu overruns), rx %llu, tx %llu, dropped %llu, tx failed %llu, "
        "ignored %llu, refused torque %llu\n",
        static_cast<unsigned long long>(c.steps), static_cast<unsigned long long>(overruns),
        static_cast<unsigned long long>(c.rx_frames), static_cast<unsigned long long>(c.tx_frames),
        static_cast<unsigned long long>(c.tx_dropped), static_cast<unsigned long long>(c.tx_failed),
        static_cast<unsigned long long>(st.rx_ignored), static_cast<unsigned long long>(st.refused_torque));
    return 0;
}

}  // namespace ddmr::tools
