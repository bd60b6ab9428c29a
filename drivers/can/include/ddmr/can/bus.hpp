// ddmr/can/bus.hpp — the transport a CAN driver is handed (protocol != transport).
//
// drivers/socketcan implements it on a raw SocketCAN socket; tests implement it with a fake
// that records what was sent and replays scripted frames, with no kernel CAN. Every call is
// allowed on the hot path: noexcept, no allocation, non-blocking.
#pragma once

#include <cstdint>

#include "ddmr/can/frame.hpp"

namespace ddmr::can {

enum class SendResult : std::uint8_t { ok, queue_full, error };
enum class RecvResult : std::uint8_t { frame, error_frame, empty, error };

// Link condition as decoded from error frames and the controller state.
enum class LinkState : std::uint8_t { error_active, error_warning, error_passive, bus_off, down };

struct BusCounters {
    std::uint64_t tx_frames = 0;
    std::uint64_t tx_queue_full = 0;  // ENOBUFS / EAGAIN on send
    std::uint64_t tx_errors = 0;
    std::uint64_t rx_frames = 0;
    std::uint64_t rx_error_frames = 0;
    std::uint64_t rx_overflow = 0;    // frames the kernel dropped (SO_RXQ_OVFL)
    std::uint64_t bus_off = 0;
    std::uint64_t error_passive = 0;
    std::uint64_t error_warning = 0;
    std::uint64_t controller_problems = 0;
    std::uint64_t lost_arbitration = 0;
    std::uint64_t protocol_violations = 0;
    std::uint64_t no_ack = 0;
};

class CanBus {
public:
    virtual ~CanBus() = default;
    virtual SendResult send(const CanFrame& frame) noexcept = 0;
    // Non-blocking: one frame or empty. Error frames are decoded into counters and link state
    // by the implementation and reported as error_frame (the frame itself is not returned).
    virtual RecvResult receive(CanFrame& out) noexcept = 0;
    virtual LinkState link_state() const noexcept = 0;
    virtual const BusCounters& counters() const noexcept = 0;
};

}  // namespace ddmr::can
