// CANopen CiA 402 for `ddmr check`; see ddmr/cia402/preflight.hpp.
#include "ddmr/cia402/preflight.hpp"

#include <cstdio>

#include "ddmr/cia402/config.hpp"
#include "ddmr/cia402/layout.hpp"
#include "ddmr/cia402/sdo_client.hpp"
#include "ddmr/drivers/protocol.hpp"

namespace ddmr::cia402 {

int frame_node(const can::CanFrame& f) noexcept {
    if (f.extended || f.id > 0x7FF) return -1;
    const std::uint32_t n = f.id & 0x7F;
    const std::uint32_t fn = f.id & 0x780;
    if (n == 0 || fn == 0x000 || fn == 0x100) return -1;  // NMT / SYNC (0x080) / TIME
    return static_cast<int>(n);
}

drivers::FrameClass classify_frame(const can::CanFrame& f) noexcept {
    drivers::FrameClass c;
    if (f.extended || f.rtr) return c;
    const int node = frame_node(f);
    if (node < 0) return c;
    const std::uint32_t fn = f.id & 0x780;
    if (fn == 0x700) {
        const Decoded<Heartbeat> h = decode_heartbeat(f);
        if (!h.ok()) return c;
        c.node = node;
        c.state = static_cast<std::uint32_t>(h.value.state);
        c.kind = h.value.state == NmtState::boot_up ? drivers::FrameKind::boot_up : drivers::FrameKind::heartbeat;
        c.state_idle = h.value.state != NmtState::operational;
        return c;
    }
    if (fn == 0x080) {
        const Decoded<Emcy> e = decode_emcy(f);
        if (!e.ok()) return c;
        c.kind = drivers::FrameKind::emergency;
        c.node = node;
        c.error = e.value.error_code;
        c.host_lost = e.value.error_code == kEmcyHeartbeatLost;
        c.drive_error = e.value.error_code != 0 && !c.host_lost;
        return c;
    }
    if (fn == 0x180 || fn == 0x280 || fn == 0x380 || fn == 0x480) {
        c.kind = is_feedback_frame(f) ? drivers::FrameKind::feedback : drivers::FrameKind::other;
        c.node = node;
        return c;
    }
    if (fn == 0x580) {
        c.kind = drivers::FrameKind::other;
        c.node = node;
        return c;
    }
    return c;  // RPDOs 0x200..0x500+n, SDO client → server 0x600+n: the host's
}

namespace {

drivers::PreflightExpect expect(const drivers::CanBackendConfig& cfg) {
    const Cia402Config& s = drivers::settings_of<Cia402Config>(cfg);
    drivers::PreflightExpect e;
    e.node[0] = s.wheel[0].node_id;
    e.node[1] = s.wheel[1].node_id;
    e.heartbeat_hz = s.heartbeat_producer_ms > 0 ? 1000.0 / s.heartbeat_producer_ms : 0.0;
    e.heartbeat_set_at_start = true;  // the driver writes 0x1017 at start-up
    e.host_loss_configured = s.host_heartbeat_ms > 0;
    e.host_loss_timeout_s = s.drive_heartbeat_consumer_ms * 1e-3;
    e.host_loss_name = "heartbeat consumer (0x1016 / 0x6007)";
    e.host_node = s.host_node_id;
    e.host_loss_hint = "set can.cia402.host_heartbeat_ms > 0, drive_heartbeat_consumer_ms and abort_connection";
    e.wheels_apart = !wheels_enable_together(s);
    if (!e.wheels_apart)
        e.together_why =
            "both wheels are node " + std::to_string(s.wheel[0].node_id) +
            " with one shared controlword (can.cia402.shared_objects): the drive cannot enable one wheel alone";
    return e;
}

drivers::FrameClass classify(const drivers::CanBackendConfig& /*cfg*/, const can::CanFrame& f) noexcept {
    return classify_frame(f);
}

const char* state_name(std::uint32_t s) noexcept { return nmt_state_name(static_cast<NmtState>(s)); }

// The statusword 0x6041 of `wheel` over SDO (the driver's own addressing), against the state the
// configured 0x6007 reaction leads to (docs/can-protocols.md §2): quick stop → Quick Stop
// Active (or Switch On Disabled once a quick-stop option code 1-3 ends the ramp), fault → Fault
// Reaction Active / Fault, disable voltage → Switch On Disabled, keep → anything but Operation
// Enabled.
bool host_loss_reaction(const drivers::CanBackendConfig& cfg, can::CanBus& bus, hal::Clock& clock, int wheel, char* msg,
                        std::size_t cap) {
    const Cia402Config& c = drivers::settings_of<Cia402Config>(cfg);
    const ObjectAddress a = object_address(c, wheel, object::kStatusword, kSharedStatusword);
    const std::uint8_t node = c.wheel[wheel].node_id;
    SdoClient sdo;
    sdo.configure(static_cast<std::int64_t>(c.sdo_timeout_ms) * 1'000'000, c.sdo_retries);
    std::int64_t now = clock.now_ns();
    CanFrame out = sdo.begin_upload(node, a.index, a.sub, 2, now);
    (void)bus.send(out);
    // Bounded: (retries + 1) attempts of sdo_timeout_ms each, polled every millisecond.
    const std::int64_t end = now + static_cast<std::int64_t>(c.sdo_timeout_ms) * 1'000'000 * (c.sdo_retries + 2);
    while (sdo.busy() && now < end) {
        CanFrame f;
        while (bus.receive(f) != can::RecvResult::empty) sdo.on_frame(f);
        now = clock.wait_until(now + 1'000'000);
        if (sdo.poll(now, out)) (void)bus.send(out);
    }
    if (sdo.status() != SdoClient::Status::done) {
        std::snprintf(msg, cap, "statusword 0x%04X:%u not read (%s)", a.index, a.sub,
                      sdo.status() == SdoClient::Status::aborted ? sdo_abort_name(sdo.abort_code()) : "no answer");
        return false;
    }
    const auto sw = static_cast<std::uint16_t>(sdo.value());
    const DriveState st = decode_statusword(sw);
    bool ok = false;
    const char* want = "";
    switch (c.abort_connection) {
        case AbortConnection::quick_stop:
            ok = st == DriveState::quick_stop_active || st == DriveState::switch_on_disabled;
            want = "quick stop (0x6007 = 3)";
            break;
        case AbortConnection::fault:
            ok = st == DriveState::fault_reaction_active || st == DriveState::fault;
            want = "fault (0x6007 = 1)";
            break;
        case AbortConnection::disable_voltage:
            ok = st == DriveState::switch_on_disabled;
            want = "disable voltage (0x6007 = 2)";
            break;
        case AbortConnection::keep:
            ok = st != DriveState::operation_enabled;
            want = "not operation enabled (0x6007 kept)";
            break;
    }
    std::snprintf(msg, cap, "statusword 0x%04X %s, reaction %s%s", sw, drive_state_name(st), want,
                  ok ? "" : ": NOT the configured reaction");
    return ok;
}

}  // namespace

int wheel_powered(const drivers::CanBackendConfig& cfg, const can::CanFrame& f, int wheel) noexcept {
    const auto* c = std::any_cast<Cia402Config>(&cfg.settings);
    if (c == nullptr || wheel < 0 || wheel >= kChannels || f.extended || f.rtr) return -1;
    Layout l;
    if (!build_layout(*c, l)) return -1;
    const NodeLayout& nl = l.node[l.node_of_wheel[wheel]];
    for (int i = 0; i < nl.tpdo_count; ++i) {
        if (f.id != tpdo_id(i, nl.node_id)) continue;
        const Decoded<TpdoValues> d = decode_tpdo(f, f.id, nl.tpdo[i]);
        if (!d.ok() || (d.value.has_statusword & (1u << wheel)) == 0) return -1;
        const DriveState st = decode_statusword(d.value.statusword[wheel]);
        return st == DriveState::operation_enabled || st == DriveState::quick_stop_active ||
                       st == DriveState::fault_reaction_active
                   ? 1
                   : 0;
    }
    return -1;
}

const drivers::PreflightProtocol kPreflight{expect,     classify,           frame_node,
                                            state_name, host_loss_reaction, wheel_powered};

}  // namespace ddmr::cia402
