// tests/cia402/test_support.hpp — frames as text, a fake clock, and a small scripted CiA 402
// slave that answers the driver on a FakeBus.
//
// Frames are written the way cansend/candump write them: "601#2F60600003000000" (id in hex,
// '#', data bytes in hex; "080#" has DLC 0). Expected frames in the tests are hand-written
// from docs/can-protocols.md; the slave below is only a peer that makes the exchange possible.
//
// FakeSlave: one CANopen node with an object dictionary (std::map; tests only), NMT state,
// up to two CiA 402 axes (each a controlword/statusword address pair and a state), SDO server,
// PDO producer (on SYNC, from the mapping the driver wrote; event-driven ones after each RPDO)
// and consumer (RPDO → objects).
// Knobs script the failure branches: no boot-up, silent SDO, an abort for one object, a write
// acknowledged but not kept, start in
// Fault, stay in Fault, EMCY at boot.
#pragma once

#include "../support/can_frame_text.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "ddmr/can/fake_bus.hpp"
#include "ddmr/cia402/protocol.hpp"
#include "ddmr/hal/clock.hpp"

namespace ddmr::cia402::test {

using can::CanFrame;
using can::FakeBus;

inline CanFrame frame(const std::string& s) { return ddmr::test::frame_from_text(s); }

inline std::string str(const CanFrame& f) {
    char buf[40];
    int n = std::snprintf(buf, sizeof buf, f.extended ? "%08X#" : "%03X#", f.id);
    if (f.rtr) return std::string(buf) + "R";
    for (int i = 0; i < f.dlc && i < 8; ++i)
        n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "%02X", f.data[i]);
    return buf;
}

inline std::vector<std::string> sent(const FakeBus& bus, std::size_t from = 0) {
    std::vector<std::string> v;
    for (std::size_t i = from; i < bus.sent_count(); ++i) v.push_back(str(bus.sent(i)));
    return v;
}

// Fake clock: every reading advances 1 µs, a wait jumps to its deadline.
inline std::int64_t g_now_ns = 0;
class FakeClock final : public hal::Clock {
public:
    std::int64_t now_ns() noexcept override { return g_now_ns += 1000; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override {
        if (deadline_ns > g_now_ns) g_now_ns = deadline_ns;
        return g_now_ns;
    }
};
inline FakeClock g_clock;

// Statuswords the slave reports (each matches exactly one docs/can-protocols.md pattern).
inline constexpr std::uint16_t kSwNotReady = 0x0200;
inline constexpr std::uint16_t kSwSwitchOnDisabled = 0x0250;
inline constexpr std::uint16_t kSwReady = 0x0231;
inline constexpr std::uint16_t kSwSwitchedOn = 0x0233;
inline constexpr std::uint16_t kSwEnabled = 0x0237;
inline constexpr std::uint16_t kSwQuickStop = 0x0217;
inline constexpr std::uint16_t kSwFault = 0x0218;

inline std::uint16_t statusword_of(DriveState s) {
    switch (s) {
        case DriveState::not_ready_to_switch_on: return kSwNotReady;
        case DriveState::switch_on_disabled: return kSwSwitchOnDisabled;
        case DriveState::ready_to_switch_on: return kSwReady;
        case DriveState::switched_on: return kSwSwitchedOn;
        case DriveState::operation_enabled: return kSwEnabled;
        case DriveState::quick_stop_active: return kSwQuickStop;
        case DriveState::fault_reaction_active: return 0x021F;
        case DriveState::fault: return kSwFault;
        default: return 0x0001;
    }
}

class FakeSlave {
public:
    struct Axis {
        ObjectAddress cw{};
        ObjectAddress sw{};
        DriveState state = DriveState::switch_on_disabled;
        std::uint16_t last_cw = 0;
        bool stuck_in_fault = false;
        bool ignores_stop = false;  // stays in Operation Enabled whatever the controlword (a drive that never stops)
    };
    struct Entry {
        std::uint32_t value = 0;
        std::uint8_t size = 4;
    };

