// `ddmr check`: the preflight (ddmr/tools/check_cli.hpp, docs/safety.md "Preflight: ddmr check").
// The phases in order: listen only, then (--enable) each wheel in turn at zero torque, its
// direction turned by hand, the host's silence and the drive's reaction, the stop. What was heard
// is judged by ddmr/drivers/preflight_check.hpp; here the listener and the drives are opened, the
// phases run and the tables printed.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/drivers/preflight.hpp"
#include "ddmr/drivers/preflight_check.hpp"
#include "ddmr/drivers/protocol.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/socketcan/link_control.hpp"
#include "ddmr/socketcan/listen_socket.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"
#include "ddmr/tools/check_cli.hpp"

namespace ddmr::tools {

namespace {

namespace pf = drivers::preflight;
using linux_clock::monotonic_now_ns;
using pf::CheckTable;
using pf::Heard;
using pf::kWheelName;
using pf::Verdict;

// SIGINT / SIGTERM / SIGHUP / SIGQUIT while enabled: the zero-torque loop ends, the drives' stop()
// runs (never a process end with the drives enabled), exit 1.
std::atomic<bool> g_check_stop{false};
extern "C" void on_check_signal(int) { g_check_stop.store(true); }
void install_check_signals() {
    struct sigaction sa {};
    sa.sa_handler = on_check_signal;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaction(sig, &sa, nullptr);
}

void print_table(const CheckTable& t, const std::string& title) {
    std::printf("\n%s\n", title.c_str());
    std::size_t w0 = 4, w1 = 8;
    for (const CheckTable::Row& r : t.rows) {
        w0 = std::max(w0, r.item.size());
        w1 = std::max(w1, r.expected.size());
    }
    std::printf("  %-6s %-*s  %-*s  %s\n", "", static_cast<int>(w0), "item", static_cast<int>(w1), "expected", "found");
    for (const CheckTable::Row& r : t.rows)
        std::printf("  %-6s %-*s  %-*s  %s\n",
                    r.verdict == Verdict::ok     ? "ok"
                    : r.verdict == Verdict::fail ? "FAIL"
                                                 : "note",
                    static_cast<int>(w0), r.item.c_str(), static_cast<int>(w1), r.expected.c_str(), r.found.c_str());
    std::fflush(stdout);
}

// What the configuration says the bus must carry. Throws ConfigError / CanBackendError.
struct CheckSetup {
    drivers::CanBackendConfig can;
    const drivers::ProtocolDescriptor* proto = nullptr;
    drivers::PreflightExpect expect;
    drivers::BusBudget budget;
    double rate_hz = 0.0;  // [Hz] the zero-torque loop
};
CheckSetup load_setup(const CheckOptions& opt) {
    CheckSetup s;
    const host::AppConfig cfg = host::load_app_config(opt.config_file);
    if (!cfg.can.IsDefined() || cfg.can.IsNull()) throw settings::ConfigError(opt.config_file + ": can: missing");
    settings::YamlMap section(cfg.can, cfg.source, "can");
    s.can = drivers::parse_can_config(section);
    if (opt.interface) s.can.interface = *opt.interface;
    s.proto = &drivers::protocol_of(s.can);
    if (s.proto->preflight == nullptr)
        throw settings::ConfigError("can.protocol " + std::string(s.proto->name) + " has no preflight (ddmr check)");
    s.proto->validate(s.can);
    s.expect = s.proto->preflight->expect(s.can);
    s.rate_hz = opt.rate_hz > 0.0 ? opt.rate_hz : cfg.rate_hz;
    s.budget = drivers::can_bus_budget(s.can, s.rate_hz);
    return s;
}

// The listen phase: nothing is sent. Its FAIL rows.
int listen_phase(const CheckOptions& opt, const CheckSetup& s, can::CanListener& listener, pf::ListenFacts facts) {
    std::printf("ddmr check: %s, protocol %s, listening only for %.1f s (nothing is sent)\n", s.can.interface.c_str(),
                s.proto->name, opt.listen_s);
    std::fflush(stdout);
    Heard heard;
    heard.witness = false;  // the listen phase judges states by `classify`; the witness is --enable's
    const std::int64_t t_listen = listener.now_ns();
    pf::drain(listener, t_listen + static_cast<std::int64_t>(opt.listen_s * 1e9), heard, *s.proto->preflight, s.can);
    facts.window_s = static_cast<double>(listener.now_ns() - t_listen) * 1e-9;
    facts.enable_follows = opt.enable;
    CheckTable listen;
    pf::judge_listen(heard, s.expect, *s.proto->preflight, s.can, listener, facts, listen);
    print_table(listen, "listen only:");
    return listen.failures();
}

// The enable phases' masks: 1 (right; the left held disabled), then 2 (left; the right held
// disabled); 3 (both together) where the drive cannot enable one wheel alone, and why.
std::vector<std::uint8_t> enable_order(const drivers::PreflightExpect& e) {
    CheckTable order;
    if (e.wheels_apart) {
        order.add("enable order", "each wheel in turn", "right alone, then left alone (the other held disabled)",
                  Verdict::ok);
    } else {
        order.add("enable order", "each wheel in turn",
                  "both wheels are enabled together because the drive cannot do otherwise: " + e.together_why,
                  Verdict::note);
        std::printf("\nenable: both wheels are enabled together because the drive cannot do otherwise (%s)\n",
                    e.together_why.c_str());
    }
    print_table(order, "enable order:");
    return e.wheels_apart ? std::vector<std::uint8_t>{1, 2} : std::vector<std::uint8_t>{3};
}

// The drives at zero torque through the protocol's own driver, one cycle per period, the bus
// drained into `during` between cycles (the listener sleeps until each cycle's deadline).
class ZeroTorqueLoop {
public:
    ZeroTorqueLoop(hal::WheelDrives& drives, can::CanListener& listener, const CheckSetup& s, const bool on[2],
                   Heard& during)
        : drives_(drives),
          listener_(listener),
          s_(s),
          on_{on[0], on[1]},
          during_(during),
          period_ns_(static_cast<std::int64_t>(std::llround(1e9 / s.rate_hz))) {}

