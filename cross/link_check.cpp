// cross/link_check.cpp — the whole cycle, linked for the target (bare metal, newlib-nano).
//
// Not a test that runs (nothing executes it): it makes the linker resolve every symbol the core
// needs — the cycle with both kinematic laws, the dynamic laws, the supervisor, the executive,
// the trajectories and their time scaling, the telemetry ring (64 records in this build) — with nothing but the toolchain's libraries, and the
// POST_BUILD symbol check (no_heap_check.cmake) then proves that no heap or exception support
// came in with them. The drives and the clock here are the smallest possible HAL backends: a
// wheel that integrates its torque, a clock that jumps to each deadline (lock-step).
//
// Two definitions every no-heap firmware image carries, here in the open:
//  - operator delete traps. The core never deletes anything, but the virtual interfaces
//    (hal::Clock, hal::WheelDrives, fw::Trajectory) have virtual destructors, so the compiler
//    emits their deleting destructors, which name operator delete, which pulls in free() and
//    with it the whole allocator. Unreachable; trapping makes that explicit.
//    (The aligned forms too: Eigen's fixed-size vectors make some of those classes over-aligned.)
//  - atexit / __aeabi_atexit register nothing: static objects of a firmware image are never
//    destroyed (main does not return to anything), and newlib's exit-handler table would
//    otherwise bring malloc in for registrations beyond its static slots (crt0 registers one).
#include <array>
#include <cstddef>
#include <cstdint>
#include <new>

#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/executive.hpp"
#include "ddmr/firmware/telemetry.hpp"
#include "ddmr/firmware/time_scaling.hpp"
#include "ddmr/firmware/trajectory.hpp"

namespace {

using namespace ddmr;

class StepClock final : public hal::Clock {
public:
    std::int64_t now_ns() noexcept override { return now_; }
    std::int64_t wait_until(std::int64_t deadline_ns) noexcept override {
        if (deadline_ns > now_) now_ = deadline_ns;
        return now_;
    }

private:
    std::int64_t now_ = 0;
};

// Each wheel: J ω̇ = τ, angle the integral of ω (semi-implicit Euler over the time between calls).
class IntegratorDrives final : public hal::WheelDrives {
public:
    hal::StartResult start() override {
        hal::StartResult r;
        r.ok = true;
        return r;
    }
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override {
        const double h = last_ns_ < 0 ? 0.0 : static_cast<double>(now_ns - last_ns_) * 1e-9;
        last_ns_ = now_ns;
        for (int w = 0; w < hal::kWheels; ++w) {
            vel_[w] += tau_[w] / kInertia * h;
            angle_[w] += vel_[w] * h;
            hal::WheelFeedback& f = out.wheel[w];
            f.angle_rad = angle_[w];
            f.velocity_rad_s = vel_[w];
            f.valid = true;
            f.age_ns = 0;
            ++f.sequence;
        }
        hal::LinkStatus link;
        link.rx_frames = hal::kWheels;
        return link;
    }
    void write(std::int64_t, const hal::TorqueCommand& cmd) noexcept override {
        for (int w = 0; w < hal::kWheels; ++w) tau_[w] = cmd.torque_nm[w];
    }
    hal::StopResult stop() noexcept override {
        tau_[0] = tau_[1] = 0.0;
        hal::StopResult r;
        r.confirmed = r.wheel_confirmed[0] = r.wheel_confirmed[1] = true;
        return r;
    }

private:
    static constexpr double kInertia = 2.0;  // [kg m²] at the wheel
    std::int64_t last_ns_ = -1;
    double vel_[hal::kWheels] = {0.0, 0.0};
    double angle_[hal::kWheels] = {0.0, 0.0};
    double tau_[hal::kWheels] = {0.0, 0.0};
};

// Static storage, as firmware would place it: nothing on the heap, nothing large on the stack.
const fw::Model g_model(fw::RobotParams::paper());
const std::array<Eigen::Vector2d, 5> g_points = {Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0), Eigen::Vector2d(6, 3),
                                                 Eigen::Vector2d(3, 6), Eigen::Vector2d(0, 5)};
const fw::WaypointTrajectory g_path(g_points, 1.0);
const fw::CircleTrajectory g_circle(0, 0, 5, 1, 0);
const fw::EightTrajectory g_eight(0, 0, 5, 40);
fw::TelemetryRing g_ring;
IntegratorDrives g_drives;
StepClock g_clock;

std::uint32_t run(const fw::Trajectory& traj, fw::KinematicLaw klaw, fw::DynamicLaw dlaw,
                  fw::InnerEstimator est = fw::InnerEstimator::backward_difference) noexcept {
    if (!traj.status().ok()) return 1;
    const fw::KinematicController kin(klaw, {});
    fw::DynamicController dyn(dlaw, g_model, {});
    fw::CycleConfig cc;
    cc.dt_s = 1e-3;
    cc.telemetry_every = 50;  // 2000 cycles: 40 records, within the ring
    cc.inner_estimator = est;
    fw::Cycle cycle(cc, g_model, g_drives, traj, kin, dyn, &g_ring, &g_clock);
    if (!cycle.begin(g_clock.now_ns())) return 2;
    const fw::ExecutiveStats st = fw::run_fixed_rate(g_clock, cycle, 2000);
    fw::Record r;
    std::uint32_t states = 0;
    while (g_ring.pop(r)) states += r.state;  // what a telemetry task would drain
    return static_cast<std::uint32_t>(st.cycles & 0xFF) + states;
}

// The reference started from rest and stopped along its path (time_scaling.hpp): the decelerating
// stop at the duration's end, the standstill held, safe.
std::uint32_t run_time_scaled(const fw::Trajectory& traj) noexcept {
    fw::TimeScaling ts;
    ts.start_from_rest = true;
    fw::TimeScaledSource source(traj, ts);
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, g_model, {});
    fw::CycleConfig cc;
    cc.dt_s = 1e-3;
    cc.telemetry_every = 100;
    cc.supervisor.stop_decelerates = true;
    cc.supervisor.stop_hold_s = 0.1;
    fw::Cycle cycle(cc, g_model, g_drives, source, kin, dyn, &g_ring, &g_clock);
    if (!cycle.begin(g_clock.now_ns())) return 2;
    const fw::ExecutiveStats st = fw::run_fixed_rate(g_clock, cycle, 2000);
    fw::Record r;
    while (g_ring.pop(r)) {}
    return static_cast<std::uint32_t>(st.cycles & 0xFF) + static_cast<std::uint32_t>(cycle.state());
}

}  // namespace

void operator delete(void*) noexcept { __builtin_trap(); }
void operator delete(void*, std::size_t) noexcept { __builtin_trap(); }
void operator delete(void*, std::align_val_t) noexcept { __builtin_trap(); }
void operator delete(void*, std::size_t, std::align_val_t) noexcept { __builtin_trap(); }
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
extern "C" int atexit(void (*)()) { return 0; }

int main() {
    std::uint32_t acc = 0;
    acc += run(g_path, fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
    acc += run(g_circle, fw::KinematicLaw::pursuit, fw::DynamicLaw::tsm);
    acc += run(g_eight, fw::KinematicLaw::kanayama, fw::DynamicLaw::lsm);
    acc += run(g_circle, fw::KinematicLaw::kanayama, fw::DynamicLaw::pi);
    acc += run(g_circle, fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm, fw::InnerEstimator::eso);
    acc += run(g_eight, fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm, fw::InnerEstimator::levant);
    acc += run_time_scaled(g_circle);
    return static_cast<int>(acc);
}
