#include "ddmr/socketcan/error_frame.hpp"

#include <linux/can/error.h>

namespace ddmr::socketcan {

ErrorFrameInfo decode_error_frame(const struct can_frame& f) noexcept {
    ErrorFrameInfo i;
    if ((f.can_id & CAN_ERR_FLAG) == 0) return i;
    i.valid = true;
    const std::uint32_t cls = f.can_id & CAN_ERR_MASK;
    const unsigned len = f.can_dlc > 8 ? 8u : f.can_dlc;
    auto byte = [&](unsigned k) -> std::uint8_t { return k < len ? f.data[k] : std::uint8_t{0}; };

    i.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0;
    i.lost_arbitration = (cls & CAN_ERR_LOSTARB) != 0;
    if (i.lost_arbitration) i.lost_arbitration_bit = byte(0);
    i.controller_problem = (cls & CAN_ERR_CRTL) != 0;
    if (i.controller_problem) {
        const std::uint8_t c = byte(1);
        i.rx_buffer_overflow = (c & CAN_ERR_CRTL_RX_OVERFLOW) != 0;
        i.tx_buffer_overflow = (c & CAN_ERR_CRTL_TX_OVERFLOW) != 0;
        i.warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
        i.passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
        i.back_to_active = (c & CAN_ERR_CRTL_ACTIVE) != 0;
    }
    i.protocol_violation = (cls & CAN_ERR_PROT) != 0;
    if (i.protocol_violation) {
        i.protocol_type = byte(2);
        i.protocol_location = byte(3);
    }
    i.transceiver = (cls & CAN_ERR_TRX) != 0;
    if (i.transceiver) i.transceiver_status = byte(4);
    i.no_ack = (cls & CAN_ERR_ACK) != 0;
    i.bus_off = (cls & CAN_ERR_BUSOFF) != 0;
    i.bus_error = (cls & CAN_ERR_BUSERROR) != 0;
    i.restarted = (cls & CAN_ERR_RESTARTED) != 0;
    i.counters_present = (cls & CAN_ERR_CNT) != 0;
    if (i.counters_present) {
        i.tx_error_count = byte(6);
        i.rx_error_count = byte(7);
    }
    return i;
}

can::LinkState next_link_state(can::LinkState current, const ErrorFrameInfo& info) noexcept {
    using can::LinkState;
    if (!info.valid) return current;
    if (info.bus_off) return LinkState::bus_off;
    const bool controller_state = info.passive || info.warning || info.back_to_active;
    if (current == LinkState::bus_off || current == LinkState::down) {
        if (!info.restarted && !info.back_to_active) return current;
        current = LinkState::error_active;  // restarted: refined below if the frame says more
    }
    if (controller_state) {
        if (info.passive) return LinkState::error_passive;
        if (info.warning) return LinkState::error_warning;
        return LinkState::error_active;
    }
    if (info.counters_present) {
        const unsigned worst = info.tx_error_count > info.rx_error_count ? info.tx_error_count : info.rx_error_count;
        if (worst >= CAN_ERROR_PASSIVE_THRESHOLD) return LinkState::error_passive;
        if (worst >= CAN_ERROR_WARNING_THRESHOLD) return LinkState::error_warning;
        return LinkState::error_active;
    }
    if (info.restarted) return LinkState::error_active;
    return current;
}

void count_error_frame(const ErrorFrameInfo& info, can::BusCounters& c) noexcept {
    if (!info.valid) return;
    ++c.rx_error_frames;
    if (info.bus_off) ++c.bus_off;
    if (info.passive) ++c.error_passive;
    if (info.warning) ++c.error_warning;
    if (info.controller_problem) ++c.controller_problems;
    if (info.lost_arbitration) ++c.lost_arbitration;
    if (info.protocol_violation) ++c.protocol_violations;
    if (info.no_ack) ++c.no_ack;
    if (info.tx_timeout) ++c.tx_errors;
}

can::LinkState apply_error_frame(const struct can_frame& f, can::LinkState current,
                                 can::BusCounters& counters) noexcept {
    const ErrorFrameInfo info = decode_error_frame(f);
    count_error_frame(info, counters);
    return next_link_state(current, info);
}

const char* link_state_name(can::LinkState s) noexcept {
    switch (s) {
        case can::LinkState::error_active: return "error_active";
        case can::LinkState::error_warning: return "error_warning";
        case can::LinkState::error_passive: return "error_passive";
        case can::LinkState::bus_off: return "bus_off";
        case can::LinkState::down: return "down";
    }
    return "unknown";
}

}  // namespace ddmr::socketcan
