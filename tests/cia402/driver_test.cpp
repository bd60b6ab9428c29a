// Cia402WheelDrives on a FakeBus with scripted CiA 402 slaves: every frame of start-up, cycle
// and stop byte for byte; decoding of hand-written feedback frames; the failure branches.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ddmr/cia402/driver.hpp"
#include "test_support.hpp"

namespace ddmr::cia402 {
namespace {

using test::FakeNet;
using test::FakeSlave;
using test::frame;
using test::sent;
using test::str;
using V = std::vector<std::string>;

constexpr double kPi = 3.14159265358979323846;
constexpr std::int64_t kMs = 1'000'000;

// Index of `needle` as a contiguous run inside `hay`, or -1.
long find_run(const V& hay, const V& needle) {
    if (needle.size() > hay.size()) return -1;
    for (std::size_t i = 0; i + needle.size() <= hay.size(); ++i) {
        bool ok = true;
        for (std::size_t j = 0; j < needle.size() && ok; ++j) ok = hay[i + j] == needle[j];
        if (ok) return static_cast<long>(i);
    }
    return -1;
}

// Two nodes (1 = right, 2 = left, mirrored), CST, rated torque 2 Nm configured.
class TwoNodes : public ::testing::Test {
protected:
    void SetUp() override {
        test::g_now_ns = 0;
        cfg.wheel[0] = {1, 0, +1};
        cfg.wheel[1] = {2, 0, -1};
        cfg.rated_torque_nm = 2.0;
        cfg.max_torque_nm = 1.5;
        s1.add_axis({0x6040, 0}, {0x6041, 0});
        s2.add_axis({0x6040, 0}, {0x6041, 0});
        net.slave[0] = &s1;
        net.slave[1] = &s2;
        net.attach(bus);
    }
    hal::StartResult start() {
        drv = std::make_unique<Cia402WheelDrives>(cfg, bus, test::g_clock);
        return drv->start();
    }
    void started() {
        const hal::StartResult r = start();
        ASSERT_TRUE(r.ok) << r.message;
        bus.clear_sent();
    }
    hal::LinkStatus read(std::int64_t t) { return drv->read(t, fb); }
    void write(std::int64_t t, double right, double left) {
        hal::TorqueCommand c;
        c.torque_nm[0] = right;
        c.torque_nm[1] = left;
        drv->write(t, c);
    }

