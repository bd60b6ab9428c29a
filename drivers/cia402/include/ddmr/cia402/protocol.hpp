// ddmr/cia402/protocol.hpp — CANopen (CiA 301) and CiA 402 frames as pure functions.
//
// Every encoder builds a can::CanFrame from values; every decoder checks identifier, DLC,
// command byte and value range and returns a Decoded<T> whose `error` says why a frame was
// refused (the value is then default, never garbage). No state, no allocation, no exception:
// usable in the cycle, by the SDO client at start-up, and by the simulated CANopen drives
// (server side: decode requests, encode responses). Facts from docs/can-protocols.md §2.
//
// COB-IDs (node n = 1..127): NMT 0x000, SYNC 0x080, EMCY 0x080+n, TPDO1..4 0x180/0x280/0x380/
// 0x480+n, RPDO1..4 0x200/0x300/0x400/0x500+n, SDO server→client 0x580+n, client→server
// 0x600+n, heartbeat 0x700+n.
#pragma once

#include <cstdint>

#include "ddmr/can/frame.hpp"

namespace ddmr::cia402 {

using can::CanFrame;

// ---------------------------------------------------------------------------------------------
// Identifiers
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint32_t emcy_id(std::uint8_t node) noexcept { return 0x080u + node; }
constexpr std::uint32_t tpdo_id(int pdo, std::uint8_t node) noexcept {
    return 0x180u + 0x100u * static_cast<std::uint32_t>(pdo) + node;
}  // pdo 0..3
constexpr std::uint32_t rpdo_id(int pdo, std::uint8_t node) noexcept {
    return 0x200u + 0x100u * static_cast<std::uint32_t>(pdo) + node;
}  // pdo 0..3
constexpr std::uint32_t sdo_response_id(std::uint8_t node) noexcept { return 0x580u + node; }  // server → client
constexpr std::uint32_t sdo_request_id(std::uint8_t node) noexcept { return 0x600u + node; }   // client → server
constexpr std::uint32_t heartbeat_id(std::uint8_t node) noexcept { return 0x700u + node; }
// The drives' cyclic feedback: TPDO1..4 (0x180..0x4FF + node).
constexpr bool is_feedback_frame(const can::CanFrame& f) noexcept {
    const std::uint32_t fn = f.id & 0x780;
    return fn == 0x180 || fn == 0x280 || fn == 0x380 || fn == 0x480;
}
constexpr bool valid_node_id(unsigned node) noexcept { return node >= 1 && node <= 127; }

// Why a decoder refused a frame.
enum class DecodeError : std::uint8_t {
    ok = 0,
    wrong_id,     // identifier (or frame format: extended / RTR) is not this message
    wrong_dlc,    // data length does not match the message
    bad_value,    // a field holds a value the protocol does not allow
    unsupported,  // valid CANopen, but not handled here (e.g. segmented SDO)
};

template <class T>
struct Decoded {
    DecodeError error = DecodeError::wrong_id;
    T value{};
    constexpr bool ok() const noexcept { return error == DecodeError::ok; }
};

// ---------------------------------------------------------------------------------------------
// NMT (id 0x000, [command, node], node 0 = all)
enum class NmtCommand : std::uint8_t {
    start = 0x01,
    stop = 0x02,
    enter_pre_operational = 0x80,
    reset_node = 0x81,
    reset_communication = 0x82,
};
struct NmtRequest {
    NmtCommand command = NmtCommand::start;
    std::uint8_t node = 0;  // 0 = all nodes
};
CanFrame encode_nmt(NmtCommand command, std::uint8_t node) noexcept;
Decoded<NmtRequest> decode_nmt(const CanFrame& f) noexcept;

// ---------------------------------------------------------------------------------------------
// SYNC (id 0x080, DLC 0; a 1-byte counter 1..240 is accepted by the decoder)
CanFrame encode_sync() noexcept;
Decoded<std::uint8_t> decode_sync(const CanFrame& f) noexcept;  // value = counter, 0 if none

// ---------------------------------------------------------------------------------------------
// Heartbeat (id 0x700+n, DLC 1, state byte; boot-up is the same frame with state 0x00)
enum class NmtState : std::uint8_t {
    boot_up = 0x00,
    stopped = 0x04,
    operational = 0x05,
    pre_operational = 0x7F,
};
struct Heartbeat {
    std::uint8_t node = 0;
    NmtState state = NmtState::boot_up;
};
CanFrame encode_heartbeat(std::uint8_t node, NmtState state) noexcept;
Decoded<Heartbeat> decode_heartbeat(const CanFrame& f) noexcept;
const char* nmt_state_name(NmtState s) noexcept;

// ---------------------------------------------------------------------------------------------
// EMCY (id 0x080+n, DLC 8: [0..1] error code u16, [2] error register, [3..7] vendor bytes)
struct Emcy {
    std::uint8_t node = 0;
    std::uint16_t error_code = 0;  // 0x0000 = error reset / no error
    std::uint8_t error_register = 0;
    std::uint8_t vendor[5] = {};
};
CanFrame encode_emcy(const Emcy& e) noexcept;
Decoded<Emcy> decode_emcy(const CanFrame& f) noexcept;

// ---------------------------------------------------------------------------------------------
// SDO, expedited transfers only: [0] command, [1..2] index, [3] sub-index, [4..7] data.
// Download request 0x2F/0x2B/0x27/0x23 (1..4 bytes; 0x22 = size not indicated), answered 0x60.
// Upload request 0x40, answered 0x4F/0x4B/0x47/0x43 (0x42 = size not indicated).
// Abort 0x80 with a u32 code in [4..7], from either side.
enum class SdoKind : std::uint8_t {
    download_request,   // client → server
    download_response,  // server → client
    upload_request,     // client → server
    upload_response,    // server → client
    abort,              // either direction
};
struct SdoMessage {
    SdoKind kind = SdoKind::abort;
    std::uint8_t node = 0;
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t size = 0;   // data bytes 1..4 for download_request / upload_response; 0 = not indicated (4 bytes)
    std::uint32_t data = 0;  // value (masked to `size`), or the abort code for `abort`
};

inline constexpr std::uint8_t kSdoDownloadResponse = 0x60;
inline constexpr std::uint8_t kSdoUploadRequest = 0x40;
inline constexpr std::uint8_t kSdoAbort = 0x80;
constexpr std::uint8_t sdo_download_command(std::uint8_t size) noexcept {
    return static_cast<std::uint8_t>(0x23u | ((4u - size) << 2));  // 1→0x2F 2→0x2B 3→0x27 4→0x23
}
constexpr std::uint8_t sdo_upload_response_command(std::uint8_t size) noexcept {
    return static_cast<std::uint8_t>(0x43u | ((4u - size) << 2));  // 1→0x4F 2→0x4B 3→0x47 4→0x43
}

// Client side: requests (0x600+n) and the decoder of what the server sends (0x580+n).
CanFrame encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::uint8_t size) noexcept;  // size 1..4
CanFrame encode_sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept;
CanFrame encode_sdo_client_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t code) noexcept;
// Accepts download_response, upload_response (expedited) and abort on 0x581..0x5FF, DLC 8.
// A segmented upload response (0x41) is `unsupported`.
Decoded<SdoMessage> decode_sdo_response(const CanFrame& f) noexcept;