    explicit FakeSlave(std::uint8_t id) : id_(id) {
        set(0x1000, 0, 0x00020192, 4);  // device type: CiA 402 drive
    }

    // --- knobs ---
    bool boots = true;                // boot-up after NMT reset communication
    bool answers_sdo = true;          // false: SDO requests go unanswered
    bool emcy_on_boot = false;        // send EMCY `boot_emcy` after boot-up
    bool event_tpdos_on_rpdo = true;  // every RPDO makes the event-driven TPDOs go out (their data "changed")
    bool fault_on_sync = false;       // the first axis goes to Fault when a SYNC comes
    std::uint16_t boot_emcy = 0x2310;
    std::uint8_t boot_emcy_register = 0x03;
    bool forget_active = false;  // acknowledge downloads of `forget_object` but keep the old value
    ObjectAddress forget_object{};
    void forget_writes_to(std::uint16_t index, std::uint8_t sub) {
        forget_active = true;
        forget_object = {index, sub};
    }
    bool abort_active = false;
    ObjectAddress abort_object{};
    std::uint32_t abort_code = 0;
    void abort_on(std::uint16_t index, std::uint8_t sub, std::uint32_t code) {
        abort_active = true;
        abort_object = {index, sub};
        abort_code = code;
    }

    int add_axis(ObjectAddress cw, ObjectAddress sw, DriveState initial = DriveState::switch_on_disabled) {
        axes_[axis_count_] = Axis{cw, sw, initial, 0, false};
        return axis_count_++;
    }
    Axis& axis(int i) { return axes_[i]; }
    void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
        od_[key(index, sub)] = Entry{value, size};
    }
    std::uint32_t get(std::uint16_t index, std::uint8_t sub) const {
        auto it = od_.find(key(index, sub));
        return it == od_.end() ? 0 : it->second.value;
    }
    bool has(std::uint16_t index, std::uint8_t sub) const { return od_.count(key(index, sub)) != 0; }
    NmtState nmt() const { return nmt_; }
    std::uint8_t id() const { return id_; }
    int sdo_requests = 0;
    int rpdos_received = 0;

