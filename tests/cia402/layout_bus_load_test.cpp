// PDO layouts derived from the configuration, per-channel addressing, and the bus-load figures
// (worked out by hand from docs/can-protocols.md §3: 55 + 10·s bits per 11-bit frame).
#include <gtest/gtest.h>

#include "ddmr/cia402/driver.hpp"
#include "ddmr/cia402/layout.hpp"

namespace ddmr::cia402 {
namespace {

Cia402Config zlac() {
    Cia402Config c;
    c.wheel[0] = {1, 1, +1};  // right = channel 1 = :02
    c.wheel[1] = {1, 0, -1};  // left  = channel 0 = :01
    c.addressing = Addressing::subindex;
    c.shared_objects = kSharedControlword | kSharedStatusword | kSharedModeOfOperation;
    c.mode = OperationMode::profile_torque;
    c.tpdo_inhibit_100us = 20;  // 2 ms → at most 500 TPDOs/s each
    c.torque_unit = TorqueUnit::current;
    c.torque_constant_nm_per_a = 1.0;
    return c;
}

TEST(Addressing, OffsetStyleAddsK0x800) {
    Cia402Config c;
    c.wheel[0] = {1, 0, 1};
    c.wheel[1] = {1, 1, 1};
    const ObjectAddress a0 = object_address(c, 0, 0x6071, 0);
    const ObjectAddress a1 = object_address(c, 1, 0x6071, 0);
    EXPECT_EQ(a0.index, 0x6071);
    EXPECT_EQ(a0.sub, 0);
    EXPECT_EQ(a1.index, 0x6871);
    EXPECT_EQ(a1.sub, 0);
}

TEST(Addressing, SubindexStyleUsesChannelPlusOneAndSharedObjectsSubZero) {
    const Cia402Config c = zlac();
    EXPECT_EQ(object_address(c, 0, 0x6064, 0).sub, 2);  // right on :02
    EXPECT_EQ(object_address(c, 1, 0x6064, 0).sub, 1);  // left on :01
    EXPECT_EQ(object_address(c, 0, 0x6064, 0).index, 0x6064);
    const ObjectAddress cw = object_address(c, 1, 0x6040, kSharedControlword);
    EXPECT_EQ(cw.index, 0x6040);
    EXPECT_EQ(cw.sub, 0);
}

TEST(Layout, OneNodePerWheel) {
    Layout l;
    ASSERT_TRUE(build_layout(Cia402Config{}, l));
    ASSERT_EQ(l.node_count, 2);
    for (int n = 0; n < 2; ++n) {
        const NodeLayout& nl = l.node[n];
        EXPECT_EQ(nl.node_id, n + 1);
        EXPECT_EQ(nl.wheel_mask, 1 << n);
        ASSERT_EQ(nl.rpdo_count, 1);
        ASSERT_EQ(nl.rpdo[0].count, 2);
        EXPECT_EQ(nl.rpdo[0].entry[0].encoded(), 0x60400010u);
        EXPECT_EQ(nl.rpdo[0].entry[1].encoded(), 0x60710010u);
        ASSERT_EQ(nl.tpdo_count, 2);
        EXPECT_EQ(nl.tpdo[0].entry[0].encoded(), 0x60640020u);
        EXPECT_EQ(nl.tpdo[0].entry[1].encoded(), 0x606C0020u);
        EXPECT_EQ(nl.tpdo[0].dlc(), 8);
        EXPECT_EQ(nl.tpdo[1].entry[0].encoded(), 0x60410010u);
        EXPECT_EQ(nl.tpdo[1].entry[1].encoded(), 0x60770010u);
        EXPECT_EQ(nl.tpdo[1].dlc(), 4);
    }
}

TEST(Layout, DualChannelOffsetStyleNothingShared) {
    Cia402Config c;
    c.wheel[0] = {3, 0, 1};
    c.wheel[1] = {3, 1, -1};
    Layout l;
    ASSERT_TRUE(build_layout(c, l));
    ASSERT_EQ(l.node_count, 1);
    const NodeLayout& nl = l.node[0];
    EXPECT_EQ(nl.wheel_mask, 3);
    ASSERT_EQ(nl.rpdo_count, 1);
    ASSERT_EQ(nl.rpdo[0].count, 4);
    EXPECT_EQ(nl.rpdo[0].entry[0].encoded(), 0x60400010u);
    EXPECT_EQ(nl.rpdo[0].entry[1].encoded(), 0x60710010u);
    EXPECT_EQ(nl.rpdo[0].entry[2].encoded(), 0x68400010u);
    EXPECT_EQ(nl.rpdo[0].entry[3].encoded(), 0x68710010u);
    ASSERT_EQ(nl.tpdo_count, 3);
    EXPECT_EQ(nl.tpdo[0].entry[0].encoded(), 0x60640020u);
    EXPECT_EQ(nl.tpdo[1].entry[0].encoded(), 0x68640020u);
    EXPECT_EQ(nl.tpdo[1].entry[1].encoded(), 0x686C0020u);
    ASSERT_EQ(nl.tpdo[2].count, 4);
    EXPECT_EQ(nl.tpdo[2].entry[2].encoded(), 0x68410010u);
    EXPECT_EQ(nl.tpdo[2].entry[3].encoded(), 0x68770010u);
}

TEST(Layout, DualChannelSubindexStyleWithSharedWords) {
    Layout l;
    ASSERT_TRUE(build_layout(zlac(), l));
    ASSERT_EQ(l.node_count, 1);
    const NodeLayout& nl = l.node[0];
    ASSERT_EQ(nl.rpdo_count, 1);
    ASSERT_EQ(nl.rpdo[0].count, 3);
    EXPECT_EQ(nl.rpdo[0].entry[0].encoded(), 0x60400010u);
    EXPECT_EQ(nl.rpdo[0].entry[0].wheel_mask, 3);
    EXPECT_EQ(nl.rpdo[0].entry[1].encoded(), 0x60710210u);  // right :02
    EXPECT_EQ(nl.rpdo[0].entry[2].encoded(), 0x60710110u);  // left :01
    ASSERT_EQ(nl.tpdo_count, 3);
    EXPECT_EQ(nl.tpdo[0].entry[0].encoded(), 0x60640220u);
    EXPECT_EQ(nl.tpdo[0].entry[1].encoded(), 0x606C0220u);
    EXPECT_EQ(nl.tpdo[1].entry[0].encoded(), 0x60640120u);
    EXPECT_EQ(nl.tpdo[1].entry[1].encoded(), 0x606C0120u);
    ASSERT_EQ(nl.tpdo[2].count, 3);
    EXPECT_EQ(nl.tpdo[2].entry[0].encoded(), 0x60410010u);
    EXPECT_EQ(nl.tpdo[2].entry[1].encoded(), 0x60770210u);
    EXPECT_EQ(nl.tpdo[2].entry[2].encoded(), 0x60770110u);
    EXPECT_EQ(nl.tpdo[2].dlc(), 6);
}

TEST(Layout, WithoutTorqueFeedback) {
    Cia402Config c;
    c.torque_feedback = false;
    Layout l;
    ASSERT_TRUE(build_layout(c, l));
    ASSERT_EQ(l.node[0].tpdo_count, 2);
    EXPECT_EQ(l.node[0].tpdo[1].count, 1);
    EXPECT_EQ(l.node[0].tpdo[1].dlc(), 2);
}

// Per cycle per node: RPDO 4 B (95 bits) + TPDO 8 B (135) + TPDO 4 B (95) = 325 bits;
// two nodes 650 + SYNC (DLC 0, 55) = 705 bits per cycle; heartbeats 2 × 65 bits × 10/s of the
// drives + 65 bits × 10/s of the host (host_heartbeat_ms 100).
TEST(BusLoad, DefaultCstTwoNodes) {
    const Cia402Config c;
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(c, 1000.0),
                     705.0 * 1000 + 1300.0 + 650.0);  // 706,950 bit/s: 70.7 % of 1 Mbit/s
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(c, 500.0), 705.0 * 500 + 1300.0 + 650.0);
    Cia402Config quiet = c;  // no host heartbeat: no consumer either
    quiet.host_heartbeat_ms = 0;
    quiet.drive_heartbeat_consumer_ms = 0;
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(quiet, 1000.0), 705.0 * 1000 + 1300.0);
    Cia402Config fast = c;  // host heartbeat every 20 ms: 65 × 50
    fast.host_heartbeat_ms = 20;
    fast.drive_heartbeat_consumer_ms = 60;
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(fast, 1000.0), 705.0 * 1000 + 1300.0 + 3250.0);
}