// Server side: responses (0x580+n) and the decoder of what the client sends (0x600+n).
CanFrame encode_sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept;
CanFrame encode_sdo_upload_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                    std::uint8_t size) noexcept;  // size 1..4
CanFrame encode_sdo_server_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t code) noexcept;
// Accepts expedited download_request, upload_request and abort on 0x601..0x67F, DLC 8.
// Segmented / block requests are `unsupported` (a server answers them with abort 0x05040001).
Decoded<SdoMessage> decode_sdo_request(const CanFrame& f) noexcept;

// Standard CiA 301 SDO abort codes.
namespace abort_code {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kCommandSpecifier = 0x05040001;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kNotMappable = 0x06040041;
inline constexpr std::uint32_t kPdoLength = 0x06040042;
inline constexpr std::uint32_t kTypeMismatch = 0x06070010;
inline constexpr std::uint32_t kNoSubIndex = 0x06090011;
inline constexpr std::uint32_t kValueRange = 0x06090030;
inline constexpr std::uint32_t kGeneral = 0x08000000;
inline constexpr std::uint32_t kDeviceState = 0x08000022;
}  // namespace abort_code
// Text of a standard abort code ("value range of parameter exceeded"); "unknown abort code"
// for anything not in the CiA 301 table.
const char* sdo_abort_name(std::uint32_t code) noexcept;

