#include "ddmr/drivers/can_backend.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/socketcan/link_control.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"

namespace ddmr::drivers {

namespace {

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

}  // namespace

BusBudget can_bus_budget(const CanBackendConfig& c, double loop_rate_hz) {
    if (!std::isfinite(loop_rate_hz) || loop_rate_hz <= 0.0)
        throw CanBackendError(c.interface + ": loop rate " + fmt("%g", loop_rate_hz) + " Hz must be > 0");
    if (c.bitrate_bit_s == 0) throw CanBackendError(c.interface + ": bitrate must be > 0");
    BusBudget b;
    b.bitrate_bit_s = c.bitrate_bit_s;
    b.limit = c.max_bus_load;
    const ProtocolDescriptor& p = protocol_of(c);
    p.validate(c);
    const BusLoadBits l = p.bus_load(c, loop_rate_hz);
    b.bits_per_s = l.total;
    b.tx_bits_per_s = l.tx;
    b.rx_bits_per_s = l.rx;
    b.share = b.bits_per_s / b.bitrate_bit_s;
    return b;
}

void check_bus_budget(const CanBackendConfig& c, double loop_rate_hz) {
    if (!(c.max_bus_load > 0.0 && c.max_bus_load <= 1.0))
        throw CanBackendError(c.interface + ": max_bus_load " + fmt("%g", c.max_bus_load) + " must be in (0, 1]");
    const BusBudget b = can_bus_budget(c, loop_rate_hz);
    if (b.fits()) return;
    throw CanBackendError(
        c.interface + ": bus load " + fmt("%.0f", b.bits_per_s) + " bit/s at " + fmt("%g", loop_rate_hz) + " Hz is " +
        fmt("%.1f", b.share * 100.0) + " % of " + std::to_string(c.bitrate_bit_s) + " bit/s, above the allowed " +
        fmt("%g", b.limit * 100.0) +
        " % (can.max_bus_load); lower the loop rate or the drives' cyclic rates, or raise the bitrate");
}

// ---------------- the owning wrapper ----------------

struct CanWheelDrives::Parts {
    std::unique_ptr<socketcan::CanLinkControl> link;
    std::unique_ptr<socketcan::SocketCanBus> bus;
    linux_clock::MonotonicClock clock;  // the drivers' start-up waits and timeouts
    std::unique_ptr<hal::WheelDrives> driver;
};

CanWheelDrives::CanWheelDrives(std::unique_ptr<Parts> parts, BusBudget budget)
    : parts_(std::move(parts)), driver_(parts_->driver.get()), budget_(budget) {}

CanWheelDrives::~CanWheelDrives() = default;

hal::StartResult CanWheelDrives::start() {
    // A controller left in bus-off (restart-ms 0, or restarted before) gets one manual restart.
    if (parts_->bus->link_state() == can::LinkState::bus_off && parts_->link->restart()) parts_->bus->note_restarted();
    return driver_->start();
}
hal::LinkStatus CanWheelDrives::read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept {
    return driver_->read(now_ns, out);
}
void CanWheelDrives::write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept { driver_->write(now_ns, cmd); }
hal::StopResult CanWheelDrives::stop() noexcept { return driver_->stop(); }
const can::BusCounters& CanWheelDrives::bus_counters() const noexcept { return parts_->bus->counters(); }
can::LinkState CanWheelDrives::link_state() const noexcept { return parts_->bus->link_state(); }

// ---------------- the factory ----------------

std::unique_ptr<hal::WheelDrives> make_can_wheel_drives(const CanBackendConfig& c, double loop_rate_hz) {
    if (c.interface.empty()) throw CanBackendError("can: interface name is empty");

    // 1 + 2: validation and bus budget, before any I/O.
    const ProtocolDescriptor& protocol = protocol_of(c);
    protocol.validate(c);
    const std::vector<std::uint32_t> rx_ids = protocol.rx_ids(c);
    const BusBudget budget = can_bus_budget(c, loop_rate_hz);
    check_bus_budget(c, loop_rate_hz);

    auto parts = std::make_unique<CanWheelDrives::Parts>();

    // 3: the link (nothing for vcan).
    bool is_virtual = c.is_virtual;
    if (!is_virtual) {
        const auto kind = socketcan::link_kind(c.interface);
        if (!kind) throw CanBackendError(c.interface + ": no such CAN interface");
        is_virtual = socketcan::is_virtual_link_kind(*kind);
    }
    parts->link = socketcan::make_link_control(c.interface, is_virtual);
    parts->link->configure(socketcan::LinkSettings{c.bitrate_bit_s, c.restart_ms});

    // 4: the socket, filtered to the drives' identifiers.
    parts->bus = std::make_unique<socketcan::SocketCanBus>(c.interface, rx_ids);

    // 5: the protocol driver.
    parts->driver = protocol.make_driver(c, *parts->bus, parts->clock);
    return std::make_unique<CanWheelDrives>(std::move(parts), budget);
}

}  // namespace ddmr::drivers
