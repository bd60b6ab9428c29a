// ddmr/can/fake_bus.hpp — a CanBus with no kernel behind it, for unit tests.
//
// Frames pushed with inject() are returned by receive() in order; frames the code under test
// sends are kept in sent() (fixed capacity; oldest dropped first, counted). An optional
// responder is called on every send, so a test can script a peer (e.g. answer an SDO request).
// Fixed-size storage: constructing it allocates nothing, and neither does any call, so it can
// stand in during zero-allocation tests.
#pragma once

#include <array>
#include <cstddef>

#include "ddmr/can/bus.hpp"

namespace ddmr::can {

class FakeBus : public CanBus {
public:
    static constexpr std::size_t kCapacity = 4096;
    using Responder = void (*)(FakeBus& bus, const CanFrame& sent, void* user);

    SendResult send(const CanFrame& frame) noexcept override {
        if (fail_sends_ > 0) {
            --fail_sends_;
            ++counters_.tx_queue_full;
            return SendResult::queue_full;
        }
        if (sent_count_ == kCapacity) {
            // keep the newest: shift window by dropping the oldest
            for (std::size_t i = 1; i < kCapacity; ++i) sent_[i - 1] = sent_[i];
            --sent_count_;
            ++sent_dropped_;
        }
        sent_[sent_count_++] = frame;
        ++counters_.tx_frames;
        if (responder_ != nullptr) responder_(*this, frame, responder_user_);
        return SendResult::ok;
    }

    RecvResult receive(CanFrame& out) noexcept override {
        if (rx_head_ == rx_tail_) return RecvResult::empty;
        out = rx_[rx_head_ % kCapacity];
        ++rx_head_;
        ++counters_.rx_frames;
        return RecvResult::frame;
    }

    LinkState link_state() const noexcept override { return state_; }
    const BusCounters& counters() const noexcept override { return counters_; }

    // --- test control ---
    bool inject(const CanFrame& f) noexcept {
        if (rx_tail_ - rx_head_ >= kCapacity) return false;
        rx_[rx_tail_ % kCapacity] = f;
        ++rx_tail_;
        return true;
    }
    std::size_t pending_rx() const noexcept { return rx_tail_ - rx_head_; }
    void set_link_state(LinkState s) noexcept { state_ = s; }
    void fail_next_sends(int n) noexcept { fail_sends_ = n; }
    void set_responder(Responder r, void* user) noexcept {
        responder_ = r;
        responder_user_ = user;
    }
    std::size_t sent_count() const noexcept { return sent_count_; }
    const CanFrame& sent(std::size_t i) const noexcept { return sent_[i]; }
    void clear_sent() noexcept { sent_count_ = 0; }
    BusCounters& mutable_counters() noexcept { return counters_; }

private:
    std::array<CanFrame, kCapacity> sent_{};
    std::size_t sent_count_ = 0;
    std::size_t sent_dropped_ = 0;
    std::array<CanFrame, kCapacity> rx_{};
    std::size_t rx_head_ = 0;
    std::size_t rx_tail_ = 0;
    LinkState state_ = LinkState::error_active;
    BusCounters counters_{};
    int fail_sends_ = 0;
    Responder responder_ = nullptr;
    void* responder_user_ = nullptr;
};

}  // namespace ddmr::can