// ---------------------------------------------------------------------------------------------
// CiA 402 objects, state machine and command words.
namespace object {
inline constexpr std::uint16_t kDeviceType = 0x1000;
inline constexpr std::uint16_t kHeartbeatConsumer = 0x1016;  // :01.. u32 (node << 16 | time [ms]); :00 u8 count
inline constexpr std::uint16_t kHeartbeatProducer = 0x1017;  // u16 [ms]
inline constexpr std::uint16_t kAbortConnection = 0x6007;    // i16: 1 fault, 2 disable voltage, 3 quick stop
inline constexpr std::uint16_t kRpdoComm = 0x1400;           // + pdo
inline constexpr std::uint16_t kRpdoMap = 0x1600;            // + pdo
inline constexpr std::uint16_t kTpdoComm = 0x1800;           // + pdo
inline constexpr std::uint16_t kTpdoMap = 0x1A00;            // + pdo
inline constexpr std::uint16_t kControlword = 0x6040;        // u16
inline constexpr std::uint16_t kStatusword = 0x6041;         // u16
inline constexpr std::uint16_t kModesOfOperation = 0x6060;   // i8
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr std::uint16_t kPositionActual = 0x6064;  // i32 [counts]
inline constexpr std::uint16_t kVelocityActual = 0x606C;  // i32 [vendor units]
inline constexpr std::uint16_t kTargetTorque = 0x6071;    // i16 [‰ of rated torque]
inline constexpr std::uint16_t kMaxTorque = 0x6072;       // u16 [‰]
inline constexpr std::uint16_t kRatedTorque = 0x6076;     // u32 [mNm]
inline constexpr std::uint16_t kTorqueActual = 0x6077;    // i16 [‰ of rated torque]
inline constexpr std::uint16_t kChannelOffset = 0x800;    // multi-axis: axis k at base + k·0x800
}  // namespace object

// 0x1016:01 heartbeat consumer entry (CiA 301): bits 23..16 the producer's node-ID, 15..0 the
// consumer time [ms], 31..24 reserved 0. Time 0 (or node 0) = entry unused.
constexpr std::uint32_t heartbeat_consumer_entry(std::uint8_t producer_node, std::uint16_t time_ms) noexcept {
    return (static_cast<std::uint32_t>(producer_node) << 16) | time_ms;
}
constexpr std::uint8_t heartbeat_consumer_node(std::uint32_t entry) noexcept {
    return static_cast<std::uint8_t>(entry >> 16);
}
constexpr std::uint16_t heartbeat_consumer_time_ms(std::uint32_t entry) noexcept {
    return static_cast<std::uint16_t>(entry);
}
// EMCY error code of a heartbeat consumer timeout (CiA 301: "life guard error or heartbeat error").
inline constexpr std::uint16_t kEmcyHeartbeatLost = 0x8130;

// PDO communication parameter sub-indices and values.
inline constexpr std::uint8_t kPdoCobIdSub = 1;
inline constexpr std::uint8_t kPdoTransmissionTypeSub = 2;
inline constexpr std::uint8_t kPdoInhibitTimeSub = 3;       // u16 [100 µs]
inline constexpr std::uint8_t kPdoEventTimerSub = 5;        // u16 [ms]
inline constexpr std::uint32_t kPdoDisabled = 0x80000000u;  // COB-ID bit 31
inline constexpr std::uint8_t kTransmissionEverySync = 1;
inline constexpr std::uint8_t kTransmissionEventManufacturer = 254;
inline constexpr std::uint8_t kTransmissionEventProfile = 255;

enum class DriveState : std::uint8_t {
    unknown,  // the statusword matches none of the CiA 402 patterns (an impossible value)
    not_ready_to_switch_on,
    switch_on_disabled,
    ready_to_switch_on,
    switched_on,
    operation_enabled,
    quick_stop_active,
    fault_reaction_active,
    fault,
};
// Masks exactly as docs/can-protocols.md §2.
constexpr DriveState decode_statusword(std::uint16_t sw) noexcept {
    if ((sw & 0x4F) == 0x00) return DriveState::not_ready_to_switch_on;
    if ((sw & 0x4F) == 0x40) return DriveState::switch_on_disabled;
    if ((sw & 0x6F) == 0x21) return DriveState::ready_to_switch_on;
    if ((sw & 0x6F) == 0x23) return DriveState::switched_on;
    if ((sw & 0x6F) == 0x27) return DriveState::operation_enabled;
    if ((sw & 0x6F) == 0x07) return DriveState::quick_stop_active;
    if ((sw & 0x4F) == 0x0F) return DriveState::fault_reaction_active;
    if ((sw & 0x4F) == 0x08) return DriveState::fault;
    return DriveState::unknown;
}
const char* drive_state_name(DriveState s) noexcept;

