// ddmr/can/bus.hpp — the transport a CAN driver is handed (protocol != transport).
//
// drivers/socketcan implements it on a raw SocketCAN socket; tests implement it with a fake
// that records what was sent and replays scripted frames, with no kernel CAN. Every call is
// allowed on the hot path: noexcept, no allocation, non-blocking.
#pragma once

#include <cstddef>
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
    std::uint64_t rx_overflow = 0;  // frames the kernel dropped (SO_RXQ_OVFL)
    std::uint64_t bus_off = 0;
    std::uint64_t error_passive = 0;
    std::uint64_t error_warning = 0;
    std::uint64_t controller_problems = 0;
    std::uint64_t lost_arbitration = 0;
    std::uint64_t protocol_violations = 0;
    std::uint64_t no_ack = 0;
    std::uint64_t rx_stamp_offset_reused = 0;  // receive calls that dated frames with the last tight
                                               // realtime→monotonic offset (SocketCanBus)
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

    // Batches: the same effect as the single calls, in as few system calls as the transport
    // allows (SocketCAN: sendmmsg / recvmmsg). A cycle sends and receives a handful of frames;
    // where a system call is expensive (a virtualised or instrumented kernel) one per frame is
    // most of the cycle's I/O time. The defaults loop over the single calls (fakes, loopback).
    //
    // Sends frames[0..n) in order, as n send() calls would: a refused frame is counted by the
    // implementation and skipped, the frames after it are still sent. Returns how many went out.
    virtual std::size_t send_batch(const CanFrame* frames, std::size_t n) noexcept {
        std::size_t ok = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (send(frames[i]) == SendResult::ok) ++ok;
        return ok;
    }
    // Takes at most `max` messages off the receive queue, in order, as receive() until it is
    // empty would: frames go to out[0..returned), error frames are accounted and not returned.
    // `end`: empty (the queue was drained), error, or frame (`max` messages taken: more may wait).
    virtual std::size_t receive_batch(CanFrame* out, std::size_t max, RecvResult& end) noexcept {
        std::size_t n = 0;
        for (std::size_t i = 0; i < max; ++i) {
            const RecvResult r = receive(out[n]);
            if (r == RecvResult::empty || r == RecvResult::error) {
                end = r;
                return n;
            }
            if (r == RecvResult::frame) ++n;
        }
        end = RecvResult::frame;
        return n;
    }
};

// Frames per receive_batch / send_batch call that the callers below and SocketCanBus size for.
inline constexpr std::size_t kBatchFrames = 32;

// Drains the receive queue in batches: at most `max_messages` messages (frames and error
// frames), each data frame handed to on_frame(const CanFrame&) in order. Stops early when the
// queue is empty or the transport reports an error. Returns the number of data frames.
template <class OnFrame>
std::size_t drain_frames(CanBus& bus, std::size_t max_messages, OnFrame&& on_frame) noexcept {
    CanFrame batch[kBatchFrames];
    std::size_t frames = 0;
    while (max_messages > 0) {  // bounded: max_messages shrinks by a whole batch per pass
        const std::size_t ask = max_messages < kBatchFrames ? max_messages : kBatchFrames;
        RecvResult end = RecvResult::empty;
        const std::size_t n = bus.receive_batch(batch, ask, end);
        for (std::size_t i = 0; i < n; ++i) on_frame(static_cast<const CanFrame&>(batch[i]));
        frames += n;
        if (end != RecvResult::frame) break;
        max_messages -= ask;
    }
    return frames;
}

}  // namespace ddmr::can
