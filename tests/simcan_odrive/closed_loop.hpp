// The firmware's cycle (fw::Cycle + run_fixed_rate, wired as host/src/runner.cpp does) over the
// real ODrive driver and the simulated ODrive axes in co-simulation. Everything is built before
// the first cycle; the loop itself is the firmware's, unchanged.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "cosim.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/trajectory.hpp"

namespace ddmr::simtest {

struct CanRun {
    bool started = false;
    std::string start_message;
    double startup_s = 0.0;  // simulated start-up time
    fw::RunMetrics metrics{};
    fw::ExecutiveStats exec{};
    fw::SupervisorState state = fw::SupervisorState::run;
    fw::FaultReason fault = fw::FaultReason::none;
    int fault_wheel = -1;
    std::uint32_t fault_code = 0;
    std::uint64_t cycle_allocations = 0;  // during run_fixed_rate (when a counter is given)
    sim::EmulatorStatus drives{};
    sim::SimNodeCounters node{};
    double final_x = 0.0, final_y = 0.0;  // true position at the end
};

// cfg: a scenario with a circle trajectory (paper.yaml); can: the drives' wiring.
inline CanRun run_circle_over_can(const host::AppConfig& cfg, const drivers::CanBackendConfig& can,
                                  const sim::FaultSwitches& faults = {}, std::uint64_t (*allocations)() = nullptr) {
    CanRun r;
    const fw::Model model(cfg.model);
    const host::TrajectoryConfig& t = cfg.trajectory;
    const fw::CircleTrajectory traj(t.circle_cx_m, t.circle_cy_m, t.circle_radius_m, t.circle_speed_m_s,
                                    t.circle_phase_rad);
    const fw::KinematicController kin(cfg.kinematic_law, cfg.kinematic);
    fw::DynamicController dyn(cfg.dynamic_law, model, cfg.dynamic);
    CoSim s(can, faults, {}, cfg.plant, cfg.sensors);
    fw::Cycle cycle(cfg.cycle, model, *s.drv, traj, kin, dyn, nullptr, nullptr);

    const hal::StartResult sr = s.drv->start();
    r.started = sr.ok;
    r.start_message = sr.message;
    r.startup_s = s.t_s();
    if (!sr.ok) return r;
    const auto n_cycles = static_cast<std::uint64_t>(std::llround(cfg.duration_s * cfg.rate_hz));

    // --- the loop: no allocation from here to the end of run_fixed_rate ---
    const std::uint64_t a0 = allocations ? allocations() : 0;
    if (cycle.begin(s.clock->now_ns())) r.exec = fw::run_fixed_rate(*s.clock, cycle, n_cycles);
    const std::uint64_t a1 = allocations ? allocations() : 0;
    r.cycle_allocations = a1 - a0;

    s.drv->stop();
    r.metrics = cycle.metrics();
    r.state = cycle.state();
    r.fault = cycle.fault();
    r.fault_wheel = cycle.fault_wheel();
    r.fault_code = cycle.fault_code();
    r.drives = s.emu->status();
    r.node = s.node->counters();
    r.final_x = s.robot->plant().state().x;
    r.final_y = s.robot->plant().state().y;
    return r;
}

// paper.yaml for `seconds`, telemetry off (the in-process reference and the CAN run share it).
inline host::AppConfig paper_scenario(double seconds) {
    host::AppConfig cfg = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    cfg.duration_s = seconds;
    cfg.telemetry = false;
    return cfg;
}

}  // namespace ddmr::simtest
