// boards/mps2-an500/main.cpp — the paper scenario, closed loop, on the emulated Cortex-M7.
//
// The unchanged core (firmware/) runs behind hal::WheelDrives, whose backend here is the
// simulated robot (sim/'s portable part) compiled for the target: a software-in-the-loop board.
// Every value of the run comes from ddmr_scenario.hpp, which the host's `ddmr config
// --emit-header` generated from the YAML file at build time (the parser stays on Linux), so the
// figures are those of the host's `ddmr run` of the same file, up to floating-point differences
// (docs/benchmarks.md, "Cortex-M7"). The configured dynamic law runs first, then the other three
// on the same scenario: each prints the summary figures of `ddmr run` (for the comparison,
// tests/board/) and its instruction count per cycle of the control core alone.
//
// What is measured: the SysTick (board.hpp) is read when the executive's wait_until() returns
// (the cycle starts), around the drives' read() and write() (the plant: RK4 sub-steps, the
// sensors), and when the next wait_until() is entered. core = cycle - read - write - the cost of
// the readings themselves: odometry, estimator, reference, kinematic and dynamic law, limits,
// supervisor, metrics, the telemetry record, the executive's bookkeeping. The telemetry ring is
// drained in wait_until(), outside the window, as a telemetry task would between cycles.
//
// Static storage only: the objects of a run are made once (placement into static buffers), the
// start-up heap is locked before the first cycle (sbrk.cpp), no exception, no RTTI.
#include <cstdint>
#include <new>

#include "board.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/telemetry.hpp"
#include "ddmr/firmware/trajectory.hpp"
#include "ddmr/sim/sim_drives.hpp"
#include "ddmr_scenario.hpp"

