// SocketCanBus on a real CAN stack (vcan). Skipped where there is none (this build host: no
// AF_CAN); run for real with `tests/hil/can-run -- build/tests/socketcan/socketcan_vcan_test`
// (native vcan0 or User-Mode Linux). Interface: $CAN_RUN_IFACE, default vcan0.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <string>

#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/socketcan/link_control.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"

using ddmr::can::CanFrame;
using ddmr::can::RecvResult;
using ddmr::can::SendResult;
using namespace ddmr::socketcan;

namespace {

std::string iface() {
    const char* e = std::getenv("CAN_RUN_IFACE");
    return e != nullptr && *e != '\0' ? e : "vcan0";
}

bool have_can_stack() {
    const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) return false;
    ::close(fd);
    return true;
}

std::int64_t mono_ns() { return ddmr::linux_clock::monotonic_now_ns(); }

CanFrame frame(std::uint32_t id, std::uint8_t dlc, std::uint8_t fill) {
    CanFrame f;
    f.id = id;
    f.dlc = dlc;
    for (int i = 0; i < dlc; ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
    return f;
}

// Waits (bounded) for the next frame.
RecvResult receive_within(SocketCanBus& bus, CanFrame& out, int ms) {
    for (int i = 0; i < ms * 10; ++i) {
        const RecvResult r = bus.receive(out);
        if (r != RecvResult::empty) return r;
        ::usleep(100);
    }
    return RecvResult::empty;
}

#define REQUIRE_VCAN()                                                                       \
    do {                                                                                     \
        if (!have_can_stack()) GTEST_SKIP() << "no AF_CAN on this kernel (run via can-run)"; \
    } while (0)

}  // namespace

TEST(Vcan, LinkKindIsVirtual) {
    REQUIRE_VCAN();
    const auto kind = link_kind(iface());
    ASSERT_TRUE(kind.has_value()) << iface() << " missing";
    EXPECT_TRUE(is_virtual_link_kind(*kind)) << *kind;
    EXPECT_TRUE(make_link_control(iface(), false)->is_virtual());
}

TEST(Vcan, FiltersPassExactlyTheGivenIdsWithTimestamps) {
    REQUIRE_VCAN();
    const std::uint32_t ids[] = {0x021, 0x009, 0x12345 | kExtendedId};
    SocketCanBus rx(iface(), ids);
    SocketCanBus tx(iface(), {});

    const std::int64_t t0 = mono_ns();
    ASSERT_EQ(tx.send(frame(0x100, 8, 0x10)), SendResult::ok);  // foreign: filtered out
    ASSERT_EQ(tx.send(frame(0x021, 8, 0x20)), SendResult::ok);
    CanFrame ext = frame(0x12345, 2, 0x30);
    ext.extended = true;
    ASSERT_EQ(tx.send(ext), SendResult::ok);
    CanFrame remote = frame(0x009, 8, 0);
    remote.rtr = true;  // remote frame on a filtered id: filtered out (data frames only)
    ASSERT_EQ(tx.send(remote), SendResult::ok);
    ASSERT_EQ(tx.send(frame(0x009, 8, 0x40)), SendResult::ok);
    CanFrame ext_as_std = frame(0x021, 1, 0x50);
    ext_as_std.extended = true;  // same number, 29-bit: filtered out
    ASSERT_EQ(tx.send(ext_as_std), SendResult::ok);

    CanFrame f;
    ASSERT_EQ(receive_within(rx, f, 500), RecvResult::frame);
    EXPECT_EQ(f.id, 0x021u);
    EXPECT_FALSE(f.extended);
    EXPECT_EQ(f.dlc, 8);
    EXPECT_EQ(f.data[0], 0x20);
    EXPECT_EQ(f.data[7], 0x27);
    // kernel receive time, converted to CLOCK_MONOTONIC
    EXPECT_GE(f.timestamp_ns, t0 - 1'000'000);
    EXPECT_LE(f.timestamp_ns, mono_ns() + 1'000'000);

    ASSERT_EQ(receive_within(rx, f, 500), RecvResult::frame);
    EXPECT_EQ(f.id, 0x12345u);
    EXPECT_TRUE(f.extended);
    EXPECT_EQ(f.dlc, 2);

    ASSERT_EQ(receive_within(rx, f, 500), RecvResult::frame);
    EXPECT_EQ(f.id, 0x009u);
    EXPECT_FALSE(f.rtr);
    EXPECT_EQ(f.data[0], 0x40);

    EXPECT_EQ(receive_within(rx, f, 50), RecvResult::empty);
    EXPECT_EQ(rx.counters().rx_frames, 3u);
    EXPECT_EQ(tx.counters().tx_frames, 6u);
    EXPECT_EQ(rx.link_state(), ddmr::can::LinkState::error_active);
}