    // Runs for `seconds`, calling each(ns since the start) after every cycle; false once a drive
    // reported a fault or a signal came (fault_text() says which).
    template <class Each>
    bool run_for(double seconds, Each&& each) {
        const std::int64_t t0 = monotonic_now_ns();
        const std::int64_t end = t0 + static_cast<std::int64_t>(seconds * 1e9);
        std::int64_t next = t0;
        while (next < end) {
            pf::drain(listener_, next, during_, *s_.proto->preflight, s_.can);
            const std::int64_t now = monotonic_now_ns();
            if (g_check_stop.load()) {
                faulted_ = true;
                fault_text_ = "interrupted by a signal";
                return false;
            }
            if (!cycle(now)) return false;
            each(now - t0);
            next += period_ns_;
            if (now - next > 10 * period_ns_) next = now;  // a stall: re-phase
        }
        return true;
    }
    const hal::DriveFeedback& feedback() const { return fb_; }
    const std::string& fault_text() const { return fault_text_; }
    std::int64_t last_write_ns() const { return last_write_ns_; }

private:
    bool cycle(std::int64_t now) {
        drives_.read(now, fb_);
        drives_.write(now, zero_);
        last_write_ns_ = monotonic_now_ns();
        for (int w = 0; w < 2 && !faulted_; ++w)
            if (fb_.wheel[w].fault) {
                faulted_ = true;
                fault_text_ = std::string(kWheelName[w]) + (on_[w] ? "" : " (held disabled)") + ": fault, error " +
                              pf::hex(fb_.wheel[w].error) + ", state " + pf::hex(fb_.wheel[w].status);
            }
        return !faulted_;
    }
    hal::WheelDrives& drives_;
    can::CanListener& listener_;
    const CheckSetup& s_;
    bool on_[2];
    Heard& during_;
    std::int64_t period_ns_;
    hal::DriveFeedback fb_{};
    hal::TorqueCommand zero_{};
    std::int64_t last_write_ns_ = 0;
    bool faulted_ = false;
    std::string fault_text_;
};

// The direction check: the enabled wheel(s) turned forward by hand, the angles printed meanwhile.
bool direction_step(const CheckOptions& opt, ZeroTorqueLoop& loop, const bool on[2], const std::string& pre,
                    CheckTable& t) {
    const bool both = on[0] && on[1];
    std::printf("\ndirection: turn the %s FORWARD by hand (the robot's forward), at least %.2f rad, within %.0f s\n",
                both ? "wheels" : (std::string(kWheelName[on[0] ? 0 : 1]) + " wheel").c_str(), opt.turn_min_rad,
                opt.turn_s);
    std::fflush(stdout);
    const double a0[2] = {loop.feedback().wheel[0].angle_rad, loop.feedback().wheel[1].angle_rad};
    std::int64_t next_print = 0;
    const bool tty = ::isatty(STDOUT_FILENO) != 0;
    const bool ok = loop.run_for(opt.turn_s, [&](std::int64_t dt) {
        if (dt < next_print) return;
        next_print += 100'000'000;  // 10 lines a second
        std::printf("  t %5.1f s", static_cast<double>(dt) * 1e-9);
        for (int w = 0; w < 2; ++w)
            if (on[w]) std::printf("   %s %+8.3f rad", kWheelName[w], loop.feedback().wheel[w].angle_rad - a0[w]);
        std::printf(tty ? "\r" : "\n");
        std::fflush(stdout);
    });
    if (tty) std::printf("\n");
    if (!ok) {
        t.add(pre + "direction", "no fault", loop.fault_text(), Verdict::fail);
        return false;
    }
    const double turned[2] = {loop.feedback().wheel[0].angle_rad - a0[0], loop.feedback().wheel[1].angle_rad - a0[1]};
    pf::judge_direction(turned, on, opt.turn_min_rad, pre, t);
    return true;
}

// The host-loss test: the host goes silent (no frame at all), the enabled drives must react
// within the configured time; then the configured reaction asked of each (CiA 402: the
// statusword over SDO; ODrive's is the idle state in the report).
void host_loss_step(const CheckSetup& s, can::CanListener& listener, const ZeroTorqueLoop& loop, const Heard& during,
                    const bool on[2], const std::string& pre, CheckTable& t) {
    const drivers::PreflightExpect& e = s.expect;
    std::printf("\nhost loss: the host goes silent (no frame at all); %s expected within %.3f s\n", e.host_loss_name,
                e.host_loss_timeout_s);
    std::fflush(stdout);
    const auto tested = pf::tested_nodes(e, on);
    const std::int64_t deadline =
        loop.last_write_ns() +
        static_cast<std::int64_t>((e.host_loss_timeout_s + pf::host_loss_slack_s(e) + 0.5) * 1e9);
    const Heard silent = pf::listen_for_host_loss(listener, deadline, tested, *s.proto->preflight, s.can, g_check_stop);
    pf::judge_host_loss(during, silent, loop.last_write_ns(), e, tested, pre, t);
    if (s.proto->preflight->host_loss_reaction == nullptr) return;
    try {
        socketcan::SocketCanBus ask(s.can.interface, s.proto->rx_ids(s.can));
        linux_clock::MonotonicClock clk;
        for (int w = 0; w < 2; ++w) {
            if (!on[w]) continue;
            char msg[200] = {};
            const bool r = s.proto->preflight->host_loss_reaction(s.can, ask, clk, w, msg, sizeof msg);
            t.add(pre + kWheelName[w] + " host-loss reaction", "the configured one", msg,
                  r ? Verdict::ok : Verdict::fail);
        }
    } catch (const std::exception& ex) {
        t.add(pre + "host-loss reaction", "the configured one", ex.what(), Verdict::fail);
    }
}

struct PhaseOutcome {
    int failures = 0;
    bool go_on = false;  // the next wheel may be enabled
    bool opened = true;  // the drives could be opened (false: exit 1 at once)
};

// One enable phase: the wheels of `mask` at zero torque, the other held disabled.
PhaseOutcome enable_phase(const CheckOptions& opt, const CheckSetup& s, can::CanListener& listener, std::uint8_t mask) {
    const bool on[2] = {(mask & 1u) != 0, (mask & 2u) != 0};
    const std::string label = mask == 3 ? std::string("both") : std::string(kWheelName[mask == 1 ? 0 : 1]);
    const std::string pre = "[" + label + "] ";
    const drivers::PreflightProtocol& pp = *s.proto->preflight;
    drivers::CanBackendConfig phase_cfg = s.can;
    phase_cfg.enable_mask = mask;
    std::unique_ptr<hal::WheelDrives> drives;
    try {
        drives = drivers::make_can_wheel_drives(phase_cfg, s.rate_hz);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr check: %s\n", e.what());
        return {0, false, false};
    }
    if (mask == 3) std::printf("\nenable: both drives to torque control at 0 Nm (%g Hz loop)\n", s.rate_hz);
    else
        std::printf(
            "\nenable: the %s wheel's drive to torque control at 0 Nm, the %s wheel's held disabled (%g Hz loop)\n",
            kWheelName[on[0] ? 0 : 1], kWheelName[on[0] ? 1 : 0], s.rate_hz);
    std::fflush(stdout);
    {  // what the bus carried before this phase (the last phase's stop) is not this phase's
        Heard before;
        pf::drain_queued(listener, before, pp, s.can);
    }
    CheckTable t;
    Heard during;
    const std::uint32_t lost0 = listener.dropped();
    const hal::StartResult st = drives->start();
    // What came while start() ran is not witnessed: a wheel held off may still report the last
    // phase's quick stop until start() has brought it down (and confirmed it, over SDO / its
    // heartbeat, before it enabled the other). From here on every report counts.
    during.witness = false;
    pf::drain_queued(listener, during, pp, s.can);
    during.witness = true;
    t.add(pre + "zero-torque enable",
          mask == 3 ? "torque control at 0 Nm" : "torque control at 0 Nm, the other disabled", st.message,
          st.ok ? Verdict::ok : Verdict::fail);
    ZeroTorqueLoop loop(*drives, listener, s, on, during);
    bool ok = st.ok;
    if (ok) {
        ok = loop.run_for(opt.hold_s, [](std::int64_t) {});
        const hal::DriveFeedback& fb = loop.feedback();
        std::string found;
        for (int w = 0; w < 2; ++w)
            found += std::string(w ? ", " : "") + kWheelName[w] + (fb.wheel[w].valid ? " feedback ok" : " no feedback");
        t.add(pre + "zero torque held " + pf::fmt("%.1f s", opt.hold_s), "no fault, feedback from both",
              ok ? found : loop.fault_text(),
              ok && fb.wheel[0].valid && fb.wheel[1].valid ? Verdict::ok : Verdict::fail);
    }
    if (ok && opt.turn_s > 0.0) ok = direction_step(opt, loop, on, pre, t);
    if (st.ok) pf::judge_start_heartbeats(during, s.expect, pre, t);
    if (st.ok && pp.wheel_powered != nullptr) pf::judge_witness(during, on, pre, t);
    if (ok && s.expect.host_loss_configured) host_loss_step(s, listener, loop, during, on, pre, t);
    else if (ok) t.add(pre + s.expect.host_loss_name, "configured", "off: not tested", Verdict::fail);
    const hal::StopResult sr = drives->stop();
    t.add(pre + "stop", "drives disabled", std::string(sr.confirmed ? "confirmed: " : "NOT CONFIRMED: ") + sr.message,
          sr.confirmed ? Verdict::ok : Verdict::note);
    pf::add_listener_row(t, pre, listener.dropped() - lost0);
    print_table(t, mask == 3 ? "enable (both wheels):" : "enable (" + label + " wheel alone):");
    // A fault, a signal or a stop the drives did not confirm ends the check (the next wheel is
    // never enabled beside one that may still be); a mismatch (direction) goes on to the next wheel.
    return {t.failures(), ok && sr.confirmed, true};
}

}  // namespace

int run_check(const CheckOptions& opt) {
    CheckSetup s;
    try {
        s = load_setup(opt);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr check: %s\n", e.what());
        return 2;
    }
    std::unique_ptr<socketcan::ListenSocket> listener;
    pf::ListenFacts facts;
    facts.link_virtual = s.can.is_virtual;
    facts.budget = s.budget;
    try {
        listener = std::make_unique<socketcan::ListenSocket>(s.can.interface);
        // The controller state as the kernel has it (read over netlink: nothing on the bus).
        std::unique_ptr<socketcan::CanLinkControl> link =
            socketcan::make_link_control(s.can.interface, s.can.is_virtual);
        facts.link_virtual = link->is_virtual();
        facts.link_state = link->query_state();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr check: %s\n", e.what());
        return 1;
    }
    int failures = listen_phase(opt, s, *listener, facts);
    if (!opt.enable) {
        std::printf("\n%s\n", failures == 0
                                  ? "check: everything heard matches the configuration (listen only; --enable "
                                    "for the enable, direction and host-loss tests)"
                                  : "check: MISMATCH (the FAIL rows above)");
        return failures == 0 ? 0 : 1;
    }
    if (failures > 0) {
        std::printf("\ncheck: MISMATCH while listening: the drives are not enabled (the FAIL rows above)\n");
        return 1;
    }
    install_check_signals();
    for (const std::uint8_t mask : enable_order(s.expect)) {
        const PhaseOutcome o = enable_phase(opt, s, *listener, mask);
        if (!o.opened) return 1;
        failures += o.failures;
        if (!o.go_on) break;
    }
    std::printf("\n%s\n", failures == 0 ? "check: everything matches the configuration"
                                        : "check: MISMATCH (the FAIL rows above)");
    return failures == 0 ? 0 : 1;
}

}  // namespace ddmr::tools
