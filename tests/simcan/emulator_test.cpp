// The simulated CiA 402 drives frame by frame: every request and every expected answer is
// written by hand from docs/can-protocols.md §2 (COB-IDs, NMT, SDO command bytes, abort codes,
// statusword masks, PDO mapping entries), never produced by the codecs under test.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "cia402_emulator.hpp"
#include "ddmr/cia402/descriptor.hpp"
#include "ddmr/sim/can_emulators.hpp"
#include "frames.hpp"

namespace ddmr::sim {
namespace {

using cia402::Cia402Config;
using cia402::DriveState;
using cia402::NmtState;
using simcan_test::frame;
using simcan_test::strs;
using simcan_test::V;

// The statusword patterns of docs/can-protocols.md §2, spelled out here (not the driver's decoder).
bool is_switch_on_disabled(std::uint32_t sw) { return (sw & 0x4F) == 0x40; }
bool is_ready(std::uint32_t sw) { return (sw & 0x6F) == 0x21; }
bool is_switched_on(std::uint32_t sw) { return (sw & 0x6F) == 0x23; }
bool is_enabled(std::uint32_t sw) { return (sw & 0x6F) == 0x27; }
bool is_quick_stop(std::uint32_t sw) { return (sw & 0x6F) == 0x07; }
bool is_fault_reaction(std::uint32_t sw) { return (sw & 0x4F) == 0x0F; }
bool is_fault(std::uint32_t sw) { return (sw & 0x4F) == 0x08; }
bool is_not_ready(std::uint32_t sw) { return (sw & 0x4F) == 0x00; }

sim::PlantConfig still_plant() {
    sim::PlantConfig p;
    p.disturbance.enabled = false;  // the robot stays where it is unless a drive pushes it
    return p;
}

class Emulator : public ::testing::Test {
protected:
    // Node 1 = right, node 2 = left (mirrored), CST, 4096 counts/rev, rated torque 2 Nm.
    void SetUp() override {
        cfg.wheel[0] = {1, 0, +1};
        cfg.wheel[1] = {2, 0, -1};
        cfg.rated_torque_nm = 2.0;
        cfg.max_torque_nm = 4.0;
    }
    void make(const Cia402EmulatorOptions& opt = {}, bool skip_boot = true) {
        emu = std::make_unique<Cia402Emulator>(cfg, opt);
        robot = std::make_unique<SimRobot>(still_plant(), SensorConfig{});
        if (skip_boot) tick(0.0);  // power-on boot-up frames out of the way
    }
    V rx(const std::string& s) {
        out.clear();
        emu->on_frame(frame(s), t, out);
        return strs(out);
    }
    V tick(double dt = 0.0005) {
        t += dt;
        robot->advance_to(t);
        out.clear();
        emu->tick(t, *robot, out);
        return strs(out);
    }
    V inject(int wheel) {
        out.clear();
        emu->inject_drive_error(wheel, t, out);
        return strs(out);
    }
    std::uint32_t sw(int wheel) const { return emu->statusword(wheel); }
    // Controlword over SDO, expecting the download response.
    void cw(std::uint8_t node, std::uint16_t value) {
        char req[32], resp[32];
        std::snprintf(req, sizeof req, "6%02X#2B406000%02X%02X0000", node, value & 0xFF, value >> 8);
        std::snprintf(resp, sizeof resp, "5%02X#6040600000000000", 0x80 + node);
        EXPECT_EQ(rx(req), V{resp}) << req;
    }
    void enable(std::uint8_t node) {
        cw(node, 0x0006);
        cw(node, 0x0007);
        cw(node, 0x000F);
    }
    // TPDO1 = [position, velocity], TPDO2 = [statusword, torque actual], RPDO1 = [controlword,
    // target torque], all SYNC-driven (type 1): the frames the firmware's driver sends.
    void map_like_the_driver_node1() {
        const V req = {
            "601#2300180181010080", "601#2F00180201000000", "601#2F001A0000000000", "601#23001A0120006460",
            "601#23001A0220006C60", "601#2F001A0002000000", "601#2300180181010000", "601#2301180181020080",
            "601#2F01180201000000", "601#2F011A0000000000", "601#23011A0110004160", "601#23011A0210007760",
            "601#2F011A0002000000", "601#2301180181020000", "601#2300140101020080", "601#2F00140201000000",
            "601#2F00160000000000", "601#2300160110004060", "601#2300160210007160", "601#2F00160002000000",
            "601#2300140101020000", "601#2F6060000A000000",
        };
        for (const auto& r : req) {
            // download response: 0x60, same index and sub-index, data 0
            const std::string expected = "581#60" + r.substr(6, 6) + "00000000";
            EXPECT_EQ(rx(r), V{expected}) << r;
        }
    }