    can::FakeBus bus;
    FakeSlave s1{1};
    FakeSlave s2{2};
    FakeNet net;
    Cia402Config cfg;
    std::unique_ptr<Cia402WheelDrives> drv;
    hal::DriveFeedback fb;
};

const V kNode1Config = {
    "601#2F6060000A000000",  // 0x6060 modes of operation = 10 (CST)
    // TPDO1: position actual + velocity actual, every SYNC
    "601#2300180181010080", "601#2F00180201000000", "601#2F001A0000000000", "601#23001A0120006460",
    "601#23001A0220006C60", "601#2F001A0002000000", "601#2300180181010000",
    // TPDO2: statusword + torque actual, every SYNC
    "601#2301180181020080", "601#2F01180201000000", "601#2F011A0000000000", "601#23011A0110004160",
    "601#23011A0210007760", "601#2F011A0002000000", "601#2301180181020000",
    // TPDO3, TPDO4 disabled
    "601#2302180181030080", "601#2303180181040080",
    // RPDO1: controlword + target torque, applied at SYNC
    "601#2300140101020080", "601#2F00140201000000", "601#2F00160000000000", "601#2300160110004060",
    "601#2300160210007160", "601#2F00160002000000", "601#2300140101020000",
    "601#2B17100064000000",  // heartbeat producer 100 ms
    // heartbeat consumer 0x1016:01 = 0x007F012C (host node 127, 300 ms; UNSIGNED32, command 0x23), read back
    "601#231610012C017F00", "601#4016100100000000",
    // abort connection option 0x6007 = 3 quick stop (INTEGER16, command 0x2B), read back
    "601#2B07600003000000", "601#4007600000000000",
    "601#2B71600000000000",  // target torque 0
};
const V kNode2Config = {
    "602#2F6060000A000000", "602#2300180182010080", "602#2F00180201000000", "602#2F001A0000000000",
    "602#23001A0120006460", "602#23001A0220006C60", "602#2F001A0002000000", "602#2300180182010000",
    "602#2301180182020080", "602#2F01180201000000", "602#2F011A0000000000", "602#23011A0110004160",
    "602#23011A0210007760", "602#2F011A0002000000", "602#2301180182020000", "602#2302180182030080",
    "602#2303180182040080", "602#2300140102020080", "602#2F00140201000000", "602#2F00160000000000",
    "602#2300160110004060", "602#2300160210007160", "602#2F00160002000000", "602#2300140102020000",
    "602#2B17100064000000", "602#231610012C017F00", "602#4016100100000000", "602#2B07600003000000",
    "602#4007600000000000", "602#2B71600000000000",
};
// Both axes to Switched On, node by node; then Enable Operation to both back to back, then the
// confirmation: no wheel takes torque while the other node is still being walked.
const V kNode1SwitchOn = {
    "601#4041600000000000",  // statusword? → 0x0250 switch on disabled
    "601#2B40600006000000",  // shutdown
    "601#4041600000000000",  // → 0x0231 ready to switch on
    "601#2B40600007000000",  // switch on
    "601#4041600000000000",  // → 0x0233 switched on
};
const V kNode2SwitchOn = {
    "602#4041600000000000", "602#2B40600006000000", "602#4041600000000000",
    "602#2B40600007000000", "602#4041600000000000",
};
const V kEnableBoth = {
    "601#2B4060000F000000", "602#2B4060000F000000",  // enable operation, node 1 then node 2
    "601#4041600000000000", "602#4041600000000000",  // → 0x0237 operation enabled, both
};

V concat(std::initializer_list<V> parts) {
    V out;
    for (const V& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
}

// ---------------------------------------------------------------------------------------------
TEST_F(TwoNodes, StartUpSendsExactlyTheseFrames) {
    const hal::StartResult r = start();
    ASSERT_TRUE(r.ok) << r.message;
    // The host's heartbeat (0x77F, [05] operational) first: it is a producer from the start.
    const V expected = concat({{"77F#05", "000#8201", "000#8202"},
                               kNode1Config,
                               kNode2Config,
                               {"000#0101", "000#0102"},
                               kNode1SwitchOn,
                               kNode2SwitchOn,
                               kEnableBoth,
                               {"201#0F000000", "202#0F000000", "080#"}});  // first feedback: torque 0 + SYNC
    EXPECT_EQ(sent(bus), expected);
    EXPECT_EQ(s1.nmt(), NmtState::operational);
    EXPECT_EQ(s1.axis(0).state, DriveState::operation_enabled);
    EXPECT_EQ(s2.axis(0).state, DriveState::operation_enabled);
    EXPECT_TRUE(drv->started());
}

TEST_F(TwoNodes, CycleSendsRpdosThenSyncAndDecodesTheTpdosItTriggers) {
    s1.set(0x6064, 0, 4096, 4);        // one motor turn
    s1.set(0x606C, 0, 2048, 4);        // half a turn per second
    s1.set(0x6077, 0, 500, 2);         // 500 ‰ of 2 Nm
    s2.set(0x6064, 0, 0xFFFFF800, 4);  // -2048
    s2.set(0x606C, 0, 1024, 4);
    s2.set(0x6077, 0, 0xFF06, 2);  // -250 ‰
    started();
    read(0);
    EXPECT_TRUE(fb.wheel[0].valid);  // start() waited for the first TPDOs
    EXPECT_TRUE(fb.wheel[1].valid);
    EXPECT_EQ(fb.wheel[0].sequence, 1u);
    write(0, 1.0, 1.0);
    // right: +1 Nm = 500 ‰ (0x01F4); left is mirrored: -500 ‰ (0xFE0C); then SYNC.
    // the cycle's first write() also carries the host heartbeat (0x77F [05]), after the SYNC
    EXPECT_EQ(sent(bus), (V{"201#0F00F401", "202#0F000CFE", "080#", "77F#05"}));
    EXPECT_EQ(s1.get(0x6071, 0), 500u);
    EXPECT_EQ(s2.get(0x6071, 0), 0xFE0Cu);
    const hal::LinkStatus ls = read(1 * kMs);
    EXPECT_EQ(ls.rx_frames, 4u);
    EXPECT_EQ(ls.rx_ignored, 0u);
    ASSERT_TRUE(fb.wheel[0].valid);
    EXPECT_NEAR(fb.wheel[0].angle_rad, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[0].velocity_rad_s, kPi, 1e-12);
    ASSERT_TRUE(fb.wheel[0].torque_valid);
    EXPECT_NEAR(fb.wheel[0].torque_nm, 1.0, 1e-12);
    EXPECT_EQ(fb.wheel[0].status, 0x0237u);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_EQ(fb.wheel[0].age_ns, 0);
    EXPECT_EQ(fb.wheel[0].sequence, 2u);
    ASSERT_TRUE(fb.wheel[1].valid);
    EXPECT_NEAR(fb.wheel[1].angle_rad, kPi, 1e-12);  // -2048 counts, mirrored
    EXPECT_NEAR(fb.wheel[1].velocity_rad_s, -kPi / 2, 1e-12);
    EXPECT_NEAR(fb.wheel[1].torque_nm, 0.5, 1e-12);
    read(2 * kMs);
    EXPECT_EQ(fb.wheel[0].age_ns, 1 * kMs);
}

TEST_F(TwoNodes, DecodesHandWrittenFeedbackFrames) {
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("181#0010000000080000"));  // pos 4096, vel 2048 counts/s
    bus.inject(frame("281#3706F401"));          // statusword 0x0637, torque 500 ‰
    bus.inject(frame("182#00E0FFFF00FCFFFF"));  // pos -8192, vel -1024
    bus.inject(frame("282#27000CFE"));          // statusword 0x0027, torque -500 ‰
    bus.inject(frame("701#05"));
    bus.inject(frame("702#05"));
    const hal::LinkStatus ls = read(1 * kMs);
    EXPECT_EQ(ls.rx_frames, 6u);
    EXPECT_EQ(ls.rx_ignored, 0u);
    EXPECT_NEAR(fb.wheel[0].angle_rad, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[0].velocity_rad_s, kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[0].torque_nm, 1.0, 1e-12);
    EXPECT_EQ(fb.wheel[0].status, 0x0637u);
    EXPECT_NEAR(fb.wheel[1].angle_rad, 4 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[1].velocity_rad_s, kPi / 2, 1e-12);
    EXPECT_NEAR(fb.wheel[1].torque_nm, 1.0, 1e-12);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_FALSE(fb.wheel[1].fault);
}

TEST_F(TwoNodes, PositionUnwrapsAcrossInt32WrapAround) {
    started();
    net.enabled = false;
    bus.inject(frame("181#F0FFFF7F00000000"));  // 0x7FFFFFF0
    read(0);
    const double a0 = fb.wheel[0].angle_rad;
    EXPECT_NEAR(a0, 2147483632.0 * 2 * kPi / 4096, 1e-6);
    bus.inject(frame("181#1000008000000000"));  // 0x80000010: +32 counts, not -2^32 + 32
    read(1 * kMs);
    EXPECT_NEAR(fb.wheel[0].angle_rad - a0, 32.0 * 2 * kPi / 4096, 1e-9);
    bus.inject(frame("181#F0FFFF7F00000000"));  // and back: -32
    read(2 * kMs);
    EXPECT_NEAR(fb.wheel[0].angle_rad, a0, 1e-9);
    // Many wraps forward: 3 steps of 0x60000000 counts each pass 2^31 twice.
    std::int64_t expected = 2147483632;
    std::uint32_t raw = 0x7FFFFFF0u;
    for (int i = 0; i < 3; ++i) {
        raw += 0x60000000u;
        expected += 0x60000000;
        CanFrame f = frame("181#0000000000000000");
        can::put_u32(f.data, 0, raw);
        bus.inject(f);
        read((3 + i) * kMs);
    }
    EXPECT_NEAR(fb.wheel[0].angle_rad, static_cast<double>(expected) * 2 * kPi / 4096, 1e-3);
}

TEST_F(TwoNodes, BadFramesAreCountedAndNeverUsed) {
    started();
    net.enabled = false;
    bus.inject(frame("181#0010000000080000"));
    bus.inject(frame("281#3706F401"));
    read(0);
    const hal::WheelFeedback before = fb.wheel[0];
    const V bad = {
        "181#00100000000800",         // TPDO1 with DLC 7
        "281#3706F40100",             // TPDO2 with DLC 5
        "281#0100FF7F",               // statusword 0x0001: no CiA 402 state
        "183#0010000000080000",       // a node we do not drive
        "701#12",                     // heartbeat state 0x12 does not exist
        "081#1023",                   // EMCY with DLC 2
        "181#R",                      // remote frame
        "00000181#0000000100000001",  // extended identifier
        "581#6060600000000000",       // a late SDO response
    };
    for (const auto& s : bad) bus.inject(frame(s));
    const hal::LinkStatus ls = read(1 * kMs);
    EXPECT_EQ(ls.rx_frames, 0u);
    EXPECT_EQ(ls.rx_ignored, bad.size());
    EXPECT_EQ(drv->rx_ignored(), bad.size());
    EXPECT_DOUBLE_EQ(fb.wheel[0].angle_rad, before.angle_rad);
    EXPECT_DOUBLE_EQ(fb.wheel[0].torque_nm, before.torque_nm);
    EXPECT_EQ(fb.wheel[0].status, before.status);
    EXPECT_EQ(fb.wheel[0].sequence, before.sequence);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_FALSE(fb.wheel[1].fault);
    bus.clear_sent();
    write(1 * kMs, 0.5, 0.0);  // still commanding: bad frames are no fault (first write: + host heartbeat)
    EXPECT_EQ(sent(bus), (V{"201#0F00FA00", "202#0F000000", "080#", "77F#05"}));
}

TEST_F(TwoNodes, EmcyLatchesFaultWithItsCodeAndZeroesBothTorques) {
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("081#0000000000000000"));  // "no error": not a fault
    read(1 * kMs);
    EXPECT_FALSE(fb.wheel[0].fault);
    bus.inject(frame("081#1023030000000000"));  // 0x2310 current, register 0x03
    read(2 * kMs);
    EXPECT_TRUE(fb.wheel[0].fault);
    EXPECT_EQ(fb.wheel[0].error, 0x01032310u);
    EXPECT_EQ(drv->fault_causes(0), kFaultEmcy);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::drive_error);
    EXPECT_FALSE(fb.wheel[1].fault);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::none);
    bus.clear_sent();
    write(2 * kMs, 1.0, 1.0);  // faulted: torque 0, but the host is alive (first write: its heartbeat)
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#", "77F#05"}));
    bus.inject(frame("081#0000000000000000"));  // latched until the next start()
    read(3 * kMs);
    EXPECT_TRUE(fb.wheel[0].fault);
}

