// `ddmr check`: the preflight (ddmr/tools/check_cli.hpp, docs/safety.md "Preflight: ddmr check").
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/drivers/preflight.hpp"
#include "ddmr/drivers/protocol.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/socketcan/error_frame.hpp"
#include "ddmr/socketcan/link_control.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/tools/check_cli.hpp"
#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::tools {

using namespace ddmr::settings;
using namespace ddmr::host;

namespace {

using linux_clock::monotonic_now_ns;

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

// A receive-only raw CAN socket: no filter (every data frame of the bus) and every error frame.
// It has no send path at all: the listen phase cannot transmit.
class Listener {
public:
    explicit Listener(const std::string& iface) {
        fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
        if (fd_ < 0) throw socketcan::SocketCanError(iface + ": CAN socket: " + std::strerror(errno));
        struct ifreq ifr {};
        std::snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface.c_str());
        if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
            const int e = errno;
            ::close(fd_);
            throw socketcan::SocketCanError(iface + ": no such CAN interface (" + std::strerror(e) + ")");
        }
        const can_err_mask_t err = CAN_ERR_MASK;
        ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err, sizeof err);
        // Each frame dated by the kernel when it arrived, not when this process got to read it: a
        // loaded host reads in batches, which would squeeze the heartbeat gaps and delay the host-loss
        // reports. A queue the check did not keep up with is counted (SO_RXQ_OVFL) and reported.
        // (Its size stays the system's: an 8 MiB queue forced here made the loaded User-Mode Linux
        // guest stall the check past the drives' 0.3 s heartbeat consumer, 3 runs in 7.)
        const int one = 1;
        if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0 ||
            ::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) {
            const int e = errno;
            ::close(fd_);
            throw socketcan::SocketCanError(iface + ": cannot enable receive timestamps / drop counts (" +
                                            std::strerror(e) + ")");
        }
        struct sockaddr_can a {};
        a.can_family = AF_CAN;
        a.can_ifindex = ifr.ifr_ifindex;
        if (::bind(fd_, reinterpret_cast<struct sockaddr*>(&a), sizeof a) < 0) {
            const int e = errno;
            ::close(fd_);
            throw socketcan::SocketCanError(iface + ": bind: " + std::strerror(e));
        }
    }
    ~Listener() { ::close(fd_); }
    Listener(const Listener&) = delete;
    Listener& operator=(const Listener&) = delete;
    // Waits at most until `deadline_ns` for one message. 1 data frame, 2 error frame (counted), 0 none.
    int next(std::int64_t deadline_ns, can::CanFrame& out) {
        for (;;) {
            struct can_frame k {};
            struct iovec iov {&k, sizeof k};
            alignas(struct cmsghdr) char control[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
            struct msghdr msg {};
            msg.msg_iov = &iov;
            msg.msg_iovlen = 1;
            msg.msg_control = control;
            msg.msg_controllen = sizeof control;
            const ssize_t n = ::recvmsg(fd_, &msg, 0);
            if (n == static_cast<ssize_t>(sizeof k)) {
                const socketcan::RxControl rc = socketcan::parse_rx_control(msg);
                if (rc.has_overflow) dropped_ = rc.overflow_total;
                if ((k.can_id & CAN_ERR_FLAG) != 0) {
                    state_ = socketcan::apply_error_frame(k, state_, counters_);
                    const socketcan::ErrorFrameInfo info = socketcan::decode_error_frame(k);
                    if (info.counters_present) {
                        tec_ = info.tx_error_count;
                        rec_ = info.rx_error_count;
                    }
                    return 2;
                }
                out = socketcan::from_kernel_frame(k);
                out.timestamp_ns = stamp(rc);
                return 1;
            }
            const std::int64_t now = monotonic_now_ns();
            if (now >= deadline_ns) return 0;
            struct pollfd p {fd_, POLLIN, 0};
            const std::int64_t wait = std::min<std::int64_t>(deadline_ns - now, 1'000'000'000);  // ns, not ms: the
            struct timespec ts {0, static_cast<long>(wait)};                                   // loop keeps its rate
            if (wait >= 1'000'000'000) ts = {1, 0};
            ::ppoll(&p, 1, &ts, nullptr);
        }
    }
    can::LinkState state() const { return state_; }
    const can::BusCounters& counters() const { return counters_; }
    int tec() const { return tec_; }
    int rec() const { return rec_; }
    // Frames the kernel dropped because this socket's queue was full, since it was opened.
    std::uint32_t dropped() const { return dropped_; }

private:
    // The kernel's arrival time on CLOCK_MONOTONIC (the receive stamp is CLOCK_REALTIME), never
    // later than now; the read time where the kernel gave none. The clocks' offset is read again
    // every 100 ms, not per frame (a clock read is a system call inside User-Mode Linux; NTP slews
    // the offset by < 0.05 ms in that time).
    std::int64_t stamp(const socketcan::RxControl& rc) {
        const std::int64_t now = monotonic_now_ns();
        if (!rc.has_timestamp) return now;
        if (!have_offset_ || now - offset_at_ns_ > 100'000'000) {
            const std::int64_t rt = linux_clock::realtime_now_ns();
            const std::int64_t m2 = monotonic_now_ns();
            offset_ns_ = offset_filter_.update(now, rt, m2);
            offset_at_ns_ = m2;
            have_offset_ = true;
        }
        const std::int64_t t = rc.timestamp_realtime_ns - offset_ns_;
        return t < now ? t : now;
    }
    int fd_ = -1;
    std::uint32_t dropped_ = 0;
    socketcan::RealtimeOffsetFilter offset_filter_;
    bool have_offset_ = false;
    std::int64_t offset_ns_ = 0, offset_at_ns_ = 0;  // [ns] CLOCK_REALTIME - CLOCK_MONOTONIC, and when read
    can::LinkState state_ = can::LinkState::error_active;
    can::BusCounters counters_{};
    int tec_ = -1, rec_ = -1;
};

struct NodeSeen {
    std::uint64_t frames = 0;
    std::uint64_t heartbeats = 0;
    std::int64_t first_hb_ns = 0, last_hb_ns = 0;
    bool boot_up = false;
    bool have_state = false;
    std::uint32_t state = 0;
    bool state_idle = true;
    std::uint32_t last_error = 0;    // last heartbeat error / EMCY code
    std::uint32_t drive_error = 0;   // a drive error seen and not reset since
    bool host_lost = false;
    std::int64_t host_lost_ns = 0;   // first host-loss report
    bool host_lost_idle = false;     // ... in a heartbeat saying idle (or an EMCY)
    std::vector<std::int64_t> hb_gaps_ns;  // between consecutive heartbeats
    // 1 / the median gap: an extra heartbeat on an NMT state change (CiA 301 producers send one)
    // or a late one does not move it, a wrong producer period does.
    double rate_hz() const {
        if (hb_gaps_ns.size() < 2) return 0.0;
        std::vector<std::int64_t> g = hb_gaps_ns;
        std::nth_element(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(g.size() / 2), g.end());
        const std::int64_t med = g[g.size() / 2];
        return med > 0 ? 1e9 / static_cast<double>(med) : 0.0;
    }
};

// Everything heard on the bus.
struct Heard {
    std::map<int, NodeSeen> nodes;
    std::uint64_t frames = 0, foreign = 0;
    std::uint64_t powered[2] = {0, 0}, unpowered[2] = {0, 0};  // per wheel: reports of its state (wheel_powered)
    bool witness = true;  // count them (off while start() brings the previous phase's states down)
    double bits = 0.0;
    void take(const drivers::PreflightProtocol& p, const drivers::CanBackendConfig& cfg, const can::CanFrame& f) {
        ++frames;
        bits += can::worst_case_frame_bits(f.dlc, f.extended);
        if (p.wheel_powered != nullptr && witness)
            for (int w = 0; w < 2; ++w) {
                const int r = p.wheel_powered(cfg, f, w);
                if (r == 1) ++powered[w];
                if (r == 0) ++unpowered[w];
            }
        const drivers::FrameClass c = p.classify(cfg, f);
        if (c.kind == drivers::FrameKind::none) {
            ++foreign;
            return;
        }
        NodeSeen& n = nodes[c.node];
        ++n.frames;
        switch (c.kind) {
            case drivers::FrameKind::heartbeat:
                if (n.heartbeats == 0) n.first_hb_ns = f.timestamp_ns;
                else n.hb_gaps_ns.push_back(f.timestamp_ns - n.last_hb_ns);
                ++n.heartbeats;
                n.last_hb_ns = f.timestamp_ns;
                n.have_state = true;
                n.state = c.state;
                n.state_idle = c.state_idle;
                n.last_error = c.drive_error ? c.error : 0;  // the host-loss bit alone is reported apart
                n.drive_error = c.drive_error ? c.error : 0;  // the heartbeat carries the current error
                break;
            case drivers::FrameKind::boot_up: n.boot_up = true; break;
            case drivers::FrameKind::emergency:
                if (!c.host_lost) n.last_error = c.error;
                if (c.drive_error) n.drive_error = c.error;
                if (c.error == 0) n.drive_error = 0;  // error reset
                break;
            default: break;
        }
        if (c.host_lost && !n.host_lost) {
            n.host_lost = true;
            n.host_lost_ns = f.timestamp_ns;
        }
        if (c.host_lost && (c.kind == drivers::FrameKind::emergency || c.state_idle)) n.host_lost_idle = true;
    }
};

// Until `until_ns`: a bus that never falls silent (a dual-channel drive's event-driven TPDOs
// every 2 ms) must not hold the zero-torque cycle past its deadline (the host heartbeat rides on
// it), so the clock is read every 16 messages too.
void drain(Listener& l, std::int64_t until_ns, Heard& h, const drivers::PreflightProtocol& p,
           const drivers::CanBackendConfig& cfg) {
    can::CanFrame f;
    for (unsigned n = 1;; ++n) {
        const int r = l.next(until_ns, f);
        if (r == 0) return;
        if (r == 1) h.take(p, cfg, f);
        if (n % 16 == 0 && monotonic_now_ns() >= until_ns) return;
    }
}

// Everything already queued on the listener, however many frames (drain() above reads only 16
// past its deadline, to keep a loop's rate): a phase's boundary. Bounded by the socket's queue,
// which a flood refills; kMaxQueued is more than a default receive buffer holds.
void drain_queued(Listener& l, Heard& h, const drivers::PreflightProtocol& p, const drivers::CanBackendConfig& cfg) {
    constexpr unsigned kMaxQueued = 1u << 16;
    can::CanFrame f;
    for (unsigned n = 0; n < kMaxQueued; ++n) {
        const int r = l.next(0, f);
        if (r == 0) return;
        if (r == 1) h.take(p, cfg, f);
    }
}

struct Table {
    struct Row {
        std::string item, expected, found;
        int verdict;  // 0 ok, 1 mismatch, 2 note
    };
    std::vector<Row> rows;
    void add(std::string item, std::string expected, std::string found, int verdict) {
        rows.push_back({std::move(item), std::move(expected), std::move(found), verdict});
    }
    int failures() const {
        int n = 0;
        for (const Row& r : rows) n += r.verdict == 1 ? 1 : 0;
        return n;
    }
    void print(const char* title) const {
        std::printf("\n%s\n", title);
        std::size_t w0 = 4, w1 = 8;
        for (const Row& r : rows) {
            w0 = std::max(w0, r.item.size());
            w1 = std::max(w1, r.expected.size());
        }
        std::printf("  %-6s %-*s  %-*s  %s\n", "", static_cast<int>(w0), "item", static_cast<int>(w1), "expected", "found");
        for (const Row& r : rows)
            std::printf("  %-6s %-*s  %-*s  %s\n", r.verdict == 0 ? "ok" : r.verdict == 1 ? "FAIL" : "note",
                        static_cast<int>(w0), r.item.c_str(), static_cast<int>(w1), r.expected.c_str(), r.found.c_str());
        std::fflush(stdout);
    }
};

// The check's own evidence: a listener that lost frames cannot vouch for "every report".
void add_listener_row(Table& t, const std::string& pre, std::uint32_t lost) {
    t.add(pre + "listener (this check's socket)", "no frame lost",
          lost == 0 ? std::string("none lost")
                    : std::to_string(lost) + " frames lost: its queue overflowed (a loaded host); the counts above are "
                                             "incomplete, run the check again",
          lost == 0 ? 0 : 1);
}

std::string fmt(const char* f, double a) {
    char b[96];
    std::snprintf(b, sizeof b, f, a);
    return b;
}
std::string hex(std::uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%X", v);
    return b;
}

const char* kWheelName[2] = {"right", "left"};

// The expected node ids, each once, with the wheels they serve.
std::vector<std::pair<int, std::string>> expected_nodes(const drivers::PreflightExpect& e) {
    std::vector<std::pair<int, std::string>> v;
    for (int w = 0; w < 2; ++w) {
        auto it = std::find_if(v.begin(), v.end(), [&](const auto& p) { return p.first == e.node[w]; });
        if (it == v.end()) v.emplace_back(e.node[w], kWheelName[w]);
        else it->second += "+" + std::string(kWheelName[w]);
    }
    return v;
}

// The listen phase's rows.
void judge_listen(const Heard& h, const drivers::PreflightExpect& e, const drivers::PreflightProtocol& p,
                  const drivers::CanBackendConfig& cfg, double window_s, const Listener& l, bool link_virtual,
                  can::LinkState link_state, const drivers::BusBudget& budget, Table& t) {
    for (const auto& [id, wheels] : expected_nodes(e)) {
        const std::string item = "node " + std::to_string(id) + " (" + wheels + ")";
        auto it = h.nodes.find(id);
        if (it == h.nodes.end()) {
            t.add(item, "heard", "not heard in " + fmt("%.1f s", window_s) + " (missing, unpowered, or another node id)", 1);
            continue;
        }
        const NodeSeen& n = it->second;
        std::string found = std::to_string(n.frames) + " frames" + (n.boot_up ? ", boot-up" : "");
        t.add(item, "heard", found, 0);
        // heartbeat rate
        const double rate = n.rate_hz();
        const std::string exp = e.heartbeat_hz > 0.0 ? fmt("%g Hz", e.heartbeat_hz) : std::string("none");
        if (e.heartbeat_hz <= 0.0) {
            t.add(item + " heartbeat", exp, n.heartbeats == 0 ? "none" : fmt("%.1f Hz", rate), n.heartbeats == 0 ? 0 : 2);
        } else if (n.heartbeats == 0 && e.heartbeat_set_at_start) {
            t.add(item + " heartbeat", exp, "none yet (the driver sets the rate at start-up; measured with --enable)", 2);
        } else if (n.heartbeats < 3) {
            t.add(item + " heartbeat", exp, std::to_string(n.heartbeats) + " heartbeats (too few to measure)", 1);
        } else {
            const bool ok = std::fabs(rate - e.heartbeat_hz) <= 0.2 * e.heartbeat_hz;
            t.add(item + " heartbeat", exp + " +-20 %", fmt("%.1f Hz", rate), ok ? 0 : 1);
        }
        // state and errors
        if (n.have_state)
            t.add(item + " state", "idle (no torque)", p.state_name(n.state),
                  n.state_idle ? 0 : 1);
        if (n.drive_error != 0)
            t.add(item + " error", "none", "drive error " + hex(n.drive_error), 1);
        else
            t.add(item + " error", "none", n.last_error == 0 ? "none" : "error reset (" + hex(n.last_error) + ")", 0);
        if (n.host_lost)
            t.add(item + " host loss", "-", std::string(e.host_loss_name) +
                                                " reports the silent host (expected while nothing is sent)", 2);
    }
    for (const auto& [id, n] : h.nodes) {
        if (id == e.node[0] || id == e.node[1]) continue;
        t.add("node " + std::to_string(id), "not on the bus",
              std::to_string(n.frames) + " frames: a drive the configuration does not name (a wrong node id?)", 1);
    }
    if (link_virtual) {
        t.add("bus state", "error_active", "virtual link (no controller state)", 2);
    } else {
        t.add("bus state", "error_active", socketcan::link_state_name(link_state),
              link_state == can::LinkState::error_active ? 0 : 1);
    }
    const can::BusCounters& c = l.counters();
    std::string errs = std::to_string(c.rx_error_frames) + " error frames";
    if (c.rx_error_frames > 0)
        errs += " (bus-off " + std::to_string(c.bus_off) + ", passive " + std::to_string(c.error_passive) + ", warning " +
                std::to_string(c.error_warning) + ", no-ack " + std::to_string(c.no_ack) + ", protocol " +
                std::to_string(c.protocol_violations) + ")";
    if (l.tec() >= 0) errs += ", TEC " + std::to_string(l.tec()) + " REC " + std::to_string(l.rec());
    t.add("bus errors", "0 error frames", errs, c.rx_error_frames == 0 ? 0 : 1);
    const double measured = h.bits / window_s / static_cast<double>(cfg.bitrate_bit_s);
    t.add("bus load (listened)", fmt("<= %.0f %% (can.max_bus_load)", cfg.max_bus_load * 100.0),
          fmt("%.1f %%", measured * 100.0) + " of " + std::to_string(cfg.bitrate_bit_s) + " bit/s, worst-case stuffed, " +
              std::to_string(h.frames) + " frames",
          measured <= cfg.max_bus_load ? 0 : 1);
    const double total = measured + (budget.tx_bits_per_s > 0.0 ? budget.tx_bits_per_s / budget.bitrate_bit_s : 0.0);
    t.add("bus load (running)", fmt("<= %.0f %%", cfg.max_bus_load * 100.0),
          fmt("budget %.1f %% at the loop rate", budget.share * 100.0) +
              (budget.tx_bits_per_s > 0.0 ? fmt("; heard + host's share %.1f %%", total * 100.0) : std::string()),
          budget.fits() && total <= cfg.max_bus_load ? 0 : 1);
    if (h.foreign > 0)
        t.add("other traffic", "-", std::to_string(h.foreign) + " frames no drive of the protocol sends", 2);
}

}  // namespace

int run_check(const CheckOptions& opt) {
    AppConfig cfg;
    drivers::CanBackendConfig can_cfg;
    const drivers::ProtocolDescriptor* proto = nullptr;
    drivers::PreflightExpect expect;
    drivers::BusBudget budget;
    double rate = 0.0;
    try {
        cfg = load_app_config(opt.config_file);
        if (!cfg.can.IsDefined() || cfg.can.IsNull()) throw ConfigError(opt.config_file + ": can: missing");
        YamlMap section(cfg.can, cfg.source, "can");
        can_cfg = drivers::parse_can_config(section);
        if (opt.interface) can_cfg.interface = *opt.interface;
        proto = &drivers::protocol_of(can_cfg);
        if (proto->preflight == nullptr)
            throw ConfigError("can.protocol " + std::string(proto->name) + " has no preflight (ddmr check)");
        proto->validate(can_cfg);
        expect = proto->preflight->expect(can_cfg);
        rate = opt.rate_hz > 0.0 ? opt.rate_hz : cfg.rate_hz;
        budget = drivers::can_bus_budget(can_cfg, rate);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr check: %s\n", e.what());
        return 2;
    }
    const drivers::PreflightProtocol& pf = *proto->preflight;

    std::unique_ptr<Listener> listener;
    bool link_virtual = can_cfg.is_virtual;
    can::LinkState link_state = can::LinkState::error_active;
    try {
        listener = std::make_unique<Listener>(can_cfg.interface);
        // The controller state as the kernel has it (read over netlink: nothing on the bus).
        std::unique_ptr<socketcan::CanLinkControl> link = socketcan::make_link_control(can_cfg.interface, can_cfg.is_virtual);
        link_virtual = link->is_virtual();
        link_state = link->query_state();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr check: %s\n", e.what());
        return 1;
    }
    std::printf("ddmr check: %s, protocol %s, listening only for %.1f s (nothing is sent)\n", can_cfg.interface.c_str(),
                proto->name, opt.listen_s);
    std::fflush(stdout);
    Heard heard;
    heard.witness = false;  // the listen phase judges states by `classify`; the witness is --enable's
    const std::int64_t t_listen = monotonic_now_ns();
    drain(*listener, t_listen + static_cast<std::int64_t>(opt.listen_s * 1e9), heard, pf, can_cfg);
    const double window_s = static_cast<double>(monotonic_now_ns() - t_listen) * 1e-9;
    Table listen;
    judge_listen(heard, expect, pf, can_cfg, window_s, *listener, link_virtual, link_state, budget, listen);
    listen.add(std::string(expect.host_loss_name), "configured",
               expect.host_loss_configured ? fmt("%.3f s (tested with --enable)", expect.host_loss_timeout_s)
                                           : std::string("off: the drives keep their last torque when the host dies; ") +
                                                 expect.host_loss_hint,
               expect.host_loss_configured ? (opt.enable ? 0 : 2) : 1);
    add_listener_row(listen, "", listener->dropped());
    listen.print("listen only:");
    int failures = listen.failures();
    if (!opt.enable) {
        std::printf("\n%s\n", failures == 0 ? "check: everything heard matches the configuration (listen only; --enable "
                                              "for the enable, direction and host-loss tests)"
                                            : "check: MISMATCH (the FAIL rows above)");
        return failures == 0 ? 0 : 1;
    }
    if (failures > 0) {
        std::printf("\ncheck: MISMATCH while listening: the drives are not enabled (the FAIL rows above)\n");
        return 1;
    }

    // ---- --enable: zero torque through the protocol's own driver, each wheel in turn ----
    // One phase per enable mask: 1 (right; the left held disabled), then 2 (left; the right held
    // disabled); 3 (both together) where the drive cannot enable one wheel alone.
    install_check_signals();
    std::vector<std::uint8_t> masks;
    if (expect.wheels_apart) masks = {1, 2};
    else masks = {3};
    Table order;
    if (expect.wheels_apart) {
        order.add("enable order", "each wheel in turn", "right alone, then left alone (the other held disabled)", 0);
    } else {
        order.add("enable order", "each wheel in turn",
                  "both wheels are enabled together because the drive cannot do otherwise: " + expect.together_why, 2);
        std::printf("\nenable: both wheels are enabled together because the drive cannot do otherwise (%s)\n",
                    expect.together_why.c_str());
    }
    order.print("enable order:");
    const auto period = static_cast<std::int64_t>(std::llround(1e9 / rate));
    bool go_on = true;
    for (const std::uint8_t mask : masks) {
        if (!go_on) break;
        const bool on[2] = {(mask & 1u) != 0, (mask & 2u) != 0};
        const std::string label = mask == 3 ? std::string("both") : std::string(kWheelName[mask == 1 ? 0 : 1]);
        const std::string pre = "[" + label + "] ";
        Table en;
        drivers::CanBackendConfig phase_cfg = can_cfg;
        phase_cfg.enable_mask = mask;
        std::unique_ptr<hal::WheelDrives> drives;
        try {
            drives = drivers::make_can_wheel_drives(phase_cfg, rate);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "ddmr check: %s\n", e.what());
            return 1;
        }
        if (mask == 3)
            std::printf("\nenable: both drives to torque control at 0 Nm (%g Hz loop)\n", rate);
        else
            std::printf("\nenable: the %s wheel's drive to torque control at 0 Nm, the %s wheel's held disabled "
                        "(%g Hz loop)\n",
                        kWheelName[on[0] ? 0 : 1], kWheelName[on[0] ? 1 : 0], rate);
        std::fflush(stdout);
        {  // what the bus carried before this phase (the last phase's stop) is not this phase's
            Heard before;
            drain_queued(*listener, before, pf, can_cfg);
        }
        Heard during;
        const std::uint32_t lost0 = listener->dropped();
        const hal::StartResult st = drives->start();
        // What came while start() ran is not witnessed: a wheel held off may still report the last
        // phase's quick stop until start() has brought it down (and confirmed it, over SDO / its
        // heartbeat, before it enabled the other). From here on every report counts.
        during.witness = false;
        drain_queued(*listener, during, pf, can_cfg);
        during.witness = true;
        en.add(pre + "zero-torque enable", mask == 3 ? "torque control at 0 Nm" : "torque control at 0 Nm, the other disabled",
               st.message, st.ok ? 0 : 1);
        hal::DriveFeedback fb{};
        hal::TorqueCommand zero{};
        std::int64_t last_write_ns = 0;
        bool faulted = false;
        std::string fault_text;
        // One zero-torque cycle; false once a drive reports a fault.
        auto cycle = [&](std::int64_t now) {
            drives->read(now, fb);
            drives->write(now, zero);
            last_write_ns = monotonic_now_ns();
            for (int w = 0; w < 2 && !faulted; ++w)
                if (fb.wheel[w].fault) {
                    faulted = true;
                    fault_text = std::string(kWheelName[w]) + (on[w] ? "" : " (held disabled)") + ": fault, error " +
                                 hex(fb.wheel[w].error) + ", state " + hex(fb.wheel[w].status);
                }
            return !faulted;
        };
        auto run_for = [&](double s, auto&& each) {
            const std::int64_t t0 = monotonic_now_ns();
            const std::int64_t end = t0 + static_cast<std::int64_t>(s * 1e9);
            std::int64_t next = t0;
            while (next < end) {
                drain(*listener, next, during, pf, can_cfg);  // sleeps until the cycle's deadline
                const std::int64_t now = monotonic_now_ns();
                if (g_check_stop.load()) {
                    faulted = true;
                    fault_text = "interrupted by a signal";
                    return false;
                }
                if (!cycle(now)) return false;
                each(now - t0);
                next += period;
                if (now - next > 10 * period) next = now;  // a stall: re-phase
            }
            return true;
        };
        bool ok = st.ok;
        if (ok) {
            ok = run_for(opt.hold_s, [](std::int64_t) {});
            std::string found;
            for (int w = 0; w < 2; ++w)
                found += std::string(w ? ", " : "") + kWheelName[w] + (fb.wheel[w].valid ? " feedback ok" : " no feedback");
            en.add(pre + "zero torque held " + fmt("%.1f s", opt.hold_s), "no fault, feedback from both",
                   ok ? found : fault_text, ok && fb.wheel[0].valid && fb.wheel[1].valid ? 0 : 1);
        }
        // ---- the wheel-direction check: the enabled wheel(s) ----
        if (ok && opt.turn_s > 0.0) {
            std::printf("\ndirection: turn the %s FORWARD by hand (the robot's forward), at least %.2f rad, within %.0f s\n",
                        mask == 3 ? "wheels" : (std::string(kWheelName[on[0] ? 0 : 1]) + " wheel").c_str(),
                        opt.turn_min_rad, opt.turn_s);
            std::fflush(stdout);
            double a0[2] = {fb.wheel[0].angle_rad, fb.wheel[1].angle_rad};
            std::int64_t next_print = 0;
            const bool tty = ::isatty(STDOUT_FILENO) != 0;
            ok = run_for(opt.turn_s, [&](std::int64_t dt) {
                if (dt < next_print) return;
                next_print += 100'000'000;  // 10 lines a second
                std::printf("  t %5.1f s", static_cast<double>(dt) * 1e-9);
                for (int w = 0; w < 2; ++w)
                    if (on[w]) std::printf("   %s %+8.3f rad", kWheelName[w], fb.wheel[w].angle_rad - a0[w]);
                std::printf(tty ? "\r" : "\n");
                std::fflush(stdout);
            });
            if (tty) std::printf("\n");
            if (!ok) en.add(pre + "direction", "no fault", fault_text, 1);
            for (int w = 0; w < 2 && ok; ++w) {
                if (!on[w]) continue;
                const double d = fb.wheel[w].angle_rad - a0[w];
                const std::string item = pre + "direction " + kWheelName[w];
                const std::string exp = fmt("turned forward >= +%.2f rad", opt.turn_min_rad);
                if (d >= opt.turn_min_rad) en.add(item, exp, fmt("%+.3f rad", d), 0);
                else if (d <= -opt.turn_min_rad)
                    en.add(item, exp,
                           fmt("%+.3f rad: counts NEGATIVE going forward; flip this wheel's direction in the can: section", d), 1);
                else en.add(item, exp, fmt("%+.3f rad: not turned far enough", d), 1);
            }
        }
        if (st.ok && expect.heartbeat_set_at_start && expect.heartbeat_hz > 0.0) {
            for (const auto& [id, wheels] : expected_nodes(expect)) {
                auto it = during.nodes.find(id);
                const double r = it == during.nodes.end() ? 0.0 : it->second.rate_hz();
                en.add(pre + "node " + std::to_string(id) + " heartbeat", fmt("%g Hz +-20 %%", expect.heartbeat_hz),
                       r > 0.0 ? fmt("%.1f Hz", r) : std::string("too few heartbeats"),
                       std::fabs(r - expect.heartbeat_hz) <= 0.2 * expect.heartbeat_hz ? 0 : 1);
            }
        }
        // ---- the bus as witness: the enabled wheel powered, the other not, while enabled ----
        if (st.ok && pf.wheel_powered != nullptr) {
            for (int w = 0; w < 2; ++w) {
                const std::uint64_t p = during.powered[w], u = during.unpowered[w];
                const std::string item = pre + kWheelName[w] + (on[w] ? " (enabled)" : " (held disabled)");
                if (on[w]) {
                    en.add(item, "reports torque control", std::to_string(p) + " of " + std::to_string(p + u) + " reports",
                           p > 0 ? 0 : 1);
                } else {
                    std::string found = std::to_string(u) + " of " + std::to_string(p + u) + " reports disabled";
                    if (p > 0) found += ": ENABLED while the other wheel was";
                    else if (u == 0) found += ": no report of its state";
                    en.add(item, "disabled in every report", found, p == 0 && u > 0 ? 0 : 1);
                }
            }
        }
        // ---- the host-loss test: go silent, the enabled drive must react within the configured time ----
        std::vector<std::pair<int, std::string>> tested;  // the enabled wheels' nodes
        for (const auto& [id, wheels] : expected_nodes(expect)) {
            bool any = false;
            for (int w = 0; w < 2; ++w) any = any || (on[w] && expect.node[w] == id);
            if (any) tested.emplace_back(id, wheels);
        }
        if (ok && expect.host_loss_configured) {
            const double to = expect.host_loss_timeout_s;
            const double hb_period = expect.heartbeat_hz > 0.0 ? 1.0 / expect.heartbeat_hz : 0.1;
            const double slack = 2.0 * hb_period + 0.05;  // the report rides on the next heartbeat / EMCY
            std::printf("\nhost loss: the host goes silent (no frame at all); %s expected within %.3f s\n",
                        expect.host_loss_name, to);
            std::fflush(stdout);
            Heard silent;
            // The drive's timer starts at the host's last keep-alive: its last heartbeat (CANopen, heard
            // on the listener: the kernel loops our own frames back to other sockets) or its last frame.
            std::int64_t t_silent = last_write_ns;
            const std::int64_t deadline = t_silent + static_cast<std::int64_t>((to + slack + 0.5) * 1e9);
            can::CanFrame f;
            for (;;) {
                const int r = listener->next(deadline, f);
                if (r == 0 || g_check_stop.load()) break;
                if (r != 1) continue;
                silent.take(pf, can_cfg, f);
                bool all = true;
                for (const auto& [id, w] : tested) {
                    auto it = silent.nodes.find(id);
                    all = all && it != silent.nodes.end() && it->second.host_lost_idle;
                }
                if (all) break;
            }
            if (expect.host_node >= 0) {
                std::int64_t last_hb = 0;
                for (const Heard* h : {&during, &silent}) {
                    auto it = h->nodes.find(expect.host_node);
                    if (it != h->nodes.end() && it->second.heartbeats > 0) last_hb = std::max(last_hb, it->second.last_hb_ns);
                }
                if (last_hb > 0) t_silent = last_hb;
            }
            for (const auto& [id, wheels] : tested) {
                const std::string item = pre + "node " + std::to_string(id) + " (" + wheels + ") host loss";
                const std::string exp = fmt("reacts within %.3f s", to) + fmt(" (+%.3f s reporting)", slack);
                auto it = silent.nodes.find(id);
                if (it == silent.nodes.end() || !it->second.host_lost) {
                    en.add(item, exp,
                           fmt("no reaction within %.3f s: the drive keeps its last torque when the host dies", to + slack + 0.5),
                           1);
                    continue;
                }
                const double el = static_cast<double>(it->second.host_lost_ns - t_silent) * 1e-9;
                const bool idle = it->second.host_lost_idle;
                std::string found = fmt("after %.3f s", el) + (idle ? " (torque off)" : " (still not idle)");
                int v = 0;
                if (!idle) v = 1;
                if (el > to + slack) {
                    found += ": later than configured";
                    v = 1;
                }
                if (el < 0.8 * to - 0.02) {
                    found += ": earlier than configured (the drive's timeout is shorter)";
                    v = 1;
                }
                en.add(item, exp, found, v);
            }
            // The configured reaction, asked of each enabled drive now that the test is over
            // (CiA 402: the statusword over SDO); ODrive's is the idle state in the report above.
            if (pf.host_loss_reaction != nullptr) {
                try {
                    socketcan::SocketCanBus ask(can_cfg.interface, proto->rx_ids(can_cfg));
                    linux_clock::MonotonicClock clk;
                    for (int w = 0; w < 2; ++w) {
                        if (!on[w]) continue;
                        char msg[200] = {};
                        const bool r = pf.host_loss_reaction(can_cfg, ask, clk, w, msg, sizeof msg);
                        en.add(pre + kWheelName[w] + " host-loss reaction", "the configured one", msg, r ? 0 : 1);
                    }
                } catch (const std::exception& e) {
                    en.add(pre + "host-loss reaction", "the configured one", e.what(), 1);
                }
            }
        } else if (ok) {
            en.add(pre + expect.host_loss_name, "configured", "off: not tested", 1);
        }
        const hal::StopResult sr = drives->stop();
        en.add(pre + "stop", "drives disabled", std::string(sr.confirmed ? "confirmed: " : "NOT CONFIRMED: ") + sr.message,
               sr.confirmed ? 0 : 2);
        add_listener_row(en, pre, listener->dropped() - lost0);
        en.print(mask == 3 ? "enable (both wheels):" : ("enable (" + label + " wheel alone):").c_str());
        failures += en.failures();
        // A fault, a signal or a stop the drives did not confirm ends the check (the next wheel is
        // never enabled beside one that may still be); a mismatch (direction) goes on to the next wheel.
        go_on = ok && sr.confirmed;
    }
    std::printf("\n%s\n", failures == 0 ? "check: everything matches the configuration"
                                        : "check: MISMATCH (the FAIL rows above)");
    return failures == 0 ? 0 : 1;
}

}  // namespace ddmr::tools
