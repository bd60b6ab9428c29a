// CiA 402 wheel drives over CANopen; see driver.hpp for the contract.
#include "ddmr/cia402/driver.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace ddmr::cia402 {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kIdleNs = 50'000;  // [ns] sleep between polls while waiting
constexpr int kMaxStartupDrain = 256;     // frames drained per pump_startup() call
constexpr int kMaxTransitions = 16;       // CiA 402 transitions tried per axis
constexpr int kSendAttempts = 20;         // start-up: tries per frame on queue_full

// The diagnosis, most specific cause first (hal::DriveFault); any other cause is protocol.
constexpr drivers::FaultMapping kDiagnosis[] = {
    {kFaultEmcy | kFaultDriveFault, hal::DriveFault::drive_error},
    {kFaultTxLost, hal::DriveFault::tx_lost},  // what may follow from it (heartbeat consumer, state) comes after
    {kFaultHeartbeatTimeout, hal::DriveFault::heartbeat_lost},
    {kFaultFeedbackTimeout, hal::DriveFault::feedback_lost},
    {kFaultNotEnabled | kFaultNmtState | kFaultOffNotDisabled, hal::DriveFault::state_lost},
};

std::uint8_t bit(int w) noexcept { return static_cast<std::uint8_t>(1u << w); }

const char* wheels_text(std::uint8_t mask) noexcept {
    switch (mask) {
        case 1: return "right wheel";
        case 2: return "left wheel";
        default: return "right and left wheels";
    }
}

void format_value(char* buf, std::size_t cap, std::uint32_t value, std::uint8_t size) noexcept {
    if (size >= 4) std::snprintf(buf, cap, "0x%08X", value);
    else std::snprintf(buf, cap, "%u", value);
}

}  // namespace

Cia402WheelDrives::Cia402WheelDrives(const Cia402Config& cfg, can::CanBus& bus, hal::Clock& clock) noexcept
    : cfg_(cfg), bus_(bus), clock_(clock) {}

// =============================================================================================
// start-up helpers

void Cia402WheelDrives::fail(int n, const char* fmt, ...) noexcept {
    result_.ok = false;
    std::size_t used = 0;
    if (n >= 0 && n < layout_.node_count) {
        const int k = std::snprintf(result_.message, sizeof result_.message, "node %u (%s): ", layout_.node[n].node_id,
                                    wheels_text(layout_.node[n].wheel_mask));
        used = k > 0 ? static_cast<std::size_t>(k) : 0;
        if (used >= sizeof result_.message) used = sizeof result_.message - 1;
    }
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(result_.message + used, sizeof result_.message - used, fmt, ap);
    va_end(ap);
}

int Cia402WheelDrives::node_of_id(std::uint32_t node_id) const noexcept {
    for (int i = 0; i < layout_.node_count; ++i)
        if (layout_.node[i].node_id == node_id) return i;
    return -1;
}

void Cia402WheelDrives::idle() noexcept {
    waiting_heartbeat(false);
    clock_.wait_until(clock_.now_ns() + kIdleNs);
}

// The host's heartbeat while start() or stop() waits (the drives consume it from the moment
// their 0x1016 is written): `now` forces one, else one when the period is over (start-up clock).
void Cia402WheelDrives::waiting_heartbeat(bool now_please) noexcept {
    if (cfg_.host_heartbeat_ms == 0) return;
    const std::int64_t t = now();
    if (!now_please && t < wait_heartbeat_next_ns_) return;
    if (bus_.send(encode_heartbeat(cfg_.host_node_id, NmtState::operational)) != can::SendResult::ok)
        counters_.dropped();
    const std::int64_t period = static_cast<std::int64_t>(cfg_.host_heartbeat_ms) * kNsPerMs;
    wait_heartbeat_next_ns_ = now_please ? t + period : wait_heartbeat_next_ns_ + period;  // no drift
    if (wait_heartbeat_next_ns_ <= t) wait_heartbeat_next_ns_ = t + period;                // no burst
}

bool Cia402WheelDrives::cycle_heartbeat_due(std::int64_t now_ns) noexcept {
    if (cfg_.host_heartbeat_ms == 0) return false;
    const std::int64_t period = static_cast<std::int64_t>(cfg_.host_heartbeat_ms) * kNsPerMs;
    if (!cycle_heartbeat_based_) {  // the cycle's first write(): its own time base starts here
        cycle_heartbeat_based_ = true;
        cycle_heartbeat_next_ns_ = now_ns + period;
        return true;
    }
    if (now_ns < cycle_heartbeat_next_ns_) return false;
    cycle_heartbeat_next_ns_ += period;
    if (cycle_heartbeat_next_ns_ <= now_ns) cycle_heartbeat_next_ns_ = now_ns + period;  // a stall: no burst
    return true;
}

void Cia402WheelDrives::send_startup(const can::CanFrame& f) noexcept {
    for (int i = 0; i < kSendAttempts; ++i) {
        if (bus_.send(f) == can::SendResult::ok) return;
        idle();
    }
    counters_.dropped();  // the peer's silence will be reported by the step's timeout
}

void Cia402WheelDrives::pump_startup() noexcept {
    can::CanFrame f;
    for (int i = 0; i < kMaxStartupDrain; ++i) {
        const can::RecvResult r = bus_.receive(f);
        if (r == can::RecvResult::empty || r == can::RecvResult::error) return;
        if (r != can::RecvResult::frame) continue;
        if (sdo_.on_frame(f)) continue;
        const Decoded<Heartbeat> hb = decode_heartbeat(f);
        if (hb.ok()) {
            const int n = node_of_id(hb.value.node);
            if (n >= 0 && hb.value.state == NmtState::boot_up) node_state_[n].booted = true;
            continue;
        }
        const Decoded<Emcy> em = decode_emcy(f);
        if (em.ok()) {
            const int n = node_of_id(em.value.node);
            if (n >= 0) {
                node_state_[n].startup_emcy_code = em.value.error_code;
                node_state_[n].startup_emcy_register = em.value.error_register;
            }
        }
        // TPDOs (profile torque sends them as soon as the node is operational) and anything
        // else are dropped: the cycle starts from a clean state.
    }
}