TEST(Vcan, EmptyFilterListReceivesNoDataFrames) {
    REQUIRE_VCAN();
    SocketCanBus rx(iface(), {});
    SocketCanBus tx(iface(), {});
    ASSERT_EQ(tx.send(frame(0x001, 8, 0)), SendResult::ok);
    CanFrame f;
    EXPECT_EQ(receive_within(rx, f, 50), RecvResult::empty);
}

TEST(Vcan, FullSocketQueueDropsAreCountedThroughSoRxqOvfl) {
    REQUIRE_VCAN();
    const std::uint32_t ids[] = {0x009};
    SocketCanBus rx(iface(), ids);
    const int small = 1;  // the kernel rounds up to its minimum receive buffer
    ::setsockopt(rx.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    SocketCanBus tx(iface(), {});
    int sent = 0;
    for (int i = 0; i < 2000; ++i) {
        if (tx.send(frame(0x009, 8, static_cast<std::uint8_t>(i))) == SendResult::ok) ++sent;
        else ::usleep(200);
    }
    ASSERT_GT(sent, 100);
    CanFrame f;
    int got = 0;
    while (receive_within(rx, f, 20) == RecvResult::frame) ++got;
    EXPECT_GT(got, 0);
    EXPECT_LT(got, sent);
    // The kernel stamps each frame with the drop count as it was when that frame was queued:
    // the drops after the last queued frame show with the next frame received.
    ASSERT_EQ(tx.send(frame(0x009, 8, 0xEE)), SendResult::ok);
    ASSERT_EQ(receive_within(rx, f, 500), RecvResult::frame);
    EXPECT_EQ(f.data[0], 0xEE);
    EXPECT_EQ(rx.counters().rx_overflow, static_cast<std::uint64_t>(sent - got));
}

// Batches (sendmmsg / recvmmsg): the same frames, in the same order, as the single calls, with
// the kernel's receive times; the batch stops at `max` and says whether the queue ran dry.
TEST(Vcan, BatchesSendAndReceiveInOrderWithTimestamps) {
    REQUIRE_VCAN();
    const std::uint32_t ids[] = {0x181, 0x182, 0x183};
    SocketCanBus rx(iface(), ids);
    SocketCanBus tx(iface(), {});
    const std::int64_t t0 = mono_ns();
    CanFrame out[5] = {frame(0x181, 8, 0x10), frame(0x182, 4, 0x20), frame(0x100, 8, 0x30),  // 0x100: filtered
                       frame(0x183, 0, 0), frame(0x181, 8, 0x50)};
    ASSERT_EQ(tx.send_batch(out, 5), 5u);
    EXPECT_EQ(tx.counters().tx_frames, 5u);
    ::usleep(20'000);

    CanFrame in[8];
    RecvResult end = RecvResult::error;
    // max 3 of the 4 queued: stops at max, more may wait
    ASSERT_EQ(rx.receive_batch(in, 3, end), 3u);
    EXPECT_EQ(end, RecvResult::frame);
    EXPECT_EQ(in[0].id, 0x181u);
    EXPECT_EQ(in[0].data[7], 0x17);
    EXPECT_EQ(in[1].id, 0x182u);
    EXPECT_EQ(in[1].dlc, 4);
    EXPECT_EQ(in[1].data[3], 0x23);
    EXPECT_EQ(in[2].id, 0x183u);
    EXPECT_EQ(in[2].dlc, 0);
    for (int i = 0; i < 3; ++i) {
        EXPECT_GE(in[i].timestamp_ns, t0 - 1'000'000) << i;
        EXPECT_LE(in[i].timestamp_ns, mono_ns()) << i;
    }
    EXPECT_LE(in[0].timestamp_ns, in[1].timestamp_ns);
    EXPECT_LE(in[1].timestamp_ns, in[2].timestamp_ns);
    // the rest: one frame, then the queue ran dry
    ASSERT_EQ(rx.receive_batch(in, 8, end), 1u);
    EXPECT_EQ(end, RecvResult::empty);
    EXPECT_EQ(in[0].id, 0x181u);
    EXPECT_EQ(in[0].data[0], 0x50);
    ASSERT_EQ(rx.receive_batch(in, 8, end), 0u);
    EXPECT_EQ(end, RecvResult::empty);
    EXPECT_EQ(rx.counters().rx_frames, 4u);
}

TEST(Vcan, BatchLongerThanOneSystemCallAndDrainHelper) {
    REQUIRE_VCAN();
    const std::uint32_t ids[] = {0x009};
    SocketCanBus rx(iface(), ids);
    SocketCanBus tx(iface(), {});
    constexpr int kN = 70;  // > 2 × kBatchFrames
    CanFrame out[kN];
    for (int i = 0; i < kN; ++i) out[i] = frame(0x009, 1, static_cast<std::uint8_t>(i));
    ASSERT_EQ(tx.send_batch(out, kN), static_cast<std::size_t>(kN));
    ::usleep(20'000);
    int expect = 0;
    bool in_order = true;
    // at most 64 messages: the remaining 6 stay queued
    const std::size_t n = ddmr::can::drain_frames(rx, 64, [&](const CanFrame& f) {
        in_order = in_order && f.data[0] == expect;
        ++expect;
    });
    EXPECT_EQ(n, 64u);
    EXPECT_TRUE(in_order);
    const std::size_t rest = ddmr::can::drain_frames(rx, 1000, [&](const CanFrame& f) {
        in_order = in_order && f.data[0] == expect;
        ++expect;
    });
    EXPECT_EQ(rest, 6u);
    EXPECT_TRUE(in_order);
}

TEST(Vcan, BatchSkipsAnUnsendableFrameAndSendsTheRest) {
    REQUIRE_VCAN();
    const std::uint32_t ids[] = {0x001, 0x002};
    SocketCanBus rx(iface(), ids);
    SocketCanBus tx(iface(), {});
    CanFrame bad = frame(0x800, 8, 0);  // above 0x7FF without the extended flag
    const CanFrame out[3] = {frame(0x001, 2, 1), bad, frame(0x002, 2, 2)};
    EXPECT_EQ(tx.send_batch(out, 3), 2u);
    EXPECT_EQ(tx.counters().tx_frames, 2u);
    EXPECT_EQ(tx.counters().tx_errors, 1u);
    ::usleep(20'000);
    CanFrame in[4];
    RecvResult end = RecvResult::error;
    ASSERT_EQ(rx.receive_batch(in, 4, end), 2u);
    EXPECT_EQ(in[0].id, 0x001u);
    EXPECT_EQ(in[1].id, 0x002u);
}

TEST(Vcan, NoKernelTimestampsWhenNotAskedFor) {
    REQUIRE_VCAN();
    const std::uint32_t ids[] = {0x001};
    SocketCanBus rx(iface(), ids, RxTimestamps::none);
    SocketCanBus tx(iface(), {});
    ASSERT_EQ(tx.send(frame(0x001, 1, 7)), SendResult::ok);
    ::usleep(20'000);
    CanFrame in[2];
    RecvResult end = RecvResult::error;
    ASSERT_EQ(rx.receive_batch(in, 2, end), 1u);
    EXPECT_EQ(in[0].timestamp_ns, 0);
    EXPECT_EQ(in[0].data[0], 7);
}
