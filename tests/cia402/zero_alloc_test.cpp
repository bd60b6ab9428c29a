// The cycle's contract: after start(), read() and write() allocate nothing — 10,000 cycles with
// feedback, heartbeats, an ignored frame, an EMCY, refused sends and the tx trip on the way.
#include <gtest/gtest.h>

#include <memory>

#include "alloc_counter.hpp"
#include "ddmr/cia402/driver.hpp"
#include "test_support.hpp"

namespace ddmr::cia402 {
namespace {

using test::frame;

TEST(Cia402Cycle, TenThousandCyclesAllocateNothing) {
    ASSERT_TRUE(ddmr::test::alloc_counter_active());
    test::g_now_ns = 0;
    auto bus = std::make_unique<can::FakeBus>();
    test::FakeSlave s1{1}, s2{2};
    s1.add_axis({0x6040, 0}, {0x6041, 0});
    s2.add_axis({0x6040, 0}, {0x6041, 0});
    test::FakeNet net;
    net.slave[0] = &s1;
    net.slave[1] = &s2;
    net.attach(*bus);
    Cia402Config cfg;
    cfg.wheel[1] = {2, 0, -1};
    cfg.rated_torque_nm = 2.0;
    cfg.feedback_timeout_ms = 50;
    Cia402WheelDrives drv(cfg, *bus, test::g_clock);
    ASSERT_TRUE(drv.start().ok);
    net.enabled = false;  // the slave's object dictionary (std::map) stays out of the loop

    const can::CanFrame tpdo[4] = {frame("181#0010000000080000"), frame("281#3706F401"), frame("182#0010000000080000"),
                                   frame("282#3706F401")};
    const can::CanFrame hb[2] = {frame("701#05"), frame("702#05")};
    const can::CanFrame junk = frame("183#00");
    const can::CanFrame emcy = frame("082#1023030000000000");
    hal::DriveFeedback fb;
    hal::TorqueCommand cmd;
    std::uint32_t seq = 0;

    const std::uint64_t before = ddmr::test::allocations_this_thread();
    for (int i = 0; i < 10'000; ++i) {
        const std::int64_t t = static_cast<std::int64_t>(i) * 1'000'000;
        for (const auto& f : tpdo) {
            can::CanFrame g = f;
            can::put_i32(g.data, 0, i * 7);  // moving wheels
            bus->inject(f.id == 0x181 || f.id == 0x182 ? g : f);
        }
        if (i % 100 == 0) {
            bus->inject(hb[0]);
            bus->inject(hb[1]);
            bus->inject(junk);
        }
        if (i == 9'000) bus->inject(emcy);
        drv.read(t, fb);
        cmd.torque_nm[0] = 0.001 * (i % 1000);
        cmd.torque_nm[1] = -0.001 * (i % 1000);
        // A refused RPDO: 4 cycles in a row now and then (counted, no trip), and from cycle
        // 9,990 on every cycle (the tx trip on the 5th).
        if ((i % 1000 >= 500 && i % 1000 < 504) || i >= 9'990) bus->fail_next_sends(1);
        drv.write(t, cmd);
        bus->fail_next_sends(0);
        bus->clear_sent();
        seq = fb.wheel[0].sequence;
    }
    const std::uint64_t after = ddmr::test::allocations_this_thread();
    EXPECT_EQ(after - before, 0u);
    EXPECT_EQ(seq, 10'001u);         // start()'s first feedback + one per cycle
    EXPECT_TRUE(fb.wheel[1].fault);  // the EMCY arrived
    EXPECT_EQ(fb.wheel[1].fault_kind, hal::DriveFault::drive_error);
    EXPECT_EQ(drv.fault_causes(0), kFaultTxLost);  // first at cycle 9,994, not before
    EXPECT_EQ(fb.wheel[0].fault_kind, hal::DriveFault::tx_lost);
    EXPECT_EQ(drv.rx_ignored(), 100u);
}

}  // namespace
}  // namespace ddmr::cia402