bool Cia402WheelDrives::run_sdo(int n, const char* op, ObjectAddress a, const char* value_text,
                                const char* what) noexcept {
    while (sdo_.busy()) {
        pump_startup();
        if (!sdo_.busy()) break;
        can::CanFrame out;
        if (sdo_.poll(now(), out)) {
            send_startup(out);
            continue;
        }
        idle();
    }
    if (sdo_.status() == SdoClient::Status::done) return true;
    if (sdo_.status() == SdoClient::Status::aborted) {
        fail(n, "SDO %s 0x%04X:%02X%s%s aborted: 0x%08X %s%s (%s)", op, a.index, a.sub, value_text[0] ? " = " : "",
             value_text, sdo_.abort_code(), sdo_abort_name(sdo_.abort_code()),
             sdo_.local_abort() ? ", response rejected by the driver" : "", what);
    } else {
        fail(n, "SDO %s 0x%04X:%02X%s%s timed out: no response to %d attempts of %u ms, sent abort 0x%08X (%s)", op,
             a.index, a.sub, value_text[0] ? " = " : "", value_text, sdo_.attempts(), cfg_.sdo_timeout_ms,
             abort_code::kTimeout, what);
    }
    return false;
}

bool Cia402WheelDrives::sdo_download(int n, ObjectAddress a, std::uint32_t value, std::uint8_t size,
                                     const char* what) noexcept {
    char vt[16];
    format_value(vt, sizeof vt, value, size);
    send_startup(sdo_.begin_download(layout_.node[n].node_id, a.index, a.sub, value, size, now()));
    return run_sdo(n, "download", a, vt, what);
}

bool Cia402WheelDrives::sdo_upload(int n, ObjectAddress a, std::uint8_t size, std::uint32_t& value,
                                   const char* what) noexcept {
    send_startup(sdo_.begin_upload(layout_.node[n].node_id, a.index, a.sub, size, now()));
    if (!run_sdo(n, "upload", a, "", what)) return false;
    value = sdo_.value();
    return true;
}

bool Cia402WheelDrives::sdo_download_verified(int n, ObjectAddress a, std::uint32_t value, std::uint8_t size,
                                              const char* what) noexcept {
    if (!sdo_download(n, a, value, size, what)) return false;
    std::uint32_t back = 0;
    if (!sdo_upload(n, a, size, back, what)) return false;
    const std::uint32_t mask = size >= 4 ? 0xFFFFFFFFu : (1u << (8 * size)) - 1u;
    if ((back & mask) == (value & mask)) return true;
    char wt[16];
    char rt[16];
    format_value(wt, sizeof wt, value & mask, size);
    format_value(rt, sizeof rt, back & mask, size);
    fail(n, "%s 0x%04X:%02X: wrote %s, reads back %s (the drive does not keep it)", what, a.index, a.sub, wt, rt);
    return false;
}

bool Cia402WheelDrives::write_controlword(int n, int wheel, std::uint16_t cw) noexcept {
    return sdo_download(n, object_address(cfg_, wheel, object::kControlword, kSharedControlword), cw, 2, "controlword");
}

bool Cia402WheelDrives::read_statusword(int n, int wheel, std::uint16_t& sw) noexcept {
    std::uint32_t v = 0;
    if (!sdo_upload(n, object_address(cfg_, wheel, object::kStatusword, kSharedStatusword), 2, v, "statusword"))
        return false;
    sw = static_cast<std::uint16_t>(v);
    return true;
}

bool Cia402WheelDrives::boot_nodes() noexcept {
    pump_startup();  // drop anything queued before we began
    for (int n = 0; n < layout_.node_count; ++n) node_state_[n].booted = false;
    if (cfg_.startup_nmt == StartupNmt::reset_communication) {
        for (int n = 0; n < layout_.node_count; ++n)
            send_startup(encode_nmt(NmtCommand::reset_communication, layout_.node[n].node_id));
        const std::int64_t deadline = now() + static_cast<std::int64_t>(cfg_.boot_timeout_ms) * kNsPerMs;
        for (;;) {
            pump_startup();
            int missing = -1;
            for (int n = 0; n < layout_.node_count && missing < 0; ++n)
                if (!node_state_[n].booted) missing = n;
            if (missing < 0) return true;
            if (now() >= deadline) {
                const std::uint8_t id = layout_.node[missing].node_id;
                fail(missing,
                     "boot-up: no boot-up message (0x%03X#00) within %u ms after NMT reset communication (000#82%02X)",
                     heartbeat_id(id), cfg_.boot_timeout_ms, id);
                return false;
            }
            idle();
        }
    }
    for (int n = 0; n < layout_.node_count; ++n)
        send_startup(encode_nmt(NmtCommand::enter_pre_operational, layout_.node[n].node_id));
    for (int n = 0; n < layout_.node_count; ++n) {
        std::uint32_t device_type = 0;
        if (!sdo_upload(n, {object::kDeviceType, 0}, 0, device_type, "presence check: device type")) return false;
    }
    return true;
}

