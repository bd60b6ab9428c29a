// The socket edge without a kernel CAN stack: frame conversion, control-message parsing on a
// hand-built msghdr, and the open failure this host gives (no AF_CAN) or UML gives (no such
// interface), both with a message naming the interface.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>

#include <cstring>
#include <ctime>
#include <string>

#include "ddmr/socketcan/link_control.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"

using ddmr::can::CanFrame;
using namespace ddmr::socketcan;

TEST(SocketEdge, StandardDataFrameToKernel) {
    CanFrame f;
    f.id = 0x02E;
    f.dlc = 4;
    const std::uint8_t d[4] = {0x00, 0x00, 0xC0, 0x3F};
    std::memcpy(f.data, d, 4);
    can_frame k;
    ASSERT_TRUE(to_kernel_frame(f, k));
    EXPECT_EQ(k.can_id, 0x02Eu);
    EXPECT_EQ(k.can_dlc, 4);
    EXPECT_EQ(std::memcmp(k.data, d, 4), 0);
}

TEST(SocketEdge, ExtendedAndRemoteFlagsToKernel) {
    CanFrame f;
    f.id = 0x1ABCDE;
    f.extended = true;
    f.dlc = 0;
    can_frame k;
    ASSERT_TRUE(to_kernel_frame(f, k));
    EXPECT_EQ(k.can_id, 0x1ABCDEu | CAN_EFF_FLAG);
    CanFrame r;
    r.id = 0x029;
    r.rtr = true;
    r.dlc = 8;
    ASSERT_TRUE(to_kernel_frame(r, k));
    EXPECT_EQ(k.can_id, 0x029u | CAN_RTR_FLAG);
    EXPECT_EQ(k.can_dlc, 8);
}

TEST(SocketEdge, UnsendableFramesAreRefused) {
    can_frame k;
    CanFrame f;
    f.dlc = 9;
    EXPECT_FALSE(to_kernel_frame(f, k));
    f.dlc = 0;
    f.id = 0x800;  // 12 bits in an 11-bit frame
    EXPECT_FALSE(to_kernel_frame(f, k));
    f.extended = true;
    f.id = 0x20000000;
    EXPECT_FALSE(to_kernel_frame(f, k));
}

TEST(SocketEdge, KernelFrameToCanFrame) {
    can_frame k{};
    k.can_id = 0x009;
    k.can_dlc = 8;
    const std::uint8_t d[8] = {0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x20, 0xC0};
    std::memcpy(k.data, d, 8);
    const CanFrame f = from_kernel_frame(k);
    EXPECT_EQ(f.id, 0x009u);
    EXPECT_EQ(f.dlc, 8);
    EXPECT_FALSE(f.extended);
    EXPECT_FALSE(f.rtr);
    EXPECT_EQ(std::memcmp(f.data, d, 8), 0);
    EXPECT_EQ(f.timestamp_ns, 0);
    k.can_id = 0x12345678u | CAN_EFF_FLAG;
    EXPECT_EQ(from_kernel_frame(k).id, 0x12345678u);
    EXPECT_TRUE(from_kernel_frame(k).extended);
}

TEST(SocketEdge, ControlMessagesGiveTimestampAndDropCount) {
    alignas(cmsghdr) unsigned char buf[kRxControlBytes] = {};
    msghdr msg{};
    msg.msg_control = buf;
    msg.msg_controllen = sizeof buf;
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_TIMESTAMPNS;
    c->cmsg_len = CMSG_LEN(sizeof(timespec));
    const timespec ts{1'700'000'000, 123'456'789};
    std::memcpy(CMSG_DATA(c), &ts, sizeof ts);
    c = CMSG_NXTHDR(&msg, c);
    ASSERT_NE(c, nullptr);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SO_RXQ_OVFL;
    c->cmsg_len = CMSG_LEN(sizeof(std::uint32_t));
    const std::uint32_t dropped = 42;
    std::memcpy(CMSG_DATA(c), &dropped, sizeof dropped);

    const RxControl r = parse_rx_control(msg);
    EXPECT_TRUE(r.has_timestamp);
    EXPECT_EQ(r.timestamp_realtime_ns, 1'700'000'000'123'456'789LL);
    EXPECT_TRUE(r.has_overflow);
    EXPECT_EQ(r.overflow_total, 42u);
}

TEST(SocketEdge, NoControlMessagesGiveNothing) {
    msghdr msg{};
    const RxControl r = parse_rx_control(msg);
    EXPECT_FALSE(r.has_timestamp);
    EXPECT_FALSE(r.has_overflow);
}

TEST(SocketEdge, OpeningAMissingInterfaceFailsWithAClearMessage) {
    try {
        SocketCanBus bus("ddmrnocan0", {});
        FAIL() << "opened a CAN interface that does not exist";
    } catch (const SocketCanError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("ddmrnocan0: "), std::string::npos) << m;
        // This host: no AF_CAN at all. Inside UML (CAN modules loaded): no such interface.
        EXPECT_TRUE(m.find("AF_CAN not supported by this kernel") != std::string::npos ||
                    m.find("no such CAN interface") != std::string::npos)
            << m;
    }
}