TEST_F(TwoNodes, HeartbeatTimeoutIsAFault) {
    started();
    net.enabled = false;
    read(0);  // supervision starts here
    bus.inject(frame("701#05"));
    bus.inject(frame("702#05"));
    read(100 * kMs);
    read(400 * kMs);  // 300 ms since the last: not yet
    EXPECT_FALSE(fb.wheel[0].fault);
    bus.inject(frame("702#05"));
    read(401 * kMs);
    EXPECT_TRUE(fb.wheel[0].fault);
    EXPECT_EQ(fb.wheel[0].error >> 24, kFaultHeartbeatTimeout);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::heartbeat_lost);
    EXPECT_FALSE(fb.wheel[1].fault);
    bus.clear_sent();
    write(401 * kMs, 1.0, 1.0);
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#", "77F#05"}));
}

TEST_F(TwoNodes, HeartbeatStateOtherThanOperationalIsAFault) {
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("702#7F"));
    read(1 * kMs);
    EXPECT_TRUE(fb.wheel[1].fault);
    EXPECT_EQ(drv->fault_causes(1), kFaultNmtState);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::state_lost);
    EXPECT_FALSE(fb.wheel[0].fault);
}

TEST_F(TwoNodes, StatuswordLeavingOperationEnabledIsAFault) {
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("281#18020000"));  // Fault
    bus.inject(frame("282#50020000"));  // switch on disabled
    read(1 * kMs);
    EXPECT_EQ(drv->fault_causes(0), kFaultDriveFault);
    EXPECT_EQ(drv->fault_causes(1), kFaultNotEnabled);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::drive_error);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::state_lost);
    EXPECT_EQ(fb.wheel[0].status, 0x0218u);
}

TEST_F(TwoNodes, FeedbackTimeoutWhenConfigured) {
    cfg.feedback_timeout_ms = 20;
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("181#0010000000080000"));
    bus.inject(frame("182#0010000000080000"));
    read(10 * kMs);
    bus.inject(frame("182#0010000000080000"));
    read(31 * kMs);
    EXPECT_EQ(drv->fault_causes(0), kFaultFeedbackTimeout);
    EXPECT_EQ(drv->fault_causes(1), 0u);
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::feedback_lost);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::none);
}

TEST_F(TwoNodes, TorqueIsClampedAndNanCommandsZero) {
    started();
    net.enabled = false;
    write(0, 100.0, -100.0);   // clamp to ±1.5 Nm = 750 ‰ (0x02EE); left mirrored
    write(0, -0.001, 0.0005);  // -0.5 ‰ and -0.25 ‰ round to 0
    write(0, std::nan(""), 1.0);
    write(0, 1.0, INFINITY);
    EXPECT_EQ(sent(bus), (V{"201#0F00EE02", "202#0F00EE02", "080#", "77F#05",  // first write: + host heartbeat
                            "201#0F000000", "202#0F000000", "080#", "201#0F000000", "202#0F000000", "080#",
                            "201#0F000000", "202#0F000000", "080#"}));
}

TEST_F(TwoNodes, CurrentUnitsClampToInt16) {
    cfg.torque_unit = TorqueUnit::current;
    cfg.torque_constant_nm_per_a = 0.001;  // 1 mNm/A: 100 Nm would be 10^8 mA
    cfg.max_torque_nm = 100.0;
    cfg.rated_torque_nm = 0.0;
    started();
    net.enabled = false;
    write(0, 100.0, 0.002);  // right saturates at 0x7FFF; left 0.002 Nm = 2 A = 2000 mA, mirrored: -2000
    EXPECT_EQ(sent(bus), (V{"201#0F00FF7F", "202#0F0030F8", "080#", "77F#05"}));
}

TEST_F(TwoNodes, TransmitFailuresAreCounted) {
    started();
    net.enabled = false;
    bus.fail_next_sends(2);
    write(0, 0.0, 0.0);
    const hal::LinkStatus ls = read(0);
    EXPECT_EQ(ls.tx_dropped, 2u);
}

// Issue 13: N (max_consecutive_tx_drops, 5) cycles in a row with a refused frame trip with their
// own reason (kFaultTxLost on both wheels, hal::DriveFault::tx_lost); the cycle then sends 0.
TEST_F(TwoNodes, FiveCyclesInARowWithARefusedFrameTripTxLost) {
    ASSERT_EQ(cfg.max_consecutive_tx_drops, 5u);
    started();
    net.enabled = false;
    for (int i = 0; i < 4; ++i) {
        bus.fail_next_sends(i % 2 == 0 ? 1 : 3);  // the right RPDO, or the whole cycle
        write(i * kMs, 0.5, 0.0);
        bus.fail_next_sends(0);
        read(i * kMs);
        ASSERT_FALSE(fb.wheel[0].fault || fb.wheel[1].fault) << "cycle " << i;
    }
    bus.fail_next_sends(1);
    write(4 * kMs, 0.5, 0.0);  // the fifth in a row
    bus.fail_next_sends(0);
    EXPECT_EQ(drv->fault_causes(0), kFaultTxLost);
    EXPECT_EQ(drv->fault_causes(1), kFaultTxLost);
    const hal::LinkStatus ls = read(5 * kMs);
    EXPECT_EQ(ls.tx_dropped, 9u);  // 1 + 3 + 1 + 3 + 1
    for (int w = 0; w < 2; ++w) {
        EXPECT_TRUE(fb.wheel[w].fault);
        EXPECT_EQ(fb.wheel[w].fault_kind, hal::DriveFault::tx_lost);
        EXPECT_EQ(fb.wheel[w].error >> 24, kFaultTxLost);
    }
    bus.clear_sent();
    write(5 * kMs, 0.5, 0.0);  // the queue drains again: latched, 0 to both
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#"}));
}

