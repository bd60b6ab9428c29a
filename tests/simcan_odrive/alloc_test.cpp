// Zero heap allocations in the cycles of the closed loop over co-simulated CAN: the firmware's
// cycle, the real ODrive driver, the LoopbackBus, SimNode and the simulated ODrive axes
// (on_frame / tick) all run inside run_fixed_rate here (the CoSimClock steps the node while the
// executive waits). The counting allocator sees every malloc / operator new of this thread.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "closed_loop.hpp"

using namespace ddmr;

namespace {
std::uint64_t allocations() { return test::allocations_this_thread(); }
}  // namespace

TEST(OdriveCoSimAllocation, CounterIsActive) {
    ASSERT_TRUE(test::alloc_counter_active());
    const std::uint64_t before = test::allocations_this_thread();
    void* volatile p = ::operator new(16);
    ::operator delete(p);
    EXPECT_EQ(test::allocations_this_thread() - before, 1u);
}

TEST(OdriveCoSimAllocation, PaperCircleOverCanAllocatesNothingPerCycle) {
    ASSERT_TRUE(test::alloc_counter_active());
    const host::AppConfig cfg = simtest::paper_scenario(20.0);
    const simtest::CanRun r = simtest::run_circle_over_can(cfg, simtest::shipped_can_config(), {}, &allocations);
    ASSERT_TRUE(r.started) << r.start_message;
    EXPECT_EQ(r.exec.cycles, 20000u);
    EXPECT_EQ(r.state, fw::SupervisorState::run);
    EXPECT_EQ(r.cycle_allocations, 0u) << "heap allocations during 20,000 co-simulated cycles";
}

TEST(OdriveCoSimAllocation, FaultPathsAllocateNothingEither) {
    ASSERT_TRUE(test::alloc_counter_active());
    // Dropped feedback, then a drive error (fault latch, zero torque, Estop frames, refused torque).
    const host::AppConfig cfg = simtest::paper_scenario(3.0);
    sim::FaultSwitches f;
    f.drop_share = 0.1;
    f.drive_error_at_s = 1.5;
    f.drive_error_wheel = 1;
    const simtest::CanRun r = simtest::run_circle_over_can(cfg, simtest::shipped_can_config(), f, &allocations);
    ASSERT_TRUE(r.started) << r.start_message;
    EXPECT_EQ(r.state, fw::SupervisorState::fault);
    EXPECT_EQ(r.fault, fw::FaultReason::drive_fault);
    EXPECT_EQ(r.fault_wheel, 1);
    EXPECT_EQ(r.fault_code, sim::odrive_codes::kAxisMotorFailed);
    EXPECT_GT(r.node.tx_dropped, 0u);
    EXPECT_EQ(r.cycle_allocations, 0u);
}
