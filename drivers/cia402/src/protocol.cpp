// Pure CANopen / CiA 402 codecs; see protocol.hpp.
#include "ddmr/cia402/protocol.hpp"

namespace ddmr::cia402 {

namespace {

CanFrame make(std::uint32_t id, std::uint8_t dlc) noexcept {
    CanFrame f;
    f.id = id;
    f.dlc = dlc;
    return f;
}

bool standard_data(const CanFrame& f) noexcept { return !f.extended && !f.rtr; }

CanFrame sdo_frame(std::uint32_t id, std::uint8_t cmd, std::uint16_t index, std::uint8_t sub,
                   std::uint32_t data) noexcept {
    CanFrame f = make(id, 8);
    f.data[0] = cmd;
    can::put_u16(f.data, 1, index);
    f.data[3] = sub;
    can::put_u32(f.data, 4, data);
    return f;
}

std::uint32_t mask_to(std::uint32_t v, std::uint8_t size) noexcept {
    return size >= 4 || size == 0 ? v : (v & ((1u << (8u * size)) - 1u));
}

// Node of an SDO frame on base (0x580 / 0x600), 0 if not one.
std::uint8_t sdo_node(const CanFrame& f, std::uint32_t base) noexcept {
    if (f.id <= base || f.id > base + 127) return 0;
    return static_cast<std::uint8_t>(f.id - base);
}

void fill_header(SdoMessage& m, const CanFrame& f, std::uint8_t node) noexcept {
    m.node = node;
    m.index = can::get_u16(f.data, 1);
    m.sub = f.data[3];
}

std::uint8_t lowest_wheel(std::uint8_t mask) noexcept { return (mask & 1u) != 0 ? 0 : 1; }

}  // namespace

// --- NMT -------------------------------------------------------------------------------------
CanFrame encode_nmt(NmtCommand command, std::uint8_t node) noexcept {
    CanFrame f = make(kNmtId, 2);
    f.data[0] = static_cast<std::uint8_t>(command);
    f.data[1] = node;
    return f;
}

Decoded<NmtRequest> decode_nmt(const CanFrame& f) noexcept {
    Decoded<NmtRequest> r;
    if (!standard_data(f) || f.id != kNmtId) return r;
    if (f.dlc != 2) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    switch (f.data[0]) {
        case 0x01:
        case 0x02:
        case 0x80:
        case 0x81:
        case 0x82: break;
        default: r.error = DecodeError::bad_value; return r;
    }
    if (f.data[1] > 127) {
        r.error = DecodeError::bad_value;
        return r;
    }
    r.value.command = static_cast<NmtCommand>(f.data[0]);
    r.value.node = f.data[1];
    r.error = DecodeError::ok;
    return r;
}

// --- SYNC ------------------------------------------------------------------------------------
CanFrame encode_sync() noexcept { return make(kSyncId, 0); }

Decoded<std::uint8_t> decode_sync(const CanFrame& f) noexcept {
    Decoded<std::uint8_t> r;
    if (!standard_data(f) || f.id != kSyncId) return r;
    if (f.dlc == 0) {
        r.error = DecodeError::ok;
        return r;
    }
    if (f.dlc != 1) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    if (f.data[0] < 1 || f.data[0] > 240) {
        r.error = DecodeError::bad_value;
        return r;
    }
    r.value = f.data[0];
    r.error = DecodeError::ok;
    return r;
}

// --- heartbeat -------------------------------------------------------------------------------
CanFrame encode_heartbeat(std::uint8_t node, NmtState state) noexcept {
    CanFrame f = make(heartbeat_id(node), 1);
    f.data[0] = static_cast<std::uint8_t>(state);
    return f;
}

Decoded<Heartbeat> decode_heartbeat(const CanFrame& f) noexcept {
    Decoded<Heartbeat> r;
    if (!standard_data(f) || f.id < 0x701 || f.id > 0x77F) return r;
    if (f.dlc != 1) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    switch (f.data[0]) {
        case 0x00:
        case 0x04:
        case 0x05:
        case 0x7F: break;
        default: r.error = DecodeError::bad_value; return r;
    }
    r.value.node = static_cast<std::uint8_t>(f.id - 0x700);
    r.value.state = static_cast<NmtState>(f.data[0]);
    r.error = DecodeError::ok;
    return r;
}

const char* nmt_state_name(NmtState s) noexcept {
    switch (s) {
        case NmtState::boot_up: return "boot-up";
        case NmtState::stopped: return "stopped";
        case NmtState::operational: return "operational";
        case NmtState::pre_operational: return "pre-operational";
    }
    return "unknown";
}

// --- EMCY ------------------------------------------------------------------------------------
CanFrame encode_emcy(const Emcy& e) noexcept {
    CanFrame f = make(emcy_id(e.node), 8);
    can::put_u16(f.data, 0, e.error_code);
    f.data[2] = e.error_register;
    for (int i = 0; i < 5; ++i) f.data[3 + i] = e.vendor[i];
    return f;
}

Decoded<Emcy> decode_emcy(const CanFrame& f) noexcept {
    Decoded<Emcy> r;
    if (!standard_data(f) || f.id < 0x081 || f.id > 0x0FF) return r;
    if (f.dlc != 8) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    r.value.node = static_cast<std::uint8_t>(f.id - 0x080);
    r.value.error_code = can::get_u16(f.data, 0);
    r.value.error_register = f.data[2];
    for (int i = 0; i < 5; ++i) r.value.vendor[i] = f.data[3 + i];
    r.error = DecodeError::ok;
    return r;
}

// --- SDO, client side ------------------------------------------------------------------------
CanFrame encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::uint8_t size) noexcept {
    if (size < 1 || size > 4) size = 4;
    return sdo_frame(sdo_request_id(node), sdo_download_command(size), index, sub, mask_to(value, size));
}

