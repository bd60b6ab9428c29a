// ddmr/odrive/odrive_wheel_drives.hpp — hal::WheelDrives for two ODrive axes on CAN Simple.
//
// Handed a can::CanBus (socket or fake) and a hal::Clock (start-up timeouts only); owns no
// thread and no socket. Protocol bytes come from protocol.hpp; this file adds the state machine.
// Stamps, timeouts, fault latching, the hal::DriveFault diagnosis, the zero-torque decision and
// the counters are drivers::WheelSupervisor / Watchdog / DriveCounters (drivers/supervision),
// shared with every protocol: ODrive defines its causes (Fault) and their mapping.
//
// start() (outside the cycle, bounded by start_timeout_ns):
//   1. discards whatever is queued on the bus (stale heartbeats from before);
//   2. per axis, right then left: Clear_Errors (if clear_errors_on_start), Set_Controller_Mode
//      torque (1) + passthrough (1), Set_Input_Torque 0, Set_Axis_State closed loop (8);
//   3. polls the bus every start_poll_ns (clock.wait_until) until every axis has sent a heartbeat
//      with state 8 and axis error 0 AND at least one encoder estimate.
//   On timeout it sends torque 0 + idle to every axis and returns ok = false with, per failing
//   axis, the wheel, node id and why: no heartbeat / axis error code and state / the state it
//   stayed in / no encoder estimates.
//   An axis OFF in enable_mask (`ddmr check --enable`, one wheel at a time) gets none of step 2:
//   only Set_Axis_State idle, and start() waits for a heartbeat after it with state idle and no
//   error other than the watchdog's (CONFIRMED idle, not assumed); it fails naming the axis
//   otherwise. While running, the off axis is sent nothing at all (no torque, no enable: its
//   watchdog, if enabled, expires, which is expected and not a fault), and its supervision is
//   the inverse of an enabled one's: a heartbeat with any state but idle latches
//   Fault::off_not_idle (both wheels then get 0 Nm), an axis error other than the watchdog's
//   latches axis_error; heartbeat and encoder timeouts stay supervised.
//
// read(now) (per cycle): drains at most max_rx_frames_per_read frames (in receive_batch calls of
// up to can::kBatchFrames: one recvmmsg for a cycle's few frames); decodes heartbeats,
// encoder estimates, Get_Torques, Get_Iq, Get_Error and bus voltage/current of its two nodes.
// Anything else (foreign node, unknown or host → drive command, extended/remote frame, wrong
// DLC, NaN/Inf, unknown axis state) is counted in LinkStatus::rx_ignored and never used. Units:
//   angle_rad      = direction · pos_turns · 2π / gear_ratio
//   velocity_rad_s = direction · vel_turns_s · 2π / gear_ratio
//   torque_nm      = direction · motor_torque_nm · gear_ratio   (Get_Torques estimate, or Iq · Kt)
//   age_ns         = now − receive timestamp of the newest encoder estimate (now of the read that
//                    took it in, if the bus gave no timestamp); negative when it arrived during
//                    the read itself
// While running, an axis latches a fault when its heartbeat reports an axis error, a state other
// than closed loop, or stops for heartbeat_timeout_ns, or its encoder estimates stop for
// feedback_timeout_ns. A latched fault stays until the next start().
//
// write(now, cmd) (per cycle): one Set_Input_Torque per enabled axis, in one send_batch, motor torque = wheel torque ·
// direction / gear_ratio. A NaN/Inf command (either wheel) or a latched fault (either axis) →
// both axes get 0 Nm (a differential drive with one wheel driven spins). A cycle in which the
// bus refused either Set_Input_Torque extends a run (drivers::TxDropStreak); the
// max_consecutive_tx_drops-th such cycle in a row latches Fault::tx_lost on both axes. On a latched fault
// with estop_on_fault, each axis also gets one Estop frame (resent next cycle if it could not be
// queued). Nothing is sent while not running (before start(), after stop()).
//
// stop() (outside the cycle, bounded by stop_timeout_ns, drivers::StopSequence): after a fault
// with estop_on_fault, the Estop the cycle could not queue; Set_Input_Torque 0 to every axis,
// then Set_Axis_State idle (1), each frame retried every start_poll_ns while the bus refuses it
// (TX queue full); then it drains the bus until every axis has sent a heartbeat after the request
// with axis state idle — CONFIRMED — resending torque 0 + idle to an axis still not idle after
// one heartbeat period. The StopResult names per wheel idle, or the state it stayed in / no
// heartbeat, and counts the refused sends. start()'s failure paths send torque 0 + idle the
// same way (retried, not confirmed). estop(): Estop to every axis now and latch the fault
// (reason estop).
//
// read/write/estop: noexcept, no allocation, no lock, bounded (≤ max_rx_frames_per_read
// receives, ≤ 4 sends). stop(): noexcept, no allocation, waits on the clock for at most
// stop_timeout_ns. The constructor throws std::invalid_argument for an invalid config.
#pragma once