    Cia402Config cfg;
    std::unique_ptr<Cia402Emulator> emu;
    std::unique_ptr<SimRobot> robot;
    FrameOut out;
    double t = 0.0;
};

// --- power-on, NMT, heartbeat ------------------------------------------------------------------
TEST_F(Emulator, PowerOnSendsOneBootUpPerNode) {
    make({}, false);
    EXPECT_EQ(tick(0.0), (V{"701#00", "702#00"}));
    EXPECT_EQ(tick(), V{});
    EXPECT_EQ(emu->nmt_state(0), NmtState::pre_operational);
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
}

TEST_F(Emulator, RxIdsAreNmtSyncRpdosAndSdoRequestsOfItsNodes) {
    make();
    EXPECT_EQ(emu->rx_ids(), (std::vector<std::uint32_t>{0x000, 0x080, 0x201, 0x301, 0x401, 0x501, 0x601, 0x202, 0x302,
                                                         0x402, 0x502, 0x602, 0x77F}));  // + host heartbeat
    EXPECT_STREQ(emu->protocol(), "cia402");
}

TEST_F(Emulator, NmtResetCommunicationAndResetNodeBootUpAgainNodeZeroIsAll) {
    make();
    EXPECT_EQ(rx("000#8201"), V{"701#00"});
    EXPECT_EQ(rx("000#8202"), V{"702#00"});
    EXPECT_EQ(rx("000#8200"), (V{"701#00", "702#00"}));
    EXPECT_EQ(rx("000#8100"), (V{"701#00", "702#00"}));
    EXPECT_EQ(rx("000#8203"), V{});  // node 3 is not here
    EXPECT_EQ(rx("000#0301"), V{});  // no such command: ignored
    EXPECT_EQ(rx("000#82"), V{});    // DLC 1: ignored
    EXPECT_EQ(emu->status().rx_ignored, 2u);
}

TEST_F(Emulator, HeartbeatAtTheWrittenTimeWithTheNmtState) {
    make();
    EXPECT_EQ(rx("601#2B17100064000000"), V{"581#6017100000000000"});  // 0x1017 = 100 ms
    EXPECT_EQ(rx("601#4017100000000000"), V{"581#4B17100064000000"});
    V hb;
    auto run_100ms = [&] {
        hb.clear();
        for (int i = 0; i < 200; ++i)  // 0.5 ms ticks
            for (const auto& f : tick())
                if (f[0] == '7') hb.push_back(f);
    };
    run_100ms();
    EXPECT_EQ(hb, V{"701#7F"});  // pre-operational, once, at 100 ms; node 2 has no heartbeat yet
    EXPECT_EQ(rx("000#0101"), V{});
    run_100ms();
    EXPECT_EQ(hb, V{"701#05"});
    rx("000#0201");
    run_100ms();
    EXPECT_EQ(hb, V{"701#04"});
    // Stopped: SDO is not served.
    EXPECT_EQ(rx("601#4041600000000000"), V{});
    rx("000#8001");
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600050020000"});
}

TEST_F(Emulator, ResetCommunicationKeepsTheApplicationResetNodeDoesNot) {
    make();
    EXPECT_EQ(rx("601#2F6060000A000000"), V{"581#6060600000000000"});
    EXPECT_EQ(rx("601#2B17100064000000"), V{"581#6017100000000000"});
    rx("000#8201");
    EXPECT_EQ(rx("601#4060600000000000"), V{"581#4F6060000A000000"});  // mode stays 10
    EXPECT_EQ(rx("601#4017100000000000"), V{"581#4B17100000000000"});  // heartbeat back to 0
    rx("000#8101");
    EXPECT_EQ(rx("601#4060600000000000"), V{"581#4F60600000000000"});  // mode back to 0
    EXPECT_TRUE(is_not_ready(sw(0)));                                  // application restart ...
    tick();
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));  // ... then switch-on disabled
}

// --- SDO server ---------------------------------------------------------------------------------
TEST_F(Emulator, SdoExampleOfTheProtocolDocument) {
    make();
    EXPECT_EQ(rx("601#2F60600003000000"), V{"581#6060600000000000"});  // 0x6060 = 3
    EXPECT_EQ(rx("601#4061600000000000"), V{"581#4F61600003000000"});  // display follows
    EXPECT_EQ(rx("601#4000100000000000"), V{"581#4300100092010200"});  // device type 0x00020192
}

