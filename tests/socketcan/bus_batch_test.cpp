// The CanBus batch calls' default behaviour (fakes, loopback) and drain_frames(): the same
// frames, order and counting as the single calls, bounded by the message limit.
#include <gtest/gtest.h>

#include "ddmr/can/bus.hpp"
#include "ddmr/can/fake_bus.hpp"

using ddmr::can::CanBus;
using ddmr::can::CanFrame;
using ddmr::can::FakeBus;
using ddmr::can::RecvResult;

namespace {

CanFrame frame(std::uint32_t id, std::uint8_t b0) {
    CanFrame f;
    f.id = id;
    f.dlc = 1;
    f.data[0] = b0;
    return f;
}

// A bus whose queue holds data frames and error frames, in order (error frames are accounted,
// never returned), to check that batches skip them and count them against the limit.
class MixedBus final : public CanBus {
public:
    ddmr::can::SendResult send(const CanFrame&) noexcept override { return ddmr::can::SendResult::ok; }
    RecvResult receive(CanFrame& out) noexcept override {
        if (i_ >= n_) return RecvResult::empty;
        const Item& it = q_[i_++];
        if (it.error_frame) {
            ++errors_;
            return RecvResult::error_frame;
        }
        out = it.f;
        return RecvResult::frame;
    }
    ddmr::can::LinkState link_state() const noexcept override { return ddmr::can::LinkState::error_active; }
    const ddmr::can::BusCounters& counters() const noexcept override { return c_; }
    void push(const CanFrame& f) { q_[n_++] = Item{false, f}; }
    void push_error_frame() { q_[n_++] = Item{true, CanFrame{}}; }
    int errors_ = 0;
    int left() const { return n_ - i_; }

private:
    struct Item {
        bool error_frame;
        CanFrame f;
    };
    Item q_[128]{};
    int n_ = 0, i_ = 0;
    ddmr::can::BusCounters c_{};
};

}  // namespace

TEST(BusBatch, DefaultSendBatchSendsEveryFrameAndSkipsARefusedOne) {
    FakeBus bus;
    const CanFrame out[3] = {frame(1, 1), frame(2, 2), frame(3, 3)};
    bus.fail_next_sends(1);  // the first is refused (queue full): the others still go
    EXPECT_EQ(bus.send_batch(out, 3), 2u);
    ASSERT_EQ(bus.sent_count(), 2u);
    EXPECT_EQ(bus.sent(0).id, 2u);
    EXPECT_EQ(bus.sent(1).id, 3u);
    EXPECT_EQ(bus.counters().tx_queue_full, 1u);
}

TEST(BusBatch, DefaultReceiveBatchStopsAtMaxOrWhenEmpty) {
    FakeBus bus;
    for (std::uint8_t i = 0; i < 5; ++i) bus.inject(frame(0x10, i));
    CanFrame in[8];
    RecvResult end = RecvResult::error;
    ASSERT_EQ(bus.receive_batch(in, 3, end), 3u);
    EXPECT_EQ(end, RecvResult::frame);
    EXPECT_EQ(in[2].data[0], 2);
    ASSERT_EQ(bus.receive_batch(in, 8, end), 2u);
    EXPECT_EQ(end, RecvResult::empty);
    EXPECT_EQ(in[0].data[0], 3);
    EXPECT_EQ(in[1].data[0], 4);
}

TEST(BusBatch, ErrorFramesAreSkippedButCountAgainstTheLimit) {
    MixedBus bus;
    bus.push(frame(1, 0));
    bus.push_error_frame();
    bus.push(frame(2, 0));
    bus.push_error_frame();
    bus.push(frame(3, 0));
    CanFrame in[8];
    RecvResult end = RecvResult::error;
    ASSERT_EQ(bus.receive_batch(in, 4, end), 2u);  // 4 messages: 2 frames, 2 error frames
    EXPECT_EQ(end, RecvResult::frame);
    EXPECT_EQ(in[0].id, 1u);
    EXPECT_EQ(in[1].id, 2u);
    EXPECT_EQ(bus.errors_, 2);
    EXPECT_EQ(bus.left(), 1);
}

TEST(BusBatch, DrainFramesIsBoundedByTheMessageLimitAcrossBatches) {
    FakeBus bus;
    for (int i = 0; i < 100; ++i) bus.inject(frame(0x20, static_cast<std::uint8_t>(i)));
    int next = 0;
    bool in_order = true;
    // 70 messages: two whole batches of kBatchFrames and a part one
    EXPECT_EQ(ddmr::can::drain_frames(bus, 70, [&](const CanFrame& f) { in_order = in_order && f.data[0] == next++; }),
              70u);
    EXPECT_TRUE(in_order);
    EXPECT_EQ(bus.pending_rx(), 30u);
    EXPECT_EQ(
        ddmr::can::drain_frames(bus, 1000, [&](const CanFrame& f) { in_order = in_order && f.data[0] == next++; }),
        30u);
    EXPECT_TRUE(in_order);
    EXPECT_EQ(ddmr::can::drain_frames(bus, 0, [&](const CanFrame&) { ++next; }), 0u);
}
