// Error frames built by hand from <linux/can/error.h> constants, the way the kernel's CAN device
// layer builds them (can_change_state, can_bus_off, can_restart), decoded without kernel CAN.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>

#include "ddmr/socketcan/error_frame.hpp"

using ddmr::can::BusCounters;
using ddmr::can::LinkState;
using namespace ddmr::socketcan;

namespace {
can_frame err(canid_t classes, std::initializer_list<std::pair<int, std::uint8_t>> bytes = {}) {
    can_frame f{};
    f.can_id = CAN_ERR_FLAG | classes;
    f.can_dlc = CAN_ERR_DLC;
    for (auto [i, v] : bytes) f.data[i] = v;
    return f;
}
}  // namespace

TEST(ErrorFrame, BusOffSetsBusOffAndCountsIt) {
    BusCounters c;
    const LinkState s = apply_error_frame(err(CAN_ERR_BUSOFF), LinkState::error_passive, c);
    EXPECT_EQ(s, LinkState::bus_off);
    EXPECT_EQ(c.bus_off, 1u);
    EXPECT_EQ(c.rx_error_frames, 1u);
}

TEST(ErrorFrame, ControllerTxPassiveSetsErrorPassive) {
    BusCounters c;
    const auto f = err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_PASSIVE}});
    EXPECT_EQ(apply_error_frame(f, LinkState::error_active, c), LinkState::error_passive);
    EXPECT_EQ(c.error_passive, 1u);
    EXPECT_EQ(c.controller_problems, 1u);
    EXPECT_EQ(c.error_warning, 0u);
}

TEST(ErrorFrame, ControllerRxWarningSetsErrorWarning) {
    BusCounters c;
    const auto f = err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_WARNING}});
    EXPECT_EQ(apply_error_frame(f, LinkState::error_active, c), LinkState::error_warning);
    EXPECT_EQ(c.error_warning, 1u);
}

TEST(ErrorFrame, PassiveWinsOverWarningInOneFrame) {
    BusCounters c;
    const auto f = err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_WARNING | CAN_ERR_CRTL_RX_PASSIVE}});
    EXPECT_EQ(apply_error_frame(f, LinkState::error_active, c), LinkState::error_passive);
}

TEST(ErrorFrame, RecoveredToActiveFromPassive) {
    BusCounters c;
    const auto f = err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}});
    EXPECT_EQ(apply_error_frame(f, LinkState::error_passive, c), LinkState::error_active);
}

TEST(ErrorFrame, BusOffIsStickyUntilTheControllerIsRestarted) {
    BusCounters c;
    LinkState s = LinkState::bus_off;
    s = apply_error_frame(err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_WARNING}}), s, c);
    EXPECT_EQ(s, LinkState::bus_off);
    s = apply_error_frame(err(CAN_ERR_LOSTARB), s, c);
    EXPECT_EQ(s, LinkState::bus_off);
    s = apply_error_frame(err(CAN_ERR_RESTARTED), s, c);
    EXPECT_EQ(s, LinkState::error_active);
}

TEST(ErrorFrame, BusOffWinsOverAControllerStateInTheSameFrame) {
    BusCounters c;
    const auto f = err(CAN_ERR_BUSOFF | CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}});
    EXPECT_EQ(apply_error_frame(f, LinkState::error_passive, c), LinkState::bus_off);
}

TEST(ErrorFrame, LostArbitrationIsCountedWithItsBitAndLeavesTheState) {
    BusCounters c;
    const auto f = err(CAN_ERR_LOSTARB, {{0, 7}});
    const ErrorFrameInfo i = decode_error_frame(f);
    EXPECT_TRUE(i.lost_arbitration);
    EXPECT_EQ(i.lost_arbitration_bit, 7);
    EXPECT_EQ(apply_error_frame(f, LinkState::error_warning, c), LinkState::error_warning);
    EXPECT_EQ(c.lost_arbitration, 1u);
}

