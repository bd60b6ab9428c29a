// Co-simulation rig: the firmware's real OdriveWheelDrives on one end of a LoopbackBus, the
// simulated ODrive axes (SimNode + OdriveEmulator + SimRobot) on the other, stepped in lock-step
// by a CoSimClock at 2 kHz. Everything built before the first cycle.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "ddmr/can/loopback_bus.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/drivers/can_config.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/odrive/descriptor.hpp"
#include "ddmr/odrive/odrive_wheel_drives.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "ddmr/sim/sim_node.hpp"
#include "odrive_emulator.hpp"
#include "odrive_settings.hpp"

namespace ddmr::simtest {

inline constexpr std::int64_t kMs = 1'000'000;
inline constexpr double kNodeRateHz = 2000.0;

// The can: section of the shipped HIL scenario (config/odrive-vcan.yaml, base paper.yaml).
inline drivers::CanBackendConfig shipped_can_config() {
    const host::AppConfig app = host::load_app_config(DDMR_SOURCE_DIR "/config/odrive-vcan.yaml");
    settings::YamlMap section(app.can, app.source, "can");
    return drivers::parse_can_config(section);
}

struct CoSim {
    drivers::CanBackendConfig can_cfg;
    std::unique_ptr<sim::SimRobot> robot;
    std::unique_ptr<sim::OdriveEmulator> emu;
    std::unique_ptr<can::LoopbackBus> bus;
    std::unique_ptr<sim::SimNode> node;
    std::unique_ptr<sim::CoSimClock> clock;
    std::unique_ptr<odrive::OdriveWheelDrives> drv;
    hal::DriveFeedback fb{};
    hal::LinkStatus link{};

    explicit CoSim(const drivers::CanBackendConfig& c, const sim::FaultSwitches& faults = {},
                   const sim::OdriveEmulatorOptions& opt = {}, const sim::PlantConfig& plant = {},
                   const sim::SensorConfig& sensors = {})
        : can_cfg(c) {
        robot = std::make_unique<sim::SimRobot>(plant, sensors);
        emu = std::make_unique<sim::OdriveEmulator>(can_cfg, opt);
        bus = std::make_unique<can::LoopbackBus>();
        node = std::make_unique<sim::SimNode>(*robot, *emu, bus->drives(), faults);
        clock = std::make_unique<sim::CoSimClock>(*node, kNodeRateHz);
        drv = std::make_unique<odrive::OdriveWheelDrives>(odrive::to_odrive_config(can_cfg), bus->host(), *clock);
    }
    double t_s() const { return static_cast<double>(clock->now_ns()) * 1e-9; }
    // One 1 ms cycle as the firmware does it: wait, read, write.
    void cycle(double tau_r, double tau_l, bool write = true) {
        const std::int64_t now = clock->wait_until(clock->now_ns() + kMs);
        link = drv->read(now, fb);
        hal::TorqueCommand cmd;
        cmd.torque_nm[0] = tau_r;
        cmd.torque_nm[1] = tau_l;
        if (write) drv->write(now, cmd);
    }
    // Cycles until the driver latches a fault (or n cycles). Returns the cycles run.
    int cycles_until_fault(int n, double tau_r = 0.0, double tau_l = 0.0) {
        for (int k = 0; k < n; ++k) {
            cycle(tau_r, tau_l);
            if (drv->any_fault()) return k + 1;
        }
        return n;
    }
};

}  // namespace ddmr::simtest