CanFrame encode_sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept {
    return sdo_frame(sdo_request_id(node), kSdoUploadRequest, index, sub, 0);
}

CanFrame encode_sdo_client_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                 std::uint32_t code) noexcept {
    return sdo_frame(sdo_request_id(node), kSdoAbort, index, sub, code);
}

Decoded<SdoMessage> decode_sdo_response(const CanFrame& f) noexcept {
    Decoded<SdoMessage> r;
    if (!standard_data(f)) return r;
    const std::uint8_t node = sdo_node(f, 0x580);
    if (node == 0) return r;
    if (f.dlc != 8) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    fill_header(r.value, f, node);
    const std::uint8_t cmd = f.data[0];
    if (cmd == kSdoDownloadResponse) {
        r.value.kind = SdoKind::download_response;
    } else if (cmd == kSdoAbort) {
        r.value.kind = SdoKind::abort;
        r.value.data = can::get_u32(f.data, 4);
    } else if ((cmd & 0xE0) == 0x40) {  // upload response (scs = 2)
        if ((cmd & 0x10) != 0) {        // reserved bit
            r.error = DecodeError::bad_value;
            return r;
        }
        const bool expedited = (cmd & 0x02) != 0;
        const bool size_indicated = (cmd & 0x01) != 0;
        if (!expedited) {
            r.error = DecodeError::unsupported;  // segmented upload
            return r;
        }
        r.value.kind = SdoKind::upload_response;
        r.value.size = size_indicated ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 0;
        r.value.data = mask_to(can::get_u32(f.data, 4), r.value.size);
    } else if ((cmd & 0xE0) == 0x00 || (cmd & 0xE0) == 0x20 || (cmd & 0xE0) == 0xA0 || (cmd & 0xE0) == 0xC0) {
        r.error = DecodeError::unsupported;  // segment / block transfer responses
        return r;
    } else {
        r.error = DecodeError::bad_value;
        return r;
    }
    r.error = DecodeError::ok;
    return r;
}

// --- SDO, server side ------------------------------------------------------------------------
CanFrame encode_sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept {
    return sdo_frame(sdo_response_id(node), kSdoDownloadResponse, index, sub, 0);
}

CanFrame encode_sdo_upload_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                    std::uint8_t size) noexcept {
    if (size < 1 || size > 4) size = 4;
    return sdo_frame(sdo_response_id(node), sdo_upload_response_command(size), index, sub, mask_to(value, size));
}

CanFrame encode_sdo_server_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                 std::uint32_t code) noexcept {
    return sdo_frame(sdo_response_id(node), kSdoAbort, index, sub, code);
}