bool Cia402WheelDrives::configure_pdo(int n, bool tx, int pdo, const PdoMap& map) noexcept {
    const std::uint8_t id = layout_.node[n].node_id;
    const auto comm = static_cast<std::uint16_t>((tx ? object::kTpdoComm : object::kRpdoComm) + pdo);
    const auto mapping = static_cast<std::uint16_t>((tx ? object::kTpdoMap : object::kRpdoMap) + pdo);
    const std::uint32_t cob = tx ? tpdo_id(pdo, id) : rpdo_id(pdo, id);
    const bool cst = cfg_.mode == OperationMode::cyclic_sync_torque;
    const char* name = tx ? "TPDO" : "RPDO";
    char what[48];
    std::snprintf(what, sizeof what, "%s%d: disable", name, pdo + 1);
    if (!sdo_download(n, {comm, kPdoCobIdSub}, kPdoDisabled | cob, 4, what)) return false;
    std::snprintf(what, sizeof what, "%s%d: transmission type", name, pdo + 1);
    if (!sdo_download(n, {comm, kPdoTransmissionTypeSub}, cst ? kTransmissionEverySync : kTransmissionEventProfile, 1,
                      what))
        return false;
    if (tx && !cst && cfg_.tpdo_inhibit_100us != 0) {
        std::snprintf(what, sizeof what, "%s%d: inhibit time", name, pdo + 1);
        if (!sdo_download(n, {comm, kPdoInhibitTimeSub}, cfg_.tpdo_inhibit_100us, 2, what)) return false;
    }
    if (tx && !cst && cfg_.tpdo_event_timer_ms != 0) {
        std::snprintf(what, sizeof what, "%s%d: event timer", name, pdo + 1);
        if (!sdo_download(n, {comm, kPdoEventTimerSub}, cfg_.tpdo_event_timer_ms, 2, what)) return false;
    }
    std::snprintf(what, sizeof what, "%s%d: clear mapping", name, pdo + 1);
    if (!sdo_download(n, {mapping, 0}, 0, 1, what)) return false;
    for (int j = 0; j < map.count; ++j) {
        std::snprintf(what, sizeof what, "%s%d: mapping entry %d", name, pdo + 1, j + 1);
        if (!sdo_download(n, {mapping, static_cast<std::uint8_t>(j + 1)}, map.entry[j].encoded(), 4, what))
            return false;
    }
    std::snprintf(what, sizeof what, "%s%d: mapping count", name, pdo + 1);
    if (!sdo_download(n, {mapping, 0}, map.count, 1, what)) return false;
    std::snprintf(what, sizeof what, "%s%d: enable", name, pdo + 1);
    return sdo_download(n, {comm, kPdoCobIdSub}, cob, 4, what);
}

bool Cia402WheelDrives::configure_node(int n) noexcept {
    const NodeLayout& nl = layout_.node[n];
    const bool shared_mode = (cfg_.shared_objects & kSharedModeOfOperation) != 0;
    bool done = false;
    for (int w = 0; w < kChannels; ++w) {
        if ((nl.wheel_mask & bit(w)) == 0 || (shared_mode && done)) continue;
        if (!sdo_download(n, object_address(cfg_, w, object::kModesOfOperation, kSharedModeOfOperation),
                          static_cast<std::uint8_t>(cfg_.mode), 1, "modes of operation"))
            return false;
        done = true;
    }
    for (int i = 0; i < nl.tpdo_count; ++i)
        if (!configure_pdo(n, true, i, nl.tpdo[i])) return false;
    if (cfg_.disable_unused_tpdos) {
        for (int i = nl.tpdo_count; i < kMaxPdos; ++i) {
            if (!sdo_download(n, {static_cast<std::uint16_t>(object::kTpdoComm + i), kPdoCobIdSub},
                              kPdoDisabled | tpdo_id(i, nl.node_id), 4, "disable unused TPDO"))
                return false;
        }
    }
    for (int i = 0; i < nl.rpdo_count; ++i)
        if (!configure_pdo(n, false, i, nl.rpdo[i])) return false;
    if (!sdo_download(n, {object::kHeartbeatProducer, 0}, cfg_.heartbeat_producer_ms, 2, "heartbeat producer time"))
        return false;
    // The drive watches the host: consumer entry 1 for the host's heartbeat, and what to do on
    // its loss (0x6007 per axis); both read back, a drive that does not keep them fails here.
    if (cfg_.host_heartbeat_ms != 0 &&
        !sdo_download_verified(n, {object::kHeartbeatConsumer, 1},
                               heartbeat_consumer_entry(cfg_.host_node_id, cfg_.drive_heartbeat_consumer_ms), 4,
                               "heartbeat consumer (host)"))
        return false;
    if (cfg_.abort_connection != AbortConnection::keep) {
        for (int w = 0; w < kChannels; ++w) {
            if ((nl.wheel_mask & bit(w)) == 0) continue;
            const auto code = static_cast<std::uint16_t>(static_cast<std::int16_t>(cfg_.abort_connection));
            if (!sdo_download_verified(n, object_address(cfg_, w, object::kAbortConnection, 0), code, 2,
                                       "abort connection option code"))
                return false;
        }
    }
    if (cfg_.torque_unit == TorqueUnit::per_mille_rated && !(cfg_.rated_torque_nm > 0.0)) {
        const bool shared = (cfg_.shared_objects & kSharedRatedTorque) != 0;
        double shared_value = 0.0;
        bool read = false;
        for (int w = 0; w < kChannels; ++w) {
            if ((nl.wheel_mask & bit(w)) == 0) continue;
            if (shared && read) {
                rated_torque_nm_[w] = shared_value;
                continue;
            }
            const ObjectAddress a = object_address(cfg_, w, object::kRatedTorque, kSharedRatedTorque);
            std::uint32_t mnm = 0;
            if (!sdo_upload(n, a, 4, mnm, "rated torque")) return false;
            if (mnm == 0) {
                fail(n, "rated torque 0x%04X:%02X reads 0 mNm: set rated_torque_nm in the configuration", a.index,
                     a.sub);
                return false;
            }
            rated_torque_nm_[w] = shared_value = mnm / 1000.0;
            read = true;
        }
    }
    for (int w = 0; w < kChannels; ++w) {
        if ((nl.wheel_mask & bit(w)) == 0) continue;
        if (!sdo_download(n, object_address(cfg_, w, object::kTargetTorque, 0), 0, 2,
                          "target torque 0 before enabling"))
            return false;
    }
    return true;
}

