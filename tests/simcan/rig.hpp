// tests/simcan/rig.hpp — the real CiA 402 driver against the simulated drives in one process:
// SimRobot + Cia402Emulator behind a SimNode on the drives' end of a LoopbackBus, the driver
// on the host's end, both on one CoSimClock (the node ticks at 2 kHz while the driver waits).
#pragma once

#include <memory>
#include <string>

#include "cia402_emulator.hpp"
#include "ddmr/can/loopback_bus.hpp"
#include "ddmr/cia402/driver.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/sim/sim_node.hpp"

namespace ddmr::simcan_test {

inline constexpr double kNodeRateHz = 2000.0;

// A shipped scenario file and its can: section.
struct Scenario {
    host::AppConfig app;
    drivers::CanBackendConfig can;
    const cia402::Cia402Config& cia402() const { return drivers::settings_of<cia402::Cia402Config>(can); }
};
inline Scenario load_scenario(const std::string& file) {
    Scenario s;
    s.app = host::load_app_config(file);
    settings::YamlMap section(s.app.can, s.app.source, "can");
    s.can = drivers::parse_can_config(section);
    return s;
}
// The paper scenario over CiA 402 CST, one node per wheel (config/cia402-vcan.yaml).
inline Scenario cst_scenario() { return load_scenario(DDMR_SOURCE_DIR "/config/cia402-vcan.yaml"); }
// The paper plant with the ZLAC8015D-style dual-channel profile-torque drive
// (config/cia402-zlac-can0.yaml, whose loop runs at 500 Hz).
inline Scenario zlac_scenario() {
    Scenario s = load_scenario(DDMR_SOURCE_DIR "/config/cia402-zlac-can0.yaml");
    s.app = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    s.app.rate_hz = 500.0;
    return s;
}

struct Rig {
    Rig(const Scenario& s, const sim::FaultSwitches& faults = {}, const sim::Cia402EmulatorOptions& opt = {})
        : robot(s.app.plant, s.app.sensors),
          emu(s.cia402(), opt),
          node(robot, emu, bus.drives(), faults),
          clock(node, kNodeRateHz),
          drv(s.cia402(), bus.host(), clock),
          period_ns(static_cast<std::int64_t>(1e9 / s.app.rate_hz + 0.5)) {}

    hal::StartResult start() {
        const hal::StartResult r = drv.start();
        started_at_ns = clock.now_ns();
        deadline_ns = started_at_ns;
        return r;
    }
    // One firmware period: wait for the next deadline (the node ticks meanwhile), read, write.
    void cycle(double right_nm, double left_nm) {
        deadline_ns += period_ns;
        clock.wait_until(deadline_ns);
        link = drv.read(deadline_ns, fb);
        hal::TorqueCommand c;
        c.torque_nm[0] = right_nm;
        c.torque_nm[1] = left_nm;
        drv.write(deadline_ns, c);
    }
    double t_s() const { return static_cast<double>(deadline_ns) * 1e-9; }

    sim::SimRobot robot;
    sim::Cia402Emulator emu;
    can::LoopbackBus bus;
    sim::SimNode node;
    sim::CoSimClock clock;
    cia402::Cia402WheelDrives drv;
    std::int64_t period_ns;
    std::int64_t started_at_ns = 0;
    std::int64_t deadline_ns = 0;
    hal::DriveFeedback fb{};
    hal::LinkStatus link{};
};

}  // namespace ddmr::simcan_test