TEST_F(TwoNodes, FourRefusedCyclesThenOneThatGoesOutDoNotTrip) {
    started();
    net.enabled = false;
    std::int64_t t = 0;
    for (int round = 0; round < 3; ++round) {
        for (int i = 0; i < 4; ++i) {
            bus.fail_next_sends(3);
            write(t += kMs, 0.5, 0.0);
        }
        bus.fail_next_sends(0);
        bus.clear_sent();
        write(t += kMs, 0.5, 0.0);  // every frame out: the run ends
        EXPECT_EQ(sent(bus), (V{"201#0F00FA00", "202#0F000000", "080#"})) << "round " << round;  // 0.5 Nm = 250 ‰
        read(t);
        EXPECT_FALSE(fb.wheel[0].fault || fb.wheel[1].fault) << "round " << round;
    }
    EXPECT_EQ(drv->fault_causes(0), 0u);
    EXPECT_EQ(drv->fault_causes(1), 0u);
}

TEST_F(TwoNodes, TheTxTripFollowsTheConfiguredCount) {
    cfg.max_consecutive_tx_drops = 1;
    started();
    net.enabled = false;
    bus.fail_next_sends(1);
    write(0, 0.0, 0.0);
    EXPECT_EQ(drv->fault_causes(0), kFaultTxLost);
}

TEST_F(TwoNodes, LinkStateIsReported) {
    started();
    bus.set_link_state(can::LinkState::bus_off);
    hal::LinkStatus ls = read(0);
    EXPECT_FALSE(ls.ok);
    EXPECT_TRUE(ls.bus_off);
    bus.set_link_state(can::LinkState::error_passive);
    ls = read(0);
    EXPECT_TRUE(ls.ok);
    EXPECT_TRUE(ls.error_passive);
}

TEST_F(TwoNodes, StopSendsZeroTorqueThenQuickStopThenPreOperational) {
    started();
    const hal::StopResult st = drv->stop();
    EXPECT_TRUE(st.confirmed) << st.message;
    EXPECT_STREQ(st.message, "right quick stop active, left quick stop active");
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#", "201#02000000", "202#02000000", "080#", "000#8001",
                            "000#8002"}));
    EXPECT_EQ(s1.axis(0).state, DriveState::quick_stop_active);
    EXPECT_EQ(s1.nmt(), NmtState::pre_operational);
    EXPECT_FALSE(drv->started());
    bus.clear_sent();
    write(0, 1.0, 1.0);  // after stop() nothing is sent
    EXPECT_EQ(bus.sent_count(), 0u);
}

// ---- the enable mask (`ddmr check --enable`: one wheel at a time) ----
TEST_F(TwoNodes, MaskRightHoldsTheLeftInSwitchOnDisabledAndNeverEnablesIt) {
    cfg.enable_mask = 1;
    const hal::StartResult r = start();
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_NE(std::string(r.message).find("left wheel held in switch on disabled (confirmed)"), std::string::npos)
        << r.message;
    // Both nodes booted, configured and started; the left one's statusword read (0x0250 switch on
    // disabled: confirmed) and never a controlword to it; only the right one walked up.
    const V expected =
        concat({{"77F#05", "000#8201", "000#8202"},
                kNode1Config,
                kNode2Config,
                {"000#0101", "000#0102"},
                {"602#4041600000000000"},
                kNode1SwitchOn,
                {"601#2B4060000F000000", "601#4041600000000000"},
                {"201#0F000000", "202#00000000", "080#"}});  // first feedback: the left disable voltage, torque 0
    EXPECT_EQ(sent(bus), expected);
    EXPECT_EQ(s1.axis(0).state, DriveState::operation_enabled);
    EXPECT_EQ(s2.axis(0).state, DriveState::switch_on_disabled);
    bus.clear_sent();
    // The cycle: the left RPDO carries disable voltage 0x0000 and torque 0 whatever is commanded;
    // its statusword (switch on disabled, TPDO2 at the SYNC) does not trip.
    read(0);
    write(0, 1.0, 1.0);
    EXPECT_EQ(sent(bus), (V{"201#0F00F401", "202#00000000", "080#", "77F#05"}));
    EXPECT_EQ(s2.axis(0).state, DriveState::switch_on_disabled);
    read(1 * kMs);
    EXPECT_FALSE(fb.wheel[0].fault);
    EXPECT_FALSE(fb.wheel[1].fault) << std::hex << fb.wheel[1].error;
    EXPECT_EQ(fb.wheel[1].status, 0x0250u);
    EXPECT_TRUE(fb.wheel[1].valid);  // its feedback still comes (the direction check's other wheel)
    bus.clear_sent();
    const hal::StopResult st = drv->stop();
    EXPECT_TRUE(st.confirmed) << st.message;
    EXPECT_STREQ(st.message, "right quick stop active, left switch on disabled");
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#00000000", "080#", "201#02000000", "202#00000000", "080#", "000#8001",
                            "000#8002"}));
}

TEST_F(TwoNodes, MaskLeftDisablesAnEnabledRightFirstAndConfirmsIt) {
    cfg.enable_mask = 2;
    s1.axis(0).state = DriveState::operation_enabled;  // left so by someone else
    const hal::StartResult r = start();
    ASSERT_TRUE(r.ok) << r.message;
    const V hold = {"601#4041600000000000",   // → 0x0237 operation enabled
                    "601#2B40600000000000",   // disable voltage
                    "601#4041600000000000"};  // → 0x0250 switch on disabled: confirmed
    EXPECT_GE(
        find_run(
            sent(bus),
            concat({{"000#0101", "000#0102"}, hold, kNode2SwitchOn, {"602#2B4060000F000000", "602#4041600000000000"}})),
        0);
    for (const std::string& f : sent(bus))  // the right node never gets an enabling controlword
        EXPECT_TRUE(f.rfind("601#2B406000", 0) != 0 || f == "601#2B40600000000000") << f;
    EXPECT_EQ(s1.axis(0).state, DriveState::switch_on_disabled);
    EXPECT_EQ(s2.axis(0).state, DriveState::operation_enabled);
}

TEST_F(TwoNodes, HeldOffWheelLeavingSwitchOnDisabledTripsAndZeroesBoth) {
    cfg.enable_mask = 1;
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("282#37020000"));  // the held-off left wheel reports operation enabled
    read(1 * kMs);
    EXPECT_TRUE(fb.wheel[1].fault);
    EXPECT_EQ(drv->fault_causes(1), kFaultOffNotDisabled);
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::state_lost);
    EXPECT_FALSE(fb.wheel[0].fault);
    bus.clear_sent();
    write(1 * kMs, 1.0, 1.0);  // both zero (the first write also carries the host heartbeat)
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#00000000", "080#", "77F#05"}));
}

TEST_F(TwoNodes, AnEnabledWheelStillTripsOnSwitchOnDisabledUnderAMask) {
    cfg.enable_mask = 1;
    started();
    net.enabled = false;
    read(0);
    bus.inject(frame("281#50020000"));  // the enabled right wheel drops to switch on disabled
    read(1 * kMs);
    EXPECT_EQ(drv->fault_causes(0), kFaultNotEnabled);
    EXPECT_FALSE(fb.wheel[1].fault);
}