bool Cia402WheelDrives::enable_axis(int n, int wheel, DriveState target) noexcept {
    const bool off = target == DriveState::switch_on_disabled;  // a wheel held off: down, never up
    const char* step = off ? "hold off (switch on disabled)" : "enable";
    std::uint16_t sw = 0;
    if (!read_statusword(n, wheel, sw)) return false;
    int resets = 0;
    for (int t = 0; t < kMaxTransitions; ++t) {
        const DriveState st = decode_statusword(sw);
        std::uint16_t cw[2] = {0, 0};
        int cw_count = 0;
        switch (st) {
            case DriveState::operation_enabled:
                if (!off) return true;
                cw[cw_count++] = controlword::kDisableVoltage;
                break;
            case DriveState::switch_on_disabled:
                if (off) return true;  // confirmed by the statusword just read
                cw[cw_count++] = controlword::kShutdown;
                break;
            case DriveState::ready_to_switch_on:
                cw[cw_count++] = off ? controlword::kDisableVoltage : controlword::kSwitchOn;
                break;
            case DriveState::switched_on:
                if (target == DriveState::switched_on) return true;
                cw[cw_count++] = off ? controlword::kDisableVoltage : controlword::kEnableOperation;
                break;
            case DriveState::quick_stop_active: cw[cw_count++] = controlword::kDisableVoltage; break;
            case DriveState::fault:
                if (resets >= cfg_.fault_reset_attempts) {
                    const NodeState& ns = node_state_[n];
                    fail(n,
                         "fault reset: drive stays in Fault after %d reset(s) (statusword 0x%04X, last EMCY 0x%04X "
                         "register 0x%02X)",
                         resets, sw, ns.startup_emcy_code, ns.startup_emcy_register);
                    return false;
                }
                ++resets;
                cw[cw_count++] = controlword::kDisableVoltage;  // bit 7 low ...
                cw[cw_count++] = controlword::kFaultReset;      // ... then its rising edge
                break;
            case DriveState::not_ready_to_switch_on:
            case DriveState::fault_reaction_active: break;  // the drive leaves these by itself
            case DriveState::unknown: fail(n, "%s: statusword 0x%04X is no CiA 402 state", step, sw); return false;
        }
        for (int i = 0; i < cw_count; ++i)
            if (!write_controlword(n, wheel, cw[i])) return false;
        // Wait until the drive leaves `st` (bounded); the next iteration decides what follows.
        const std::int64_t deadline = now() + static_cast<std::int64_t>(cfg_.state_timeout_ms) * kNsPerMs;
        for (;;) {
            if (!read_statusword(n, wheel, sw)) return false;
            if (decode_statusword(sw) != st) break;
            if (now() >= deadline) {
                if (st == DriveState::fault) break;  // the loop head retries or gives up
                if (cw_count > 0) {
                    fail(n, "%s: statusword stayed 0x%04X (%s) for %u ms after controlword 0x%04X", step, sw,
                         drive_state_name(st), cfg_.state_timeout_ms, cw[cw_count - 1]);
                } else {
                    fail(n, "%s: statusword stayed 0x%04X (%s) for %u ms", step, sw, drive_state_name(st),
                         cfg_.state_timeout_ms);
                }
                return false;
            }
            const std::int64_t until = now() + static_cast<std::int64_t>(cfg_.state_poll_ms) * kNsPerMs;
            while (now() < until) {
                pump_startup();
                idle();
            }
        }
    }
    fail(n, "%s: no %s after %d transitions (statusword 0x%04X, %s)", step,
         off ? "Switch On Disabled" : "Operation Enabled", kMaxTransitions, sw,
         drive_state_name(decode_statusword(sw)));
    return false;
}

bool Cia402WheelDrives::await_first_feedback() noexcept {
    // The cycle's first read() must find every wheel's position and velocity: command torque 0
    // with Operation Enabled (RPDO; in CST also the SYNC that makes the drives sample and send)
    // every state_poll_ms until every wheel has reported, bounded by state_timeout_ms.
    const std::int16_t zero[kChannels] = {0, 0};
    const std::int64_t start_ns = now();
    const std::int64_t deadline = start_ns + static_cast<std::int64_t>(cfg_.state_timeout_ms) * kNsPerMs;
    const std::int64_t resend_ns =
        static_cast<std::int64_t>(cfg_.state_poll_ms > 0 ? cfg_.state_poll_ms : 1) * kNsPerMs;
    std::int64_t next_send = start_ns;
    for (;;) {
        const std::int64_t t = now();
        if (t >= next_send) {
            send_cycle(controlword::kEnableOperation, zero);
            next_send = t + resend_ns;
        }
        can::CanFrame f;
        for (int i = 0; i < kMaxStartupDrain; ++i) {
            const can::RecvResult r = bus_.receive(f);
            if (r == can::RecvResult::empty || r == can::RecvResult::error) break;
            if (r != can::RecvResult::frame) continue;
            if (!handle_frame(t, f)) counters_.ignored();
        }
        int missing = -1;
        for (int w = 0; w < kChannels && missing < 0; ++w)
            if (!(wheel_[w].have_position && wheel_[w].have_velocity)) missing = w;
        for (int w = 0; w < kChannels; ++w) {
            const WheelState& ws = wheel_[w];
            if (!sup_[w].faulted()) continue;
            fail(layout_.node_of_wheel[w],
                 "first feedback: the drive reported a fault (causes 0x%02X, statusword 0x%04X, EMCY 0x%04X register "
                 "0x%02X)",
                 sup_[w].causes(), ws.statusword, ws.emcy_code, ws.emcy_register);
            return false;
        }
        if (missing < 0) return true;
        if (now() >= deadline) {
            const bool cst = cfg_.mode == OperationMode::cyclic_sync_torque;
            fail(layout_.node_of_wheel[missing],
                 "first feedback: no TPDO with the %s wheel's position and velocity within %u ms after operation "
                 "enabled%s",
                 missing == 0 ? "right" : "left", cfg_.state_timeout_ms,
                 cst ? " (RPDO + SYNC sent)"
                     : " (profile torque: event-driven TPDOs come on change or at the event timer; set "
                       "tpdo_event_timer_ms)");
            return false;
        }
        idle();
    }
}