namespace {

using namespace ddmr;
namespace sc = ddmr::scenario;

// Instruction counts of one window, accumulated (counts of 40 instructions, board.hpp).
struct CostStat {
    std::uint64_t sum = 0, n = 0;
    std::uint32_t min = 0xFFFFFFFFu, max = 0;
    void add(std::uint32_t c) noexcept {
        sum += c;
        ++n;
        if (c < min) min = c;
        if (c > max) max = c;
    }
};

// The wheel drives as the cycle sees them (the simulated robot), with the time spent inside them
// measured, so the plant can be taken out of the cycle's cost.
class TimedDrives final : public hal::WheelDrives {
public:
    explicit TimedDrives(sim::SimWheelDrives& inner) : inner_(inner) {}
    const hal::GroundTruth* ground_truth() const noexcept override { return inner_.ground_truth(); }
    hal::StartResult start() override { return inner_.start(); }
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override {
        const std::uint32_t t0 = board::systick_now();
        const hal::LinkStatus l = inner_.read(now_ns, out);
        io_ += board::systick_elapsed(t0, board::systick_now());
        return l;
    }
    void write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept override {
        const std::uint32_t t0 = board::systick_now();
        inner_.write(now_ns, cmd);
        io_ += board::systick_elapsed(t0, board::systick_now());
    }
    hal::StopResult stop() noexcept override { return inner_.stop(); }
    std::uint32_t take_io() noexcept {
        const std::uint32_t v = io_;
        io_ = 0;
        return v;
    }

private:
    sim::SimWheelDrives& inner_;
    std::uint32_t io_ = 0;
};

// Lock-step time (the host run's sim::LockStepClock: time jumps to each deadline), and the
// cycle window's end and start.
class BoardClock final : public hal::Clock {
public:
    BoardClock(fw::TelemetryRing& ring, TimedDrives& drives) : ring_(ring), drives_(drives) {}
    std::int64_t now_ns() noexcept override { return t_; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override {
        const std::uint32_t end = board::systick_now();
        if (open_) {
            const std::uint32_t cycle = board::systick_elapsed(start_, end);
            const std::uint32_t io = drives_.take_io();
            // The readings' own instructions (a load each, ~3 instructions: measured at start-up
            // and printed) stay in: below the counter's resolution of 40.
            const std::uint32_t core = cycle > io ? cycle - io : 0;
            core_.add(core);
            plant_.add(io);
        }
        fw::Record r;
        while (ring_.pop(r)) {}
        if (deadline_ns > t_) t_ = deadline_ns;
        open_ = true;
        start_ = board::systick_now();
        return t_;
    }
    void close() noexcept { open_ = false; }
    const CostStat& core() const noexcept { return core_; }
    const CostStat& plant() const noexcept { return plant_; }

private:
    fw::TelemetryRing& ring_;
    TimedDrives& drives_;
    std::int64_t t_ = 0;
    bool open_ = false;
    std::uint32_t start_ = 0;
    CostStat core_, plant_;
};

const char* law_name(fw::DynamicLaw l) {
    switch (l) {
        case fw::DynamicLaw::lsm: return "lsm";
        case fw::DynamicLaw::tsm: return "tsm";
        case fw::DynamicLaw::twotsm: return "2tsm";
        case fw::DynamicLaw::pi: return "pi";
    }
    return "?";
}

// The objects of a run, in static storage, made in place for each law.
alignas(16) unsigned char g_traj_buf[sizeof(fw::CircleTrajectory) > sizeof(fw::EightTrajectory)
                                         ? (sizeof(fw::CircleTrajectory) > sizeof(fw::LineTrajectory)
                                                ? sizeof(fw::CircleTrajectory)
                                                : sizeof(fw::LineTrajectory))
                                         : (sizeof(fw::EightTrajectory) > sizeof(fw::LineTrajectory)
                                                ? sizeof(fw::EightTrajectory)
                                                : sizeof(fw::LineTrajectory))];
alignas(16) unsigned char g_robot_buf[sizeof(sim::SimRobot)];
alignas(16) unsigned char g_dyn_buf[sizeof(fw::DynamicController)];
alignas(16) unsigned char g_cycle_buf[sizeof(fw::Cycle)];
fw::TelemetryRing g_ring;

const fw::Trajectory& make_trajectory() {
    switch (sc::kTrajectory) {
        case sc::Trajectory::circle:
            return *new (g_traj_buf)
                fw::CircleTrajectory(sc::kCircle[0], sc::kCircle[1], sc::kCircle[2], sc::kCircle[3], sc::kCircle[4]);
        case sc::Trajectory::eight:
            return *new (g_traj_buf) fw::EightTrajectory(sc::kEight[0], sc::kEight[1], sc::kEight[2], sc::kEight[3]);
        case sc::Trajectory::line: break;
    }
    return *new (g_traj_buf) fw::LineTrajectory(sc::kLine[0], sc::kLine[1], sc::kLine[2], sc::kLine[3]);
}

// One run of the scenario with `law`, as host/src/runner.cpp's run() makes it. Returns false
// when the run faulted or the start-up failed.
bool run(fw::DynamicLaw law) {
    // --- initialisation (the start-up heap still open; nothing here takes any) ---
    const fw::Model model(sc::kModel);
    const fw::Trajectory& traj = make_trajectory();
    const fw::KinematicController kin(sc::kKinematicLaw, sc::kKinematicGains);
    fw::DynamicController& dyn = *new (g_dyn_buf) fw::DynamicController(law, model, sc::kDynamicGains);
    sim::SimRobot& robot = *new (g_robot_buf) sim::SimRobot(sc::kPlant, sc::kSensors);
    sim::SimWheelDrives sim_drives(robot);
    TimedDrives drives(sim_drives);
    BoardClock clock(g_ring, drives);
    fw::Cycle& cycle = *new (g_cycle_buf) fw::Cycle(sc::kCycle, model, drives, traj, kin, dyn, &g_ring, nullptr);
    fw::ExecutiveConfig ec;
    ec.max_cycles = sc::kCycles;
    ec.overrun_budget = sc::kOverrunBudget;
    board::lock_heap();  // from here on _sbrk refuses (and counts)

    cycle.arming();
    const hal::StartResult sr = drives.start();
    bool ok = sr.ok;
    fw::ExecutiveStats st{};
    if (ok && cycle.begin(clock.now_ns())) {
        ec.start_ns = clock.now_ns();
        st = fw::run_fixed_rate(clock, cycle, ec);
    }
    clock.close();
    const fw::SupervisorState end_state = cycle.state();  // at the end of the loop, as the host's summary
    const hal::StopResult stop = drives.stop();
    if (stop.confirmed) cycle.drives_disabled();

    const fw::RunMetrics& m = cycle.metrics();
    const bool faulted = end_state == fw::SupervisorState::fault || end_state == fw::SupervisorState::estop;
    board::Line l;
    l.str("ddmr m7: ")
        .str(law_name(law))
        .str(" + ")
        .str(sc::kKinematicLaw == fw::KinematicLaw::kanayama ? "kanayama" : "pursuit")
        .str(", ")
        .fixed(sc::kRateHz, 0)
        .str(" Hz, ")
        .str(sc::kSource)
        .str("\n")
        .print();
    l.str("  cycles run              ")
        .u64(st.cycles)
        .str(" (overruns ")
        .u64(st.overruns)
        .str(", skipped slots ")
        .u64(st.skipped_slots)
        .str(")\n")
        .print();
    l.str("  state                   ")
        .str(fw::to_string(end_state))
        .str(" at the end of the loop, reason ")
        .str(fw::to_string(cycle.fault()))
        .str("\n")
        .print();
    l.str("  distance error (t>")
        .fixed(sc::kCycle.transient_s, 1)
        .str("s) RMS ")
        .fixed(m.best_rms_distance(), 6)
        .str(" m, max ")
        .fixed(m.best_max_distance(), 6)
        .str(" m\n")
        .print();
    l.str("  torque total variation  ").fixed(m.tv_per_s(), 3).str(" Nm/s (sum of both wheels)\n").print();
    l.str("  peak torque             ").fixed(m.peak_torque_nm, 3).str(" Nm\n").print();
    l.str("  saturated cycles        ").u64(m.saturated_cycles).str("\n").print();
    l.str("  heap after start-up     ")
        .u64(board::heap_refusals())
        .str(" _sbrk calls refused (")
        .u64(board::heap_bytes_at_init())
        .str(" bytes taken before)\n")
        .print();
    const CostStat& c = clock.core();
    const CostStat& p = clock.plant();
    const double k = board::kInstructionsPerCount;
    l.str("  instructions per cycle  core mean ")
        .fixed(c.n ? static_cast<double>(c.sum) * k / static_cast<double>(c.n) : 0.0, 0)
        .str(", min ")
        .u64(static_cast<std::uint64_t>(c.min) * board::kInstructionsPerCount)
        .str(", max ")
        .u64(static_cast<std::uint64_t>(c.max) * board::kInstructionsPerCount)
        .str(" (+-40); plant (read+write) mean ")
        .fixed(p.n ? static_cast<double>(p.sum) * k / static_cast<double>(p.n) : 0.0, 0)
        .str(" over ")
        .u64(c.n)
        .str(" cycles\n")
        .print();
    // The exact figures, for the comparison with the host (tests/board/m7_compare.cpp).
    l.str("exact ")
        .str(law_name(law))
        .str(" cycles=")
        .u64(st.cycles)
        .str(" faulted=")
        .u64(faulted ? 1 : 0)
        .str(" state=")
        .str(fw::to_string(end_state))
        .str(" reason=")
        .str(fw::to_string(cycle.fault()))
        .str(" rms=")
        .bits(m.best_rms_distance())
        .str(" max=")
        .bits(m.best_max_distance())
        .str(" tv=")
        .bits(m.tv_per_s())
        .print();
    l.str(" peak=")
        .bits(m.peak_torque_nm)
        .str(" saturated=")
        .u64(m.saturated_cycles)
        .str(" core_mean=")
        .fixed(c.n ? static_cast<double>(c.sum) * k / static_cast<double>(c.n) : 0.0, 1)
        .str(" core_max=")
        .u64(static_cast<std::uint64_t>(c.max) * board::kInstructionsPerCount)
        .str("\n")
        .print();

    cycle.~Cycle();
    robot.~SimRobot();
    dyn.~DynamicController();
    traj.~Trajectory();
    return !faulted && board::heap_refusals() == 0;
}

// A loop of known length: n iterations of SUBS + BNE, 2 instructions each.
[[gnu::noinline]] std::uint32_t counted_loop(std::uint32_t n) {
    const std::uint32_t t0 = board::systick_now();
    asm volatile(
        "1: subs %0, %0, #1\n"
        "   bne 1b\n"
        : "+r"(n)
        :
        : "cc");
    return board::systick_elapsed(t0, board::systick_now());
}

}  // namespace

// No heap, no exceptions: the deleting destructors the virtual interfaces make the compiler emit
// name operator delete, which would pull the allocator in; they are never called.
void operator delete(void*) noexcept { __builtin_trap(); }
void operator delete(void*, std::size_t) noexcept { __builtin_trap(); }
void operator delete(void*, std::align_val_t) noexcept { __builtin_trap(); }
void operator delete(void*, std::size_t, std::align_val_t) noexcept { __builtin_trap(); }
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
extern "C" int atexit(void (*)()) { return 0; }

extern "C" int board_main() {  // called by startup.cpp after the C++ run-time is set up
    board::systick_start();
    // The counter checked against a known instruction count (QEMU -icount shift=0: 1 ns each).
    board::paint_stack();
    // What one SysTick reading costs (1000 of them, in counts of 40 instructions).
    const std::uint32_t t0 = board::systick_now();
    std::uint32_t sink = 0;
    for (int i = 0; i < 1000; ++i) sink += board::systick_now();
    const std::uint32_t probe = board::systick_elapsed(t0, board::systick_now());
    asm volatile("" : : "r"(sink));
    constexpr std::uint32_t kLoop = 500000;
    const std::uint32_t counts = counted_loop(kLoop);
    board::Line l;
    l.str("counter check: ")
        .u64(2ull * kLoop)
        .str(" instructions in a loop, SysTick ")
        .u64(counts)
        .str(" counts = ")
        .u64(static_cast<std::uint64_t>(counts) * board::kInstructionsPerCount)
        .str(" instructions at ")
        .u64(board::kInstructionsPerCount)
        .str(" per count; one reading ")
        .fixed(probe * 40.0 / 1000.0, 1)
        .str(" instructions\n")
        .print();
    l.str("calibration ")
        .u64(2ull * kLoop)
        .str(" ")
        .u64(static_cast<std::uint64_t>(counts) * board::kInstructionsPerCount)
        .str("\n")
        .print();

    bool ok = run(sc::kDynamicLaw);
    const fw::DynamicLaw all[] = {fw::DynamicLaw::twotsm, fw::DynamicLaw::tsm, fw::DynamicLaw::lsm, fw::DynamicLaw::pi};
    for (fw::DynamicLaw law : all)
        if (law != sc::kDynamicLaw) ok = run(law) && ok;
    const bool guard = board::heap_guard_check();
    l.str("heap guard check: a request after start-up ")
        .str(guard ? "refused and counted" : "NOT REFUSED")
        .str("\n")
        .print();
    ok = ok && guard;
    l.str("stack used ")
        .u64(board::stack_used())
        .str(" of ")
        .u64(board::stack_size())
        .str(" bytes (painted at start-up)\n")
        .print();
    board::write(ok ? "ddmr m7: done\n" : "ddmr m7: FAILED (a fault, or heap after start-up)\n");
    return ok ? 0 : 1;
}