namespace controlword {
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kDisableOperation = 0x0007;
inline constexpr std::uint16_t kFaultReset = 0x0080;  // bit 7, acts on its rising edge
}  // namespace controlword

// ---------------------------------------------------------------------------------------------
// PDO mapping as data: the same table configures the drive (SDO writes of the entries) and
// encodes / decodes the PDO in the cycle, so the two cannot disagree.
constexpr std::uint32_t pdo_mapping_entry(std::uint16_t index, std::uint8_t sub, std::uint8_t bits) noexcept {
    return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
}

enum class Signal : std::uint8_t {
    controlword,      // RPDO, u16
    target_torque,    // RPDO, i16
    statusword,       // TPDO, u16
    position_actual,  // TPDO, i32
    velocity_actual,  // TPDO, i32
    torque_actual,    // TPDO, i16
};
constexpr std::uint8_t signal_bits(Signal s) noexcept {
    return (s == Signal::position_actual || s == Signal::velocity_actual) ? 32 : 16;
}

// Where a channel's object lives on its node.
struct ObjectAddress {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
};

struct MappingEntry {
    ObjectAddress object{};
    Signal signal = Signal::statusword;
    std::uint8_t wheel_mask = 0;  // wheels this value belongs to (bit 0 right, bit 1 left; both = shared object)
    constexpr std::uint8_t bits() const noexcept { return signal_bits(signal); }
    constexpr std::uint32_t encoded() const noexcept { return pdo_mapping_entry(object.index, object.sub, bits()); }
};

inline constexpr int kMaxPdoEntries = 4;  // 4 × 16 bits fill a frame; no layout here needs more
struct PdoMap {
    std::uint8_t count = 0;
    MappingEntry entry[kMaxPdoEntries]{};
    constexpr int bits() const noexcept {
        int b = 0;
        for (int i = 0; i < count; ++i) b += entry[i].bits();
        return b;
    }
    constexpr std::uint8_t dlc() const noexcept { return static_cast<std::uint8_t>(bits() / 8); }
};

// Values per wheel (index 0 right, 1 left) carried by RPDOs / TPDOs.
struct RpdoValues {
    std::uint16_t controlword[2] = {0, 0};
    std::int16_t target_torque[2] = {0, 0};
};
struct TpdoValues {
    std::uint8_t has_statusword = 0;  // wheel masks: which fields this PDO carried
    std::uint8_t has_position = 0;
    std::uint8_t has_velocity = 0;
    std::uint8_t has_torque = 0;
    std::uint16_t statusword[2] = {0, 0};
    std::int32_t position[2] = {0, 0};
    std::int32_t velocity[2] = {0, 0};
    std::int16_t torque[2] = {0, 0};
};

// RPDO frame with id `cob_id` laid out by `map` (RPDO signals only; a shared entry takes the
// value of the lowest wheel in its mask).
CanFrame encode_rpdo(std::uint32_t cob_id, const PdoMap& map, const RpdoValues& v) noexcept;
// Server side (simulated drive): the inverse. wrong_id / wrong_dlc (DLC must equal the map).
Decoded<RpdoValues> decode_rpdo(const CanFrame& f, std::uint32_t cob_id, const PdoMap& map) noexcept;
// TPDO frame by `map` (server side). Shared entries take the lowest wheel's value.
CanFrame encode_tpdo(std::uint32_t cob_id, const PdoMap& map, const TpdoValues& v) noexcept;
// Client side: wrong_id, wrong_dlc (DLC must equal the map), bad_value (a statusword that is
// no CiA 402 state).
Decoded<TpdoValues> decode_tpdo(const CanFrame& f, std::uint32_t cob_id, const PdoMap& map) noexcept;

}  // namespace ddmr::cia402
