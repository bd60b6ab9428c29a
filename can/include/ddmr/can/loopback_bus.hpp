// ddmr/can/loopback_bus.hpp — two CanBus endpoints wired to each other in memory.
//
// What one end sends, the other receives, in order (fixed-capacity queues; a full queue refuses
// the send as queue_full, like a full kernel queue). No kernel, no allocation, single-threaded:
// used to run a real protocol driver against the simulated drives in one process (in-process
// HIL), where the same pair over vcan is the out-of-process HIL.
#pragma once

#include <array>
#include <cstddef>

#include "ddmr/can/bus.hpp"

namespace ddmr::can {

class LoopbackBus {
public:
    static constexpr std::size_t kCapacity = 1024;

    class End final : public CanBus {
    public:
        SendResult send(const CanFrame& f) noexcept override {
            Queue& q = peer_->rx_;
            if (q.tail - q.head >= kCapacity) {
                ++counters_.tx_queue_full;
                return SendResult::queue_full;
            }
            q.buf[q.tail % kCapacity] = f;
            ++q.tail;
            ++counters_.tx_frames;
            return SendResult::ok;
        }
        RecvResult receive(CanFrame& out) noexcept override {
            if (rx_.head == rx_.tail) return RecvResult::empty;
            out = rx_.buf[rx_.head % kCapacity];
            ++rx_.head;
            ++counters_.rx_frames;
            return RecvResult::frame;
        }
        LinkState link_state() const noexcept override { return LinkState::error_active; }
        const BusCounters& counters() const noexcept override { return counters_; }
        std::size_t pending() const noexcept { return rx_.tail - rx_.head; }

    private:
        friend class LoopbackBus;
        struct Queue {
            std::array<CanFrame, kCapacity> buf{};
            std::size_t head = 0, tail = 0;
        };
        Queue rx_;
        End* peer_ = nullptr;
        BusCounters counters_{};
    };

    LoopbackBus() {
        a_.peer_ = &b_;
        b_.peer_ = &a_;
    }
    LoopbackBus(const LoopbackBus&) = delete;
    LoopbackBus& operator=(const LoopbackBus&) = delete;

    End& host() noexcept { return a_; }
    End& drives() noexcept { return b_; }

private:
    End a_, b_;
};

}  // namespace ddmr::can