TEST_F(Emulator, SdoAbortCodes) {
    make();
    EXPECT_EQ(rx("601#4000200000000000"), V{"581#8000200000000206"});  // 0x2000: no object 0x06020000
    EXPECT_EQ(rx("601#2B00200001000000"), V{"581#8000200000000206"});
    EXPECT_EQ(rx("601#4041600100000000"), V{"581#8041600111000906"});  // 0x6041:01: no sub-index 0x06090011
    EXPECT_EQ(rx("601#4040680000000000"), V{"581#8040680000000206"});  // one channel: no 0x6840
    EXPECT_EQ(rx("601#2B60600003000000"), V{"581#8060600010000706"});  // 2 bytes into i8: 0x06070010
    EXPECT_EQ(rx("601#2360600003000000"), V{"581#8060600010000706"});  // 4 bytes into i8
    EXPECT_EQ(rx("601#2F60600002000000"), V{"581#8060600030000906"});  // mode 2 unsupported: 0x06090030
    EXPECT_EQ(rx("601#2F606000FF000000"), V{"581#8060600030000906"});  // mode -1
    EXPECT_EQ(rx("601#2B41600000000000"), V{"581#8041600002000106"});  // statusword read-only: 0x06010002
    EXPECT_EQ(rx("601#2364600000000000"), V{"581#8064600002000106"});  // position actual read-only
    EXPECT_EQ(rx("601#2376600000000000"), V{"581#8076600030000906"});  // rated torque 0
    EXPECT_EQ(rx("601#2140600002000000"), V{"581#8040600001000405"});  // segmented: 0x05040001
    EXPECT_EQ(rx("601#8060600000000405"), V{});                        // client abort: nothing
    EXPECT_EQ(rx("601#40416000"), V{});                                // DLC 4: not an SDO
    EXPECT_EQ(rx("602#4076600000000000"), V{"582#43766000D0070000"});  // node 2 rated torque 2000 mNm
}

TEST_F(Emulator, ObjectsTheFirmwareReadsAndWrites) {
    make();
    EXPECT_EQ(rx("601#2B71600000000000"), V{"581#6071600000000000"});  // target torque 0
    EXPECT_EQ(rx("601#4071600000000000"), V{"581#4B71600000000000"});
    EXPECT_EQ(rx("601#4064600000000000"), V{"581#4364600000000000"});  // position actual i32
    EXPECT_EQ(rx("601#406C600000000000"), V{"581#436C600000000000"});  // velocity actual i32
    EXPECT_EQ(rx("601#4077600000000000"), V{"581#4B77600000000000"});  // torque actual i16
    EXPECT_EQ(rx("601#4040600000000000"), V{"581#4B40600000000000"});  // controlword u16
    EXPECT_EQ(rx("601#4000180000000000"), V{"581#4F00180005000000"});  // TPDO1 comm: 5 sub-indices
    EXPECT_EQ(rx("601#4000180100000000"), V{"581#4300180181010000"});  // TPDO1 COB-ID 0x181, enabled
    EXPECT_EQ(rx("601#4001180100000000"), V{"581#4301180181020080"});  // TPDO2 0x281, disabled
    EXPECT_EQ(rx("601#4000140100000000"), V{"581#4300140101020000"});  // RPDO1 COB-ID 0x201
    EXPECT_EQ(rx("601#40001A0000000000"), V{"581#4F001A0001000000"});  // default TPDO1: one entry ...
    EXPECT_EQ(rx("601#40001A0100000000"), V{"581#43001A0110004160"});  // ... the statusword
    EXPECT_EQ(rx("601#4000160100000000"), V{"581#4300160110004060"});  // default RPDO1: controlword
}

// --- CiA 402 state machine ----------------------------------------------------------------------
TEST_F(Emulator, StateMachineWalkWithExactStatuswords) {
    make();
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600050020000"});
    EXPECT_TRUE(is_switch_on_disabled(0x0250));
    cw(1, 0x000F);  // enable operation from switch-on disabled: no transition
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
    cw(1, 0x0006);
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600031020000"});
    EXPECT_TRUE(is_ready(0x0231));
    cw(1, 0x0007);
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600033020000"});
    EXPECT_TRUE(is_switched_on(0x0233));
    cw(1, 0x000F);
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600037020000"});
    EXPECT_TRUE(is_enabled(0x0237));
    cw(1, 0x0007);  // disable operation
    EXPECT_TRUE(is_switched_on(sw(0)));
    cw(1, 0x000F);
    cw(1, 0x0002);  // quick stop
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600017020000"});
    EXPECT_TRUE(is_quick_stop(0x0217));
    cw(1, 0x000F);  // transition 16
    EXPECT_TRUE(is_enabled(sw(0)));
    cw(1, 0x0006);  // shutdown from operation enabled
    EXPECT_TRUE(is_ready(sw(0)));
    cw(1, 0x0002);  // quick stop from ready: switch-on disabled
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
    enable(1);
    cw(1, 0x0000);  // disable voltage
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
    EXPECT_TRUE(is_switch_on_disabled(sw(1)));  // node 2 never moved
}

