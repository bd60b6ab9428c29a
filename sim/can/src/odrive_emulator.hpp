// odrive_emulator.hpp — two simulated ODrive axes speaking CAN Simple (private to sim/can and its
// tests; the public entry point is make_odrive_emulator() in ddmr/sim/can_emulators.hpp).
//
// Frames are decoded and encoded ONLY with the pure codecs of drivers/odrive/protocol.hpp (the
// firmware's driver uses the same ones); the axis state machine below is the drive's own, written
// from docs/can-protocols.md §1 and ODrive firmware 0.5.x (axis.cpp, can_simple.cpp), never the driver's.
//
// Behaviour (firmware 0.5 unless the configuration says 0.6; index 0 = right, 1 = left):
//   - Each axis starts in IDLE (1), no error, control mode POSITION (3) + input mode PASSTHROUGH
//     (1): the 0.5 defaults, so torque needs Set_Controller_Mode torque first. The emulated motors
//     are pre-calibrated (as after `motor.config.pre_calibrated = True`).
//   - Set_Axis_State 8 → CLOSED_LOOP_CONTROL at once if the axis has no error; with an error it
//     stays IDLE with that error. A latched hardware fault (inject_drive_error) is raised again on
//     every arming attempt, so Clear_Errors alone cannot bring a faulted axis back.
//     1 → IDLE. The procedures 2 (startup sequence), 3, 4, 6, 7, 9, 10 are accepted: the axis sits
//     in that state for `procedure_time_s` (0.6: procedure result BUSY) and returns to IDLE
//     (0.6: SUCCESS). 11 (homing) fails at once in 0.5 with HOMING_WITHOUT_ENDSTOP (no endstops are
//     emulated, as a real 0.5 axis does); in 0.6 it is a procedure like the others. 0 (undefined)
//     means "no request" to a 0.5 axis: ignored. Values outside the known states: 0.5 raises
//     INVALID_STATE (0x1) and goes IDLE (axis.cpp's default branch); 0.6 ignores them.
//     A new request cancels a running procedure (0.6: CANCELLED).
//   - Set_Controller_Mode stores control mode and input mode (known values only). Only torque
//     control is emulated; in closed loop with another control mode the axis holds 0 Nm.
//     Input modes: PASSTHROUGH (setpoint = input), TORQUE_RAMP (slew limited by
//     `torque_ramp_rate_nm_s`, 0.5 default 0.01 Nm/s), INACTIVE (setpoint frozen); any other
//     input mode is applied as passthrough.
//   - Set_Input_Torque [motor Nm] is taken ONLY in closed loop with control mode torque and no
//     error; otherwise it is refused (not stored) and counted in status().refused_torque. A real
//     ODrive stores it anyway; refusing makes a host that commands torque too early visible.
//     The input torque is NOT reset when the axis disarms (as on a real ODrive): a host must send
//     0 before re-arming (the driver does). Wheel torque = motor torque × gear ratio × direction.
//   - Clear_Errors (0.5: DLC 0; 0.6: DLC 1, identify ignored; both accepted) clears the axis'
//     errors (0.5: axis + motor error; 0.6: active errors + disarm reason), not its state. A real
//     0.5 board clears both of its axes; here each node is cleared on its own.
//   - Estop (any payload, as 0.5's can_simple does not look at it) → axis error ESTOP_REQUESTED
//     (0.5: 0x4000, 0.6: 0x2000000), IDLE, 0 Nm, latched until Clear_Errors.
//   - Watchdog (0.5 semantics, off unless enabled in the options; make_odrive_emulator takes them
//     from `can.odrive.watchdog_enabled` / `watchdog_timeout_s`): every frame addressed to the axis
//     feeds it (0.5 can_simple.cpp do_command(): axis.watchdog_feed() before the command is looked
//     at), entering closed loop feeds it, it is checked in every state; expiry →
//     WATCHDOG_TIMER_EXPIRED (0.5: 0x800, 0.6: 0x1000000), IDLE, 0 Nm.
//   - Cyclic messages at the configured rates, first ones at the first tick: heartbeat, encoder
//     estimates (MOTOR position [turns] and velocity [turns/s] = wheel × gear ratio × direction / 2π,
//     from SimRobot::sample, i.e. with the configured encoder quantisation / delay), Get_Iq and
//     (0.6 only) Get_Torques when their rate is > 0. At most one of each per tick and axis.
//   - Remote (RTR) polls — and, as in 0.5, data frames with DLC 0 — on heartbeat, 0x03, encoder
//     estimates, Get_Iq, bus voltage/current and (0.6) Get_Torques are answered at once with the
//     values of the last tick. 0x03 is Get_Error in 0.6 (active errors, disarm reason) and
//     Get_Motor_Error in 0.5 (the u64 motor error in bytes 0..7); 0x1C in 0.5 (Get_ADC_Voltage)
//     is not emulated.
//   - Set_Input_Vel / Set_Limits are decoded and stored but not acted upon (no velocity or
//     position controller, no current limit: the plant's own torque limit applies).
//   - Frames a real drive would reject or that are malformed for the codec (wrong DLC, NaN, unknown
//     command, a drive → host id) are counted in status().rx_ignored. Every standard frame of one
//     of the two node ids counts in status().rx_frames (and feeds the watchdog); extended frames
//     and other nodes are not for these drives.
//   - inject_drive_error(): 0.5 axis error MOTOR_FAILED (0x40) with motor error DRV_FAULT (0x8)
//     (heartbeat byte 5 = motor-error flag); 0.6 active error DRV_FAULT (0x20) and disarm reason
//     DRV_FAULT. The axis drops to IDLE and applies no torque; the fault stays (see above).
//   - status(): state = axis state, error = axis error (0.6: active errors), torque_enabled = closed
//     loop in torque control without error (the commanded torque reaches the robot),
//     commanded_torque_nm = the wheel torque set on the SimRobot at the last tick.
//   - rx_ids(): per node the 7 host → drive commands, then the 6 pollable ids. Over SocketCAN the
//     sim-node's kernel filters pass data frames only (drivers/socketcan), so there remote polls
//     never arrive; 0.5's DLC-0 data-frame polls do. In-process (LoopbackBus) both work.
//
// on_frame / tick / inject_drive_error: noexcept, allocation-free, O(1).
#pragma once

