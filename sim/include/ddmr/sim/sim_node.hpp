// ddmr/sim/sim_node.hpp — the simulated drives on a bus: robot + drive emulator + fault switches.
//
// One step(t): take in what the host sent (bounded), advance the robot to t, let the emulator
// apply torque and emit its cyclic frames, and send them through the fault switches (drop a
// share, delay, stop answering). The process `ddmr sim-node` calls step() in real time on a
// SocketCAN bus; tests call it in lock-step on a LoopbackBus. Portable (no Linux), allocation-
// free after construction.
#pragma once

#include <array>
#include <cstdint>

#include "ddmr/can/bus.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/sim/drive_emulator.hpp"
#include "ddmr/sim/sim_robot.hpp"

namespace ddmr::sim {

struct FaultSwitches {
    double drop_share = 0.0;            // [0, 1] share of the drives' outgoing frames dropped
    bool drop_feedback_only = true;     // drop only cyclic feedback (encoder/PDO), not SDO/NMT replies
    double delay_s = 0.0;               // [s] every outgoing frame delayed by this
    double stop_answering_at_s = -1.0;  // from then on nothing is received or sent (< 0: never)
    double drive_error_at_s = -1.0;     // the drive of `drive_error_wheel` reports an error (< 0: never)
    int drive_error_wheel = 0;
    std::uint64_t seed = 1;  // for the drop decisions
    // A node that is not there (unplugged, unpowered): its frames are neither taken in nor sent.
    // `frame_node` is the protocol's rule for a frame's node (PreflightProtocol::node_of).
    int silent_node = -1;  // (< 0: none)
    int (*frame_node)(const can::CanFrame& f) noexcept = nullptr;
    // A hand on the wheels: this torque [Nm] on both wheels, each forward (the robot's forward),
    // from push_at_s for push_for_s, on top of what the drives apply (ddmr check's direction test).
    double push_torque_nm = 0.0;
    double push_at_s = 0.0;
    double push_for_s = 86400.0;
};

struct SimNodeCounters {
    std::uint64_t steps = 0;
    std::uint64_t rx_frames = 0;
    std::uint64_t tx_frames = 0;
    std::uint64_t tx_dropped = 0;  // by the drop switch
    std::uint64_t tx_failed = 0;   // the bus refused (queue full)
    std::uint64_t tx_delay_overflow = 0;
    std::uint64_t emulator_overflow = 0;
    bool answering = true;
    bool drive_error_injected = false;
};

class SimNode {
public:
    static constexpr std::size_t kMaxRxPerStep = 256;
    static constexpr std::size_t kDelayCapacity = 8192;

    SimNode(SimRobot& robot, DriveEmulator& emulator, can::CanBus& bus, const FaultSwitches& faults);
    void step(double t_s) noexcept;  // receive() then advance(t_s)
    // The two halves of a step, for a real-time caller: take in what the host sent, then read the
    // clock and advance to it. The drives' samples are then taken right before they are sent,
    // with no receive system call (and its chance of being preempted) between the sample instant
    // and its frame's kernel timestamp, as on a drive that samples and transmits in one go.
    void receive() noexcept;
    void advance(double t_s) noexcept;
    const SimNodeCounters& counters() const noexcept { return c_; }

private:
    void emit(const can::CanFrame& f, double t_s) noexcept;
    bool silent(const can::CanFrame& f) const noexcept;  // a frame of the --silent-node
    void flush_delayed(double t_s) noexcept;
    // A tick's outgoing frames leave in one send_batch (one sendmmsg), in order.
    void queue_tx(const can::CanFrame& f) noexcept;
    void flush_tx() noexcept;
    double uniform01() noexcept;
    SimRobot& robot_;
    DriveEmulator& emu_;
    can::CanBus& bus_;
    FaultSwitches f_;
    SimNodeCounters c_{};
    FrameOut out_{};
    std::array<can::CanFrame, kMaxRxPerStep> rx_{};
    std::size_t rx_n_ = 0;
    std::array<can::CanFrame, can::kBatchFrames> tx_{};
    std::size_t tx_n_ = 0;
    std::uint64_t rng_;
    struct Delayed {
        double due_s;
        can::CanFrame frame;
    };
    std::array<Delayed, kDelayCapacity> delayed_{};
    std::size_t d_head_ = 0, d_tail_ = 0;
};

// Co-simulation time for running a real CAN driver against a SimNode in one process: waiting
// until a deadline steps the node through every one of its ticks up to it (node rate fixed), so
// drives and firmware interleave deterministically on a LoopbackBus. Lock-step, no real time.
class CoSimClock final : public hal::Clock {
public:
    CoSimClock(SimNode& node, double node_rate_hz) noexcept
        : node_(node), tick_ns_(static_cast<std::int64_t>(1e9 / node_rate_hz + 0.5)) {}
    std::int64_t now_ns() noexcept override { return t_; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override {
        while (next_tick_ns_ <= deadline_ns) {  // bounded: (deadline − now) / tick
            node_.step(static_cast<double>(next_tick_ns_) * 1e-9);
            next_tick_ns_ += tick_ns_;
        }
        if (deadline_ns > t_) t_ = deadline_ns;
        return t_;
    }

private:
    SimNode& node_;
    std::int64_t tick_ns_;
    std::int64_t next_tick_ns_ = 0;
    std::int64_t t_ = 0;
};

}  // namespace ddmr::sim