TEST_F(TwoNodes, StopWithDisableOperationAndNmtStop) {
    cfg.stop_command = StopCommand::disable_operation;
    cfg.stop_nmt = StopNmt::stopped;
    started();
    drv->stop();
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#", "201#07000000", "202#07000000", "080#", "000#0201",
                            "000#0202"}));
    EXPECT_EQ(s2.axis(0).state, DriveState::switched_on);
    EXPECT_EQ(s2.nmt(), NmtState::stopped);
}

// A TX queue full at the stop: every RPDO and SYNC is retried until queued, in order, and the
// TPDO statuswords that follow confirm Quick Stop Active.
TEST_F(TwoNodes, QueueFullAtTheStopIsRetriedThenConfirmedByTheStatusword) {
    started();
    bus.fail_next_sends(9);
    const hal::StopResult st = drv->stop();
    EXPECT_TRUE(st.confirmed) << st.message;
    EXPECT_EQ(st.frames_refused, 9u);
    EXPECT_EQ(st.frames_given_up, 0u);
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#", "201#02000000", "202#02000000", "080#", "000#8001",
                            "000#8002"}));
    EXPECT_EQ(s1.axis(0).state, DriveState::quick_stop_active);
    EXPECT_EQ(s2.axis(0).state, DriveState::quick_stop_active);
}

// A drive that stays in Operation Enabled: the stop RPDO + SYNC again every state_poll_ms, then
// after stop_timeout_ms NOT confirmed, naming the wheel, the node and the state; NMT still sent.
TEST_F(TwoNodes, ADriveThatStaysEnabledIsNotConfirmed) {
    cfg.stop_timeout_ms = 100;
    started();
    s2.axis(0).ignores_stop = true;
    const std::int64_t t0 = test::g_now_ns;
    const hal::StopResult st = drv->stop();
    EXPECT_FALSE(st.confirmed);
    EXPECT_TRUE(st.wheel_confirmed[0]);
    EXPECT_FALSE(st.wheel_confirmed[1]);
    EXPECT_STREQ(st.message, "left wheel (node 2) still in operation enabled (statusword 0x0237)");
    EXPECT_GE(test::g_now_ns - t0, 100 * 1'000'000);
    const V out = sent(bus);
    ASSERT_GE(out.size(), 8u);
    EXPECT_GE(std::count(out.begin(), out.end(), std::string("202#02000000")), 40);  // every 2 ms for 100 ms
    EXPECT_EQ(out[out.size() - 2], "000#8001");
    EXPECT_EQ(out.back(), "000#8002");
}

TEST_F(TwoNodes, RestartAfterStop) {
    started();
    drv->stop();
    const hal::StartResult r = drv->start();
    EXPECT_TRUE(r.ok) << r.message;
}

// --- the host as heartbeat producer, the drives as its consumers -------------------------------
TEST_F(TwoNodes, CycleSendsTheHostHeartbeatAtItsPeriodAfterTheSync) {
    started();
    net.enabled = false;
    const V cycle = {"201#0F000000", "202#0F000000", "080#"};
    const V with_hb = concat({cycle, {"77F#05"}});  // 0x700 + 127, state 0x05 operational, last in the batch
    write(5 * kMs, 0.0, 0.0);                       // the cycle's first write(): its time base starts here
    EXPECT_EQ(sent(bus), with_hb);
    // due at 105, 205, 305 (missed: the stall 205 → 480 sends one at 480; no burst), then 580, 680
    const std::int64_t at[] = {6, 104, 105, 106, 204, 205, 480, 481, 579, 580, 581, 680};  // [ms]
    const bool hb[] = {false, false, true, false, false, true, true, false, false, true, false, true};
    for (std::size_t i = 0; i < sizeof at / sizeof at[0]; ++i) {
        bus.clear_sent();
        write(at[i] * kMs, 0.0, 0.0);
        EXPECT_EQ(sent(bus), hb[i] ? with_hb : cycle) << at[i] << " ms";
    }
}

TEST_F(TwoNodes, NoHostHeartbeatNoConsumerWhenOff) {
    cfg.host_heartbeat_ms = 0;
    cfg.drive_heartbeat_consumer_ms = 0;
    cfg.abort_connection = AbortConnection::keep;
    ASSERT_TRUE(start().ok);
    for (const auto& f : sent(bus)) {
        EXPECT_NE(f, "77F#05");
        EXPECT_NE(f.substr(4, 8), "23161001") << f;
        EXPECT_NE(f.substr(4, 8), "2B076000") << f;
    }
    EXPECT_FALSE(s1.has(0x1016, 1));
    bus.clear_sent();
    net.enabled = false;
    write(0, 0.0, 0.0);
    EXPECT_EQ(sent(bus), (V{"201#0F000000", "202#0F000000", "080#"}));
}

TEST_F(TwoNodes, HostNodeAndConsumerTimeAndReactionFromTheConfiguration) {
    cfg.host_node_id = 100;  // 0x64
    cfg.host_heartbeat_ms = 50;
    cfg.drive_heartbeat_consumer_ms = 1000;  // 0x03E8
    cfg.abort_connection = AbortConnection::fault;
    ASSERT_TRUE(start().ok);
    // 0x1016:01 = 0x006403E8; 0x6007 = 1; first the host's heartbeat 0x764
    EXPECT_EQ(sent(bus).front(), "764#05");
    EXPECT_GE(find_run(sent(bus), {"601#2B17100064000000", "601#23161001E8036400", "601#4016100100000000",
                                   "601#2B07600001000000", "601#4007600000000000", "601#2B71600000000000"}),
              0);
    EXPECT_EQ(s2.get(0x1016, 1), 0x006403E8u);
    EXPECT_EQ(s2.get(0x6007, 0), 1u);
}

TEST_F(TwoNodes, DriveThatDoesNotKeepTheConsumerFailsStart) {
    s2.forget_writes_to(0x1016, 1);
    s2.set(0x1016, 1, 0, 4);  // an unused entry
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 2 (left wheel): heartbeat consumer (host) 0x1016:01: wrote 0x007F012C, reads back 0x00000000 "
                 "(the drive does not keep it)");
    EXPECT_EQ(sent(bus).back(), "602#4016100100000000");  // nothing after the read-back
    EXPECT_NE(s1.nmt(), NmtState::operational);
}

TEST_F(TwoNodes, DriveThatDoesNotKeepTheAbortConnectionOptionFailsStart) {
    s1.forget_writes_to(0x6007, 0);
    s1.set(0x6007, 0, 1, 2);  // stays at 1 (fault)
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): abort connection option code 0x6007:00: wrote 3, reads back 1 (the drive does "
                 "not keep it)");
}

TEST_F(TwoNodes, DriveWithoutTheAbortConnectionObjectFailsStartNamingIt) {
    s1.abort_on(0x6007, 0, 0x06020000);
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): SDO download 0x6007:00 = 3 aborted: 0x06020000 object does not exist in the "
                 "object dictionary (abort connection option code)");
}