#include <cstdint>
#include <vector>

#include "ddmr/odrive/config.hpp"
#include "ddmr/odrive/descriptor.hpp"
#include "ddmr/odrive/protocol.hpp"
#include "ddmr/sim/drive_emulator.hpp"

namespace ddmr::sim {

// Error codes the emulated axes report (ODrive's own values).
namespace odrive_codes {
// 0.5: axis.error (odrive-interface.yaml, Axis.Error)
inline constexpr std::uint32_t kAxisInvalidState = 0x00000001;
inline constexpr std::uint32_t kAxisMotorFailed = 0x00000040;
inline constexpr std::uint32_t kAxisWatchdogTimerExpired = 0x00000800;  // docs/can-protocols.md §1
inline constexpr std::uint32_t kAxisEstopRequested = 0x00004000;
inline constexpr std::uint32_t kAxisHomingWithoutEndstop = 0x00020000;
// 0.5: motor.error (Motor.Error)
inline constexpr std::uint64_t kMotorDrvFault = 0x00000008;
// 0.6: ODriveError (active_errors / disarm_reason)
inline constexpr std::uint32_t kDrvFault06 = 0x00000020;
inline constexpr std::uint32_t kWatchdogTimerExpired06 = 0x01000000;
inline constexpr std::uint32_t kEstopRequested06 = 0x02000000;
// 0.6: ProcedureResult (heartbeat byte 5)
inline constexpr std::uint8_t kProcedureSuccess = 0;
inline constexpr std::uint8_t kProcedureBusy = 1;
inline constexpr std::uint8_t kProcedureCancelled = 2;
inline constexpr std::uint8_t kProcedureDisarmed = 3;
}  // namespace odrive_codes

// What the `can:` configuration does not say about the drives.
struct OdriveEmulatorOptions {
    bool watchdog_enabled = false;        // axis.config.enable_watchdog
    double watchdog_timeout_s = 0.1;      // axis.config.watchdog_timeout [s]
    double procedure_time_s = 0.5;        // [s] simulated duration of a calibration / homing / ...
    double torque_ramp_rate_nm_s = 0.01;  // controller.config.torque_ramp_rate [Nm/s] (0.5 default)
    double bus_voltage_v = 24.0;          // Get_Bus_Voltage_Current
    // Motor torque constant [Nm/A] for Get_Iq when the wheel's is 0 (ODrive's default 0.04).
    double default_torque_constant_nm_per_a = 0.04;
};

class OdriveEmulator final : public DriveEmulator {
public:
    // Throws std::invalid_argument (message names the problem) for an unusable configuration.
    explicit OdriveEmulator(const drivers::CanBackendConfig& cfg, const OdriveEmulatorOptions& opt = {});