void Cia402WheelDrives::reset_runtime() noexcept {
    for (auto& w : wheel_) w = WheelState{};
    for (auto& s : sup_) s.reset();
    tx_streak_.reset();
    for (auto& n : node_state_) {
        n.baseline_set = false;
        n.heartbeat.feed(0);
        n.tpdo_seen = false;
        n.tpdo.feed(0);
    }
}

hal::StartResult Cia402WheelDrives::start() {
    result_ = hal::StartResult{};
    started_ = false;
    nmt_started_ = false;
    layout_ok_ = false;
    for (auto& n : node_state_) n = NodeState{};
    reset_runtime();

    char why[200];
    if (!validate_cia402_config(cfg_, why, sizeof why)) {
        fail(-1, "cia402 configuration: %s", why);
        return result_;
    }
    layout_ok_ = build_layout(cfg_, layout_);  // validated above: cannot fail
    sdo_.configure(static_cast<std::int64_t>(cfg_.sdo_timeout_ms) * kNsPerMs, cfg_.sdo_retries);
    cycle_heartbeat_based_ = false;
    waiting_heartbeat(true);  // the host is a heartbeat producer from here on

    for (int w = 0; w < kChannels; ++w) rated_torque_nm_[w] = cfg_.rated_torque_nm;

    if (!boot_nodes()) return result_;
    for (int n = 0; n < layout_.node_count; ++n)
        if (!configure_node(n)) return result_;
    for (int n = 0; n < layout_.node_count; ++n) send_startup(encode_nmt(NmtCommand::start, layout_.node[n].node_id));
    nmt_started_ = true;
    // Every axis to Switched On first, then Enable Operation to all of them back to back, then the
    // confirmation: the wheels take torque within one SDO exchange of each other. Walked node by
    // node to Operation Enabled, the first wheel stood torque-enabled alone (the load acting on it)
    // for the second node's whole walk, 10-20 ms in the HIL runs: the robot turned by 1-2e-5 rad
    // before the loop's first cycle set the odometry's heading (docs/hil.md).
    // A wheel held off (enable_mask) is brought to Switch On Disabled and confirmed there first,
    // and never walked up.
    const bool shared_cw = (cfg_.shared_objects & kSharedControlword) != 0;
    for (int w = 0; w < kChannels; ++w)
        if (!enabled(w) && !enable_axis(layout_.node_of_wheel[w], w, DriveState::switch_on_disabled)) return result_;
    const auto each_axis = [&](auto&& f) {
        for (int n = 0; n < layout_.node_count; ++n) {
            bool walked = false;
            for (int w = 0; w < kChannels; ++w) {
                if ((layout_.node[n].wheel_mask & bit(w)) == 0 || !enabled(w) || (shared_cw && walked)) continue;
                if (!f(n, w)) return false;
                walked = true;
            }
        }
        return true;
    };
    if (!each_axis([&](int n, int w) { return enable_axis(n, w, DriveState::switched_on); })) return result_;
    if (!each_axis([&](int n, int w) { return write_controlword(n, w, controlword::kEnableOperation); }))
        return result_;
    if (!each_axis([&](int n, int w) { return enable_axis(n, w, DriveState::operation_enabled); })) return result_;

    // Conversions (direction and gear ratio included), now that the rated torque is known.
    for (int w = 0; w < kChannels; ++w) {
        const double dir = cfg_.wheel[w].direction;
        const double motor_rad_per_count = kTwoPi / cfg_.encoder_counts_per_rev;
        rad_per_count_[w] = dir * motor_rad_per_count / cfg_.gear_ratio;
        double motor_rad_s_per_unit = 0.0;
        switch (cfg_.velocity_unit) {
            case VelocityUnit::counts_per_s: motor_rad_s_per_unit = motor_rad_per_count; break;
            case VelocityUnit::rpm_0_1: motor_rad_s_per_unit = 0.1 * kTwoPi / 60.0; break;
            case VelocityUnit::custom: motor_rad_s_per_unit = cfg_.velocity_rev_s_per_unit * kTwoPi; break;
        }
        rad_s_per_velocity_unit_[w] = dir * motor_rad_s_per_unit / cfg_.gear_ratio;
        const double motor_nm_per_unit = cfg_.torque_unit == TorqueUnit::current
                                             ? cfg_.actual_current_a_per_unit * cfg_.torque_constant_nm_per_a
                                             : rated_torque_nm_[w] / 1000.0;
        nm_per_torque_unit_[w] = dir * motor_nm_per_unit * cfg_.gear_ratio;
        const double target_motor_nm_per_unit = cfg_.torque_unit == TorqueUnit::current
                                                    ? cfg_.target_current_a_per_unit * cfg_.torque_constant_nm_per_a
                                                    : rated_torque_nm_[w] / 1000.0;
        torque_unit_per_nm_[w] = dir / (target_motor_nm_per_unit * cfg_.gear_ratio);
    }

    pump_startup();  // stale heartbeats / TPDOs from the bring-up
    reset_runtime();
    if (!await_first_feedback()) return result_;
    started_ = true;
    result_.ok = true;
    std::snprintf(result_.message, sizeof result_.message, "cia402: %d node(s) in %s, %s", layout_.node_count,
                  cfg_.mode == OperationMode::cyclic_sync_torque ? "cyclic synchronous torque" : "profile torque",
                  cfg_.enable_mask == 3 ? "operation enabled"
                  : cfg_.enable_mask == 1
                      ? "right wheel operation enabled, left wheel held in switch on disabled (confirmed)"
                      : "left wheel operation enabled, right wheel held in switch on disabled (confirmed)");
    return result_;
}

