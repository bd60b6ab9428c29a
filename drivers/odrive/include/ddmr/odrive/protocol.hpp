// ddmr/odrive/protocol.hpp — ODrive "CAN Simple": every message, both directions, as pure
// functions over can::CanFrame.
//
// Facts from docs/can-protocols.md §1 (ODrive docs/can-protocol.rst,
// can_simple.cpp 0.5.x; ros_odrive can_simple_messages.hpp 0.6.x):
//   - 11-bit identifier id = node_id << 5 | cmd_id (node 0..63, cmd 0..31);
//   - little-endian; floats are IEEE-754 single;
//   - units on the bus: turns, turns/s, Nm, A, V (the driver converts to SI at its edge).
//
// Two users: the firmware's OdriveWheelDrives (encodes host → drive commands, decodes drive →
// host messages) and the simulated drives (sim-node: decodes commands, encodes heartbeats and
// estimates). So every message has an encoder AND a decoder, and nothing here holds state.
//
// Encoders always produce a valid frame (standard id, exact DLC, payload); they do not check
// the node id beyond masking it to 6 bits (callers pass configured, validated node ids) and
// they encode float values as given (NaN included: the caller decides what to send).
// Decoders check, in this order: 11-bit data frame (not extended, not remote), the command id,
// the exact DLC of the message, then the values (finite floats, known axis state / control
// mode / input mode). On any failure they return the error and a default value; a decoded
// value is never garbage. The node id is NOT checked (it is in Decoded::node); matching a node
// is the caller's job.
//
// All functions: constexpr-cheap, noexcept, no allocation, O(1); callable on the hot path.
#pragma once

#include <cstdint>

#include "ddmr/can/frame.hpp"

