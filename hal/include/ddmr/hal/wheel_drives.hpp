// ddmr/hal/wheel_drives.hpp — the one interface the control cycle uses to reach the motors.
//
// A backend (the simulated robot in sim/, CAN drives in drivers/) implements WheelDrives.
// The cycle calls read() once and write() once per period; both are on the hot path and are
// bound by the cycle's contract: no heap allocation, no exception, no lock, bounded work,
// no system call other than the backend's own I/O. start() and stop() run outside the cycle
// (start-up and shut-down) and may block for a bounded time.
//
// Conventions (SI at this boundary; the backend converts from the drive's units):
//   - wheel index 0 = right, 1 = left (paper eq. 5: v = R(φ̇_R + φ̇_L)/2).
//   - angle and velocity are the WHEEL's (after gear ratio), positive when that wheel drives
//     the robot forward (mirror-mounted motors are sign-corrected by the backend).
//   - torque is the torque at the wheel [Nm], positive = forward.
#pragma once

#include <cstdint>

#include "ddmr/hal/ground_truth.hpp"

namespace ddmr::hal {

inline constexpr int kRight = 0;
inline constexpr int kLeft = 1;
inline constexpr int kWheels = 2;

// Why a drive's feedback carries `fault` (the backend's diagnosis; `error` has the drive's code).
enum class DriveFault : std::uint8_t {
    none = 0,
    drive_error,     // the drive reports an error (ODrive axis error, CANopen EMCY / Fault state)
    heartbeat_lost,  // the drive's heartbeat stopped
    feedback_lost,   // the cyclic position/velocity messages stopped
    state_lost,      // the drive left torque control on its own (not closed loop / not Operation Enabled)
    estop,           // the drive is in an emergency stop
    protocol,        // anything else the backend cannot trust
    tx_lost,         // the backend could not send the torque commands (N consecutive cycles refused by the bus)
};

// What one drive reports about its wheel. `age_ns` is the time between the drive producing
// the newest sample and the read() call; a backend that has never received data sets
// `valid = false` and the other fields to 0.
struct WheelFeedback {
    double angle_rad = 0.0;       // [rad] wheel angle, accumulated (no wrap)
    double velocity_rad_s = 0.0;  // [rad/s]
    double torque_nm = 0.0;       // [Nm] measured/estimated torque, if torque_valid
    bool torque_valid = false;
    bool valid = false;                        // at least one sample received since start()
    bool fault = false;                        // the drive reports a fault (error != 0 or a latched e-stop)
    DriveFault fault_kind = DriveFault::none;  // why, when fault (backends that cannot tell: drive_error)
    std::uint32_t status = 0;                  // backend-specific state word (ODrive axis state, CiA 402 statusword)
    std::uint32_t error = 0;                   // backend-specific error code, 0 = none
    std::int64_t age_ns = 0;                   // [ns] age of the sample at read()'s now_ns: now − the sample's
                                               // receive time; < 0 (by at most the read's own duration) when it
                                               // arrived during the read
    std::uint32_t sequence = 0;                // increments with every new sample (detects stale data)
};

struct DriveFeedback {
    WheelFeedback wheel[kWheels];
};

// Bus / link level condition reported with each read (CAN: error counters and link state).
struct LinkStatus {
    bool ok = true;  // link usable (not bus-off, socket open)
    bool error_passive = false;
    bool bus_off = false;
    std::uint32_t rx_frames = 0;   // frames accepted this read
    std::uint32_t rx_ignored = 0;  // total frames counted and ignored (bad id/DLC/value)
    std::uint32_t tx_dropped = 0;  // total frames the backend could not send (queue full)
};

struct TorqueCommand {
    double torque_nm[kWheels] = {0.0, 0.0};  // [Nm] at the wheel
};

// Result of start(): a backend that could not bring a drive to torque control says which
// one and why, in a fixed buffer (start-up may use the heap; the message is plain text).
struct StartResult {
    bool ok = false;
    char message[256] = {};
};

// Result of stop(): whether every drive CONFIRMED the disabled state the stop leads to (ODrive:
// a heartbeat with axis state idle; CiA 402: a statusword in the state the stop controlword
// leads to), per wheel; the frames the bus refused on the way (queue full: each refused attempt,
// retried until the stop's deadline); the time it took; and a plain-text detail ("right idle,
// left idle" or which wheel stayed in which state). A backend without drives to confirm (the
// simulated robot) sets confirmed from its own state.
struct StopResult {
    bool confirmed = false;  // every wheel confirmed
    bool wheel_confirmed[kWheels] = {false, false};
    std::uint32_t frames_refused = 0;   // send attempts refused by the bus during stop()
    std::uint32_t frames_given_up = 0;  // stop frames never queued before the deadline
    std::uint32_t tx_dropped = 0;       // the backend's total dropped frames after stop()
                                        // (LinkStatus::tx_dropped, including the last cycle's)
    std::int64_t elapsed_ns = 0;        // [ns] from the call to the confirmation / deadline
    char message[256] = {};
};

class WheelDrives {
public:
    virtual ~WheelDrives() = default;

    // Bring the drives to torque control. Outside the cycle; bounded in time.
    virtual StartResult start() = 0;

    // Per cycle, first: take in everything the drives sent since the last call (bounded),
    // fill `out` with the newest sample per wheel, return the link condition.
    // `now_ns` is the cycle's clock reading.
    virtual LinkStatus read(std::int64_t now_ns, DriveFeedback& out) noexcept = 0;

    // Per cycle, last: command the wheel torques for the coming period.
    virtual void write(std::int64_t now_ns, const TorqueCommand& cmd) noexcept = 0;

    // Controlled stop outside the cycle: torque 0, then disable / idle the drives, each frame
    // retried while the bus refuses it, then wait for the drives to confirm — all bounded by the
    // backend's stop timeout. Callable after start() (also after a failed one: it then stops
    // whatever start() had reached) and more than once.
    virtual StopResult stop() noexcept = 0;

    // The robot's true state, if this backend knows it (ground_truth.hpp): the in-process
    // simulated robot does; real drives do not (null, the default). Valid for the backend's life.
    virtual const GroundTruth* ground_truth() const noexcept { return nullptr; }
};

}  // namespace ddmr::hal