    void on_frame(FakeBus& bus, const CanFrame& f) {
        if (f.id == 0x000 && f.dlc == 2 && (f.data[1] == 0 || f.data[1] == id_)) {
            on_nmt(bus, f.data[0]);
        } else if (f.id == 0x600u + id_) {
            ++sdo_requests;
            if (answers_sdo && nmt_ != NmtState::stopped) on_sdo(bus, f);
        } else if (f.id == 0x080 && f.dlc == 0) {
            if (nmt_ == NmtState::operational) {
                if (fault_on_sync && axis_count_ > 0) axes_[0].state = DriveState::fault;
                emit_sync_tpdos(bus);
            }
        } else if (nmt_ == NmtState::operational) {
            if (on_rpdo(f) && event_tpdos_on_rpdo) emit_tpdos_of_type(bus, false);
        }
    }

private:
    static std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
        return (static_cast<std::uint32_t>(index) << 8) | sub;
    }

    Axis* axis_with_cw(std::uint16_t index, std::uint8_t sub) {
        for (int i = 0; i < axis_count_; ++i)
            if (axes_[i].cw.index == index && axes_[i].cw.sub == sub) return &axes_[i];
        return nullptr;
    }
    Axis* axis_with_sw(std::uint16_t index, std::uint8_t sub) {
        for (int i = 0; i < axis_count_; ++i)
            if (axes_[i].sw.index == index && axes_[i].sw.sub == sub) return &axes_[i];
        return nullptr;
    }

    std::uint32_t read_object(std::uint16_t index, std::uint8_t sub) {
        if (Axis* a = axis_with_sw(index, sub)) return statusword_of(a->state);
        return get(index, sub);
    }

    static void apply_controlword(Axis& a, std::uint16_t cw) {
        const bool rising_reset = (cw & 0x80) != 0 && (a.last_cw & 0x80) == 0;
        a.last_cw = cw;
        if (a.ignores_stop && a.state == DriveState::operation_enabled) return;
        if (a.state == DriveState::fault) {
            if (rising_reset && !a.stuck_in_fault) a.state = DriveState::switch_on_disabled;
            return;
        }
        if ((cw & 0x82) == 0x00) {  // disable voltage
            a.state = DriveState::switch_on_disabled;
        } else if ((cw & 0x86) == 0x02) {  // quick stop
            a.state = a.state == DriveState::operation_enabled ? DriveState::quick_stop_active
                                                               : DriveState::switch_on_disabled;
        } else if ((cw & 0x87) == 0x06) {  // shutdown
            if (a.state == DriveState::switch_on_disabled || a.state == DriveState::switched_on ||
                a.state == DriveState::operation_enabled)
                a.state = DriveState::ready_to_switch_on;
        } else if ((cw & 0x8F) == 0x07) {  // switch on / disable operation
            if (a.state == DriveState::ready_to_switch_on || a.state == DriveState::operation_enabled)
                a.state = DriveState::switched_on;
        } else if ((cw & 0x8F) == 0x0F) {  // enable operation
            if (a.state == DriveState::switched_on || a.state == DriveState::ready_to_switch_on)
                a.state = DriveState::operation_enabled;
        }
    }

    void on_nmt(FakeBus& bus, std::uint8_t cmd) {
        switch (cmd) {
            case 0x01: nmt_ = NmtState::operational; break;
            case 0x02: nmt_ = NmtState::stopped; break;
            case 0x80: nmt_ = NmtState::pre_operational; break;
            case 0x81:
            case 0x82:
                nmt_ = NmtState::pre_operational;
                if (boots) {
                    CanFrame b;
                    b.id = 0x700u + id_;
                    b.dlc = 1;
                    b.data[0] = 0x00;
                    bus.inject(b);
                    if (emcy_on_boot) {
                        CanFrame e;
                        e.id = 0x080u + id_;
                        e.dlc = 8;
                        e.data[0] = static_cast<std::uint8_t>(boot_emcy);
                        e.data[1] = static_cast<std::uint8_t>(boot_emcy >> 8);
                        e.data[2] = boot_emcy_register;
                        bus.inject(e);
                    }
                }
                break;
            default: break;
        }
    }

    void on_sdo(FakeBus& bus, const CanFrame& f) {
        const Decoded<SdoMessage> d = decode_sdo_request(f);
        if (!d.ok()) return;
        const SdoMessage& m = d.value;
        if (abort_active && m.index == abort_object.index && m.sub == abort_object.sub) {
            bus.inject(encode_sdo_server_abort(id_, m.index, m.sub, abort_code));
            return;
        }
        if (m.kind == SdoKind::download_request) {
            if (Axis* a = axis_with_cw(m.index, m.sub)) apply_controlword(*a, static_cast<std::uint16_t>(m.data));
            if (!(forget_active && m.index == forget_object.index && m.sub == forget_object.sub))
                set(m.index, m.sub, m.data, m.size == 0 ? 4 : m.size);
            bus.inject(encode_sdo_download_response(id_, m.index, m.sub));
        } else if (m.kind == SdoKind::upload_request) {
            if (Axis* a = axis_with_sw(m.index, m.sub)) {
                bus.inject(encode_sdo_upload_response(id_, m.index, m.sub, statusword_of(a->state), 2));
            } else if (has(m.index, m.sub)) {
                const Entry& e = od_[key(m.index, m.sub)];
                bus.inject(encode_sdo_upload_response(id_, m.index, m.sub, e.value, e.size));
            } else {
                bus.inject(encode_sdo_server_abort(id_, m.index, m.sub, abort_code::kNoObject));
            }
        }
    }

    void emit_sync_tpdos(FakeBus& bus) { emit_tpdos_of_type(bus, true); }