// --- start-up failure branches ---------------------------------------------------------------
TEST_F(TwoNodes, NoBootUpTimesOutNamingNodeAndStep) {
    s2.boots = false;
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 2 (left wheel): boot-up: no boot-up message (0x702#00) within 2000 ms after NMT reset "
                 "communication (000#8202)");
    // nothing else was attempted but the host's heartbeat, which goes on while start() waits:
    // first, then every 100 ms of the 2000 ms wait (t0, t0 + 100, ..., t0 + 1900 ms: 20; the one
    // at t0 + 2000 falls on the deadline)
    EXPECT_EQ(sent(bus), concat({{"77F#05", "000#8201", "000#8202"}, V(19, "77F#05")}));
}

TEST_F(TwoNodes, SdoAbortNamesNodeObjectAndCode) {
    s2.abort_on(0x6060, 0, 0x06090030);
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 2 (left wheel): SDO download 0x6060:00 = 10 aborted: 0x06090030 value range of parameter "
                 "exceeded (modes of operation)");
    EXPECT_EQ(sent(bus).back(), "602#2F6060000A000000");  // no retry after an abort
}

TEST_F(TwoNodes, SdoTimeoutRetriesThenAbortsAndFails) {
    s1.answers_sdo = false;
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): SDO download 0x6060:00 = 10 timed out: no response to 3 attempts of 100 ms, "
                 "sent abort 0x05040000 (modes of operation)");
    // 3 × 100 ms of SDO timeouts: the host heartbeat goes on every 100 ms (at t0 + 100, + 200)
    EXPECT_EQ(sent(bus), (V{"77F#05", "000#8201", "000#8202", "601#2F6060000A000000", "601#2F6060000A000000", "77F#05",
                            "601#2F6060000A000000", "77F#05", "601#8060600000000405"}));
}

TEST_F(TwoNodes, PdoMappingAbortNamesTheEntry) {
    s1.abort_on(0x1A01, 2, 0x06040041);
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): SDO download 0x1A01:02 = 0x60770010 aborted: 0x06040041 object cannot be "
                 "mapped to the PDO (TPDO2: mapping entry 2)");
}

TEST_F(TwoNodes, DriveInFaultIsResetThenEnabled) {
    s1.axis(0).state = DriveState::fault;
    s1.emcy_on_boot = true;  // as a drive reports its fault after boot-up
    const hal::StartResult r = start();
    ASSERT_TRUE(r.ok) << r.message;
    const V walk = {
        "601#4041600000000000",                                                  // → 0x0218 fault
        "601#2B40600000000000",                                                  // bit 7 low
        "601#2B40600080000000",                                                  // fault reset: rising edge of bit 7
        "601#4041600000000000",                                                  // → switch on disabled
        "601#2B40600006000000",                                                  // then 0x0006
        "601#4041600000000000", "601#2B40600007000000", "601#4041600000000000",  // → switched on
    };
    EXPECT_GE(find_run(sent(bus), concat({{"000#0101", "000#0102"}, walk, kNode2SwitchOn, kEnableBoth})), 0);
    EXPECT_EQ(s1.axis(0).state, DriveState::operation_enabled);
    // The EMCY of the bring-up is history, not a fault of the cycle.
    net.enabled = false;
    read(0);
    EXPECT_FALSE(fb.wheel[0].fault);
}

TEST_F(TwoNodes, DriveThatStaysInFaultFails) {
    s1.axis(0).state = DriveState::fault;
    s1.axis(0).stuck_in_fault = true;
    s1.emcy_on_boot = true;
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): fault reset: drive stays in Fault after 1 reset(s) (statusword 0x0218, last "
                 "EMCY 0x2310 register 0x03)");
    EXPECT_LE(test::g_now_ns, 10'000 * kMs);  // bounded
}

TEST_F(TwoNodes, DriveThatIgnoresTheControlwordTimesOut) {
    s1.axis(0).cw = {0x6040, 9};  // the slave listens elsewhere: our 0x0006 changes nothing
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): enable: statusword stayed 0x0250 (switch on disabled) for 500 ms after "
                 "controlword 0x0006");
}

TEST_F(TwoNodes, FailedStartThenStopStillDisablesOverSdo) {
    s2.abort_on(0x6041, 0, 0x08000000);  // node 2 cannot report its state
    const hal::StartResult r = start();
    ASSERT_FALSE(r.ok);
    bus.clear_sent();
    const hal::StopResult st = drv->stop();
    // The controlword by SDO, then the statusword read back by SDO every state_poll_ms: node 1
    // answers Switch On Disabled (confirmed), node 2 aborts every read (not confirmed).
    const V out = sent(bus);
    ASSERT_GE(out.size(), 6u);
    EXPECT_EQ(out[0], "601#2B40600002000000");
    EXPECT_EQ(out[1], "602#2B40600002000000");
    EXPECT_EQ(out[2], "601#4041600000000000");
    EXPECT_EQ(out[3], "602#4041600000000000");
    EXPECT_EQ(std::count(out.begin(), out.end(), std::string("601#4041600000000000")), 1);
    EXPECT_GE(std::count(out.begin(), out.end(), std::string("602#4041600000000000")), 100);  // 500 ms / 2 ms
    EXPECT_EQ(out[out.size() - 2], "000#8001");
    EXPECT_EQ(out.back(), "000#8002");
    EXPECT_FALSE(st.confirmed);
    EXPECT_TRUE(st.wheel_confirmed[0]);
    EXPECT_STREQ(st.message, "left wheel (node 2): no statusword since the stop controlword 0x0002");
    EXPECT_EQ(std::string(r.message).find("node 2"), 0u)
        << "the start-up failure stays the reported one: " << r.message;
    // Node 1 had got only to Switched On (no axis is enabled before all are switched on): the
    // quick-stop controlword takes it to Switch On Disabled.
    EXPECT_EQ(s1.axis(0).state, DriveState::switch_on_disabled);
}

TEST_F(TwoNodes, RatedTorqueIsReadWhenNotConfigured) {
    cfg.rated_torque_nm = 0.0;
    s1.set(0x6076, 0, 2000, 4);  // 2000 mNm
    s2.set(0x6076, 0, 1500, 4);
    const hal::StartResult r = start();
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_GE(find_run(sent(bus),
                       {"601#2B17100064000000", "601#231610012C017F00", "601#4016100100000000", "601#2B07600003000000",
                        "601#4007600000000000", "601#4076600000000000", "601#2B71600000000000"}),
              0);
    EXPECT_DOUBLE_EQ(drv->rated_torque_nm(0), 2.0);
    EXPECT_DOUBLE_EQ(drv->rated_torque_nm(1), 1.5);
    bus.clear_sent();
    net.enabled = false;
    write(0, 0.75, 0.75);  // 375 ‰ of 2 Nm; left: -500 ‰ of 1.5 Nm
    EXPECT_EQ(sent(bus), (V{"201#0F007701", "202#0F000CFE", "080#", "77F#05"}));
}

TEST_F(TwoNodes, RatedTorqueMissingOnTheDriveFails) {
    cfg.rated_torque_nm = 0.0;
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): SDO upload 0x6076:00 aborted: 0x06020000 object does not exist in the object "
                 "dictionary (rated torque)");
}

