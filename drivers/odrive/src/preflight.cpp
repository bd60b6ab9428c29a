// ODrive CAN Simple for `ddmr check`; see ddmr/odrive/preflight.hpp.
#include "ddmr/odrive/preflight.hpp"

#include "ddmr/odrive/descriptor.hpp"

namespace ddmr::odrive {

int frame_node(const can::CanFrame& f) noexcept {
    if (f.extended) return -1;
    return node_of(f.id);
}

drivers::FrameClass classify_frame(const can::CanFrame& f, Firmware fw) noexcept {
    drivers::FrameClass c;
    if (f.extended || f.rtr) return c;  // a remote frame is a host's poll, not a drive's answer
    const int node = node_of(f.id);
    switch (static_cast<Cmd>(cmd_of(f.id))) {
        case Cmd::heartbeat: {
            const Decoded<Heartbeat> h = decode_heartbeat(f, fw);
            if (!h.ok()) return c;
            c.kind = drivers::FrameKind::heartbeat;
            c.node = node;
            c.state = h.value.axis_state;
            c.error = h.value.axis_error;
            c.state_idle = h.value.axis_state == static_cast<std::uint8_t>(AxisState::idle);
            const std::uint32_t wd = watchdog_bit(fw);
            c.host_lost = (c.error & wd) != 0;
            c.drive_error = (c.error & ~wd) != 0;
            return c;
        }
        case Cmd::get_encoder_estimates:
            if (f.dlc != kDlcEncoderEstimates) return c;
            c.kind = drivers::FrameKind::feedback;
            c.node = node;
            return c;
        case Cmd::get_error:
        case Cmd::get_iq:
        case Cmd::get_bus_voltage_current:
        case Cmd::get_torques:
            if (f.dlc != 8) return c;
            c.kind = drivers::FrameKind::other;
            c.node = node;
            return c;
        default: return c;  // a host command (set_*, estop, clear_errors) or an unknown id
    }
}

namespace {

drivers::PreflightExpect expect(const drivers::CanBackendConfig& cfg) {
    const OdriveCanSettings& s = drivers::settings_of<OdriveCanSettings>(cfg);
    drivers::PreflightExpect e;
    e.node[0] = s.wheel[0].node_id;
    e.node[1] = s.wheel[1].node_id;
    e.heartbeat_hz = s.odrive.heartbeat_rate_hz;
    e.heartbeat_set_at_start = false;  // axis.config.can.heartbeat_rate_ms lives in the drive
    e.host_loss_configured = s.odrive.watchdog_enabled;
    e.host_loss_timeout_s = s.odrive.watchdog_timeout_s;
    e.host_loss_name = "ODrive watchdog";
    e.host_loss_hint =
        "set axis.config.enable_watchdog = True and axis.config.watchdog_timeout on both axes, "
        "then can.odrive.watchdog_enabled: true and watchdog_timeout_s to match";
    return e;
}

drivers::FrameClass classify(const drivers::CanBackendConfig& cfg, const can::CanFrame& f) noexcept {
    const auto* s = std::any_cast<OdriveCanSettings>(&cfg.settings);
    return classify_frame(f, s != nullptr ? s->odrive.firmware : Firmware::v0_5);
}

const char* state_name(std::uint32_t s) noexcept { return axis_state_name(s); }

}  // namespace

int wheel_powered(const drivers::CanBackendConfig& cfg, const can::CanFrame& f, int wheel) noexcept {
    const auto* s = std::any_cast<OdriveCanSettings>(&cfg.settings);
    if (s == nullptr || wheel < 0 || wheel > 1) return -1;
    const drivers::FrameClass c = classify_frame(f, s->odrive.firmware);
    if (c.kind != drivers::FrameKind::heartbeat || c.node != s->wheel[wheel].node_id) return -1;
    return c.state_idle ? 0 : 1;
}

const drivers::PreflightProtocol kPreflight{expect, classify, frame_node, state_name, nullptr, wheel_powered};

}  // namespace ddmr::odrive
