// Wheel supervision shared by the protocol drivers; see supervision.hpp.
#include "ddmr/drivers/supervision.hpp"

#include <cstdio>

namespace ddmr::drivers {

hal::DriveFault diagnose(std::uint32_t causes, std::span<const FaultMapping> table) noexcept {
    if (causes == 0) return hal::DriveFault::none;
    for (const FaultMapping& m : table)
        if ((m.causes & causes) != 0) return m.kind;
    return hal::DriveFault::protocol;
}

void stop_message(hal::StopResult& r, const char* right, const char* left) noexcept {
    if (r.confirmed) std::snprintf(r.message, sizeof r.message, "%s, %s", right, left);
    else
        std::snprintf(r.message, sizeof r.message, "%s%s%s", r.wheel_confirmed[0] ? "" : right,
                      !r.wheel_confirmed[0] && !r.wheel_confirmed[1] ? "; " : "", r.wheel_confirmed[1] ? "" : left);
}

hal::LinkStatus DriveCounters::link_status(const can::CanBus& bus) const noexcept {
    hal::LinkStatus ls;
    const can::LinkState link = bus.link_state();
    ls.bus_off = link == can::LinkState::bus_off;
    ls.error_passive = link == can::LinkState::error_passive;
    ls.ok = link != can::LinkState::bus_off && link != can::LinkState::down;
    report(ls);
    return ls;
}

}  // namespace ddmr::drivers