// Dual node, nothing shared: RPDO 8 B (135) + 3 TPDOs of 8 B (405) + SYNC 55 = 595 bits/cycle.
TEST(BusLoad, CstDualChannel) {
    Cia402Config c;
    c.wheel[0] = {1, 0, 1};
    c.wheel[1] = {1, 1, -1};
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(c, 1000.0), 595.0 * 1000 + 650.0 + 650.0);  // + host heartbeat
}

// ZLAC-style profile torque: RPDO 6 B (115) per cycle; TPDOs 8 B, 8 B, 6 B (385 bits) at most
// every inhibit time (2 ms → 500/s); no SYNC; one heartbeat node + the host's. At 500 Hz:
// 251,300 bit/s = 50.3 % of 500 kbit/s.
TEST(BusLoad, ProfileTorqueDualChannelZlac) {
    const Cia402Config c = zlac();
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(c, 500.0), 115.0 * 500 + 385.0 * 500 + 650.0 + 650.0);
    // Without inhibit time: event-driven TPDOs assumed once per cycle.
    Cia402Config d = c;
    d.tpdo_inhibit_100us = 0;
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(d, 250.0), 500.0 * 250 + 650.0 + 650.0);
    // An event timer faster than the loop dominates.
    d.tpdo_event_timer_ms = 1;
    EXPECT_DOUBLE_EQ(cia402_bus_load_bits_per_s(d, 250.0), 115.0 * 250 + 385.0 * 1000 + 650.0 + 650.0);
}

TEST(BusLoad, InvalidRateGivesZero) { EXPECT_EQ(cia402_bus_load_bits_per_s(Cia402Config{}, 0.0), 0.0); }

}  // namespace
}  // namespace ddmr::cia402