TEST_F(Emulator, InjectedErrorFaultsWithEmcyAndFaultResetOnTheRisingEdgeOfBit7) {
    make();
    enable(1);
    rx("601#2F6060000A000000");
    EXPECT_EQ(inject(0), V{"081#1023030000000000"});  // 0x2310 over-current, register 0x03
    EXPECT_TRUE(is_fault_reaction(sw(0)));
    EXPECT_EQ(emu->status().error[0], 0x2310u);
    EXPECT_FALSE(emu->status().torque_enabled[0]);
    tick();
    EXPECT_TRUE(is_fault(sw(0)));
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600018020000"});
    EXPECT_EQ(rx("601#4001100000000000"), V{"581#4F01100003000000"});  // error register 0x1001
    cw(1, 0x000F);                                                     // no fault reset: stays
    EXPECT_TRUE(is_fault(sw(0)));
    cw(1, 0x0000);
    EXPECT_EQ(rx("601#2B40600080000000"), (V{"081#0000000000000000", "581#6040600000000000"}));  // error reset
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
    EXPECT_EQ(emu->status().error[0], 0u);
    EXPECT_EQ(rx("601#4001100000000000"), V{"581#4F01100000000000"});
    enable(1);
    EXPECT_TRUE(is_enabled(sw(0)));
}

TEST_F(Emulator, NoEmcyFromAStoppedNode) {
    make();
    rx("000#0202");
    EXPECT_EQ(inject(1), V{});
    tick();
    EXPECT_TRUE(is_fault(sw(1)));
}

// --- heartbeat consumer (0x1016) and abort connection option (0x6007) ---------------------------
class Consumer : public Emulator {
protected:
    // Node 1 operational, axis Operation Enabled in CST commanding +1 Nm, consuming node 127's
    // heartbeat with 300 ms, abort connection option `code`.
    void drive_with_consumer(std::uint16_t code) {
        make();
        map_like_the_driver_node1();
        // 0x1016:01 = 0x007F012C (node 127 = 0x7F, 300 ms = 0x012C), UNSIGNED32: command 0x23
        EXPECT_EQ(rx("601#231610012C017F00"), V{"581#6016100100000000"});
        char req[32];
        std::snprintf(req, sizeof req, "601#2B076000%02X000000", code);  // 0x6007 INTEGER16: command 0x2B
        EXPECT_EQ(rx(req), V{"581#6007600000000000"});
        rx("000#0101");
        enable(1);
        rx("77F#05");  // arms the consumer
        rx("201#0F00F401");
        rx("080#");
        tick();
        ASSERT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 1.0);
    }
    // Ticks of 1 ms without a host heartbeat until the EMCY comes; returns the tick's frames.
    V until_emcy(double& lost_after_s) {
        const double t0 = t;
        for (int i = 0; i < 1000; ++i) {
            V f = tick(0.001);
            for (const auto& s : f)
                if (s.rfind("081#", 0) == 0) {
                    lost_after_s = t - t0;
                    return f;
                }
        }
        lost_after_s = -1;
        return {};
    }
};

TEST_F(Consumer, ObjectsAnswerUploadsAndRefuseBadValues) {
    make();
    EXPECT_EQ(rx("601#4016100000000000"), V{"581#4F16100001000000"});  // 0x1016:00 = 1 entry
    EXPECT_EQ(rx("601#4016100100000000"), V{"581#4316100100000000"});  // :01 = 0 after a reset
    EXPECT_EQ(rx("601#4007600000000000"), V{"581#4B07600001000000"});  // 0x6007 = 1 (fault) after a reset
    EXPECT_EQ(rx("601#231610012C017F00"), V{"581#6016100100000000"});
    EXPECT_EQ(rx("601#4016100100000000"), V{"581#431610012C017F00"});
    EXPECT_EQ(rx("601#2B07600003000000"), V{"581#6007600000000000"});
    EXPECT_EQ(rx("601#4007600000000000"), V{"581#4B07600003000000"});
    EXPECT_EQ(emu->heartbeat_consumer(0), 0x007F012Cu);
    EXPECT_EQ(emu->abort_connection(0), 3);
    EXPECT_EQ(rx("601#2B07600004000000"), V{"581#8007600030000906"});  // 4: value range 0x06090030
    EXPECT_EQ(rx("601#2F07600003000000"), V{"581#8007600010000706"});  // 1 byte for an INTEGER16: 0x06070010
    EXPECT_EQ(rx("601#2F16100005000000"), V{"581#8016100002000106"});  // :00 read-only 0x06010002
    EXPECT_EQ(rx("601#231610022C017F00"), V{"581#8016100211000906"});  // no :02 0x06090011
    EXPECT_EQ(rx("601#2316100164000001"), V{"581#8016100130000906"});  // reserved bits 31..24
    EXPECT_EQ(rx("601#4007680000000000"), V{"581#8007680000000206"});  // node 1 has one axis: no 0x6807
}

