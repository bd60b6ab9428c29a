// The preflight's judging (ddmr/drivers/preflight_check.hpp).
#include "ddmr/drivers/preflight_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ddmr/socketcan/error_frame.hpp"

namespace ddmr::drivers::preflight {

double NodeSeen::rate_hz() const {
    if (hb_gaps_ns.size() < 2) return 0.0;
    std::vector<std::int64_t> g = hb_gaps_ns;
    std::nth_element(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(g.size() / 2), g.end());
    const std::int64_t med = g[g.size() / 2];
    return med > 0 ? 1e9 / static_cast<double>(med) : 0.0;
}

void Heard::take(const PreflightProtocol& p, const CanBackendConfig& cfg, const can::CanFrame& f) {
    ++frames;
    bits += can::worst_case_frame_bits(f.dlc, f.extended);
    if (p.wheel_powered != nullptr && witness)
        for (int w = 0; w < 2; ++w) {
            const int r = p.wheel_powered(cfg, f, w);
            if (r == 1) ++powered[w];
            if (r == 0) ++unpowered[w];
        }
    const FrameClass c = p.classify(cfg, f);
    if (c.kind == FrameKind::none) {
        ++foreign;
        return;
    }
    NodeSeen& n = nodes[c.node];
    ++n.frames;
    switch (c.kind) {
        case FrameKind::heartbeat:
            if (n.heartbeats == 0) n.first_hb_ns = f.timestamp_ns;
            else n.hb_gaps_ns.push_back(f.timestamp_ns - n.last_hb_ns);
            ++n.heartbeats;
            n.last_hb_ns = f.timestamp_ns;
            n.have_state = true;
            n.state = c.state;
            n.state_idle = c.state_idle;
            n.last_error = c.drive_error ? c.error : 0;   // the host-loss bit alone is reported apart
            n.drive_error = c.drive_error ? c.error : 0;  // the heartbeat carries the current error
            break;
        case FrameKind::boot_up: n.boot_up = true; break;
        case FrameKind::emergency:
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
    if (c.host_lost && (c.kind == FrameKind::emergency || c.state_idle)) n.host_lost_idle = true;
}

void drain(can::CanListener& l, std::int64_t until_ns, Heard& h, const PreflightProtocol& p,
           const CanBackendConfig& cfg) {
    can::CanFrame f;
    for (unsigned n = 1;; ++n) {
        const can::ListenResult r = l.next(until_ns, f);
        if (r == can::ListenResult::none) return;
        if (r == can::ListenResult::frame) h.take(p, cfg, f);
        if (n % 16 == 0 && l.now_ns() >= until_ns) return;
    }
}

void drain_queued(can::CanListener& l, Heard& h, const PreflightProtocol& p, const CanBackendConfig& cfg) {
    constexpr unsigned kMaxQueued = 1u << 16;
    can::CanFrame f;
    for (unsigned n = 0; n < kMaxQueued; ++n) {
        const can::ListenResult r = l.next(0, f);
        if (r == can::ListenResult::none) return;
        if (r == can::ListenResult::frame) h.take(p, cfg, f);
    }
}

void CheckTable::add(std::string item, std::string expected, std::string found, Verdict v) {
    rows.push_back({std::move(item), std::move(expected), std::move(found), v});
}
int CheckTable::failures() const {
    int n = 0;
    for (const Row& r : rows) n += r.verdict == Verdict::fail ? 1 : 0;
    return n;
}
const CheckTable::Row* CheckTable::find(const std::string& item) const {
    for (const Row& r : rows)
        if (r.item == item) return &r;
    return nullptr;
}

std::string fmt(const char* f, double a) {
    char b[160];
    std::snprintf(b, sizeof b, f, a);
    return b;
}
std::string hex(std::uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%X", v);
    return b;
}

std::vector<std::pair<int, std::string>> expected_nodes(const PreflightExpect& e) {
    std::vector<std::pair<int, std::string>> v;
    for (int w = 0; w < 2; ++w) {
        auto it = std::find_if(v.begin(), v.end(), [&](const auto& p) { return p.first == e.node[w]; });
        if (it == v.end()) v.emplace_back(e.node[w], kWheelName[w]);
        else it->second += "+" + std::string(kWheelName[w]);
    }
    return v;
}

std::vector<std::pair<int, std::string>> tested_nodes(const PreflightExpect& e, const bool on[2]) {
    std::vector<std::pair<int, std::string>> tested;
    for (const auto& [id, wheels] : expected_nodes(e)) {
        bool any = false;
        for (int w = 0; w < 2; ++w) any = any || (on[w] && e.node[w] == id);
        if (any) tested.emplace_back(id, wheels);
    }
    return tested;
}

namespace {

constexpr Verdict kOk = Verdict::ok, kFail = Verdict::fail, kNote = Verdict::note;

void judge_node(const std::string& item, const NodeSeen& n, const PreflightExpect& e, const PreflightProtocol& p,
                CheckTable& t) {
    t.add(item, "heard", std::to_string(n.frames) + " frames" + (n.boot_up ? ", boot-up" : ""), kOk);
    const double rate = n.rate_hz();
    const std::string exp = e.heartbeat_hz > 0.0 ? fmt("%g Hz", e.heartbeat_hz) : std::string("none");
    if (e.heartbeat_hz <= 0.0) {
        t.add(item + " heartbeat", exp, n.heartbeats == 0 ? "none" : fmt("%.1f Hz", rate),
              n.heartbeats == 0 ? kOk : kNote);
    } else if (n.heartbeats == 0 && e.heartbeat_set_at_start) {
        t.add(item + " heartbeat", exp, "none yet (the driver sets the rate at start-up; measured with --enable)",
              kNote);
    } else if (n.heartbeats < 3) {
        t.add(item + " heartbeat", exp, std::to_string(n.heartbeats) + " heartbeats (too few to measure)", kFail);
    } else {
        const bool ok = std::fabs(rate - e.heartbeat_hz) <= 0.2 * e.heartbeat_hz;
        t.add(item + " heartbeat", exp + " +-20 %", fmt("%.1f Hz", rate), ok ? kOk : kFail);
    }
    if (n.have_state) t.add(item + " state", "idle (no torque)", p.state_name(n.state), n.state_idle ? kOk : kFail);
    if (n.drive_error != 0) t.add(item + " error", "none", "drive error " + hex(n.drive_error), kFail);
    else t.add(item + " error", "none", n.last_error == 0 ? "none" : "error reset (" + hex(n.last_error) + ")", kOk);
    if (n.host_lost)
        t.add(item + " host loss", "-",
              std::string(e.host_loss_name) + " reports the silent host (expected while nothing is sent)", kNote);
}

void judge_bus(const Heard& h, const CanBackendConfig& cfg, const can::CanListener& l, const ListenFacts& facts,
               CheckTable& t) {
    if (facts.link_virtual) {
        t.add("bus state", "error_active", "virtual link (no controller state)", kNote);
    } else {
        t.add("bus state", "error_active", socketcan::link_state_name(facts.link_state),
              facts.link_state == can::LinkState::error_active ? kOk : kFail);
    }
    const can::BusCounters& c = l.counters();
    std::string errs = std::to_string(c.rx_error_frames) + " error frames";
    if (c.rx_error_frames > 0)
        errs += " (bus-off " + std::to_string(c.bus_off) + ", passive " + std::to_string(c.error_passive) +
                ", warning " + std::to_string(c.error_warning) + ", no-ack " + std::to_string(c.no_ack) +
                ", protocol " + std::to_string(c.protocol_violations) + ")";
    if (l.tec() >= 0) errs += ", TEC " + std::to_string(l.tec()) + " REC " + std::to_string(l.rec());
    t.add("bus errors", "0 error frames", errs, c.rx_error_frames == 0 ? kOk : kFail);
    const double measured =
        facts.window_s > 0.0 ? h.bits / facts.window_s / static_cast<double>(cfg.bitrate_bit_s) : 0.0;
    t.add("bus load (listened)", fmt("<= %.0f %% (can.max_bus_load)", cfg.max_bus_load * 100.0),
          fmt("%.1f %%", measured * 100.0) + " of " + std::to_string(cfg.bitrate_bit_s) +
              " bit/s, worst-case stuffed, " + std::to_string(h.frames) + " frames",
          measured <= cfg.max_bus_load ? kOk : kFail);
    const BusBudget& b = facts.budget;
    const double total = measured + (b.tx_bits_per_s > 0.0 ? b.tx_bits_per_s / b.bitrate_bit_s : 0.0);
    t.add("bus load (running)", fmt("<= %.0f %%", cfg.max_bus_load * 100.0),
          fmt("budget %.1f %% at the loop rate", b.share * 100.0) +
              (b.tx_bits_per_s > 0.0 ? fmt("; heard + host's share %.1f %%", total * 100.0) : std::string()),
          b.fits() && total <= cfg.max_bus_load ? kOk : kFail);
    if (h.foreign > 0)
        t.add("other traffic", "-", std::to_string(h.foreign) + " frames no drive of the protocol sends", kNote);
}

}  // namespace

void judge_listen(const Heard& h, const PreflightExpect& e, const PreflightProtocol& p, const CanBackendConfig& cfg,
                  const can::CanListener& l, const ListenFacts& facts, CheckTable& t) {
    for (const auto& [id, wheels] : expected_nodes(e)) {
        const std::string item = "node " + std::to_string(id) + " (" + wheels + ")";
        auto it = h.nodes.find(id);
        if (it == h.nodes.end())
            t.add(item, "heard",
                  "not heard in " + fmt("%.1f s", facts.window_s) + " (missing, unpowered, or another node id)", kFail);
        else judge_node(item, it->second, e, p, t);
    }
    for (const auto& [id, n] : h.nodes) {
        if (id == e.node[0] || id == e.node[1]) continue;
        t.add("node " + std::to_string(id), "not on the bus",
              std::to_string(n.frames) + " frames: a drive the configuration does not name (a wrong node id?)", kFail);
    }
    judge_bus(h, cfg, l, facts, t);
    t.add(std::string(e.host_loss_name), "configured",
          e.host_loss_configured
              ? fmt("%.3f s (tested with --enable)", e.host_loss_timeout_s)
              : std::string("off: the drives keep their last torque when the host dies; ") + e.host_loss_hint,
          e.host_loss_configured ? (facts.enable_follows ? kOk : kNote) : kFail);
    add_listener_row(t, "", l.dropped());
}

void add_listener_row(CheckTable& t, const std::string& pre, std::uint32_t lost) {
    t.add(pre + "listener (this check's socket)", "no frame lost",
          lost == 0 ? std::string("none lost")
                    : std::to_string(lost) +
                          " frames lost: its queue overflowed (a loaded host); the counts above are "
                          "incomplete, run the check again",
          lost == 0 ? kOk : kFail);
}

void judge_start_heartbeats(const Heard& during, const PreflightExpect& e, const std::string& pre, CheckTable& t) {
    if (!e.heartbeat_set_at_start || e.heartbeat_hz <= 0.0) return;
    for (const auto& [id, wheels] : expected_nodes(e)) {
        auto it = during.nodes.find(id);
        const double r = it == during.nodes.end() ? 0.0 : it->second.rate_hz();
        t.add(pre + "node " + std::to_string(id) + " heartbeat", fmt("%g Hz +-20 %%", e.heartbeat_hz),
              r > 0.0 ? fmt("%.1f Hz", r) : std::string("too few heartbeats"),
              std::fabs(r - e.heartbeat_hz) <= 0.2 * e.heartbeat_hz ? kOk : kFail);
    }
}

void judge_witness(const Heard& during, const bool on[2], const std::string& pre, CheckTable& t) {
    for (int w = 0; w < 2; ++w) {
        const std::uint64_t p = during.powered[w], u = during.unpowered[w];
        const std::string item = pre + kWheelName[w] + (on[w] ? " (enabled)" : " (held disabled)");
        if (on[w]) {
            t.add(item, "reports torque control", std::to_string(p) + " of " + std::to_string(p + u) + " reports",
                  p > 0 ? kOk : kFail);
        } else {
            std::string found = std::to_string(u) + " of " + std::to_string(p + u) + " reports disabled";
            if (p > 0) found += ": ENABLED while the other wheel was";
            else if (u == 0) found += ": no report of its state";
            t.add(item, "disabled in every report", found, p == 0 && u > 0 ? kOk : kFail);
        }
    }
}

void judge_direction(const double turned_rad[2], const bool on[2], double min_rad, const std::string& pre,
                     CheckTable& t) {
    for (int w = 0; w < 2; ++w) {
        if (!on[w]) continue;
        const double d = turned_rad[w];
        const std::string item = pre + "direction " + kWheelName[w];
        const std::string exp = fmt("turned forward >= +%.2f rad", min_rad);
        if (d >= min_rad) t.add(item, exp, fmt("%+.3f rad", d), kOk);
        else if (d <= -min_rad)
            t.add(item, exp,
                  fmt("%+.3f rad: counts NEGATIVE going forward; flip this wheel's direction in the can: section", d),
                  kFail);
        else t.add(item, exp, fmt("%+.3f rad: not turned far enough", d), kFail);
    }
}

Heard listen_for_host_loss(can::CanListener& l, std::int64_t deadline_ns,
                           const std::vector<std::pair<int, std::string>>& tested, const PreflightProtocol& p,
                           const CanBackendConfig& cfg, const std::atomic<bool>& stop) {
    Heard silent;
    can::CanFrame f;
    for (;;) {
        const can::ListenResult r = l.next(deadline_ns, f);
        if (r == can::ListenResult::none || stop.load()) break;
        if (r != can::ListenResult::frame) continue;
        silent.take(p, cfg, f);
        bool all = true;
        for (const auto& [id, w] : tested) {
            auto it = silent.nodes.find(id);
            all = all && it != silent.nodes.end() && it->second.host_lost_idle;
        }
        if (all) break;
    }
    return silent;
}

double host_loss_slack_s(const PreflightExpect& e) {
    const double hb_period = e.heartbeat_hz > 0.0 ? 1.0 / e.heartbeat_hz : 0.1;
    return 2.0 * hb_period + 0.05;
}

void judge_host_loss(const Heard& during, const Heard& silent, std::int64_t last_write_ns, const PreflightExpect& e,
                     const std::vector<std::pair<int, std::string>>& tested, const std::string& pre, CheckTable& t) {
    const double to = e.host_loss_timeout_s;
    const double slack = host_loss_slack_s(e);
    // The drive's timer starts at the host's last keep-alive: its last heartbeat (CANopen, heard
    // on the listener: the kernel loops our own frames back to other sockets) or its last frame.
    std::int64_t t_silent = last_write_ns;
    if (e.host_node >= 0) {
        std::int64_t last_hb = 0;
        for (const Heard* h : {&during, &silent}) {
            auto it = h->nodes.find(e.host_node);
            if (it != h->nodes.end() && it->second.heartbeats > 0) last_hb = std::max(last_hb, it->second.last_hb_ns);
        }
        if (last_hb > 0) t_silent = last_hb;
    }
    for (const auto& [id, wheels] : tested) {
        const std::string item = pre + "node " + std::to_string(id) + " (" + wheels + ") host loss";
        const std::string exp = fmt("reacts within %.3f s", to) + fmt(" (+%.3f s reporting)", slack);
        auto it = silent.nodes.find(id);
        if (it == silent.nodes.end() || !it->second.host_lost) {
            t.add(
                item, exp,
                fmt("no reaction within %.3f s: the drive keeps its last torque when the host dies", to + slack + 0.5),
                kFail);
            continue;
        }
        const double el = static_cast<double>(it->second.host_lost_ns - t_silent) * 1e-9;
        const bool idle = it->second.host_lost_idle;
        std::string found = fmt("after %.3f s", el) + (idle ? " (torque off)" : " (still not idle)");
        Verdict v = idle ? kOk : kFail;
        if (el > to + slack) {
            found += ": later than configured";
            v = kFail;
        }
        if (el < 0.8 * to - 0.02) {
            found += ": earlier than configured (the drive's timeout is shorter)";
            v = kFail;
        }
        t.add(item, exp, found, v);
    }
}

}  // namespace ddmr::drivers::preflight