TEST_F(TwoNodes, RatedTorqueZeroOnTheDriveFails) {
    cfg.rated_torque_nm = 0.0;
    s1.set(0x6076, 0, 0, 4);
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): rated torque 0x6076:00 reads 0 mNm: set rated_torque_nm in the configuration");
}

TEST_F(TwoNodes, PreOperationalStartUpChecksPresenceOverSdo) {
    cfg.startup_nmt = StartupNmt::pre_operational;
    const hal::StartResult r = start();
    ASSERT_TRUE(r.ok) << r.message;
    const V s = sent(bus);
    ASSERT_GE(s.size(), 4u);
    ASSERT_GE(s.size(), 5u);
    EXPECT_EQ((V{s[0], s[1], s[2], s[3], s[4]}),
              (V{"77F#05", "000#8001", "000#8002", "601#4000100000000000", "602#4000100000000000"}));
}

TEST_F(TwoNodes, FaultWhileWaitingForTheFirstFeedbackFailsStart) {
    s1.fault_on_sync = true;
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right wheel): first feedback: the drive reported a fault (causes 0x08, statusword 0x0218, "
                 "EMCY 0x0000 register 0x00)");
    EXPECT_FALSE(drv->started());
}

TEST_F(TwoNodes, InvalidConfigurationFailsBeforeAnyFrame) {
    cfg.wheel[1] = cfg.wheel[0];
    const hal::StartResult r = start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "cia402 configuration: wheels: right and left are both node 1 channel 0: a dual-channel node needs "
                 "channels 0 and 1");
    EXPECT_EQ(bus.sent_count(), 0u);
}

// --- one dual-channel node -------------------------------------------------------------------
// ZLAC8015D style: sub-index per channel (:01 left, :02 right), one controlword/statusword/mode
// for both, profile torque with event-driven PDOs, current in mA / 0.1 A, velocity in 0.1 rpm.
class ZlacNode : public ::testing::Test {
protected:
    void SetUp() override {
        test::g_now_ns = 0;
        cfg.wheel[0] = {1, 1, +1};
        cfg.wheel[1] = {1, 0, -1};
        cfg.addressing = Addressing::subindex;
        cfg.shared_objects = kSharedControlword | kSharedStatusword | kSharedModeOfOperation;
        cfg.mode = OperationMode::profile_torque;
        cfg.tpdo_inhibit_100us = 20;
        cfg.tpdo_event_timer_ms = 10;
        cfg.torque_unit = TorqueUnit::current;
        cfg.torque_constant_nm_per_a = 0.5;
        cfg.target_current_a_per_unit = 0.001;
        cfg.actual_current_a_per_unit = 0.1;
        cfg.velocity_unit = VelocityUnit::rpm_0_1;
        cfg.max_torque_nm = 5.0;
        slave.add_axis({0x6040, 0}, {0x6041, 0});
        net.slave[0] = &slave;
        net.attach(bus);
    }
    can::FakeBus bus;
    FakeSlave slave{1};
    FakeNet net;
    Cia402Config cfg;
    hal::DriveFeedback fb;
};

TEST_F(ZlacNode, OneSharedControlwordRefusesEnablingOneWheelAlone) {
    cfg.enable_mask = 1;
    char why[200];
    EXPECT_FALSE(validate_cia402_config(cfg, why, sizeof why));
    EXPECT_NE(std::string(why).find("enables them only together"), std::string::npos) << why;
    Cia402WheelDrives drv(cfg, bus, test::g_clock);
    const hal::StartResult r = drv.start();
    EXPECT_FALSE(r.ok);
    EXPECT_NE(std::string(r.message).find("shared controlword"), std::string::npos) << r.message;
    EXPECT_EQ(bus.sent_count(), 0u);
    cfg.enable_mask = 3;
    EXPECT_TRUE(validate_cia402_config(cfg, why, sizeof why)) << why;
    cfg.enable_mask = 0;
    EXPECT_FALSE(validate_cia402_config(cfg, why, sizeof why));
}

TEST_F(ZlacNode, StartUpFrames) {
    Cia402WheelDrives drv(cfg, bus, test::g_clock);
    const hal::StartResult r = drv.start();
    ASSERT_TRUE(r.ok) << r.message;
    const V expected = {
        "77F#05", "000#8201",
        "601#2F60600004000000",  // profile torque, once for the node
        // TPDO1: right position/velocity (:02), event-driven, inhibit 2 ms, event timer 10 ms
        "601#2300180181010080", "601#2F001802FF000000", "601#2B00180314000000", "601#2B0018050A000000",
        "601#2F001A0000000000", "601#23001A0120026460", "601#23001A0220026C60", "601#2F001A0002000000",
        "601#2300180181010000",
        // TPDO2: left position/velocity (:01)
        "601#2301180181020080", "601#2F011802FF000000", "601#2B01180314000000", "601#2B0118050A000000",
        "601#2F011A0000000000", "601#23011A0120016460", "601#23011A0220016C60", "601#2F011A0002000000",
        "601#2301180181020000",
        // TPDO3: statusword (shared), torque actual right, left
        "601#2302180181030080", "601#2F021802FF000000", "601#2B02180314000000", "601#2B0218050A000000",
        "601#2F021A0000000000", "601#23021A0110004160", "601#23021A0210027760", "601#23021A0310017760",
        "601#2F021A0003000000", "601#2302180181030000", "601#2303180181040080",
        // RPDO1: controlword (shared), target torque right, left; event
        "601#2300140101020080", "601#2F001402FF000000", "601#2F00160000000000", "601#2300160110004060",
        "601#2300160210027160", "601#2300160310017160", "601#2F00160003000000", "601#2300140101020000",
        "601#2B17100064000000", "601#231610012C017F00", "601#4016100100000000",  // consumer of the host, read back
        // abort connection option 3 (quick stop) per channel, sub-index addressed: right :02, left :01
        "601#2B07600203000000", "601#4007600200000000", "601#2B07600103000000", "601#4007600100000000",
        "601#2B71600200000000", "601#2B71600100000000",  // target torque 0, right then left
        "000#0101", "601#4041600000000000", "601#2B40600006000000", "601#4041600000000000", "601#2B40600007000000",
        "601#4041600000000000", "601#2B4060000F000000", "601#4041600000000000",
        "201#0F0000000000",  // first feedback: torque 0, no SYNC; the event-driven TPDOs answer
    };
    EXPECT_EQ(sent(bus), expected);
}

TEST_F(ZlacNode, NoFirstFeedbackFailsStartNamingTheWheel) {
    slave.event_tpdos_on_rpdo = false;  // a drive whose event-driven TPDOs never come
    Cia402WheelDrives drv(cfg, bus, test::g_clock);
    const hal::StartResult r = drv.start();
    EXPECT_FALSE(r.ok);
    EXPECT_STREQ(r.message,
                 "node 1 (right and left wheels): first feedback: no TPDO with the right wheel's position and velocity "
                 "within 500 ms after operation enabled (profile torque: event-driven TPDOs come on change or at the "
                 "event timer; set tpdo_event_timer_ms)");
    // The torque-0 RPDO was repeated every state_poll_ms meanwhile, nothing else was sent but
    // the host heartbeat every 100 ms.
    V s = sent(bus);
    const auto hb = std::count(s.begin(), s.end(), "77F#05");
    EXPECT_GE(hb, 5);
    EXPECT_LE(hb, 7);
    s.erase(std::remove(s.begin(), s.end(), "77F#05"), s.end());
    EXPECT_EQ(s.back(), "201#0F0000000000");
    EXPECT_GT(std::count(s.begin(), s.end(), "201#0F0000000000"), 100);
}