TEST(ErrorFrame, ProtocolViolationCarriesTypeAndLocation) {
    BusCounters c;
    const auto f = err(CAN_ERR_PROT | CAN_ERR_BUSERROR, {{2, CAN_ERR_PROT_STUFF}, {3, CAN_ERR_PROT_LOC_DATA}});
    const ErrorFrameInfo i = decode_error_frame(f);
    EXPECT_TRUE(i.protocol_violation);
    EXPECT_TRUE(i.bus_error);
    EXPECT_EQ(i.protocol_type, CAN_ERR_PROT_STUFF);
    EXPECT_EQ(i.protocol_location, CAN_ERR_PROT_LOC_DATA);
    apply_error_frame(f, LinkState::error_active, c);
    EXPECT_EQ(c.protocol_violations, 1u);
}

TEST(ErrorFrame, NoAckIsCounted) {
    BusCounters c;
    EXPECT_EQ(apply_error_frame(err(CAN_ERR_ACK), LinkState::error_active, c), LinkState::error_active);
    EXPECT_EQ(c.no_ack, 1u);
}

TEST(ErrorFrame, TxTimeoutCountsAsTxError) {
    BusCounters c;
    apply_error_frame(err(CAN_ERR_TX_TIMEOUT), LinkState::error_active, c);
    EXPECT_EQ(c.tx_errors, 1u);
}

TEST(ErrorFrame, ErrorCountersAloneDecideTheStateByTheKernelThresholds) {
    BusCounters c;
    EXPECT_EQ(apply_error_frame(err(CAN_ERR_CNT, {{6, 130}, {7, 0}}), LinkState::error_active, c),
              LinkState::error_passive);
    EXPECT_EQ(apply_error_frame(err(CAN_ERR_CNT, {{6, 0}, {7, 100}}), LinkState::error_active, c),
              LinkState::error_warning);
    EXPECT_EQ(apply_error_frame(err(CAN_ERR_CNT, {{6, 10}, {7, 95}}), LinkState::error_warning, c),
              LinkState::error_active);
    const ErrorFrameInfo i = decode_error_frame(err(CAN_ERR_CNT, {{6, 12}, {7, 34}}));
    EXPECT_EQ(i.tx_error_count, 12);
    EXPECT_EQ(i.rx_error_count, 34);
}

TEST(ErrorFrame, ControllerStateWinsOverErrorCounters) {
    BusCounters c;
    const auto f = err(CAN_ERR_CRTL | CAN_ERR_CNT, {{1, CAN_ERR_CRTL_TX_WARNING}, {6, 200}});
    EXPECT_EQ(apply_error_frame(f, LinkState::error_active, c), LinkState::error_warning);
}

TEST(ErrorFrame, ControllerBufferOverflowIsAControllerProblemNotAStateChange) {
    BusCounters c;
    const auto f = err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_OVERFLOW}});
    const ErrorFrameInfo i = decode_error_frame(f);
    EXPECT_TRUE(i.rx_buffer_overflow);
    EXPECT_EQ(apply_error_frame(f, LinkState::error_warning, c), LinkState::error_warning);
    EXPECT_EQ(c.controller_problems, 1u);
    EXPECT_EQ(c.rx_overflow, 0u);  // the socket's drop count is separate (SO_RXQ_OVFL)
}

TEST(ErrorFrame, DataFrameIsNotAnErrorFrameAndChangesNothing) {
    can_frame f{};
    f.can_id = 0x021;
    f.can_dlc = 8;
    BusCounters c;
    EXPECT_FALSE(decode_error_frame(f).valid);
    EXPECT_EQ(apply_error_frame(f, LinkState::error_passive, c), LinkState::error_passive);
    EXPECT_EQ(c.rx_error_frames, 0u);
}

TEST(ErrorFrame, ShortErrorFrameReadsMissingBytesAsZero) {
    can_frame f = err(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_PASSIVE}});
    f.can_dlc = 1;  // data[1] is beyond the DLC
    EXPECT_FALSE(decode_error_frame(f).passive);
}

TEST(ErrorFrame, LinkStateNames) {
    EXPECT_STREQ(link_state_name(LinkState::bus_off), "bus_off");
    EXPECT_STREQ(link_state_name(LinkState::error_passive), "error_passive");
}
