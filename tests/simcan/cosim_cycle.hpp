// tests/simcan/cosim_cycle.hpp — the firmware's fw::Cycle (as host::run wires it) over the real
// CiA 402 driver and the simulated drives in co-simulation (rig.hpp), on the CoSimClock.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "rig.hpp"

namespace ddmr::simcan_test {

struct CoSimCycle {
    explicit CoSimCycle(const Scenario& s, const sim::FaultSwitches& faults = {})
        : scenario(s),
          rig(std::make_unique<Rig>(s, faults)),
          model(s.app.model),
          traj(circle(s)),
          kin(s.app.kinematic_law, s.app.kinematic),
          dyn(s.app.dynamic_law, model, s.app.dynamic),
          cycle(s.app.cycle, model, rig->drv, traj, kin, dyn, nullptr, nullptr) {}

    static fw::CircleTrajectory circle(const Scenario& s) {
        const host::TrajectoryConfig& t = s.app.trajectory;
        if (t.type != host::TrajectoryType::circle) throw std::invalid_argument("the closed-loop tests run the circle");
        return fw::CircleTrajectory(t.circle_cx_m, t.circle_cy_m, t.circle_radius_m, t.circle_speed_m_s,
                                    t.circle_phase_rad);
    }

    // start() + begin(): false with the reason in `message`.
    bool begin() {
        const hal::StartResult r = rig->start();
        message = r.message;
        if (!r.ok) return false;
        if (!cycle.begin(rig->clock.now_ns())) {
            message = std::string("cycle.begin(): ") + fw::to_string(cycle.fault());
            return false;
        }
        return true;
    }
    fw::ExecutiveStats run(double seconds) {
        const auto n = static_cast<std::uint64_t>(seconds * scenario.app.rate_hz + 0.5);
        return fw::run_fixed_rate(rig->clock, cycle, n);
    }

    Scenario scenario;
    std::unique_ptr<Rig> rig;
    fw::Model model;
    fw::CircleTrajectory traj;
    fw::KinematicController kin;
    fw::DynamicController dyn;
    fw::Cycle cycle;
    std::string message;
};

}  // namespace ddmr::simcan_test
