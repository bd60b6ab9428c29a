// Cross-field validation of Cia402Config; see config.hpp.
#include "ddmr/cia402/config.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "ddmr/cia402/layout.hpp"

namespace ddmr::cia402 {

namespace {
bool bad(char* msg, std::size_t cap, const char* fmt, ...) noexcept {
    if (msg != nullptr && cap > 0) {
        va_list ap;
        va_start(ap, fmt);
        std::vsnprintf(msg, cap, fmt, ap);
        va_end(ap);
    }
    return false;
}
bool valid_host_node(unsigned id) noexcept { return id >= 1 && id <= 127; }
bool positive(double v) noexcept { return std::isfinite(v) && v > 0.0; }
const char* wheel_key(int w) noexcept { return w == 0 ? "wheels.right" : "wheels.left"; }
}  // namespace

bool validate_cia402_config(const Cia402Config& c, char* msg, std::size_t cap) noexcept {
    if (msg != nullptr && cap > 0) msg[0] = '\0';
    for (int w = 0; w < kChannels; ++w) {
        const WheelChannel& wc = c.wheel[w];
        if (wc.node_id < 1 || wc.node_id > 127)
            return bad(msg, cap, "%s.node = %u: must be in [1, 127]", wheel_key(w), wc.node_id);
        if (wc.channel > 1) return bad(msg, cap, "%s.channel = %u: must be 0 or 1", wheel_key(w), wc.channel);
        if (wc.direction != 1 && wc.direction != -1)
            return bad(msg, cap, "%s.direction = %d: must be 1 or -1", wheel_key(w), wc.direction);
    }
    if (c.wheel[0].node_id == c.wheel[1].node_id && c.wheel[0].channel == c.wheel[1].channel)
        return bad(msg, cap,
                   "wheels: right and left are both node %u channel %u: a dual-channel node needs channels 0 and 1",
                   c.wheel[0].node_id, c.wheel[0].channel);
    if (c.mode != OperationMode::cyclic_sync_torque && c.mode != OperationMode::profile_torque)
        return bad(msg, cap, "mode = %d: must be 10 (cyclic synchronous torque) or 4 (profile torque)",
                   static_cast<int>(c.mode));
    if (c.addressing != Addressing::offset_0x800 && c.addressing != Addressing::subindex)
        return bad(msg, cap, "addressing: unknown value %d", static_cast<int>(c.addressing));
    if ((c.shared_objects & ~static_cast<unsigned>(kSharedAll)) != 0)
        return bad(msg, cap, "shared_objects = 0x%X: unknown flags", c.shared_objects);
    if (!positive(c.encoder_counts_per_rev))
        return bad(msg, cap, "encoder_counts_per_rev = %g: must be > 0", c.encoder_counts_per_rev);
    if (!positive(c.gear_ratio)) return bad(msg, cap, "gear_ratio = %g: must be > 0", c.gear_ratio);
    if (c.velocity_unit == VelocityUnit::custom && !positive(c.velocity_rev_s_per_unit))
        return bad(msg, cap, "velocity_rev_s_per_unit = %g: must be > 0 with velocity_unit custom",
                   c.velocity_rev_s_per_unit);
    if (!positive(c.max_torque_nm)) return bad(msg, cap, "max_torque_nm = %g: must be > 0", c.max_torque_nm);
    if (c.torque_unit == TorqueUnit::current) {
        if (!positive(c.torque_constant_nm_per_a))
            return bad(msg, cap, "torque_constant_nm_per_a = %g: must be > 0 with torque_unit current",
                       c.torque_constant_nm_per_a);
        if (!positive(c.target_current_a_per_unit))
            return bad(msg, cap, "target_current_a_per_unit = %g: must be > 0", c.target_current_a_per_unit);
        if (!positive(c.actual_current_a_per_unit))
            return bad(msg, cap, "actual_current_a_per_unit = %g: must be > 0", c.actual_current_a_per_unit);
    } else if (!(std::isfinite(c.rated_torque_nm) && c.rated_torque_nm >= 0.0)) {
        return bad(msg, cap, "rated_torque_nm = %g: must be >= 0 (0 = read 0x6076 from the drive)", c.rated_torque_nm);
    }
    if (c.heartbeat_producer_ms == 0 && c.heartbeat_timeout_ms != 0)
        return bad(msg, cap, "heartbeat_timeout_ms = %u: needs heartbeat_producer_ms > 0 (or set it to 0)",
                   c.heartbeat_timeout_ms);
    if (c.heartbeat_timeout_ms != 0 && c.heartbeat_timeout_ms <= c.heartbeat_producer_ms)
        return bad(msg, cap, "heartbeat_timeout_ms = %u: must be > heartbeat_producer_ms = %u", c.heartbeat_timeout_ms,
                   c.heartbeat_producer_ms);
    if (c.host_heartbeat_ms != 0) {
        if (!valid_host_node(c.host_node_id))
            return bad(msg, cap, "host_node_id = %u: must be in [1, 127]", c.host_node_id);
        for (int w = 0; w < kChannels; ++w)
            if (c.wheel[w].node_id == c.host_node_id)
                return bad(
                    msg, cap,
                    "host_node_id = %u: is also %s.node; the host's heartbeat (0x%03X) would collide with that drive's",
                    c.host_node_id, wheel_key(w), 0x700u + c.host_node_id);
        if (c.drive_heartbeat_consumer_ms <= c.host_heartbeat_ms)
            return bad(msg, cap, "drive_heartbeat_consumer_ms = %u: must be > host_heartbeat_ms = %u (3 x is usual)",
                       c.drive_heartbeat_consumer_ms, c.host_heartbeat_ms);
    } else if (c.drive_heartbeat_consumer_ms != 0) {
        return bad(msg, cap, "drive_heartbeat_consumer_ms = %u: needs host_heartbeat_ms > 0 (or set it to 0)",
                   c.drive_heartbeat_consumer_ms);
    }
    if (c.abort_connection != AbortConnection::keep && c.abort_connection != AbortConnection::fault &&
        c.abort_connection != AbortConnection::disable_voltage && c.abort_connection != AbortConnection::quick_stop)
        return bad(msg, cap, "abort_connection: unknown value %d", static_cast<int>(c.abort_connection));
    if (c.boot_timeout_ms == 0) return bad(msg, cap, "boot_timeout_ms = 0: must be >= 1");
    if (c.sdo_timeout_ms == 0) return bad(msg, cap, "sdo_timeout_ms = 0: must be >= 1");
    if (c.state_timeout_ms == 0) return bad(msg, cap, "state_timeout_ms = 0: must be >= 1");
    if (c.stop_timeout_ms == 0 || c.stop_timeout_ms > 10000)
        return bad(msg, cap, "stop_timeout_ms = %u: must be in 1..10000 (can.stop_timeout_s)", c.stop_timeout_ms);
    if (c.state_poll_ms >= c.state_timeout_ms)
        return bad(msg, cap, "state_poll_ms = %u: must be < state_timeout_ms = %u", c.state_poll_ms,
                   c.state_timeout_ms);
    if (c.mode == OperationMode::cyclic_sync_torque && (c.tpdo_inhibit_100us != 0 || c.tpdo_event_timer_ms != 0))
        return bad(msg, cap,
                   "tpdo_inhibit_100us / tpdo_event_timer_ms: only for mode profile_torque (CST TPDOs follow SYNC)");
    if (c.mode == OperationMode::profile_torque && c.feedback_timeout_ms != 0 &&
        (c.tpdo_event_timer_ms == 0 || c.tpdo_event_timer_ms >= c.feedback_timeout_ms))
        return bad(msg, cap,
                   "feedback_timeout_ms = %u: in profile_torque the TPDOs are event-driven, so it needs "
                   "tpdo_event_timer_ms in [1, feedback_timeout_ms)",
                   c.feedback_timeout_ms);
    if (c.stop_command != StopCommand::quick_stop && c.stop_command != StopCommand::disable_operation &&
        c.stop_command != StopCommand::disable_voltage)
        return bad(msg, cap, "stop_command: unknown value");
    Layout layout;
    if (!build_layout(c, layout)) return bad(msg, cap, "wheels: the PDO mapping does not fit four PDOs");
    if (c.enable_mask < 1 || c.enable_mask > 3)
        return bad(msg, cap, "enable mask %u: must be 1 (right), 2 (left) or 3 (both)", c.enable_mask);
    if (c.enable_mask != 3 && wheels_enable_together(c))
        return bad(msg, cap,
                   "enable mask %u: both wheels are node %u with one shared controlword / statusword; the drive "
                   "enables them only together",
                   c.enable_mask, c.wheel[0].node_id);
    return true;
}

}  // namespace ddmr::cia402
