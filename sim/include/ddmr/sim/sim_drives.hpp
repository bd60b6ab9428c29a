// ddmr/sim/sim_drives.hpp — the simulated robot as a HAL backend (in-process) and the
// lock-step clock that drives it.
//
// SimWheelDrives implements hal::WheelDrives on a SimRobot: read(now) advances the plant to
// `now` (relative to the first read) and reports the wheels as a drive would; write() sets the
// torque held until the next read. The firmware cannot tell it from a CAN drive; only the study's
// metrics ask it for the plant's true state (hal::GroundTruth), which no CAN drive offers.
// LockStepClock: time jumps to each deadline (as fast as possible, deterministic). When given a
// telemetry ring it paces itself to the ring's consumer (waits for free slots before the next
// period): in simulation that is virtual time standing still, never a blocked real-time cycle.
#pragma once

#include <cstdint>

#include "ddmr/firmware/telemetry.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"
#include "ddmr/sim/sim_robot.hpp"

namespace ddmr::sim {

class SimWheelDrives final : public hal::WheelDrives, public hal::GroundTruth {
public:
    explicit SimWheelDrives(SimRobot& robot) : robot_(robot) {}
    // The plant's state at its current time (after read(): the cycle's instant).
    const hal::GroundTruth* ground_truth() const noexcept override { return this; }
    hal::TrueState true_state() const noexcept override;
    hal::StartResult start() override;
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override;
    void write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept override;
    hal::StopResult stop() noexcept override;  // torque 0; confirmed (the plant obeys at once)
    std::uint64_t truncated_advances() const noexcept { return truncated_; }

private:
    SimRobot& robot_;
    bool have_origin_ = false;
    std::int64_t origin_ns_ = 0;
    std::uint32_t seq_ = 0;
    std::uint64_t truncated_ = 0;
};

class LockStepClock final : public hal::Clock {
public:
    explicit LockStepClock(const fw::TelemetryRing* pace_ring = nullptr, std::size_t min_free = 1)
        : ring_(pace_ring), min_free_(min_free) {}
    std::int64_t now_ns() noexcept override { return t_; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override;

private:
    const fw::TelemetryRing* ring_;
    std::size_t min_free_;
    std::int64_t t_ = 0;
};

}  // namespace ddmr::sim