Decoded<SdoMessage> decode_sdo_request(const CanFrame& f) noexcept {
    Decoded<SdoMessage> r;
    if (!standard_data(f)) return r;
    const std::uint8_t node = sdo_node(f, 0x600);
    if (node == 0) return r;
    if (f.dlc != 8) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    fill_header(r.value, f, node);
    const std::uint8_t cmd = f.data[0];
    const std::uint8_t ccs = cmd >> 5;
    if (cmd == kSdoAbort) {
        r.value.kind = SdoKind::abort;
        r.value.data = can::get_u32(f.data, 4);
    } else if (ccs == 1) {  // initiate download
        if ((cmd & 0x10) != 0) {
            r.error = DecodeError::bad_value;
            return r;
        }
        const bool expedited = (cmd & 0x02) != 0;
        const bool size_indicated = (cmd & 0x01) != 0;
        if (!expedited) {
            r.error = DecodeError::unsupported;  // segmented download
            return r;
        }
        r.value.kind = SdoKind::download_request;
        r.value.size = size_indicated ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 0;
        r.value.data = mask_to(can::get_u32(f.data, 4), r.value.size);
    } else if (ccs == 2) {  // initiate upload
        if ((cmd & 0x1F) != 0) {
            r.error = DecodeError::bad_value;
            return r;
        }
        r.value.kind = SdoKind::upload_request;
    } else if (ccs == 0 || ccs == 3 || ccs == 5 || ccs == 6) {
        r.error = DecodeError::unsupported;  // segments, block transfers
        return r;
    } else {
        r.error = DecodeError::bad_value;
        return r;
    }
    r.error = DecodeError::ok;
    return r;
}

const char* sdo_abort_name(std::uint32_t code) noexcept {
    switch (code) {
        case 0x05030000: return "toggle bit not alternated";
        case 0x05040000: return "SDO protocol timed out";
        case 0x05040001: return "client/server command specifier not valid or unknown";
        case 0x05040002: return "invalid block size";
        case 0x05040003: return "invalid sequence number";
        case 0x05040004: return "CRC error";
        case 0x05040005: return "out of memory";
        case 0x06010000: return "unsupported access to an object";
        case 0x06010001: return "attempt to read a write only object";
        case 0x06010002: return "attempt to write a read only object";
        case 0x06020000: return "object does not exist in the object dictionary";
        case 0x06040041: return "object cannot be mapped to the PDO";
        case 0x06040042: return "the number and length of the objects to be mapped would exceed PDO length";
        case 0x06040043: return "general parameter incompatibility reason";
        case 0x06040047: return "general internal incompatibility in the device";
        case 0x06060000: return "access failed due to a hardware error";
        case 0x06070010: return "data type does not match, length of service parameter does not match";
        case 0x06070012: return "data type does not match, length of service parameter too high";
        case 0x06070013: return "data type does not match, length of service parameter too low";
        case 0x06090011: return "sub-index does not exist";
        case 0x06090030: return "value range of parameter exceeded";
        case 0x06090031: return "value of parameter written too high";
        case 0x06090032: return "value of parameter written too low";
        case 0x06090036: return "maximum value is less than minimum value";
        case 0x060A0023: return "resource not available: SDO connection";
        case 0x08000000: return "general error";
        case 0x08000020: return "data cannot be transferred or stored to the application";
        case 0x08000021: return "data cannot be transferred or stored to the application because of local control";
        case 0x08000022:
            return "data cannot be transferred or stored to the application because of the present device state";
        case 0x08000023: return "object dictionary dynamic generation fails or no object dictionary is present";
        case 0x08000024: return "no data available";
        default: return "unknown abort code";
    }
}

const char* drive_state_name(DriveState s) noexcept {
    switch (s) {
        case DriveState::unknown: return "no CiA 402 state";
        case DriveState::not_ready_to_switch_on: return "not ready to switch on";
        case DriveState::switch_on_disabled: return "switch on disabled";
        case DriveState::ready_to_switch_on: return "ready to switch on";
        case DriveState::switched_on: return "switched on";
        case DriveState::operation_enabled: return "operation enabled";
        case DriveState::quick_stop_active: return "quick stop active";
        case DriveState::fault_reaction_active: return "fault reaction active";
        case DriveState::fault: return "fault";
    }
    return "no CiA 402 state";
}

// --- PDOs ------------------------------------------------------------------------------------
namespace {
void put_signal(std::uint8_t* d, int bit_off, std::uint8_t bits, std::uint32_t v) noexcept {
    const int off = bit_off / 8;
    if (bits == 16) can::put_u16(d, off, static_cast<std::uint16_t>(v));
    else can::put_u32(d, off, v);
}
std::uint32_t get_signal(const std::uint8_t* d, int bit_off, std::uint8_t bits) noexcept {
    const int off = bit_off / 8;
    return bits == 16 ? can::get_u16(d, off) : can::get_u32(d, off);
}
}  // namespace