TEST_F(Consumer, QuickStopOnLossWithEmcy8130AndTorqueZero) {
    drive_with_consumer(3);
    for (int i = 0; i < 5; ++i) {  // fed every 100 ms: no loss over 500 ms
        for (int k = 0; k < 100; ++k) tick(0.001);
        rx("77F#05");
    }
    EXPECT_EQ(emu->heartbeat_losses(), 0u);
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 1.0);
    double lost = 0;
    const V f = until_emcy(lost);
    // EMCY 0x081: code 0x8130 little-endian, error register 0x11 (generic + communication), 5 zero bytes
    ASSERT_FALSE(f.empty());
    EXPECT_EQ(f[0], "081#3081110000000000");
    EXPECT_NEAR(lost, 0.301, 1e-9);  // the first tick past 300 ms
    EXPECT_TRUE(is_quick_stop(sw(0)));
    EXPECT_EQ(emu->status().state[0], 0x0217u);
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);
    EXPECT_EQ(emu->target_torque_raw(0), 0);
    EXPECT_EQ(rx("601#4001100000000000"), V{"581#4F01100011000000"});  // error register 0x1001
    tick();
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);
    EXPECT_FALSE(emu->status().torque_enabled[0]);
    for (int k = 0; k < 500; ++k) EXPECT_EQ(tick(0.001), V{}) << k;  // one EMCY per loss, not one per tick
    EXPECT_EQ(emu->heartbeat_losses(), 1u);
}

TEST_F(Consumer, FaultReactionOnLoss) {
    drive_with_consumer(1);
    double lost = 0;
    EXPECT_EQ(until_emcy(lost), V{"081#3081110000000000"});
    EXPECT_TRUE(is_fault_reaction(sw(0)));
    EXPECT_EQ(emu->status().error[0], 0x8130u);
    tick();
    EXPECT_TRUE(is_fault(sw(0)));
    EXPECT_EQ(emu->status().state[0], 0x0218u);
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);
}

TEST_F(Consumer, DisableVoltageOnLoss) {
    drive_with_consumer(2);
    double lost = 0;
    EXPECT_EQ(until_emcy(lost), V{"081#3081110000000000"});
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
    EXPECT_EQ(emu->status().state[0], 0x0250u);
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);
    rx("201#0F00F401");  // the host back: enable operation from switch-on disabled does nothing
    rx("080#");
    tick();
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);
}

TEST_F(Consumer, NotArmedWithoutAHeartbeatNorOutsideOperational) {
    make();
    rx("601#2300180181010080");  // TPDO1 off: every tick below must be silent
    rx("601#231610012C017F00");
    rx("000#0101");
    for (int k = 0; k < 1000; ++k) EXPECT_EQ(tick(0.001), V{});  // never heard of node 127: not armed (CiA 301)
    rx("77F#05");
    rx("000#8001");  // pre-operational: not watched
    for (int k = 0; k < 1000; ++k) EXPECT_EQ(tick(0.001), V{});
    EXPECT_EQ(rx("77E#05"), V{});  // another node's heartbeat does not feed it
    rx("000#0101");
    double lost = 0;
    EXPECT_EQ(until_emcy(lost), V{"081#3081110000000000"});  // stale since before pre-operational
    EXPECT_NEAR(lost, 0.001, 1e-9);
}

// --- PDOs ---------------------------------------------------------------------------------------
TEST_F(Emulator, PdoMappingWrittenOverSdoDrivesSyncTpdosAndRpdos) {
    Cia402EmulatorOptions opt;
    opt.position_offset_counts[0] = 0x12345678;
    make(opt);
    map_like_the_driver_node1();
    tick();
    EXPECT_EQ(rx("080#"), V{});  // pre-operational: no PDOs
    EXPECT_EQ(tick(), V{});
    rx("000#0101");
    EXPECT_EQ(tick(), V{});  // type 1: nothing without SYNC
    EXPECT_EQ(rx("080#"), V{});
    EXPECT_EQ(tick(), (V{"181#7856341200000000", "281#50020000"}));  // pos, vel | statusword, torque
    EXPECT_EQ(tick(), V{});

    // Torque before Operation Enabled is refused (and the RPDO acts at the SYNC: type 1).
    EXPECT_EQ(rx("201#0F00F401"), V{});
    EXPECT_EQ(emu->status().refused_torque, 0u);
    rx("080#");
    EXPECT_EQ(emu->status().refused_torque, 1u);
    tick();
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);

    enable(1);
    rx("201#0F000000");
    rx("080#");
    tick();
    EXPECT_EQ(rx("201#0F00F401"), V{});  // 500 ‰ of 2 Nm
    tick();
    EXPECT_EQ(emu->status().commanded_torque_nm[0], 0.0);  // not before the SYNC
    rx("080#");
    const V f = tick();
    ASSERT_EQ(f.size(), 2u);
    EXPECT_EQ(f[1], "281#3702F401");  // operation enabled, torque actual 500 ‰
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 1.0);
    EXPECT_TRUE(emu->status().torque_enabled[0]);
    EXPECT_EQ(emu->status().refused_torque, 1u);
    EXPECT_EQ(rx("201#0F00F4"), V{});  // DLC 3 does not match the mapping: ignored
    EXPECT_EQ(rx("301#0F00"), V{});    // RPDO2 is disabled: ignored
    EXPECT_EQ(emu->status().rx_ignored, 2u);
}

