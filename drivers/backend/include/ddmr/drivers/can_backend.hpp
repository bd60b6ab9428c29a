// ddmr/drivers/can_backend.hpp — the CAN wheel-drive backend: one configuration, one factory.
//
// The executable (tools/) turns the `can:` YAML section into a CanBackendConfig
// (drivers::parse_can_config) and calls make_can_wheel_drives() once, at start-up. The factory
// looks the protocol up in the protocol table (ddmr/drivers/protocol.hpp) and:
//   1. validates the configuration (the protocol's own rules: ProtocolDescriptor::validate);
//   2. computes the bus load of the cyclic traffic at the loop rate (worst-case stuffed frames,
//      ProtocolDescriptor::bus_load) and REFUSES a configuration above max_bus_load × bitrate
//      (CanBackendError with the numbers: bits/s, share, limit) — before any I/O, so it is
//      checked on any machine;
//   3. configures the link (bitrate, restart-ms) with libsocketcan — skipped for a virtual link
//      (is_virtual, or the interface's link kind is vcan/vxcan);
//   4. opens a raw SocketCAN socket on `interface` with kernel filters for exactly the drives'
//      receive identifiers (ProtocolDescriptor::rx_ids);
//   5. builds the protocol driver (ProtocolDescriptor::make_driver) on it.
// The returned object owns socket, link control, start-up clock and driver; it is a
// hal::WheelDrives (a CanWheelDrives, for diagnostics). Everything here is start-up work:
// allocates, throws CanBackendError / socketcan::SocketCanError / std::invalid_argument.
// The returned object's read()/write() are the protocol driver's: cycle-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "ddmr/can/bus.hpp"
#include "ddmr/drivers/protocol.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"

namespace ddmr::drivers {

// The bus budget of a configuration at a loop rate.
struct BusBudget {
    double bits_per_s = 0.0;     // worst case, both directions
    double tx_bits_per_s = 0.0;  // host → drives (0 when the protocol reports only the total)
    double rx_bits_per_s = 0.0;  // drives → host (idem)
    double bitrate_bit_s = 0.0;
    double share = 0.0;  // bits_per_s / bitrate
    double limit = 0.0;  // max_bus_load
    bool fits() const noexcept { return share <= limit; }
};
// Pure: the numbers, no check. Throws CanBackendError for an unknown protocol, settings that
// fail its validation, or an invalid loop rate.
BusBudget can_bus_budget(const CanBackendConfig& cfg, double loop_rate_hz);
// Throws CanBackendError when the budget does not fit, e.g.
//   "can0: bus load 462700 bit/s at 1000 Hz is 92.5 % of 500000 bit/s, above the allowed 70 %
//    (can.max_bus_load); lower the loop rate or the drives' cyclic rates, or raise the bitrate"
void check_bus_budget(const CanBackendConfig& cfg, double loop_rate_hz);

// The object make_can_wheel_drives returns.
class CanWheelDrives final : public hal::WheelDrives {
public:
    struct Parts;  // socket, link control, clock, driver (defined in the .cpp)
    CanWheelDrives(std::unique_ptr<Parts> parts, BusBudget budget);
    ~CanWheelDrives() override;

    hal::StartResult start() override;
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override;
    void write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept override;
    hal::StopResult stop() noexcept override;

    const can::BusCounters& bus_counters() const noexcept;
    can::LinkState link_state() const noexcept;
    const BusBudget& budget() const noexcept { return budget_; }
    hal::WheelDrives& protocol_driver() noexcept { return *driver_; }

private:
    std::unique_ptr<Parts> parts_;
    hal::WheelDrives* driver_ = nullptr;  // owned by parts_
    BusBudget budget_;
};

// The factory (see the top of this file). `loop_rate_hz` = the cycle's rate [Hz].
std::unique_ptr<hal::WheelDrives> make_can_wheel_drives(const CanBackendConfig& cfg, double loop_rate_hz);

}  // namespace ddmr::drivers