// =============================================================================================
// cycle

void Cia402WheelDrives::latch_node_fault(int n, std::uint32_t cause) noexcept {
    for (int w = 0; w < kChannels; ++w)
        if ((layout_.node[n].wheel_mask & bit(w)) != 0) sup_[w].latch(cause);
}

void Cia402WheelDrives::apply_tpdo(int n, std::int64_t stamp_ns, const TpdoValues& v) noexcept {
    node_state_[n].tpdo_seen = true;
    node_state_[n].tpdo.feed(stamp_ns);  // receive time, as every sample: a backlog after a stall is not fresh
    for (int w = 0; w < kChannels; ++w) {
        const std::uint8_t m = bit(w);
        WheelState& ws = wheel_[w];
        if ((v.has_position & m) != 0) {
            const std::int32_t raw = v.position[w];
            if (!ws.have_position) {
                ws.position_counts = raw;
            } else {
                // int32 wrap-around: the modular difference is the true step.
                const auto delta = static_cast<std::int32_t>(static_cast<std::uint32_t>(raw) -
                                                             static_cast<std::uint32_t>(ws.last_position_raw));
                ws.position_counts += delta;
            }
            ws.last_position_raw = raw;
            ws.have_position = true;
        }
        if ((v.has_velocity & m) != 0) {
            ws.velocity_raw = v.velocity[w];
            ws.have_velocity = true;
        }
        if ((v.has_position & m) != 0 || (v.has_velocity & m) != 0) {
            sup_[w].on_sample(stamp_ns);  // the frame's receive time: the drive sampled just before it sent
        }
        if ((v.has_torque & m) != 0) {
            ws.torque_raw = v.torque[w];
            ws.have_torque = true;
        }
        if ((v.has_statusword & m) != 0) {
            ws.statusword = v.statusword[w];
            ws.have_statusword = true;
            ++ws.statuswords;
            const DriveState st = decode_statusword(ws.statusword);
            if (st == DriveState::fault || st == DriveState::fault_reaction_active) sup_[w].latch(kFaultDriveFault);
            else if (!enabled(w)) {
                if (st != DriveState::switch_on_disabled)
                    sup_[w].latch(kFaultOffNotDisabled);  // held off: must stay so
            } else if (st != DriveState::operation_enabled && !stopping_) sup_[w].latch(kFaultNotEnabled);
        }
    }
}

bool Cia402WheelDrives::handle_frame(std::int64_t now_ns, const can::CanFrame& f) noexcept {
    if (f.extended || f.rtr) return false;
    for (int n = 0; n < layout_.node_count; ++n) {
        const NodeLayout& nl = layout_.node[n];
        for (int i = 0; i < nl.tpdo_count; ++i) {
            if (f.id != tpdo_id(i, nl.node_id)) continue;
            const Decoded<TpdoValues> d = decode_tpdo(f, f.id, nl.tpdo[i]);
            if (!d.ok()) return false;
            apply_tpdo(n, drivers::frame_stamp_ns(f, now_ns), d.value);
            return true;
        }
        if (f.id == heartbeat_id(nl.node_id)) {
            const Decoded<Heartbeat> d = decode_heartbeat(f);
            if (!d.ok()) return false;
            node_state_[n].heartbeat.feed(drivers::frame_stamp_ns(f, now_ns));
            if (d.value.state != NmtState::operational) latch_node_fault(n, kFaultNmtState);
            return true;
        }
        if (f.id == emcy_id(nl.node_id)) {
            const Decoded<Emcy> d = decode_emcy(f);
            if (!d.ok()) return false;
            if (d.value.error_code != 0) {
                latch_node_fault(n, kFaultEmcy);
                for (int w = 0; w < kChannels; ++w) {
                    if ((nl.wheel_mask & bit(w)) == 0) continue;
                    wheel_[w].emcy_code = d.value.error_code;
                    wheel_[w].emcy_register = d.value.error_register;
                }
            }
            return true;
        }
    }
    return false;
}

void Cia402WheelDrives::supervise(std::int64_t now_ns) noexcept {
    for (int n = 0; n < layout_.node_count; ++n) {
        const NodeState& ns = node_state_[n];
        if (ns.heartbeat.expired(now_ns, static_cast<std::int64_t>(cfg_.heartbeat_timeout_ms) * kNsPerMs))
            latch_node_fault(n, kFaultHeartbeatTimeout);
        if (ns.tpdo.expired(now_ns, static_cast<std::int64_t>(cfg_.feedback_timeout_ms) * kNsPerMs))
            latch_node_fault(n, kFaultFeedbackTimeout);
    }
}