TEST_F(Emulator, MirroredWheelGetsTheNegatedValue) {
    make();
    const V req = {"602#2300140102020080", "602#2F00140201000000", "602#2F00160000000000", "602#2300160110004060",
                   "602#2300160210007160", "602#2F00160002000000", "602#2300140102020000", "602#2F6060000A000000"};
    for (const auto& r : req) EXPECT_EQ(rx(r), V{"582#60" + r.substr(6, 6) + "00000000"}) << r;
    rx("000#0102");
    enable(2);
    rx("202#0F000CFE");  // -500 ‰ on the mirrored left wheel ...
    rx("080#");
    tick();
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[1], 1.0);  // ... is +1 Nm forward
    EXPECT_EQ(emu->target_torque_raw(1), -500);
}

TEST_F(Emulator, TransmissionTypeNIsEveryNthSync) {
    make();
    map_like_the_driver_node1();
    EXPECT_EQ(rx("601#2300180181010080"), V{"581#6000180100000000"});
    EXPECT_EQ(rx("601#2F00180203000000"), V{"581#6000180200000000"});  // TPDO1 every 3rd SYNC
    EXPECT_EQ(rx("601#2300180181010000"), V{"581#6000180100000000"});
    rx("000#0101");
    int tpdo1 = 0, tpdo2 = 0;
    for (int i = 0; i < 9; ++i) {
        rx("080#");
        for (const auto& f : tick()) {
            tpdo1 += f.rfind("181#", 0) == 0;
            tpdo2 += f.rfind("281#", 0) == 0;
        }
    }
    EXPECT_EQ(tpdo1, 3);
    EXPECT_EQ(tpdo2, 9);
}

TEST_F(Emulator, PdoMappingRulesOfCiA301) {
    make();
    // Mapping while the PDO is enabled: 0x06010000.
    EXPECT_EQ(rx("601#2F001A0000000000"), V{"581#80001A0000000106"});
    EXPECT_EQ(rx("601#2300180181010080"), V{"581#6000180100000000"});
    // An entry while the count is not 0: 0x06010000.
    EXPECT_EQ(rx("601#23001A0120006460"), V{"581#80001A0100000106"});
    EXPECT_EQ(rx("601#2F001A0000000000"), V{"581#60001A0000000000"});
    // Not mappable (0x6060 into a TPDO; statusword into an RPDO; 16 of 32 bits): 0x06040041.
    EXPECT_EQ(rx("601#23001A0108006060"), V{"581#80001A0141000406"});
    EXPECT_EQ(rx("601#23001A0110006460"), V{"581#80001A0141000406"});
    EXPECT_EQ(rx("601#2300140101020080"), V{"581#6000140100000000"});
    EXPECT_EQ(rx("601#2F00160000000000"), V{"581#6000160000000000"});
    EXPECT_EQ(rx("601#2300160110004160"), V{"581#8000160141000406"});
    // An object that does not exist: 0x06020000.
    EXPECT_EQ(rx("601#23001A0110000020"), V{"581#80001A0100000206"});
    // More than 64 bits: 0x06040042.
    EXPECT_EQ(rx("601#23001A0120006460"), V{"581#60001A0100000000"});
    EXPECT_EQ(rx("601#23001A0220006C60"), V{"581#60001A0200000000"});
    EXPECT_EQ(rx("601#23001A0320006460"), V{"581#60001A0300000000"});
    EXPECT_EQ(rx("601#2F001A0003000000"), V{"581#80001A0042000406"});
    EXPECT_EQ(rx("601#2F001A0005000000"), V{"581#80001A0030000906"});  // more entries than it has
    EXPECT_EQ(rx("601#2F001A0002000000"), V{"581#60001A0000000000"});
    // COB-ID: another id while enabled, a 29-bit id: 0x06090030.
    EXPECT_EQ(rx("601#2300180181010000"), V{"581#6000180100000000"});
    EXPECT_EQ(rx("601#2300180182010000"), V{"581#8000180130000906"});
    EXPECT_EQ(rx("601#2300180181010020"), V{"581#8000180130000906"});
    // Transmission type 241 reserved; inhibit time only while disabled: 0x06090030.
    EXPECT_EQ(rx("601#2F001802F1000000"), V{"581#8000180230000906"});
    EXPECT_EQ(rx("601#2B00180314000000"), V{"581#8000180330000906"});
    EXPECT_EQ(rx("601#2B00180414000000"), V{"581#8000180411000906"});  // :04 reserved
    // The mapping in effect is the one written.
    const cia402::PdoMap& m = emu->tpdo_map(0, 0);
    ASSERT_EQ(m.count, 2);
    EXPECT_EQ(m.entry[0].encoded(), 0x60640020u);
    EXPECT_EQ(m.entry[1].encoded(), 0x606C0020u);
}

