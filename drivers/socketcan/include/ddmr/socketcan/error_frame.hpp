// ddmr/socketcan/error_frame.hpp — SocketCAN error frames → bus counters and link state.
//
// A raw CAN socket with CAN_RAW_ERR_FILTER set receives "error frames": struct can_frame with
// CAN_ERR_FLAG in can_id, the error classes as bits of can_id and details in data[]
// (<linux/can/error.h>). The kernel's CAN device layer emits them when the controller changes
// state (warning / passive / back to active: CAN_ERR_CRTL + data[1]), goes bus-off
// (CAN_ERR_BUSOFF), is restarted (CAN_ERR_RESTARTED), loses arbitration (CAN_ERR_LOSTARB), sees
// a protocol violation (CAN_ERR_PROT + data[2..3]), gets no ACK (CAN_ERR_ACK), and, on newer
// kernels, with the TX/RX error counters (CAN_ERR_CNT + data[6..7]).
//
// Everything here is a pure function of the frame (and of the current state): no socket, no
// kernel CAN needed, so it is unit-tested on hand-built frames. SocketCanBus calls
// apply_error_frame() for every error frame it receives. All functions: noexcept, O(1), no
// allocation, callable on the hot path.
//
// State rules (next_link_state):
//   - bus-off (CAN_ERR_BUSOFF) wins over everything in the same frame;
//   - bus_off and down are sticky: only CAN_ERR_RESTARTED or CAN_ERR_CRTL_ACTIVE leave them;
//   - a controller-state report sets the state: passive (RX or TX) > warning (RX or TX) > active;
//   - without a controller-state report, the error counters (CAN_ERR_CNT) decide, with the
//     thresholds of <linux/can/error.h>: ≥ 128 passive, ≥ 96 warning, else active;
//   - any other error frame (arbitration, protocol, ACK) leaves the state as it is.
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "ddmr/can/bus.hpp"

namespace ddmr::socketcan {

// What one error frame says, field by field. `valid` is false for a frame without CAN_ERR_FLAG
// (then every other field is false / 0).
struct ErrorFrameInfo {
    bool valid = false;
    bool tx_timeout = false;                // CAN_ERR_TX_TIMEOUT
    bool lost_arbitration = false;          // CAN_ERR_LOSTARB
    std::uint8_t lost_arbitration_bit = 0;  // data[0]: bit number, 0 = unspecified
    bool controller_problem = false;        // CAN_ERR_CRTL
    bool rx_buffer_overflow = false;        // data[1] & CAN_ERR_CRTL_RX_OVERFLOW (controller, not socket)
    bool tx_buffer_overflow = false;        // data[1] & CAN_ERR_CRTL_TX_OVERFLOW
    bool warning = false;                   // data[1] & (RX_WARNING | TX_WARNING)
    bool passive = false;                   // data[1] & (RX_PASSIVE | TX_PASSIVE)
    bool back_to_active = false;            // data[1] & CAN_ERR_CRTL_ACTIVE
    bool protocol_violation = false;        // CAN_ERR_PROT
    std::uint8_t protocol_type = 0;         // data[2] (CAN_ERR_PROT_BIT, _FORM, _STUFF, ...)
    std::uint8_t protocol_location = 0;     // data[3] (CAN_ERR_PROT_LOC_*)
    bool transceiver = false;               // CAN_ERR_TRX
    std::uint8_t transceiver_status = 0;    // data[4]
    bool no_ack = false;                    // CAN_ERR_ACK
    bool bus_off = false;                   // CAN_ERR_BUSOFF
    bool bus_error = false;                 // CAN_ERR_BUSERROR
    bool restarted = false;                 // CAN_ERR_RESTARTED
    bool counters_present = false;          // CAN_ERR_CNT
    std::uint8_t tx_error_count = 0;        // data[6] when counters_present
    std::uint8_t rx_error_count = 0;        // data[7] when counters_present
};

// Decodes the error classes and details. Data bytes beyond can_dlc read as 0 (the kernel always
// sends CAN_ERR_DLC = 8).
ErrorFrameInfo decode_error_frame(const struct can_frame& f) noexcept;

// The link state after `info`, starting from `current` (rules above).
can::LinkState next_link_state(can::LinkState current, const ErrorFrameInfo& info) noexcept;

// Adds one error frame to the counters: rx_error_frames always; bus_off, error_passive,
// error_warning, controller_problems, lost_arbitration, protocol_violations, no_ack for the
// classes present; tx_errors for a TX timeout. Nothing for an invalid info.
void count_error_frame(const ErrorFrameInfo& info, can::BusCounters& counters) noexcept;

// decode + count + next state, in one call. Returns the new state.
can::LinkState apply_error_frame(const struct can_frame& f, can::LinkState current,
                                 can::BusCounters& counters) noexcept;

// "error_active", "error_warning", ... (static strings, for messages and logs).
const char* link_state_name(can::LinkState s) noexcept;

}  // namespace ddmr::socketcan