TEST_F(ZlacNode, CycleHasNoSyncAndUsesCurrentUnits) {
    Cia402WheelDrives drv(cfg, bus, test::g_clock);
    ASSERT_TRUE(drv.start().ok);
    bus.clear_sent();
    net.enabled = false;
    hal::TorqueCommand c;
    c.torque_nm[0] = 1.0;  // 2 A = 2000 mA (0x07D0)
    c.torque_nm[1] = 1.0;  // mirrored: -2000 mA (0xF830)
    drv.write(0, c);
    EXPECT_EQ(sent(bus), (V{"201#0F00D00730F8", "77F#05"}));  // no SYNC; the first write's host heartbeat
    drv.read(0, fb);
    bus.inject(frame("181#00100000580200"));    // DLC 7: ignored
    bus.inject(frame("181#0010000058020000"));  // right: 4096 counts, 600 × 0.1 rpm = 60 rpm
    bus.inject(frame("281#00F0FFFFA8FDFFFF"));  // left: -4096 counts, -600 → mirrored +
    bus.inject(frame("381#37021400ECFF"));      // statusword 0x0237, right 20 × 0.1 A, left -20
    const hal::LinkStatus ls = drv.read(1 * kMs, fb);
    EXPECT_EQ(ls.rx_frames, 3u);
    EXPECT_EQ(ls.rx_ignored, 1u);  // the malformed first one
    EXPECT_NEAR(fb.wheel[0].angle_rad, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[0].velocity_rad_s, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[0].torque_nm, 1.0, 1e-12);  // 2 A × 0.5 Nm/A
    EXPECT_NEAR(fb.wheel[1].angle_rad, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[1].velocity_rad_s, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[1].torque_nm, 1.0, 1e-12);
    EXPECT_EQ(fb.wheel[0].status, 0x0237u);
    EXPECT_EQ(fb.wheel[1].status, 0x0237u);
    // One node, both wheels: an EMCY faults both.
    bus.inject(frame("081#0032010000000000"));
    drv.read(2 * kMs, fb);
    EXPECT_TRUE(fb.wheel[0].fault);
    EXPECT_TRUE(fb.wheel[1].fault);
    EXPECT_EQ(fb.wheel[1].error, 0x01013200u);
}

TEST_F(ZlacNode, StopWithoutSync) {
    Cia402WheelDrives drv(cfg, bus, test::g_clock);
    ASSERT_TRUE(drv.start().ok);
    bus.clear_sent();
    drv.stop();
    EXPECT_EQ(sent(bus), (V{"201#0F0000000000", "201#020000000000", "000#8001"}));
}

// Offset style (base + k·0x800), nothing shared, CST: two axes on node 5.
TEST(DualChannelOffset, StartUpAddressesBothAxesAndCycles) {
    test::g_now_ns = 0;
    can::FakeBus bus;
    FakeSlave slave{5};
    slave.add_axis({0x6040, 0}, {0x6041, 0});
    slave.add_axis({0x6840, 0}, {0x6841, 0});
    FakeNet net;
    net.slave[0] = &slave;
    net.attach(bus);
    Cia402Config cfg;
    cfg.wheel[0] = {5, 0, +1};
    cfg.wheel[1] = {5, 1, -1};
    cfg.rated_torque_nm = 2.0;
    Cia402WheelDrives drv(cfg, bus, test::g_clock);
    const hal::StartResult r = drv.start();
    ASSERT_TRUE(r.ok) << r.message;
    const V s = sent(bus);
    EXPECT_EQ(s[0], "77F#05");
    EXPECT_EQ(s[1], "000#8205");
    EXPECT_EQ(s[2], "605#2F6060000A000000");
    EXPECT_EQ(s[3], "605#2F6068000A000000");
    // one consumer entry for the node, 0x6007 per axis (0x6007, 0x6807), each read back
    EXPECT_GE(
        find_run(s, {"605#2B17100064000000", "605#231610012C017F00", "605#4016100100000000", "605#2B07600003000000",
                     "605#4007600000000000", "605#2B07680003000000", "605#4007680000000000", "605#2B71600000000000"}),
        0);
    EXPECT_GE(find_run(s, {"605#2300160110004060", "605#2300160210007160", "605#2300160310004068",
                           "605#2300160410007168", "605#2F00160004000000"}),
              0);
    EXPECT_GE(find_run(s, {"605#23021A0110004160", "605#23021A0210007760", "605#23021A0310004168",
                           "605#23021A0410007768", "605#2F021A0004000000"}),
              0);
    EXPECT_GE(find_run(s, {"605#2B71600000000000", "605#2B71680000000000", "000#0105"}), 0);
    // axis 0, then axis 1 to Switched On; Enable Operation to both back to back; both confirmed
    const V enable = {"605#4041600000000000", "605#2B40600006000000", "605#4041600000000000", "605#2B40600007000000",
                      "605#4041600000000000", "605#4041680000000000", "605#2B40680006000000", "605#4041680000000000",
                      "605#2B40680007000000", "605#4041680000000000", "605#2B4060000F000000", "605#2B4068000F000000",
                      "605#4041600000000000", "605#4041680000000000"};
    EXPECT_GE(find_run(s, enable), 0);
    ASSERT_GE(s.size(), 3u);
    EXPECT_EQ((V{s[s.size() - 3], s[s.size() - 2], s.back()}),
              (V{"605#4041680000000000", "205#0F0000000F000000", "080#"}));  // then first feedback
    EXPECT_EQ(slave.axis(0).state, DriveState::operation_enabled);
    EXPECT_EQ(slave.axis(1).state, DriveState::operation_enabled);

    slave.set(0x6064, 0, 4096, 4);
    slave.set(0x6864, 0, 8192, 4);
    bus.clear_sent();
    hal::DriveFeedback fb;
    drv.read(0, fb);
    hal::TorqueCommand c;
    c.torque_nm[0] = 1.0;
    c.torque_nm[1] = 1.0;
    drv.write(0, c);
    EXPECT_EQ(sent(bus), (V{"205#0F00F4010F000CFE", "080#", "77F#05"}));
    const hal::LinkStatus ls = drv.read(1 * kMs, fb);
    EXPECT_EQ(ls.rx_frames, 3u);
    EXPECT_NEAR(fb.wheel[0].angle_rad, 2 * kPi, 1e-12);
    EXPECT_NEAR(fb.wheel[1].angle_rad, -4 * kPi, 1e-12);
    EXPECT_EQ(fb.wheel[1].status, 0x0237u);
}

}  // namespace
}  // namespace ddmr::cia402