    void on_frame(const can::CanFrame& f, double t_s, FrameOut& out) noexcept override;
    void tick(double t_s, SimRobot& robot, FrameOut& out) noexcept override;
    void inject_drive_error(int wheel, double t_s, FrameOut& out) noexcept override;
    const EmulatorStatus& status() const noexcept override { return st_; }
    const char* protocol() const noexcept override { return "odrive"; }
    bool is_feedback_frame(const can::CanFrame& f) const noexcept override { return odrive::is_feedback_frame(f); }
    std::vector<std::uint32_t> rx_ids() const override;

    // A look inside one axis (tests, diagnostics).
    struct AxisView {
        std::uint8_t node_id = 0;
        std::uint8_t state = 1;             // AxisState
        std::uint32_t axis_error = 0;       // 0.5 axis.error; 0.6 active errors
        std::uint64_t motor_error = 0;      // 0.5 motor.error
        std::uint32_t disarm_reason = 0;    // 0.6
        std::uint8_t procedure_result = 0;  // 0.6
        odrive::ControlMode control_mode = odrive::ControlMode::position;
        odrive::InputMode input_mode = odrive::InputMode::passthrough;
        float input_torque_nm = 0.0f;     // [Nm] motor, last accepted
        double torque_setpoint_nm = 0.0;  // [Nm] motor, after the input mode
        float input_vel_turns_s = 0.0f;
        float vel_limit_turns_s = 0.0f, current_limit_a = 0.0f;
        bool hardware_fault = false;  // injected, persistent
        std::uint64_t watchdog_expiries = 0;
        std::uint64_t polls_answered = 0;
    };
    const AxisView& axis(int wheel) const noexcept { return ax_[wheel].v; }
    const odrive::OdriveConfig& config() const noexcept { return cfg_; }
    const OdriveEmulatorOptions& options() const noexcept { return opt_; }

private:
    struct Axis {
        AxisView v;
        int direction = 1;
        double gear_ratio = 1.0;
        double kt = 0.04;  // [Nm/A] for Get_Iq
        double procedure_end_s = 0.0;
        double wd_fed_s = 0.0;
        double next_hb_s = 0.0, next_enc_s = 0.0, next_iq_s = 0.0, next_torques_s = 0.0;
        float pos_turns = 0.0f, vel_turns_s = 0.0f;  // motor, at the last tick
        double measured_motor_nm = 0.0;              // motor, as the plant applied it at the last tick
    };

    int axis_of(std::uint8_t node) const noexcept;
    void handle(int ai, const can::CanFrame& f, double t_s, FrameOut& out) noexcept;
    void request_state(Axis& a, std::uint32_t requested, double t_s) noexcept;
    void raise(Axis& a, std::uint32_t code05, std::uint32_t code06) noexcept;
    void disarm(Axis& a) noexcept;
    bool answer(const Axis& a, odrive::Cmd c, FrameOut& out) noexcept;  // false: not a pollable message
    can::CanFrame heartbeat(const Axis& a) const noexcept;
    bool torque_mode(const Axis& a) const noexcept;
    bool v06() const noexcept { return cfg_.firmware == odrive::Firmware::v0_6; }

    odrive::OdriveConfig cfg_;
    OdriveEmulatorOptions opt_;
    Axis ax_[2];
    EmulatorStatus st_{};
    bool started_ = false;  // first tick seen (schedules and watchdog start there)
    double last_tick_s_ = 0.0;
    double hb_period_s_, enc_period_s_, iq_period_s_, torques_period_s_;
};

}  // namespace ddmr::sim