CanFrame encode_rpdo(std::uint32_t cob_id, const PdoMap& map, const RpdoValues& v) noexcept {
    CanFrame f = make(cob_id, map.dlc());
    int bit = 0;
    for (int i = 0; i < map.count; ++i) {
        const MappingEntry& e = map.entry[i];
        const std::uint8_t w = lowest_wheel(e.wheel_mask);
        std::uint32_t value = 0;
        if (e.signal == Signal::controlword) value = v.controlword[w];
        else if (e.signal == Signal::target_torque) value = static_cast<std::uint16_t>(v.target_torque[w]);
        put_signal(f.data, bit, e.bits(), value);
        bit += e.bits();
    }
    return f;
}

Decoded<RpdoValues> decode_rpdo(const CanFrame& f, std::uint32_t cob_id, const PdoMap& map) noexcept {
    Decoded<RpdoValues> r;
    if (!standard_data(f) || f.id != cob_id) return r;
    if (f.dlc != map.dlc()) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    int bit = 0;
    for (int i = 0; i < map.count; ++i) {
        const MappingEntry& e = map.entry[i];
        const std::uint32_t raw = get_signal(f.data, bit, e.bits());
        for (int w = 0; w < 2; ++w) {
            if ((e.wheel_mask & (1u << w)) == 0) continue;
            if (e.signal == Signal::controlword) r.value.controlword[w] = static_cast<std::uint16_t>(raw);
            else if (e.signal == Signal::target_torque) r.value.target_torque[w] = static_cast<std::int16_t>(raw);
        }
        bit += e.bits();
    }
    r.error = DecodeError::ok;
    return r;
}

CanFrame encode_tpdo(std::uint32_t cob_id, const PdoMap& map, const TpdoValues& v) noexcept {
    CanFrame f = make(cob_id, map.dlc());
    int bit = 0;
    for (int i = 0; i < map.count; ++i) {
        const MappingEntry& e = map.entry[i];
        const std::uint8_t w = lowest_wheel(e.wheel_mask);
        std::uint32_t value = 0;
        switch (e.signal) {
            case Signal::statusword: value = v.statusword[w]; break;
            case Signal::position_actual: value = static_cast<std::uint32_t>(v.position[w]); break;
            case Signal::velocity_actual: value = static_cast<std::uint32_t>(v.velocity[w]); break;
            case Signal::torque_actual: value = static_cast<std::uint16_t>(v.torque[w]); break;
            default: break;
        }
        put_signal(f.data, bit, e.bits(), value);
        bit += e.bits();
    }
    return f;
}

Decoded<TpdoValues> decode_tpdo(const CanFrame& f, std::uint32_t cob_id, const PdoMap& map) noexcept {
    Decoded<TpdoValues> r;
    if (!standard_data(f) || f.id != cob_id) return r;
    if (f.dlc != map.dlc()) {
        r.error = DecodeError::wrong_dlc;
        return r;
    }
    TpdoValues v;
    int bit = 0;
    for (int i = 0; i < map.count; ++i) {
        const MappingEntry& e = map.entry[i];
        const std::uint32_t raw = get_signal(f.data, bit, e.bits());
        bit += e.bits();
        if (e.signal == Signal::statusword &&
            decode_statusword(static_cast<std::uint16_t>(raw)) == DriveState::unknown) {
            r.error = DecodeError::bad_value;
            return r;
        }
        for (int w = 0; w < 2; ++w) {
            const std::uint8_t m = static_cast<std::uint8_t>(1u << w);
            if ((e.wheel_mask & m) == 0) continue;
            switch (e.signal) {
                case Signal::statusword:
                    v.statusword[w] = static_cast<std::uint16_t>(raw);
                    v.has_statusword |= m;
                    break;
                case Signal::position_actual:
                    v.position[w] = static_cast<std::int32_t>(raw);
                    v.has_position |= m;
                    break;
                case Signal::velocity_actual:
                    v.velocity[w] = static_cast<std::int32_t>(raw);
                    v.has_velocity |= m;
                    break;
                case Signal::torque_actual:
                    v.torque[w] = static_cast<std::int16_t>(raw);
                    v.has_torque |= m;
                    break;
                default: break;
            }
        }
    }
    r.value = v;
    r.error = DecodeError::ok;
    return r;
}

}  // namespace ddmr::cia402