hal::LinkStatus Cia402WheelDrives::read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept {
    hal::LinkStatus ls = counters_.link_status(bus_);
    out = hal::DriveFeedback{};
    if (!started_) return ls;
    for (int n = 0; n < layout_.node_count; ++n) {
        NodeState& ns = node_state_[n];
        if (!ns.baseline_set) {
            ns.baseline_set = true;
            ns.heartbeat.feed(now_ns);
            ns.tpdo.feed(now_ns);
        }
    }
    // In receive_batch calls (one recvmmsg for a cycle's frames); error frames: counted by the bus.
    ls.rx_frames =
        counters_.drain(bus_, kMaxRxPerRead, [&](const can::CanFrame& f) { return handle_frame(now_ns, f); });
    supervise(now_ns);

    for (int w = 0; w < kChannels; ++w) {
        const WheelState& ws = wheel_[w];
        hal::WheelFeedback& fb = out.wheel[w];
        fb.valid = ws.have_position && ws.have_velocity;
        if (fb.valid) {
            fb.angle_rad = static_cast<double>(ws.position_counts) * rad_per_count_[w];
            fb.velocity_rad_s = ws.velocity_raw * rad_s_per_velocity_unit_[w];
            fb.age_ns = sup_[w].age_ns(now_ns);
        }
        fb.torque_valid = ws.have_torque;
        if (ws.have_torque) fb.torque_nm = ws.torque_raw * nm_per_torque_unit_[w];
        sup_[w].report(fb, kDiagnosis, drivers::WheelSupervisor::Diagnosis::every_cause);
        fb.status = ws.statusword;
        const std::uint32_t fc = sup_[w].causes();
        fb.error = fc != 0 ? (fc << 24) | (static_cast<std::uint32_t>(ws.emcy_register) << 16) | ws.emcy_code : 0;
        fb.sequence = sup_[w].sequence();
    }
    counters_.report(ls);
    return ls;
}

std::int16_t Cia402WheelDrives::torque_to_raw(int wheel, double torque_nm) const noexcept {
    if (!std::isfinite(torque_nm)) return 0;
    const double t = std::fmax(-cfg_.max_torque_nm, std::fmin(cfg_.max_torque_nm, torque_nm));
    const double raw = std::nearbyint(t * torque_unit_per_nm_[wheel]);
    if (!(raw < 32767.0)) return 32767;
    if (!(raw > -32768.0)) return -32768;
    return static_cast<std::int16_t>(raw);
}

std::size_t Cia402WheelDrives::cycle_frames(std::uint16_t controlword, const std::int16_t raw[kChannels],
                                            can::CanFrame (&out)[kMaxCycleFrames], bool host_heartbeat) const noexcept {
    RpdoValues v;
    for (int w = 0; w < kChannels; ++w) {  // a wheel held off: disable voltage and torque 0, always
        v.controlword[w] = enabled(w) ? controlword : controlword::kDisableVoltage;
        v.target_torque[w] = enabled(w) ? raw[w] : std::int16_t{0};
    }
    // The cycle's RPDOs, then SYNC (CST: the drives apply them on it).
    std::size_t n_out = 0;
    for (int n = 0; n < layout_.node_count; ++n) {
        const NodeLayout& nl = layout_.node[n];
        for (int i = 0; i < nl.rpdo_count; ++i) out[n_out++] = encode_rpdo(rpdo_id(i, nl.node_id), nl.rpdo[i], v);
    }
    if (cfg_.mode == OperationMode::cyclic_sync_torque) out[n_out++] = encode_sync();
    if (host_heartbeat)
        out[n_out++] = encode_heartbeat(cfg_.host_node_id, NmtState::operational);  // after the time-critical ones
    return n_out;
}

bool Cia402WheelDrives::send_cycle(std::uint16_t controlword, const std::int16_t raw[kChannels],
                                   bool host_heartbeat) noexcept {
    can::CanFrame out[kMaxCycleFrames];
    const std::size_t n_out = cycle_frames(controlword, raw, out, host_heartbeat);
    const std::size_t sent = bus_.send_batch(out, n_out);  // in order, one sendmmsg
    counters_.sent(n_out, sent);
    return sent == n_out;
}

void Cia402WheelDrives::write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept {
    if (!started_) return;
    std::int16_t raw[kChannels] = {0, 0};
    if (!drivers::must_zero_torque(sup_, cmd))
        for (int w = 0; w < kChannels; ++w) raw[w] = torque_to_raw(w, cmd.torque_nm[w]);
    const bool all_sent = send_cycle(controlword::kEnableOperation, raw, cycle_heartbeat_due(now_ns));
    if (tx_streak_.cycle(all_sent, cfg_.max_consecutive_tx_drops))
        for (drivers::WheelSupervisor& w : sup_) w.latch(kFaultTxLost);  // both: the wheels are no longer commanded
}

void Cia402WheelDrives::send_nmt_stop(drivers::StopSequence& seq) noexcept {
    if (cfg_.stop_nmt == StopNmt::none) return;
    const NmtCommand c = cfg_.stop_nmt == StopNmt::stopped ? NmtCommand::stop : NmtCommand::enter_pre_operational;
    for (int n = 0; n < layout_.node_count; ++n) (void)seq.send(encode_nmt(c, layout_.node[n].node_id));
}

namespace {
// The states `c` leads to from Operation Enabled (quick stop: Quick Stop Active, then — by the
// quick stop option code — Switch On Disabled; disable operation: Switched On; disable voltage:
// Switch On Disabled), and Fault (the power stage is off there too).
bool stop_reached(DriveState s, StopCommand c) noexcept {
    if (s == DriveState::fault) return true;
    switch (c) {
        case StopCommand::quick_stop: return s == DriveState::quick_stop_active || s == DriveState::switch_on_disabled;
        case StopCommand::disable_operation:
            return s == DriveState::switched_on || s == DriveState::ready_to_switch_on ||
                   s == DriveState::switch_on_disabled;
        case StopCommand::disable_voltage: return s == DriveState::switch_on_disabled;
    }
    return false;
}
}  // namespace