namespace ddmr::odrive {

// ---- identifiers ----
enum class Cmd : std::uint8_t {
    heartbeat = 0x01,
    estop = 0x02,
    get_error = 0x03,  // 0.6
    set_axis_state = 0x07,
    get_encoder_estimates = 0x09,
    set_controller_mode = 0x0B,
    set_input_vel = 0x0D,
    set_input_torque = 0x0E,
    set_limits = 0x0F,
    get_iq = 0x14,
    get_bus_voltage_current = 0x17,
    clear_errors = 0x18,
    get_torques = 0x1C,  // 0.6 (0.5: Get_ADC_Voltage)
};

inline constexpr std::uint8_t kMaxNodeId = 63;
// The axis error bit WATCHDOG_TIMER_EXPIRED (docs/can-protocols.md §1): the axis' reaction to
// the host's silence.
inline constexpr std::uint32_t kWatchdogTimerExpired05 = 0x00000800;
inline constexpr std::uint32_t kWatchdogTimerExpired06 = 0x01000000;

constexpr std::uint32_t make_id(std::uint8_t node_id, Cmd cmd) noexcept {
    return (static_cast<std::uint32_t>(node_id & 0x3F) << 5) | static_cast<std::uint32_t>(cmd);
}
constexpr std::uint8_t node_of(std::uint32_t id) noexcept { return static_cast<std::uint8_t>((id >> 5) & 0x3F); }
constexpr std::uint8_t cmd_of(std::uint32_t id) noexcept { return static_cast<std::uint8_t>(id & 0x1F); }
// The drives' cyclic feedback: Get_Encoder_Estimates (cmd 0x09) of any node.
constexpr bool is_feedback_frame(const can::CanFrame& f) noexcept { return (f.id & 0x1F) == 0x09; }

// ---- enumerations ----
enum class AxisState : std::uint8_t {
    undefined = 0,
    idle = 1,
    startup_sequence = 2,
    full_calibration_sequence = 3,
    motor_calibration = 4,
    encoder_index_search = 6,
    encoder_offset_calibration = 7,
    closed_loop_control = 8,
    lockin_spin = 9,
    encoder_dir_find = 10,
    homing = 11,
};
// The states listed in docs/can-protocols.md (0–4, 6–11); anything else is "unknown".
constexpr bool is_known_axis_state(std::uint32_t s) noexcept { return s <= 11 && s != 5; }
const char* axis_state_name(std::uint32_t s) noexcept;  // "idle", "closed_loop_control", "unknown"

enum class ControlMode : std::uint32_t { voltage = 0, torque = 1, velocity = 2, position = 3 };
constexpr bool is_known_control_mode(std::uint32_t m) noexcept { return m <= 3; }

enum class InputMode : std::uint32_t {
    inactive = 0,
    passthrough = 1,
    vel_ramp = 2,
    pos_filter = 3,
    trap_traj = 5,
    torque_ramp = 6,
};
constexpr bool is_known_input_mode(std::uint32_t m) noexcept { return m <= 6 && m != 4; }

// Firmware generation: the heartbeat's bytes 5..7 and Clear_Errors' payload differ.
enum class Firmware : std::uint8_t { v0_5, v0_6 };
constexpr std::uint32_t watchdog_bit(Firmware fw) noexcept {
    return fw == Firmware::v0_5 ? kWatchdogTimerExpired05 : kWatchdogTimerExpired06;
}

// ---- decode results ----
enum class DecodeError : std::uint8_t {
    ok = 0,
    not_standard_data,  // extended id or remote frame
    wrong_cmd,          // id's command is not the message asked for
    wrong_dlc,
    not_finite,  // a float field is NaN or ±Inf
    bad_value,   // unknown axis state / control mode / input mode
};
const char* decode_error_name(DecodeError e) noexcept;

template <class T>
struct Decoded {
    DecodeError error = DecodeError::ok;
    std::uint8_t node = 0;  // node id from the identifier (valid whenever error != not_standard_data)
    T value{};
    constexpr bool ok() const noexcept { return error == DecodeError::ok; }
};

// ---- message payloads (bus units) ----
struct Heartbeat {
    std::uint32_t axis_error = 0;  // 0.5: axis.error; 0.6: active errors
    std::uint8_t axis_state = 0;   // AxisState value (known, checked)
    // 0.5 only (byte 5, 6, 7):
    bool motor_error_flag = false;
    bool encoder_error_flag = false;
    bool controller_error_flag = false;
    // both (0.5: byte 7 bit 7; 0.6: byte 6 bit 0):
    bool trajectory_done = false;
    // 0.6 only (byte 5):
    std::uint8_t procedure_result = 0;
};
struct ErrorStatus {  // Get_Error (0.6)
    std::uint32_t active_errors = 0;
    std::uint32_t disarm_reason = 0;
};
struct EncoderEstimates {
    float pos_turns = 0.0f;    // [turns] motor
    float vel_turns_s = 0.0f;  // [turns/s] motor
};
struct ControllerMode {
    ControlMode control_mode = ControlMode::torque;
    InputMode input_mode = InputMode::passthrough;
};
struct InputVel {
    float vel_turns_s = 0.0f;   // [turns/s]
    float torque_ff_nm = 0.0f;  // [Nm]
};
struct Limits {
    float vel_limit_turns_s = 0.0f;  // [turns/s]
    float current_limit_a = 0.0f;    // [A]
};
struct Iq {
    float setpoint_a = 0.0f;  // [A]
    float measured_a = 0.0f;  // [A]
};
struct Torques {
    float target_nm = 0.0f;    // [Nm] motor
    float estimate_nm = 0.0f;  // [Nm] motor
};
struct BusVoltageCurrent {
    float voltage_v = 0.0f;  // [V]
    float current_a = 0.0f;  // [A]
};
struct ClearErrors {
    bool identify = false;  // 0.6 byte 0
};
struct Empty {};

// DLC of each message on the bus.
inline constexpr std::uint8_t kDlcHeartbeat = 8;
inline constexpr std::uint8_t kDlcEstop = 0;
inline constexpr std::uint8_t kDlcGetError = 8;
inline constexpr std::uint8_t kDlcSetAxisState = 4;
inline constexpr std::uint8_t kDlcEncoderEstimates = 8;
inline constexpr std::uint8_t kDlcSetControllerMode = 8;
inline constexpr std::uint8_t kDlcSetInputVel = 8;
inline constexpr std::uint8_t kDlcSetInputTorque = 4;
inline constexpr std::uint8_t kDlcSetLimits = 8;
inline constexpr std::uint8_t kDlcGetIq = 8;
inline constexpr std::uint8_t kDlcBusVoltageCurrent = 8;
inline constexpr std::uint8_t kDlcClearErrors05 = 0;
inline constexpr std::uint8_t kDlcClearErrors06 = 1;
inline constexpr std::uint8_t kDlcTorques = 8;

// ---- host → drive: encode (firmware) and decode (simulated drive) ----
can::CanFrame encode_estop(std::uint8_t node) noexcept;
can::CanFrame encode_set_axis_state(std::uint8_t node, AxisState state) noexcept;
can::CanFrame encode_set_controller_mode(std::uint8_t node, ControlMode control, InputMode input) noexcept;
can::CanFrame encode_set_input_vel(std::uint8_t node, float vel_turns_s, float torque_ff_nm) noexcept;
can::CanFrame encode_set_input_torque(std::uint8_t node, float torque_nm) noexcept;
can::CanFrame encode_set_limits(std::uint8_t node, float vel_limit_turns_s, float current_limit_a) noexcept;
// 0.5: DLC 0; 0.6: DLC 1, byte 0 = identify.
can::CanFrame encode_clear_errors(std::uint8_t node, Firmware fw, bool identify = false) noexcept;
// A remote (RTR) frame polling a Get_* message; DLC = the length of the expected answer.
can::CanFrame encode_request(std::uint8_t node, Cmd cmd) noexcept;

Decoded<Empty> decode_estop(const can::CanFrame& f) noexcept;
Decoded<AxisState> decode_set_axis_state(const can::CanFrame& f) noexcept;
Decoded<ControllerMode> decode_set_controller_mode(const can::CanFrame& f) noexcept;
Decoded<InputVel> decode_set_input_vel(const can::CanFrame& f) noexcept;
Decoded<float> decode_set_input_torque(const can::CanFrame& f) noexcept;  // [Nm]
Decoded<Limits> decode_set_limits(const can::CanFrame& f) noexcept;
// Accepts DLC 0 (0.5) and DLC 1 (0.6).
Decoded<ClearErrors> decode_clear_errors(const can::CanFrame& f) noexcept;
// A remote frame on a Get_* identifier: the polled command in value (RTR and standard id
// required; cmd must be a drive → host message).
Decoded<Cmd> decode_request(const can::CanFrame& f) noexcept;

// ---- drive → host: encode (simulated drive) and decode (firmware) ----
can::CanFrame encode_heartbeat(std::uint8_t node, const Heartbeat& hb, Firmware fw) noexcept;
can::CanFrame encode_get_error(std::uint8_t node, const ErrorStatus& e) noexcept;
can::CanFrame encode_encoder_estimates(std::uint8_t node, float pos_turns, float vel_turns_s) noexcept;
can::CanFrame encode_iq(std::uint8_t node, float setpoint_a, float measured_a) noexcept;
can::CanFrame encode_torques(std::uint8_t node, float target_nm, float estimate_nm) noexcept;
can::CanFrame encode_bus_voltage_current(std::uint8_t node, float voltage_v, float current_a) noexcept;

Decoded<Heartbeat> decode_heartbeat(const can::CanFrame& f, Firmware fw) noexcept;
Decoded<ErrorStatus> decode_get_error(const can::CanFrame& f) noexcept;
Decoded<EncoderEstimates> decode_encoder_estimates(const can::CanFrame& f) noexcept;
Decoded<Iq> decode_iq(const can::CanFrame& f) noexcept;
Decoded<Torques> decode_torques(const can::CanFrame& f) noexcept;
Decoded<BusVoltageCurrent> decode_bus_voltage_current(const can::CanFrame& f) noexcept;

}  // namespace ddmr::odrive