#include <cstdint>

#include "ddmr/can/bus.hpp"
#include "ddmr/drivers/supervision.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"
#include "ddmr/odrive/config.hpp"
#include "ddmr/odrive/protocol.hpp"

namespace ddmr::odrive {

enum class Fault : std::uint8_t {
    none,
    axis_error,       // heartbeat axis error != 0
    not_closed_loop,  // heartbeat state != 8 while running
    heartbeat_timeout,
    feedback_timeout,  // encoder estimates stopped
    estop,             // estop() called
    tx_lost,           // the cycle's Set_Input_Torque refused by the bus max_consecutive_tx_drops cycles in a row
    off_not_idle,      // an axis off in enable_mask reports a state other than idle
};
const char* fault_name(Fault f) noexcept;

class OdriveWheelDrives final : public hal::WheelDrives {
public:
    OdriveWheelDrives(const OdriveConfig& cfg, can::CanBus& bus, hal::Clock& clock);

    hal::StartResult start() override;
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override;
    void write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept override;
    hal::StopResult stop() noexcept override;

    // Estop (0x02) to both axes now; latches Fault::estop on both.
    void estop() noexcept;

    bool running() const noexcept { return running_; }
    // The first cause latched on that wheel (the one reported), none without a fault.
    Fault fault(int wheel) const noexcept;
    bool any_fault() const noexcept { return sup_[0].faulted() || sup_[1].faulted(); }
    const OdriveConfig& config() const noexcept { return cfg_; }
    // The wheel is enabled by start() (enable_mask), else held idle.
    bool enabled(int wheel) const noexcept { return ((cfg_.enable_mask >> wheel) & 1u) != 0; }

    // Last values of the informative messages (0 until received).
    std::uint32_t active_errors(int wheel) const noexcept { return axis_[wheel].active_errors; }
    std::uint32_t disarm_reason(int wheel) const noexcept { return axis_[wheel].disarm_reason; }
    float bus_voltage_v(int wheel) const noexcept { return axis_[wheel].bus_voltage_v; }

private:
    struct Axis {
        bool hb_seen = false;
        std::uint32_t axis_error = 0;
        std::uint8_t axis_state = 0;
        drivers::Watchdog heartbeat;
        bool enc_seen = false;
        float pos_turns = 0.0f;
        float vel_turns_s = 0.0f;
        drivers::Watchdog encoder;
        bool torque_seen = false;  // Get_Torques
        float torque_estimate_nm = 0.0f;
        bool iq_seen = false;
        float iq_measured_a = 0.0f;
        std::uint32_t active_errors = 0;
        std::uint32_t disarm_reason = 0;
        float bus_voltage_v = 0.0f;
        bool estop_sent = false;
        std::uint32_t heartbeats = 0;  // heartbeats received (stop() waits for one after its request)
    };

    int axis_of(std::uint8_t node) const noexcept;
    bool handle(const can::CanFrame& f, std::int64_t now_ns) noexcept;  // false = ignored
    std::uint32_t drain(std::int64_t now_ns, int max_frames) noexcept;  // frames accepted
    void supervise(std::int64_t now_ns) noexcept;
    void latch(int a, Fault f) noexcept;
    void send_counted(const can::CanFrame& f) noexcept;
    void send_zero_and_idle(drivers::StopSequence& seq, const bool (&which)[2]) noexcept;
    void send_zero_and_idle() noexcept;  // start()'s failure paths: retried, not confirmed
    bool send_startup(const can::CanFrame& f, std::int64_t deadline_ns) noexcept;
    void reset_runtime() noexcept;

    OdriveConfig cfg_;
    can::CanBus& bus_;
    hal::Clock& clock_;
    Axis axis_[2];
    drivers::WheelSupervisor sup_[2];
    bool running_ = false;
    drivers::DriveCounters counters_;
    drivers::TxDropStreak tx_streak_;
};

}  // namespace ddmr::odrive