TEST(SocketEdge, InterfaceNamesAreChecked) {
    EXPECT_THROW(SocketCanBus("", {}), SocketCanError);
    try {
        SocketCanBus bus("a_name_far_too_long0", {});
        FAIL();
    } catch (const SocketCanError& e) {
        EXPECT_NE(std::string(e.what()).find("invalid CAN interface name"), std::string::npos) << e.what();
    }
}

TEST(LinkControl, VirtualConfigGetsTheNoOp) {
    auto l = make_link_control("ddmrnocan0", true);
    EXPECT_TRUE(l->is_virtual());
    l->configure(LinkSettings{500'000, 100});  // nothing to do, no throw
    EXPECT_EQ(l->query_state(), ddmr::can::LinkState::error_active);
    EXPECT_TRUE(l->restart());
}

TEST(LinkControl, LinkKindOfLoopbackAndOfAMissingInterface) {
    const auto lo = link_kind("lo");
    if (!lo) GTEST_SKIP() << "rtnetlink not available here";
    EXPECT_EQ(*lo, "");  // lo has no IFLA_INFO_KIND
    EXPECT_FALSE(link_kind("ddmrnocan0").has_value());
    EXPECT_TRUE(is_virtual_link_kind("vcan"));
    EXPECT_TRUE(is_virtual_link_kind("vxcan"));
    EXPECT_FALSE(is_virtual_link_kind("can"));
}

TEST(LinkControl, RealLinkQueryOfAMissingInterfaceReportsDown) {
    LibSocketCanLinkControl l("ddmrnocan0");
    EXPECT_FALSE(l.is_virtual());
    EXPECT_EQ(l.query_state(), ddmr::can::LinkState::down);
    EXPECT_THROW(l.configure(LinkSettings{1'000'000, 100}), SocketCanError);
}

// The realtime → monotonic offset for kernel receive stamps, from hand-made clock readings
// (monotonic, realtime, monotonic; the true offset here is 1,000,000,000,000 ns).
TEST(RealtimeOffsetFilter, MidpointOfATightReading) {
    RealtimeOffsetFilter f;
    // gap 100 ns, realtime read at the midpoint: offset exact
    EXPECT_EQ(f.update(5'000'000, 1'000'005'000'050, 5'000'100), 1'000'000'000'000);
    EXPECT_EQ(f.reused(), 0u);
}

TEST(RealtimeOffsetFilter, APreemptedReadingIsReplacedByTheLastTightOne) {
    RealtimeOffsetFilter f;
    EXPECT_EQ(f.update(5'000'000, 1'000'005'000'050, 5'000'100), 1'000'000'000'000);
    // preempted for 2 ms after the first monotonic read: realtime and the second monotonic are
    // 2 ms later; the midpoint would be 1 ms off
    const std::int64_t m1 = 10'000'000, rt = 1'000'012'000'050, m2 = 12'000'100;
    EXPECT_EQ(f.update(m1, rt, m2), 1'000'000'000'000);
    EXPECT_EQ(f.reused(), 1u);
    // a gap within twice the tightest + 20 us counts as tight: taken (and becomes the reference)
    EXPECT_EQ(f.update(20'000'000, 1'000'020'010'000, 20'020'000), 1'000'000'000'000);
    EXPECT_EQ(f.reused(), 1u);
}

TEST(RealtimeOffsetFilter, ANoLongerRecentTightOffsetIsNotReused) {
    RealtimeOffsetFilter f;
    EXPECT_EQ(f.update(0, 1'000'000'000'050, 100), 1'000'000'000'000);
    // 2 s later, preempted (1 ms gap), and the realtime clock was stepped by +5 ms meanwhile:
    // the old offset is too old to trust, the loose reading is used (5 ms + 0.5 ms off midpoint)
    const std::int64_t m1 = 2'000'000'000, m2 = 2'001'000'000;
    const std::int64_t rt = m1 + 1'000'000'000'000 + 5'000'000;  // read right after m1
    EXPECT_EQ(f.update(m1, rt, m2), rt - (m1 + 500'000));
    EXPECT_EQ(f.reused(), 0u);
}
