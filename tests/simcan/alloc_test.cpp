// The cycle's contract over CAN co-simulation: after start() and begin(), the firmware's cycle on
// the real CiA 402 driver, with the simulated CiA 402 drives stepping in the same thread
// (SimNode + emulator on_frame()/tick() on every CoSimClock wait), allocates nothing.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "cosim_cycle.hpp"

namespace ddmr::simcan_test {
namespace {

TEST(SimCanZeroAllocation, CounterIsActive) {
    ASSERT_TRUE(ddmr::test::alloc_counter_active());
    const std::uint64_t before = ddmr::test::allocations_this_thread();
    void* volatile p = ::operator new(16);  // a call, not a new-expression: cannot be elided
    ::operator delete(p);
    EXPECT_EQ(ddmr::test::allocations_this_thread() - before, 1u);
}

fw::ExecutiveStats expect_no_allocation(CoSimCycle& run, double seconds) {
    const std::uint64_t before = ddmr::test::allocations_this_thread();
    const fw::ExecutiveStats st = run.run(seconds);
    const std::uint64_t after = ddmr::test::allocations_this_thread();
    EXPECT_EQ(after - before, 0u) << "heap allocations during " << st.cycles << " co-simulated cycles";
    return st;
}

TEST(SimCanZeroAllocation, PaperCircleOverCiA402Cst) {
    ASSERT_TRUE(ddmr::test::alloc_counter_active());
    auto co = std::make_unique<CoSimCycle>(cst_scenario());
    ASSERT_TRUE(co->begin()) << co->message;
    const fw::ExecutiveStats st = expect_no_allocation(*co, 5.0);
    EXPECT_EQ(st.cycles, 5000u);
    EXPECT_EQ(co->cycle.state(), fw::SupervisorState::run) << fw::to_string(co->cycle.fault());
}

TEST(SimCanZeroAllocation, PaperCircleOverTheDualChannelProfileTorqueDrive) {
    ASSERT_TRUE(ddmr::test::alloc_counter_active());
    auto co = std::make_unique<CoSimCycle>(zlac_scenario());
    ASSERT_TRUE(co->begin()) << co->message;
    const fw::ExecutiveStats st = expect_no_allocation(*co, 5.0);
    EXPECT_EQ(st.cycles, 2500u);  // 500 Hz
    EXPECT_EQ(co->cycle.state(), fw::SupervisorState::run) << fw::to_string(co->cycle.fault());
}

TEST(SimCanZeroAllocation, FeedbackDropThenInjectedDriveError) {
    ASSERT_TRUE(ddmr::test::alloc_counter_active());
    sim::FaultSwitches faults;
    faults.drop_share = 0.1;
    faults.drive_error_at_s = 2.0;
    faults.drive_error_wheel = 1;
    auto co = std::make_unique<CoSimCycle>(cst_scenario(), faults);
    ASSERT_TRUE(co->begin()) << co->message;
    expect_no_allocation(*co, 5.0);
    EXPECT_EQ(co->cycle.state(), fw::SupervisorState::fault);
    EXPECT_EQ(co->cycle.fault(), fw::FaultReason::drive_fault);
    EXPECT_EQ(co->cycle.fault_wheel(), 1);
    EXPECT_EQ(co->cycle.fault_code() & 0xFFFFu, 0x2310u);
}

}  // namespace
}  // namespace ddmr::simcan_test