TEST_F(Emulator, EventDrivenTpdosOnEnteringOperationalAtTheEventTimerAndOnChangeAfterTheInhibitTime) {
    make();
    // TPDO2 = [statusword, torque actual], type 255, inhibit 2 ms, event timer 10 ms.
    const V req = {"601#2301180181020080", "601#2F011802FF000000", "601#2B01180314000000", "601#2B0118050A000000",
                   "601#2F011A0000000000", "601#23011A0110004160", "601#23011A0210007760", "601#2F011A0002000000",
                   "601#2301180181020000", "601#2300180181010080"};
    for (const auto& r : req) EXPECT_EQ(rx(r), V{"581#60" + r.substr(6, 6) + "00000000"}) << r;
    rx("000#0101");
    std::vector<double> sent_at;
    auto run = [&](int ticks) {
        for (int i = 0; i < ticks; ++i)
            for (const auto& f : tick())
                if (f.rfind("281#", 0) == 0) sent_at.push_back(t);
    };
    const double t0 = t;
    run(61);                        // 30.5 ms, nothing changes
    ASSERT_EQ(sent_at.size(), 4u);  // on entering operational, then every 10 ms
    EXPECT_NEAR(sent_at[0] - t0, 0.0005, 1e-9);
    EXPECT_NEAR(sent_at[1] - sent_at[0], 0.010, 1e-9);
    EXPECT_NEAR(sent_at[3] - sent_at[2], 0.010, 1e-9);
    // A change (statusword) goes out at once, the next change not before 2 ms after it.
    run(8);
    sent_at.clear();
    const double tc = t;
    cw(1, 0x0006);
    run(1);
    cw(1, 0x0007);
    run(1);
    cw(1, 0x000F);
    run(6);
    ASSERT_EQ(sent_at.size(), 2u);
    EXPECT_NEAR(sent_at[0] - tc, 0.0005, 1e-9);
    EXPECT_NEAR(sent_at[1] - sent_at[0], 0.002, 1e-9);
}

// --- a dual-channel node, sub-index addressing (ZLAC8015D style) --------------------------------
class DualChannel : public Emulator {
protected:
    void SetUp() override {
        cfg.wheel[0] = {1, 1, +1};  // right = motor 2 = :02
        cfg.wheel[1] = {1, 0, -1};  // left = motor 1 = :01, mirrored
        cfg.addressing = cia402::Addressing::subindex;
        cfg.shared_objects = cia402::kSharedControlword | cia402::kSharedStatusword | cia402::kSharedModeOfOperation;
        cfg.mode = cia402::OperationMode::profile_torque;
        cfg.torque_unit = cia402::TorqueUnit::current;
        cfg.torque_constant_nm_per_a = 0.5;
        cfg.target_current_a_per_unit = 0.001;  // mA
        cfg.actual_current_a_per_unit = 0.1;    // 0.1 A
        cfg.velocity_unit = cia402::VelocityUnit::rpm_0_1;
        cfg.max_torque_nm = 5.0;
    }
};

