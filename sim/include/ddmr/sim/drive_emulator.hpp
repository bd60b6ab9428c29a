// ddmr/sim/drive_emulator.hpp — simulated wheel drives on a CAN bus (the drives' side).
//
// An emulator is the behaviour of the real drives of one protocol for both wheels: it decodes
// what the host sends (with the protocol's pure decoders from drivers/), keeps the drives' own
// state machines (ODrive axis state; CANopen NMT, SDO server, CiA 402 state), applies the
// commanded torque to the SimRobot only when a real drive would (closed-loop control /
// Operation Enabled), and encodes what the drives send back (heartbeats, encoder estimates,
// PDOs) at their configured rates. It shares codecs with the firmware's drivers, never their
// state machines. Time is the simulation's [s]. Allocation-free after construction.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ddmr/can/frame.hpp"
#include "ddmr/sim/sim_robot.hpp"

namespace ddmr::sim {

// Frames an emulator emits during one call (fixed capacity; overflow counted).
struct FrameOut {
    static constexpr int kCapacity = 64;
    std::array<can::CanFrame, kCapacity> frames{};
    int n = 0;
    std::uint32_t overflow = 0;
    void push(const can::CanFrame& f) noexcept {
        if (n < kCapacity) frames[static_cast<std::size_t>(n++)] = f;
        else ++overflow;
    }
    void clear() noexcept { n = 0; }
};

// What the emulated drives look like now, for the true-state log and the tests.
struct EmulatorStatus {
    std::uint32_t state[2] = {0, 0};  // protocol state per wheel (ODrive axis state / CiA 402 statusword)
    std::uint32_t error[2] = {0, 0};  // protocol error code per wheel, 0 = none
    bool torque_enabled[2] = {false, false};
    double commanded_torque_nm[2] = {0.0, 0.0};  // [Nm] at the wheel, as applied to the robot
    std::uint64_t rx_frames = 0;                 // frames addressed to the drives
    std::uint64_t rx_ignored = 0;                // frames a real drive would ignore or reject
    std::uint64_t refused_torque = 0;            // torque commands received outside torque control
};

class DriveEmulator {
public:
    virtual ~DriveEmulator() = default;
    // A frame from the bus (anything: the emulator ignores what is not for its drives).
    virtual void on_frame(const can::CanFrame& f, double t_s, FrameOut& out) noexcept = 0;
    // One tick after the robot was advanced to t_s: set the robot's torque as the drives apply
    // it, emit the cyclic frames that are due.
    virtual void tick(double t_s, SimRobot& robot, FrameOut& out) noexcept = 0;
    // Fault switch: the drive of `wheel` reports an error from now on (protocol's own code).
    virtual void inject_drive_error(int wheel, double t_s, FrameOut& out) noexcept = 0;
    virtual const EmulatorStatus& status() const noexcept = 0;
    virtual const char* protocol() const noexcept = 0;
    // True for the drives' cyclic position/velocity frames (the protocol's own rule, the one its
    // ProtocolDescriptor::is_feedback_frame gives); the fault switches drop only these by default.
    virtual bool is_feedback_frame(const can::CanFrame& f) const noexcept = 0;
    // The identifiers the drives listen to (kernel receive filter of the sim-node). Start-up only.
    virtual std::vector<std::uint32_t> rx_ids() const = 0;
};

}  // namespace ddmr::sim
