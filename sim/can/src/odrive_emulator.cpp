// Two simulated ODrive axes on CAN Simple: see odrive_emulator.hpp for the behaviour and the
// choices made where the protocol document leaves it open.
#include "odrive_emulator.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "ddmr/sim/can_emulators.hpp"

namespace ddmr::sim {

namespace {
using odrive::AxisState;
using odrive::Cmd;
using odrive::ControlMode;
using odrive::DecodeError;
using odrive::InputMode;
namespace codes = odrive_codes;

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kEps = 1e-9;  // [s] tolerance of the cyclic schedules against rounding of t

constexpr std::uint8_t st(AxisState s) noexcept { return static_cast<std::uint8_t>(s); }

bool is_procedure(std::uint8_t s) noexcept {
    return s != st(AxisState::idle) && s != st(AxisState::closed_loop_control) && s != st(AxisState::undefined);
}

// Cyclic schedule: due now? Then the next slot, re-phased if the ticks fell behind.
bool due(double t_s, double& next_s, double period_s) noexcept {
    if (t_s + kEps < next_s) return false;
    next_s += period_s;
    if (next_s <= t_s + kEps) next_s = t_s + period_s;
    return true;
}

double period_of(double rate_hz) noexcept { return rate_hz > 0.0 ? 1.0 / rate_hz : 0.0; }
}  // namespace

OdriveEmulator::OdriveEmulator(const drivers::CanBackendConfig& cfg, const OdriveEmulatorOptions& opt) : opt_(opt) {
    if (cfg.protocol != odrive::kProtocol.name)
        throw std::invalid_argument("odrive emulator: the can: section's protocol is " + cfg.protocol + ", not " +
                                    odrive::kProtocol.name);
    try {
        cfg_ = odrive::to_odrive_config(cfg);  // the same conversion (and validation) the firmware's driver gets
    } catch (const std::exception& e) {
        throw std::invalid_argument(std::string("odrive emulator: ") + e.what());
    }
    if (!(std::isfinite(opt_.watchdog_timeout_s) && opt_.watchdog_timeout_s > 0.0))
        throw std::invalid_argument("odrive emulator: watchdog timeout must be > 0 s");
    if (!(std::isfinite(opt_.procedure_time_s) && opt_.procedure_time_s >= 0.0))
        throw std::invalid_argument("odrive emulator: procedure time must be >= 0 s");
    if (!(std::isfinite(opt_.torque_ramp_rate_nm_s) && opt_.torque_ramp_rate_nm_s > 0.0))
        throw std::invalid_argument("odrive emulator: torque ramp rate must be > 0 Nm/s");
    if (!(std::isfinite(opt_.default_torque_constant_nm_per_a) && opt_.default_torque_constant_nm_per_a > 0.0))
        throw std::invalid_argument("odrive emulator: default torque constant must be > 0 Nm/A");
    if (!std::isfinite(opt_.bus_voltage_v)) throw std::invalid_argument("odrive emulator: bus voltage must be finite");

    for (int i = 0; i < 2; ++i) {
        Axis& a = ax_[i];
        const odrive::OdriveAxisConfig& c = cfg_.axis[i];
        a.v.node_id = c.node_id;
        a.direction = c.direction;
        a.gear_ratio = c.gear_ratio;
        a.kt = c.torque_constant_nm_per_a > 0.0 ? c.torque_constant_nm_per_a : opt_.default_torque_constant_nm_per_a;
    }
    hb_period_s_ = period_of(cfg_.heartbeat_rate_hz);
    enc_period_s_ = period_of(cfg_.encoder_rate_hz);
    iq_period_s_ = period_of(cfg_.iq_rate_hz);
    torques_period_s_ = period_of(cfg_.torques_rate_hz);
    for (int i = 0; i < 2; ++i) st_.state[i] = ax_[i].v.state;
}

std::vector<std::uint32_t> OdriveEmulator::rx_ids() const {
    std::vector<std::uint32_t> ids;
    for (const Axis& a : ax_) {
        // host → drive commands, then the messages that can be polled (RTR, or 0.5's DLC-0 data frame)
        for (Cmd c : {Cmd::estop, Cmd::set_axis_state, Cmd::set_controller_mode, Cmd::set_input_vel,
                      Cmd::set_input_torque, Cmd::set_limits, Cmd::clear_errors, Cmd::heartbeat, Cmd::get_error,
                      Cmd::get_encoder_estimates, Cmd::get_iq, Cmd::get_bus_voltage_current, Cmd::get_torques})
            ids.push_back(odrive::make_id(a.v.node_id, c));
    }
    return ids;
}

int OdriveEmulator::axis_of(std::uint8_t node) const noexcept {
    if (ax_[0].v.node_id == node) return 0;
    if (ax_[1].v.node_id == node) return 1;
    return -1;
}

bool OdriveEmulator::torque_mode(const Axis& a) const noexcept {
    return a.v.state == st(AxisState::closed_loop_control) && a.v.control_mode == ControlMode::torque &&
           a.v.axis_error == 0;
}

void OdriveEmulator::disarm(Axis& a) noexcept {
    if (is_procedure(a.v.state) && v06()) a.v.procedure_result = codes::kProcedureCancelled;
    a.v.state = st(AxisState::idle);
    a.v.torque_setpoint_nm = 0.0;
}

void OdriveEmulator::raise(Axis& a, std::uint32_t code05, std::uint32_t code06) noexcept {
    const bool in_procedure = is_procedure(a.v.state);
    if (v06()) {
        a.v.axis_error |= code06;
        a.v.disarm_reason = code06;
    } else {
        a.v.axis_error |= code05;
    }
    disarm(a);
    if (in_procedure && v06()) a.v.procedure_result = codes::kProcedureDisarmed;
}

void OdriveEmulator::request_state(Axis& a, std::uint32_t requested, double t_s) noexcept {
    if (requested == st(AxisState::undefined)) {  // "no request" (0.5: requested_state_ = UNDEFINED)
        ++st_.rx_ignored;
        return;
    }
    if (!odrive::is_known_axis_state(requested)) {
        if (v06()) {
            ++st_.rx_ignored;
            return;
        }
        a.v.axis_error &= ~codes::kAxisInvalidState;  // 0.5 auto-clears INVALID_STATE on a new request...
        raise(a, codes::kAxisInvalidState, 0);        // ...and raises it again for a state it does not know
        ++st_.rx_ignored;
        return;
    }
    if (!v06()) a.v.axis_error &= ~codes::kAxisInvalidState;
    const auto s = static_cast<std::uint8_t>(requested);
    if (s == st(AxisState::idle)) {
        disarm(a);
        return;
    }
    // Anything else needs a healthy axis (and a healthy motor).
    disarm(a);  // a running procedure ends (0.6: cancelled); torque off until the new state runs
    if (a.v.hardware_fault) {
        if (!v06()) a.v.motor_error |= codes::kMotorDrvFault;
        raise(a, codes::kAxisMotorFailed, codes::kDrvFault06);
        return;
    }
    if (a.v.axis_error != 0) return;  // stays idle with its error
    if (s == st(AxisState::closed_loop_control)) {
        a.v.state = s;
        a.wd_fed_s = t_s;  // axis.cpp: watchdog_feed() on entering closed loop
        return;
    }
    if (s == st(AxisState::homing) && !v06()) {  // 0.5 without an enabled min endstop
        raise(a, codes::kAxisHomingWithoutEndstop, 0);
        return;
    }
    a.v.state = s;
    a.procedure_end_s = t_s + opt_.procedure_time_s;
    if (v06()) a.v.procedure_result = codes::kProcedureBusy;
}

can::CanFrame OdriveEmulator::heartbeat(const Axis& a) const noexcept {
    odrive::Heartbeat hb;
    hb.axis_error = a.v.axis_error;
    hb.axis_state = a.v.state;
    hb.motor_error_flag = a.v.motor_error != 0;
    hb.encoder_error_flag = false;
    hb.controller_error_flag = false;
    hb.trajectory_done = true;  // controller.trajectory_done_ starts true; no trajectory is ever run
    hb.procedure_result = a.v.procedure_result;
    return odrive::encode_heartbeat(a.v.node_id, hb, cfg_.firmware);
}

bool OdriveEmulator::answer(const Axis& a, Cmd c, FrameOut& out) noexcept {
    const std::uint8_t n = a.v.node_id;
    switch (c) {
        case Cmd::heartbeat:
            if (!v06()) return false;  // 0.5's can_simple does nothing on the heartbeat id
            out.push(heartbeat(a));
            return true;
        case Cmd::get_error:
            if (v06()) {
                out.push(odrive::encode_get_error(n, {a.v.axis_error, a.v.disarm_reason}));
            } else {  // 0.5: Get_Motor_Error, the u64 motor error little-endian in bytes 0..7
                out.push(odrive::encode_get_error(n, {static_cast<std::uint32_t>(a.v.motor_error),
                                                      static_cast<std::uint32_t>(a.v.motor_error >> 32)}));
            }
            return true;
        case Cmd::get_encoder_estimates:
            out.push(odrive::encode_encoder_estimates(n, a.pos_turns, a.vel_turns_s));
            return true;
        case Cmd::get_iq:
            out.push(odrive::encode_iq(n, static_cast<float>(a.v.torque_setpoint_nm / a.kt),
                                       static_cast<float>(a.measured_motor_nm / a.kt)));
            return true;
        case Cmd::get_bus_voltage_current:
            out.push(odrive::encode_bus_voltage_current(n, static_cast<float>(opt_.bus_voltage_v), 0.0f));
            return true;
        case Cmd::get_torques:
            if (!v06()) return false;  // 0.5: Get_ADC_Voltage, not emulated
            out.push(odrive::encode_torques(n, static_cast<float>(a.v.torque_setpoint_nm),
                                            static_cast<float>(a.measured_motor_nm)));
            return true;
        default: return false;
    }
}

void OdriveEmulator::handle(int ai, const can::CanFrame& f, double t_s, FrameOut& out) noexcept {
    Axis& a = ax_[ai];
    if (f.rtr) {
        const auto d = odrive::decode_request(f);
        if (d.ok() && answer(a, d.value, out)) ++a.v.polls_answered;
        else ++st_.rx_ignored;
        return;
    }
    switch (static_cast<Cmd>(odrive::cmd_of(f.id))) {
        case Cmd::estop:
            // decode_estop wants DLC 0; 0.5 acts on any frame of this id, and so do we.
            raise(a, codes::kAxisEstopRequested, codes::kEstopRequested06);
            return;
        case Cmd::set_axis_state: {
            const auto d = odrive::decode_set_axis_state(f);
            if (d.ok()) request_state(a, static_cast<std::uint32_t>(d.value), t_s);
            else if (d.error == DecodeError::bad_value) request_state(a, can::get_u32(f.data, 0), t_s);
            else ++st_.rx_ignored;
            return;
        }
        case Cmd::set_controller_mode: {
            const auto d = odrive::decode_set_controller_mode(f);
            if (!d.ok()) {
                ++st_.rx_ignored;
                return;
            }
            a.v.control_mode = d.value.control_mode;
            a.v.input_mode = d.value.input_mode;
            return;
        }
        case Cmd::set_input_torque: {
            const auto d = odrive::decode_set_input_torque(f);
            if (!d.ok()) {
                ++st_.rx_ignored;
                return;
            }
            if (!torque_mode(a)) {
                ++st_.refused_torque;
                return;
            }
            a.v.input_torque_nm = d.value;
            return;
        }
        case Cmd::set_input_vel: {
            const auto d = odrive::decode_set_input_vel(f);
            if (!d.ok()) {
                ++st_.rx_ignored;
                return;
            }
            a.v.input_vel_turns_s = d.value.vel_turns_s;  // velocity control is not emulated
            return;
        }
        case Cmd::set_limits: {
            const auto d = odrive::decode_set_limits(f);
            if (!d.ok()) {
                ++st_.rx_ignored;
                return;
            }
            a.v.vel_limit_turns_s = d.value.vel_limit_turns_s;
            a.v.current_limit_a = d.value.current_limit_a;
            return;
        }
        case Cmd::clear_errors: {
            const auto d = odrive::decode_clear_errors(f);
            if (!d.ok()) {
                ++st_.rx_ignored;
                return;
            }
            a.v.axis_error = 0;
            a.v.motor_error = 0;
            a.v.disarm_reason = 0;
            return;
        }
        case Cmd::heartbeat:
        case Cmd::get_error:
        case Cmd::get_encoder_estimates:
        case Cmd::get_iq:
        case Cmd::get_bus_voltage_current:
        case Cmd::get_torques:
            if (!v06() && f.dlc == 0) {  // 0.5 answers `msg.rtr || msg.len == 0`
                can::CanFrame poll = f;
                poll.rtr = true;
                const auto d = odrive::decode_request(poll);
                if (d.ok() && answer(a, d.value, out)) {
                    ++a.v.polls_answered;
                    return;
                }
            }
            ++st_.rx_ignored;  // a drive → host message from someone else on our node id
            return;
        default: ++st_.rx_ignored; return;
    }
}

void OdriveEmulator::on_frame(const can::CanFrame& f, double t_s, FrameOut& out) noexcept {
    if (f.extended || f.id > 0x7FF) return;  // CAN Simple on 11-bit ids (is_extended = false)
    const int ai = axis_of(odrive::node_of(f.id));
    if (ai < 0) return;
    ++st_.rx_frames;
    ax_[ai].wd_fed_s = t_s;  // can_simple.cpp: watchdog_feed() for every frame of the axis
    handle(ai, f, t_s, out);
    for (int i = 0; i < 2; ++i) {
        st_.state[i] = ax_[i].v.state;
        st_.error[i] = ax_[i].v.axis_error;
        st_.torque_enabled[i] = torque_mode(ax_[i]);
    }
}

void OdriveEmulator::inject_drive_error(int wheel, double /*t_s*/, FrameOut& /*out*/) noexcept {
    if (wheel < 0 || wheel > 1) return;
    Axis& a = ax_[wheel];
    a.v.hardware_fault = true;
    if (!v06()) a.v.motor_error |= codes::kMotorDrvFault;
    raise(a, codes::kAxisMotorFailed, codes::kDrvFault06);
    st_.state[wheel] = a.v.state;
    st_.error[wheel] = a.v.axis_error;
    st_.torque_enabled[wheel] = false;
    // No extra frame: a real axis reports it with its next cyclic heartbeat.
}

void OdriveEmulator::tick(double t_s, SimRobot& robot, FrameOut& out) noexcept {
    const double dt = started_ && t_s > last_tick_s_ ? t_s - last_tick_s_ : 0.0;
    started_ = true;
    last_tick_s_ = t_s;

    double wheel_nm[2] = {0.0, 0.0};
    for (int i = 0; i < 2; ++i) {
        Axis& a = ax_[i];
        if (opt_.watchdog_enabled && t_s - a.wd_fed_s > opt_.watchdog_timeout_s) {
            const std::uint32_t bit = v06() ? codes::kWatchdogTimerExpired06 : codes::kAxisWatchdogTimerExpired;
            if ((a.v.axis_error & bit) == 0) ++a.v.watchdog_expiries;
            raise(a, codes::kAxisWatchdogTimerExpired, codes::kWatchdogTimerExpired06);
        }
        if (is_procedure(a.v.state) && t_s + kEps >= a.procedure_end_s) {
            a.v.state = st(AxisState::idle);
            if (v06()) a.v.procedure_result = codes::kProcedureSuccess;
        }
        if (torque_mode(a)) {
            const double in = static_cast<double>(a.v.input_torque_nm);
            switch (a.v.input_mode) {
                case InputMode::inactive: break;  // setpoint frozen
                case InputMode::torque_ramp: {
                    const double step = opt_.torque_ramp_rate_nm_s * dt;
                    const double diff = in - a.v.torque_setpoint_nm;
                    a.v.torque_setpoint_nm += diff > step ? step : (diff < -step ? -step : diff);
                    break;
                }
                default: a.v.torque_setpoint_nm = in; break;
            }
            wheel_nm[i] = a.v.torque_setpoint_nm * a.gear_ratio * a.direction;
        } else {
            a.v.torque_setpoint_nm = 0.0;
        }
        if (wheel_nm[i] == 0.0) wheel_nm[i] = 0.0;  // no -0 into the log
    }
    robot.set_torque(wheel_nm[0], wheel_nm[1]);

    for (int i = 0; i < 2; ++i) {
        Axis& a = ax_[i];
        const WheelSample s = robot.sample(i);
        const double to_motor_turns = a.gear_ratio * a.direction / kTwoPi;
        a.pos_turns = static_cast<float>(s.angle_rad * to_motor_turns);
        a.vel_turns_s = static_cast<float>(s.velocity_rad_s * to_motor_turns);
        // A motor at rest reads +0 on a real drive (its own estimate, no mounting sign): never −0.
        if (a.pos_turns == 0.0f) a.pos_turns = 0.0f;
        if (a.vel_turns_s == 0.0f) a.vel_turns_s = 0.0f;
        a.measured_motor_nm = s.torque_nm / (a.gear_ratio * a.direction);
        if (a.measured_motor_nm == 0.0) a.measured_motor_nm = 0.0;

        const std::uint8_t n = a.v.node_id;
        if (due(t_s, a.next_hb_s, hb_period_s_)) out.push(heartbeat(a));
        if (due(t_s, a.next_enc_s, enc_period_s_))
            out.push(odrive::encode_encoder_estimates(n, a.pos_turns, a.vel_turns_s));
        if (iq_period_s_ > 0.0 && due(t_s, a.next_iq_s, iq_period_s_))
            out.push(odrive::encode_iq(n, static_cast<float>(a.v.torque_setpoint_nm / a.kt),
                                       static_cast<float>(a.measured_motor_nm / a.kt)));
        if (v06() && torques_period_s_ > 0.0 && due(t_s, a.next_torques_s, torques_period_s_))
            out.push(odrive::encode_torques(n, static_cast<float>(a.v.torque_setpoint_nm),
                                            static_cast<float>(a.measured_motor_nm)));

        st_.state[i] = a.v.state;
        st_.error[i] = a.v.axis_error;
        st_.torque_enabled[i] = torque_mode(a);
        st_.commanded_torque_nm[i] = wheel_nm[i];
    }
}

std::unique_ptr<DriveEmulator> make_odrive_emulator(const drivers::CanBackendConfig& cfg) {
    // The drives' watchdog comes from the configuration (can.odrive.watchdog_*), as on the
    // real drives it comes from their own configuration.
    const odrive::OdriveCanSection& s = drivers::settings_of<odrive::OdriveCanSettings>(cfg).odrive;
    OdriveEmulatorOptions opt;
    opt.watchdog_enabled = s.watchdog_enabled;
    opt.watchdog_timeout_s = s.watchdog_timeout_s;
    return std::make_unique<OdriveEmulator>(cfg, opt);
}

}  // namespace ddmr::sim