TEST_F(DualChannel, NoCstPerChannelSubIndicesSharedControlword) {
    make();
    EXPECT_EQ(emu->node_count(), 1);
    EXPECT_EQ(emu->rx_ids(), (std::vector<std::uint32_t>{0x000, 0x080, 0x201, 0x301, 0x401, 0x501, 0x601, 0x77F}));
    EXPECT_EQ(rx("601#2F6060000A000000"), V{"581#8060600030000906"});  // no CST on this drive
    EXPECT_EQ(rx("601#2F60600004000000"), V{"581#6060600000000000"});  // profile torque, both motors
    EXPECT_EQ(emu->mode_of_operation(0), 4);
    EXPECT_EQ(emu->mode_of_operation(1), 4);
    EXPECT_EQ(rx("601#4071600000000000"), V{"581#4F71600002000000"});  // 0x6071:00 = 2 channels
    EXPECT_EQ(rx("601#4071600300000000"), V{"581#8071600311000906"});  // no motor 3
    EXPECT_EQ(rx("601#4071680000000000"), V{"581#8071680000000206"});  // no 0x800 offset here
    EXPECT_EQ(rx("601#4076600100000000"), V{"581#43766001E8030000"});  // rated torque per channel (1 Nm default)
    cw(1, 0x0006);                                                     // one controlword for both motors
    EXPECT_TRUE(is_ready(sw(0)));
    EXPECT_TRUE(is_ready(sw(1)));
    EXPECT_EQ(rx("601#2B71600210270000"), V{"581#6071600200000000"});  // 10 A before enabling ...
    EXPECT_EQ(emu->status().refused_torque, 1u);                       // ... refused
    cw(1, 0x0007);
    cw(1, 0x000F);
    EXPECT_TRUE(is_enabled(sw(0)));
    EXPECT_EQ(rx("601#2B716002D0070000"), V{"581#6071600200000000"});  // right +2000 mA
    EXPECT_EQ(rx("601#2B71600130F80000"), V{"581#6071600100000000"});  // left -2000 mA (mirrored)
    tick();
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 1.0);  // 2 A × 0.5 Nm/A
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[1], 1.0);
    EXPECT_EQ(rx("601#4077600200000000"), V{"581#4B77600214000000"});  // torque actual 20 × 0.1 A
    EXPECT_EQ(rx("601#4077600100000000"), V{"581#4B776001ECFF0000"});  // -20 on the mirrored motor
    // Motor 1 (left) faults: one EMCY for the node, the shared statusword shows the fault,
    // motor 2 keeps its torque.
    EXPECT_EQ(inject(1), V{"081#1023030000000000"});
    tick();
    EXPECT_EQ(rx("601#4041600000000000"), V{"581#4B41600018020000"});
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[1], 0.0);
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 1.0);
}

TEST_F(DualChannel, RpdoWithTheSharedControlwordAndBothTargets) {
    make();
    // RPDO1 = [controlword, target :02 (right), target :01 (left)], event-driven: acts at once.
    const V req = {"601#2300140101020080", "601#2F001402FF000000", "601#2F00160000000000",
                   "601#2300160110004060", "601#2300160210027160", "601#2300160310017160",
                   "601#2F00160003000000", "601#2300140101020000", "601#2F60600004000000"};
    for (const auto& r : req) EXPECT_EQ(rx(r), V{"581#60" + r.substr(6, 6) + "00000000"}) << r;
    rx("000#0101");
    enable(1);
    EXPECT_EQ(rx("201#0F00D00730F8"), V{});
    EXPECT_EQ(emu->target_torque_raw(0), 2000);
    EXPECT_EQ(emu->target_torque_raw(1), -2000);
    tick();
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 1.0);
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[1], 1.0);
    EXPECT_EQ(rx("201#0200D00730F8"), V{});  // quick stop through the PDO: both motors, no torque
    EXPECT_TRUE(is_quick_stop(sw(0)));
    EXPECT_TRUE(is_quick_stop(sw(1)));
    EXPECT_EQ(emu->status().refused_torque, 2u);
    tick();
    EXPECT_DOUBLE_EQ(emu->status().commanded_torque_nm[0], 0.0);
}

// --- a dual-channel node, base + k·0x800 addressing --------------------------------------------
TEST_F(Emulator, DualChannelOffsetAddressing) {
    cfg.wheel[0] = {5, 0, +1};
    cfg.wheel[1] = {5, 1, -1};
    make();
    EXPECT_EQ(rx("605#4041680000000000"), V{"585#4B41680050020000"});
    EXPECT_EQ(rx("605#2B40680006000000"), V{"585#6040680000000000"});  // axis 1 only
    EXPECT_TRUE(is_ready(sw(1)));
    EXPECT_TRUE(is_switch_on_disabled(sw(0)));
    EXPECT_EQ(rx("605#2F6068000A000000"), V{"585#6060680000000000"});
    EXPECT_EQ(emu->mode_of_operation(1), 10);
    EXPECT_EQ(emu->mode_of_operation(0), 0);
    EXPECT_EQ(rx("605#4041700000000000"), V{"585#8041700000000206"});  // no axis 2
}

TEST(Cia402EmulatorFactory, MadeFromTheCanBackendConfigAndRefusesWhatTheDriverRefuses) {
    drivers::CanBackendConfig cc = cia402::cia402_can_config();
    auto& c402 = drivers::settings_of<cia402::Cia402Config>(cc);
    c402.wheel[0] = {1, 0, +1};
    c402.wheel[1] = {2, 0, -1};
    c402.rated_torque_nm = 2.0;
    const auto emu = make_drive_emulator(cc);
    EXPECT_STREQ(emu->protocol(), "cia402");
    c402.wheel[1] = c402.wheel[0];
    EXPECT_THROW(make_cia402_emulator(cc), std::invalid_argument);
}

}  // namespace
}  // namespace ddmr::sim
