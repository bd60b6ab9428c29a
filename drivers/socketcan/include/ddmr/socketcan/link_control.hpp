// ddmr/socketcan/link_control.hpp — configuring the CAN link itself (bitrate, restart-ms).
//
// A real controller (can0: USB or SPI adapter) must be set to the bus bitrate and should
// restart by itself after bus-off (restart-ms); that is netlink work, done with libsocketcan.
// A virtual interface (vcan, vxcan) has no bitrate, no bus-off and no controller state, so it
// gets a no-op. Which one applies: the configuration says so (is_virtual), or the interface's
// link kind (rtnetlink IFLA_INFO_KIND: "vcan", "vxcan") says so.
//
// Everything here is start-up / supervision work outside the cycle: netlink round trips,
// allocation, exceptions from configure(). Never call it from read()/write().
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "ddmr/can/bus.hpp"

namespace ddmr::socketcan {

struct LinkSettings {
    std::uint32_t bitrate_bit_s = 1'000'000;  // [bit/s]
    std::uint32_t restart_ms = 100;           // [ms] automatic restart after bus-off; 0 = manual
};

class CanLinkControl {
public:
    virtual ~CanLinkControl() = default;
    // Start-up: bring the link to `s` and up. A link already at `s` and up is left alone (so a
    // process without CAP_NET_ADMIN works on a link configured by the system). Throws
    // SocketCanError naming the interface, the value and the errno text.
    virtual void configure(const LinkSettings& s) = 0;
    // The controller state as the kernel reports it (down if it cannot be read).
    virtual can::LinkState query_state() noexcept = 0;
    // Restart the controller after bus-off (manual restart). False on failure.
    virtual bool restart() noexcept = 0;
    virtual bool is_virtual() const noexcept = 0;
};

// vcan / vxcan: nothing to configure; the state is always error_active; restart succeeds.
class NoopLinkControl final : public CanLinkControl {
public:
    void configure(const LinkSettings&) override {}
    can::LinkState query_state() noexcept override { return can::LinkState::error_active; }
    bool restart() noexcept override { return true; }
    bool is_virtual() const noexcept override { return true; }
};

// A real controller, through libsocketcan (can_set_bitrate, can_set_restart_ms, can_do_start /
// can_do_stop, can_get_state, can_do_restart).
class LibSocketCanLinkControl final : public CanLinkControl {
public:
    explicit LibSocketCanLinkControl(std::string interface);
    void configure(const LinkSettings& s) override;
    can::LinkState query_state() noexcept override;
    bool restart() noexcept override;
    bool is_virtual() const noexcept override { return false; }

private:
    std::string interface_;
};

// The rtnetlink link kind of `interface` ("vcan", "vxcan", "can", ...): "" when the interface
// has no kind (e.g. lo), nullopt when there is no such interface or netlink is unavailable.
std::optional<std::string> link_kind(const std::string& interface);
// True for the kinds that have no bitrate and no controller ("vcan", "vxcan").
bool is_virtual_link_kind(const std::string& kind) noexcept;

// NoopLinkControl when `config_says_virtual` or the link kind is virtual, else libsocketcan.
std::unique_ptr<CanLinkControl> make_link_control(const std::string& interface, bool config_says_virtual);

}  // namespace ddmr::socketcan