public:
    // TPDOs with a SYNC transmission type (1..240) when `sync`, else event-driven ones.
    void emit_tpdos_of_type(FakeBus& bus, bool sync) {
        for (int i = 0; i < 4; ++i) {
            const auto comm = static_cast<std::uint16_t>(0x1800 + i);
            if (!has(comm, 1) || (get(comm, 1) & 0x80000000u) != 0) continue;
            const std::uint32_t type = get(comm, 2);
            const bool is_sync = type >= 1 && type <= 240;
            if (is_sync != sync) continue;
            emit_one_tpdo(bus, i);
        }
    }
    void emit_one_tpdo(FakeBus& bus, int i) {
        CanFrame f;
        f.id = get(static_cast<std::uint16_t>(0x1800 + i), 1) & 0x7FF;
        const std::uint32_t count = get(static_cast<std::uint16_t>(0x1A00 + i), 0);
        int byte = 0;
        for (std::uint32_t j = 1; j <= count; ++j) {
            const std::uint32_t e = get(static_cast<std::uint16_t>(0x1A00 + i), static_cast<std::uint8_t>(j));
            const int bytes = static_cast<int>(e & 0xFF) / 8;
            const std::uint32_t v = read_object(static_cast<std::uint16_t>(e >> 16), static_cast<std::uint8_t>(e >> 8));
            for (int b = 0; b < bytes && byte < 8; ++b) f.data[byte++] = static_cast<std::uint8_t>(v >> (8 * b));
        }
        f.dlc = static_cast<std::uint8_t>(byte);
        bus.inject(f);
    }

private:
    bool on_rpdo(const CanFrame& f) {
        bool any = false;
        for (int i = 0; i < 4; ++i) {
            const auto comm = static_cast<std::uint16_t>(0x1400 + i);
            if (!has(comm, 1)) continue;
            const std::uint32_t cob = get(comm, 1);
            if ((cob & 0x80000000u) != 0 || (cob & 0x7FF) != f.id) continue;
            ++rpdos_received;
            any = true;
            const std::uint32_t count = get(static_cast<std::uint16_t>(0x1600 + i), 0);
            int byte = 0;
            for (std::uint32_t j = 1; j <= count; ++j) {
                const std::uint32_t e = get(static_cast<std::uint16_t>(0x1600 + i), static_cast<std::uint8_t>(j));
                const auto index = static_cast<std::uint16_t>(e >> 16);
                const auto sub = static_cast<std::uint8_t>(e >> 8);
                const int bytes = static_cast<int>(e & 0xFF) / 8;
                std::uint32_t v = 0;
                for (int b = 0; b < bytes && byte < f.dlc; ++b)
                    v |= static_cast<std::uint32_t>(f.data[byte++]) << (8 * b);
                if (Axis* a = axis_with_cw(index, sub)) apply_controlword(*a, static_cast<std::uint16_t>(v));
                auto it = od_.find(key(index, sub));
                if (it != od_.end()) it->second.value = v;
                else od_[key(index, sub)] = Entry{v, static_cast<std::uint8_t>(bytes)};
            }
        }
        return any;
    }

    std::uint8_t id_;
    NmtState nmt_ = NmtState::pre_operational;
    std::map<std::uint32_t, Entry> od_;
    Axis axes_[2]{};
    int axis_count_ = 0;
};

// Up to two slaves behind one FakeBus responder.
struct FakeNet {
    FakeSlave* slave[2] = {nullptr, nullptr};
    bool enabled = true;
    static void respond(FakeBus& bus, const CanFrame& f, void* user) {
        auto* net = static_cast<FakeNet*>(user);
        if (!net->enabled) return;
        for (FakeSlave* s : net->slave)
            if (s != nullptr) s->on_frame(bus, f);
    }
    void attach(FakeBus& bus) { bus.set_responder(&FakeNet::respond, this); }
};

}  // namespace ddmr::cia402::test