hal::StopResult Cia402WheelDrives::stop() noexcept {
    hal::StopResult res;
    if (!layout_ok_) {
        std::snprintf(res.message, sizeof res.message, "cia402: the configuration was refused, nothing was started");
        return res;
    }
    std::uint16_t stop_cw = controlword::kQuickStop;
    if (cfg_.stop_command == StopCommand::disable_operation) stop_cw = controlword::kDisableOperation;
    if (cfg_.stop_command == StopCommand::disable_voltage) stop_cw = controlword::kDisableVoltage;
    drivers::StopSequence seq(bus_, clock_, counters_, static_cast<std::int64_t>(cfg_.stop_timeout_ms) * kNsPerMs,
                              kIdleNs);
    const std::int16_t zero[kChannels] = {0, 0};
    can::CanFrame out[kMaxCycleFrames];
    auto send_all = [&](std::uint16_t cw) {
        const std::size_t n_out = cycle_frames(cw, zero, out);
        for (std::size_t i = 0; i < n_out; ++i) (void)seq.send(out[i]);
    };
    std::uint32_t seen_before[kChannels];
    for (int w = 0; w < kChannels; ++w) seen_before[w] = wheel_[w].statuswords;
    std::uint16_t sw_now[kChannels] = {wheel_[0].statusword, wheel_[1].statusword};
    bool heard[kChannels] = {false, false};
    auto reached = [&](int w) { return heard[w] && stop_reached(decode_statusword(sw_now[w]), cfg_.stop_command); };
    stopping_ = true;
    if (started_) {
        // Torque 0 first, then the stop controlword; confirmed by a TPDO statusword received
        // afterwards (CST: the stop RPDO + SYNC again every state_poll_ms makes the drives send).
        send_all(controlword::kEnableOperation);
        send_all(stop_cw);
        const std::int64_t resend_ns =
            static_cast<std::int64_t>(cfg_.state_poll_ms > 0 ? cfg_.state_poll_ms : 1) * kNsPerMs;
        (void)seq.await(
            resend_ns,
            [&] {
                waiting_heartbeat(false);  // the host is alive while it stops them
                const std::int64_t t = now();
                (void)counters_.drain(bus_, kMaxRxPerRead, [&](const can::CanFrame& f) { return handle_frame(t, f); });
                for (int w = 0; w < kChannels; ++w) {
                    heard[w] = wheel_[w].statuswords != seen_before[w];
                    sw_now[w] = wheel_[w].statusword;
                }
                return reached(0) && reached(1);
            },
            [&] { send_all(stop_cw); });
        // A wheel held off has no state change to report: with event-driven TPDOs (profile
        // torque) its statusword may not come; asked over SDO instead (confirmed, not assumed).
        const hal::StartResult keep = result_;
        for (int w = 0; w < kChannels; ++w) {
            if (enabled(w) || reached(w)) continue;
            std::uint16_t sw = 0;
            if (read_statusword(layout_.node_of_wheel[w], w, sw)) {
                heard[w] = true;
                sw_now[w] = sw;
            }
        }
        result_ = keep;
    } else if (nmt_started_) {
        // start() failed after NMT start: the PDOs may not be ours to trust; SDO write and read.
        const bool shared_cw = (cfg_.shared_objects & kSharedControlword) != 0;
        const hal::StartResult keep = result_;  // the start-up failure stays the reported one
        for (int n = 0; n < layout_.node_count; ++n) {
            bool done = false;
            for (int w = 0; w < kChannels; ++w) {
                if ((layout_.node[n].wheel_mask & bit(w)) == 0 || (shared_cw && done)) continue;
                // a wheel held off gets disable voltage, never the stop command (disable_operation,
                // 0x0007, is also "switch on": it would energise a held-off wheel's power stage)
                (void)write_controlword(n, w, enabled(w) ? stop_cw : controlword::kDisableVoltage);
                done = true;
            }
        }
        const std::int64_t poll_ns =
            static_cast<std::int64_t>(cfg_.state_poll_ms > 0 ? cfg_.state_poll_ms : 1) * kNsPerMs;
        std::int64_t next_read = now();
        (void)seq.await(
            0,
            [&] {
                waiting_heartbeat(false);
                if (now() < next_read) return false;
                next_read = now() + poll_ns;  // one SDO read per wheel every state_poll_ms
                for (int w = 0; w < kChannels; ++w) {
                    if (reached(w)) continue;
                    std::uint16_t sw = 0;
                    if (read_statusword(layout_.node_of_wheel[w], w, sw)) {
                        heard[w] = true;
                        sw_now[w] = sw;
                    }
                }
                return reached(0) && reached(1);
            },
            [] {});
        result_ = keep;
    } else {
        // start() failed before NMT start: the drives never left pre-operational (no PDO, no
        // torque); nothing to confirm.
        heard[0] = heard[1] = true;
        sw_now[0] = sw_now[1] = 0x0040;  // switch on disabled: what the walk starts from
    }
    const std::int64_t until = clock_.now_ns() + static_cast<std::int64_t>(cfg_.stop_settle_ms) * kNsPerMs;
    while (now() < until) {
        pump_startup();
        idle();
    }
    send_nmt_stop(seq);
    stopping_ = false;
    started_ = false;
    nmt_started_ = false;

    for (int w = 0; w < kChannels; ++w) res.wheel_confirmed[w] = reached(w);
    seq.report(res);
    char part[kChannels][110] = {};
    for (int w = 0; w < kChannels; ++w) {
        const char* name = w == 0 ? "right" : "left";
        const unsigned node = layout_.node[layout_.node_of_wheel[w]].node_id;
        const DriveState st = decode_statusword(sw_now[w]);
        if (res.wheel_confirmed[w]) std::snprintf(part[w], sizeof part[w], "%s %s", name, drive_state_name(st));
        else if (!heard[w])
            std::snprintf(part[w], sizeof part[w],
                          "%s wheel (node %u): no statusword since the stop controlword 0x%04X", name, node, stop_cw);
        else
            std::snprintf(part[w], sizeof part[w], "%s wheel (node %u) still in %s (statusword 0x%04X)", name, node,
                          drive_state_name(st), sw_now[w]);
    }
    drivers::stop_message(res, part[0], part[1]);
    return res;
}

}  // namespace ddmr::cia402
