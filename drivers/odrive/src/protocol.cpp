#include "ddmr/odrive/protocol.hpp"

#include <cmath>

namespace ddmr::odrive {

namespace {

using can::CanFrame;

CanFrame frame(std::uint8_t node, Cmd cmd, std::uint8_t dlc) noexcept {
    CanFrame f;
    f.id = make_id(node, cmd);
    f.dlc = dlc;
    return f;
}

CanFrame two_floats(std::uint8_t node, Cmd cmd, float a, float b) noexcept {
    CanFrame f = frame(node, cmd, 8);
    can::put_f32(f.data, 0, a);
    can::put_f32(f.data, 4, b);
    return f;
}

// Common checks: standard data frame, command, DLC. Fills node.
template <class T>
bool check(const CanFrame& f, Cmd cmd, std::uint8_t dlc, Decoded<T>& d) noexcept {
    if (f.extended || f.rtr || f.id > 0x7FF) {
        d.error = DecodeError::not_standard_data;
        return false;
    }
    d.node = node_of(f.id);
    if (cmd_of(f.id) != static_cast<std::uint8_t>(cmd)) {
        d.error = DecodeError::wrong_cmd;
        return false;
    }
    if (f.dlc != dlc) {
        d.error = DecodeError::wrong_dlc;
        return false;
    }
    return true;
}

template <class T>
Decoded<T> fail(Decoded<T> d, DecodeError e) noexcept {
    d.error = e;
    d.value = T{};
    return d;
}

// Two finite floats at bytes 0 and 4.
bool two_finite(const CanFrame& f, float& a, float& b) noexcept {
    a = can::get_f32(f.data, 0);
    b = can::get_f32(f.data, 4);
    return std::isfinite(a) && std::isfinite(b);
}

}  // namespace

const char* axis_state_name(std::uint32_t s) noexcept {
    switch (s) {
        case 0: return "undefined";
        case 1: return "idle";
        case 2: return "startup_sequence";
        case 3: return "full_calibration_sequence";
        case 4: return "motor_calibration";
        case 6: return "encoder_index_search";
        case 7: return "encoder_offset_calibration";
        case 8: return "closed_loop_control";
        case 9: return "lockin_spin";
        case 10: return "encoder_dir_find";
        case 11: return "homing";
        default: return "unknown";
    }
}

const char* decode_error_name(DecodeError e) noexcept {
    switch (e) {
        case DecodeError::ok: return "ok";
        case DecodeError::not_standard_data: return "not a standard data frame";
        case DecodeError::wrong_cmd: return "wrong command id";
        case DecodeError::wrong_dlc: return "wrong DLC";
        case DecodeError::not_finite: return "value not finite";
        case DecodeError::bad_value: return "value out of range";
    }
    return "unknown";
}

// ---------------- host → drive ----------------

CanFrame encode_estop(std::uint8_t node) noexcept { return frame(node, Cmd::estop, kDlcEstop); }

CanFrame encode_set_axis_state(std::uint8_t node, AxisState state) noexcept {
    CanFrame f = frame(node, Cmd::set_axis_state, kDlcSetAxisState);
    can::put_u32(f.data, 0, static_cast<std::uint32_t>(state));
    return f;
}

CanFrame encode_set_controller_mode(std::uint8_t node, ControlMode control, InputMode input) noexcept {
    CanFrame f = frame(node, Cmd::set_controller_mode, kDlcSetControllerMode);
    can::put_u32(f.data, 0, static_cast<std::uint32_t>(control));
    can::put_u32(f.data, 4, static_cast<std::uint32_t>(input));
    return f;
}

CanFrame encode_set_input_vel(std::uint8_t node, float vel_turns_s, float torque_ff_nm) noexcept {
    return two_floats(node, Cmd::set_input_vel, vel_turns_s, torque_ff_nm);
}

CanFrame encode_set_input_torque(std::uint8_t node, float torque_nm) noexcept {
    CanFrame f = frame(node, Cmd::set_input_torque, kDlcSetInputTorque);
    can::put_f32(f.data, 0, torque_nm);
    return f;
}

CanFrame encode_set_limits(std::uint8_t node, float vel_limit_turns_s, float current_limit_a) noexcept {
    return two_floats(node, Cmd::set_limits, vel_limit_turns_s, current_limit_a);
}

CanFrame encode_clear_errors(std::uint8_t node, Firmware fw, bool identify) noexcept {
    if (fw == Firmware::v0_5) return frame(node, Cmd::clear_errors, kDlcClearErrors05);
    CanFrame f = frame(node, Cmd::clear_errors, kDlcClearErrors06);
    f.data[0] = identify ? 1 : 0;
    return f;
}

namespace {
// Answer length of a drive → host message, 0 for a command that is not one.
std::uint8_t answer_dlc(Cmd c) noexcept {
    switch (c) {
        case Cmd::heartbeat: return kDlcHeartbeat;
        case Cmd::get_error: return kDlcGetError;
        case Cmd::get_encoder_estimates: return kDlcEncoderEstimates;
        case Cmd::get_iq: return kDlcGetIq;
        case Cmd::get_bus_voltage_current: return kDlcBusVoltageCurrent;
        case Cmd::get_torques: return kDlcTorques;
        default: return 0;
    }
}
}  // namespace

CanFrame encode_request(std::uint8_t node, Cmd cmd) noexcept {
    CanFrame f = frame(node, cmd, answer_dlc(cmd));
    f.rtr = true;
    return f;
}

Decoded<Empty> decode_estop(const CanFrame& f) noexcept {
    Decoded<Empty> d;
    check(f, Cmd::estop, kDlcEstop, d);
    return d;
}

Decoded<AxisState> decode_set_axis_state(const CanFrame& f) noexcept {
    Decoded<AxisState> d;
    if (!check(f, Cmd::set_axis_state, kDlcSetAxisState, d)) return d;
    const std::uint32_t s = can::get_u32(f.data, 0);
    if (!is_known_axis_state(s)) return fail(d, DecodeError::bad_value);
    d.value = static_cast<AxisState>(s);
    return d;
}

Decoded<ControllerMode> decode_set_controller_mode(const CanFrame& f) noexcept {
    Decoded<ControllerMode> d;
    if (!check(f, Cmd::set_controller_mode, kDlcSetControllerMode, d)) return d;
    const std::uint32_t c = can::get_u32(f.data, 0);
    const std::uint32_t i = can::get_u32(f.data, 4);
    if (!is_known_control_mode(c) || !is_known_input_mode(i)) return fail(d, DecodeError::bad_value);
    d.value.control_mode = static_cast<ControlMode>(c);
    d.value.input_mode = static_cast<InputMode>(i);
    return d;
}

Decoded<InputVel> decode_set_input_vel(const CanFrame& f) noexcept {
    Decoded<InputVel> d;
    if (!check(f, Cmd::set_input_vel, kDlcSetInputVel, d)) return d;
    float a, b;
    if (!two_finite(f, a, b)) return fail(d, DecodeError::not_finite);
    d.value = {a, b};
    return d;
}

Decoded<float> decode_set_input_torque(const CanFrame& f) noexcept {
    Decoded<float> d;
    if (!check(f, Cmd::set_input_torque, kDlcSetInputTorque, d)) return d;
    const float t = can::get_f32(f.data, 0);
    if (!std::isfinite(t)) return fail(d, DecodeError::not_finite);
    d.value = t;
    return d;
}

Decoded<Limits> decode_set_limits(const CanFrame& f) noexcept {
    Decoded<Limits> d;
    if (!check(f, Cmd::set_limits, kDlcSetLimits, d)) return d;
    float a, b;
    if (!two_finite(f, a, b)) return fail(d, DecodeError::not_finite);
    d.value = {a, b};
    return d;
}

Decoded<ClearErrors> decode_clear_errors(const CanFrame& f) noexcept {
    Decoded<ClearErrors> d;
    const std::uint8_t dlc = f.dlc == kDlcClearErrors06 ? kDlcClearErrors06 : kDlcClearErrors05;
    if (!check(f, Cmd::clear_errors, dlc, d)) return d;
    if (f.dlc == kDlcClearErrors06) {
        if (f.data[0] > 1) return fail(d, DecodeError::bad_value);
        d.value.identify = f.data[0] == 1;
    }
    return d;
}

Decoded<Cmd> decode_request(const CanFrame& f) noexcept {
    Decoded<Cmd> d;
    if (f.extended || !f.rtr || f.id > 0x7FF) {
        d.error = DecodeError::not_standard_data;
        return d;
    }
    d.node = node_of(f.id);
    const Cmd c = static_cast<Cmd>(cmd_of(f.id));
    if (answer_dlc(c) == 0) {
        d.error = DecodeError::wrong_cmd;
        return d;
    }
    d.value = c;
    return d;
}

// ---------------- drive → host ----------------

CanFrame encode_heartbeat(std::uint8_t node, const Heartbeat& hb, Firmware fw) noexcept {
    CanFrame f = frame(node, Cmd::heartbeat, kDlcHeartbeat);
    can::put_u32(f.data, 0, hb.axis_error);
    f.data[4] = hb.axis_state;
    if (fw == Firmware::v0_5) {
        f.data[5] = hb.motor_error_flag ? 1 : 0;
        f.data[6] = hb.encoder_error_flag ? 1 : 0;
        f.data[7] =
            static_cast<std::uint8_t>((hb.controller_error_flag ? 0x01 : 0x00) | (hb.trajectory_done ? 0x80 : 0x00));
    } else {
        f.data[5] = hb.procedure_result;
        f.data[6] = hb.trajectory_done ? 1 : 0;
        f.data[7] = 0;
    }
    return f;
}

CanFrame encode_get_error(std::uint8_t node, const ErrorStatus& e) noexcept {
    CanFrame f = frame(node, Cmd::get_error, kDlcGetError);
    can::put_u32(f.data, 0, e.active_errors);
    can::put_u32(f.data, 4, e.disarm_reason);
    return f;
}

CanFrame encode_encoder_estimates(std::uint8_t node, float pos_turns, float vel_turns_s) noexcept {
    return two_floats(node, Cmd::get_encoder_estimates, pos_turns, vel_turns_s);
}
CanFrame encode_iq(std::uint8_t node, float setpoint_a, float measured_a) noexcept {
    return two_floats(node, Cmd::get_iq, setpoint_a, measured_a);
}
CanFrame encode_torques(std::uint8_t node, float target_nm, float estimate_nm) noexcept {
    return two_floats(node, Cmd::get_torques, target_nm, estimate_nm);
}
CanFrame encode_bus_voltage_current(std::uint8_t node, float voltage_v, float current_a) noexcept {
    return two_floats(node, Cmd::get_bus_voltage_current, voltage_v, current_a);
}

Decoded<Heartbeat> decode_heartbeat(const CanFrame& f, Firmware fw) noexcept {
    Decoded<Heartbeat> d;
    if (!check(f, Cmd::heartbeat, kDlcHeartbeat, d)) return d;
    const std::uint8_t state = f.data[4];
    if (!is_known_axis_state(state)) return fail(d, DecodeError::bad_value);
    Heartbeat& h = d.value;
    h.axis_error = can::get_u32(f.data, 0);
    h.axis_state = state;
    if (fw == Firmware::v0_5) {
        h.motor_error_flag = f.data[5] != 0;
        h.encoder_error_flag = f.data[6] != 0;
        h.controller_error_flag = (f.data[7] & 0x01) != 0;
        h.trajectory_done = (f.data[7] & 0x80) != 0;
    } else {
        h.procedure_result = f.data[5];
        h.trajectory_done = (f.data[6] & 0x01) != 0;
    }
    return d;
}

Decoded<ErrorStatus> decode_get_error(const CanFrame& f) noexcept {
    Decoded<ErrorStatus> d;
    if (!check(f, Cmd::get_error, kDlcGetError, d)) return d;
    d.value = {can::get_u32(f.data, 0), can::get_u32(f.data, 4)};
    return d;
}

Decoded<EncoderEstimates> decode_encoder_estimates(const CanFrame& f) noexcept {
    Decoded<EncoderEstimates> d;
    if (!check(f, Cmd::get_encoder_estimates, kDlcEncoderEstimates, d)) return d;
    float a, b;
    if (!two_finite(f, a, b)) return fail(d, DecodeError::not_finite);
    d.value = {a, b};
    return d;
}

Decoded<Iq> decode_iq(const CanFrame& f) noexcept {
    Decoded<Iq> d;
    if (!check(f, Cmd::get_iq, kDlcGetIq, d)) return d;
    float a, b;
    if (!two_finite(f, a, b)) return fail(d, DecodeError::not_finite);
    d.value = {a, b};
    return d;
}

Decoded<Torques> decode_torques(const CanFrame& f) noexcept {
    Decoded<Torques> d;
    if (!check(f, Cmd::get_torques, kDlcTorques, d)) return d;
    float a, b;
    if (!two_finite(f, a, b)) return fail(d, DecodeError::not_finite);
    d.value = {a, b};
    return d;
}

Decoded<BusVoltageCurrent> decode_bus_voltage_current(const CanFrame& f) noexcept {
    Decoded<BusVoltageCurrent> d;
    if (!check(f, Cmd::get_bus_voltage_current, kDlcBusVoltageCurrent, d)) return d;
    float a, b;
    if (!two_finite(f, a, b)) return fail(d, DecodeError::not_finite);
    d.value = {a, b};
    return d;
}

}  // namespace ddmr::odrive
