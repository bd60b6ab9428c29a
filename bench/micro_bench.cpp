// Micro benchmarks of the cycle's stages, in ns per call (Google Benchmark). Run them with
// `ddmr bench micro` (or this binary directly; every --benchmark_* flag applies). See
// docs/benchmarks.md for the figures of the build machine and how to read them.
//
// Inputs are realistic, not constants: one lock-step closed-loop run of the paper scenario
// (2TSM + Kanayama on the circle, 1 kHz) is recorded first, and each stage replays the recorded
// sequence of its own inputs (4096 cycles, cycled) — the branches a real run takes.
//
// Every benchmark counts the heap allocations of its timed loop with the counting allocator
// (tests/support/alloc_counter.hpp) and reports them as the counter `allocs`; a non-zero count
// fails that benchmark (SkipWithError), as does a counter that is not counting.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "alloc_counter.hpp"
#include "ddmr/cia402/layout.hpp"
#include "ddmr/cia402/protocol.hpp"
#include "ddmr/firmware/cycle.hpp"
#include "ddmr/firmware/dynamic.hpp"
#include "ddmr/firmware/kinematic.hpp"
#include "ddmr/firmware/odometry.hpp"
#include "ddmr/firmware/trajectory.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/odrive/protocol.hpp"
#include "ddmr/sim/sim_drives.hpp"

using namespace ddmr;

namespace {

constexpr std::size_t kN = 4096;  // recorded cycles replayed (power of two)
constexpr double kDt = 1e-3;

// ---- allocation check around a timed loop ----
class AllocCheck {
public:
    explicit AllocCheck(benchmark::State& s) : s_(s) {
        if (!test::alloc_counter_active()) s_.SkipWithError("the allocation counter is not active");
        a0_ = test::allocations_this_thread();
    }
    // Call right after the timed loop.
    void finish() {
        const std::uint64_t n = test::allocations_this_thread() - a0_;
        s_.counters["allocs"] = static_cast<double>(n);
        if (n != 0) s_.SkipWithError("heap allocations in the timed loop (the cycle's contract is zero)");
    }

private:
    benchmark::State& s_;
    std::uint64_t a0_ = 0;
};

// ---- the paper scenario, and one recorded closed-loop run of it ----
sim::PlantConfig paper_plant() {
    sim::PlantConfig p;
    p.initial_pose = {4.5, -0.5, 1.0471975511965976};
    p.disturbance.enabled = true;
    p.disturbance.amplitude = 1.0;
    p.disturbance.frequency_rad_s = 10.0;
    p.disturbance.noise = 0.1;
    return p;
}

fw::DynamicGains paper_gains() {
    fw::DynamicGains g;
    g.k = 0.8;
    g.mu = 0.5;
    return g;
}

const std::vector<fw::Record>& recorded_run() {
    static const std::vector<fw::Record> recs = [] {
        const fw::Model model(fw::RobotParams::paper());
        const fw::CircleTrajectory traj(0, 0, 5, 1, 0);
        const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
        fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, paper_gains());
        const sim::PlantConfig pc = paper_plant();
        sim::SimRobot robot(pc, {});
        sim::SimWheelDrives drives(robot);
        sim::LockStepClock clock;
        fw::CycleConfig cc;
        cc.initial_pose = pc.initial_pose;
        fw::Cycle cycle(cc, model, drives, traj, kin, dyn, nullptr, nullptr);
        drives.start();
        cycle.begin(clock.now_ns());
        std::vector<fw::Record> out;
        out.reserve(kN);
        for (std::size_t k = 0; k < 1000 + kN; ++k) {  // skip the first second (start-up transient)
            const std::int64_t now = clock.wait_until(static_cast<std::int64_t>(k) * 1'000'000);
            cycle.step(now, 0);
            if (k >= 1000) out.push_back(cycle.last());
        }
        return out;
    }();
    return recs;
}

fw::Reference reference_of(const fw::Record& r) {
    fw::Reference ref;
    ref.pose = {r.x_ref, r.y_ref, r.theta_ref};
    ref.v_m_s = r.v_traj;
    ref.w_rad_s = r.omega_traj;
    return ref;
}

// ---- stages ----
void BM_Odometry(benchmark::State& state) {
    const auto& recs = recorded_run();
    fw::Odometry odo(0.25, 1.0);
    odo.reset({4.5, -0.5, 1.0}, recs[0].wheel_angle_r, recs[0].wheel_angle_l);
    std::size_t i = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const fw::Record& r = recs[i++ & (kN - 1)];
        odo.update(r.wheel_angle_r, r.wheel_angle_l, r.wheel_vel_r, r.wheel_vel_l);
        benchmark::DoNotOptimize(odo.pose());
    }
    alloc.finish();
}
BENCHMARK(BM_Odometry);

template <class MakeTraj>
void reference_bench(benchmark::State& state, MakeTraj make) {
    const std::unique_ptr<fw::Trajectory> traj = make();
    std::size_t i = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const double t = static_cast<double>(i++ & (kN * 8 - 1)) * kDt;  // 0 … 32.8 s
        benchmark::DoNotOptimize(traj->sample(t));
    }
    alloc.finish();
}
void BM_Reference_Circle(benchmark::State& s) {
    reference_bench(s, [] { return std::make_unique<fw::CircleTrajectory>(0, 0, 5, 1, 0); });
}
void BM_Reference_Eight(benchmark::State& s) {
    reference_bench(s, [] { return std::make_unique<fw::EightTrajectory>(0, 0, 5, 40); });
}
void BM_Reference_Line(benchmark::State& s) {
    reference_bench(s, [] { return std::make_unique<fw::LineTrajectory>(0, 0, 0.3, 1); });
}
void BM_Reference_Waypoints20(benchmark::State& s) {
    reference_bench(s, [] {
        std::vector<Eigen::Vector2d> pts;
        for (int k = 0; k < 20; ++k) pts.emplace_back(k * 1.0, (k % 2) * 0.8);
        return std::make_unique<fw::WaypointTrajectory>(pts, 1.0);
    });
}
BENCHMARK(BM_Reference_Circle);
BENCHMARK(BM_Reference_Eight);
BENCHMARK(BM_Reference_Line);
BENCHMARK(BM_Reference_Waypoints20);

void kinematic_bench(benchmark::State& state, fw::KinematicLaw law) {
    const auto& recs = recorded_run();
    fw::KinematicController kin(law, {});
    std::vector<fw::Reference> refs;
    for (const fw::Record& r : recs) refs.push_back(reference_of(r));
    std::size_t i = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const std::size_t k = i++ & (kN - 1);
        const fw::Record& r = recs[k];
        benchmark::DoNotOptimize(kin.update({r.x, r.y, r.theta}, r.v, r.omega, refs[k]));
    }
    alloc.finish();
}
void BM_Kinematic_Pursuit(benchmark::State& s) { kinematic_bench(s, fw::KinematicLaw::pursuit); }
void BM_Kinematic_Kanayama(benchmark::State& s) { kinematic_bench(s, fw::KinematicLaw::kanayama); }
BENCHMARK(BM_Kinematic_Pursuit);
BENCHMARK(BM_Kinematic_Kanayama);

void dynamic_bench(benchmark::State& state, fw::DynamicLaw law) {
    const auto& recs = recorded_run();
    const fw::Model model(fw::RobotParams::paper());
    fw::DynamicController dyn(law, model, paper_gains());
    const int sat[2] = {0, 0};
    std::size_t i = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const fw::Record& r = recs[i++ & (kN - 1)];
        const fw::StateEstimate est{fw::Vec2(r.v, r.omega), fw::Vec2(r.edd_v + r.dv_ref, r.edd_omega + r.domega_ref),
                                    fw::Vec2::Zero()};
        benchmark::DoNotOptimize(
            dyn.update(est, fw::Vec2(r.v_ref, r.omega_ref), fw::Vec2(r.dv_ref, r.domega_ref), sat, kDt));
    }
    alloc.finish();
}
void BM_Dynamic_LSM(benchmark::State& s) { dynamic_bench(s, fw::DynamicLaw::lsm); }
void BM_Dynamic_TSM(benchmark::State& s) { dynamic_bench(s, fw::DynamicLaw::tsm); }
void BM_Dynamic_2TSM(benchmark::State& s) { dynamic_bench(s, fw::DynamicLaw::twotsm); }
void BM_Dynamic_PI(benchmark::State& s) { dynamic_bench(s, fw::DynamicLaw::pi); }
BENCHMARK(BM_Dynamic_LSM);
BENCHMARK(BM_Dynamic_TSM);
BENCHMARK(BM_Dynamic_2TSM);
BENCHMARK(BM_Dynamic_PI);

// The inner loop's estimators (estimator.hpp), one cycle each on the recorded wheel angles and
// torques: the eso with a 2 ms feedback delay (its prediction over two stored torques included).
void estimator_bench(benchmark::State& state, fw::InnerEstimator which) {
    const auto& recs = recorded_run();
    const fw::Model model(fw::RobotParams::paper());
    const fw::EstimatorGains g;
    fw::BackwardDifference bd(g.accel_filter_hz);
    fw::ExtendedStateObserver eso(model, g.eso_bandwidth_v_rad_s, g.eso_bandwidth_w_rad_s);
    fw::LevantDifferentiator lev(g.levant_l_v_m_s3, g.levant_l_w_rad_s3);
    std::size_t i = 0;
    std::int64_t t = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const fw::Record& r = recs[i++ & (kN - 1)];
        t += 1'000'000;
        const fw::Vec2 body = model.wheels_to_body(r.wheel_angle_r, r.wheel_angle_l);
        switch (which) {
            case fw::InnerEstimator::backward_difference:
                benchmark::DoNotOptimize(bd.update(fw::Vec2(r.v, r.omega), kDt));
                break;
            case fw::InnerEstimator::eso:
                benchmark::DoNotOptimize(eso.update(body, t - 2'000'000, true, t, fw::Vec2::Zero()));
                eso.applied(t, fw::Vec2(r.tau_r, r.tau_l));
                break;
            case fw::InnerEstimator::levant:
                benchmark::DoNotOptimize(lev.update(body, t - 2'000'000, true, t, fw::Vec2::Zero()));
                break;
        }
    }
    alloc.finish();
}
void BM_Estimator_BackwardDifference(benchmark::State& s) {
    estimator_bench(s, fw::InnerEstimator::backward_difference);
}
void BM_Estimator_ESO(benchmark::State& s) { estimator_bench(s, fw::InnerEstimator::eso); }
void BM_Estimator_Levant(benchmark::State& s) { estimator_bench(s, fw::InnerEstimator::levant); }
BENCHMARK(BM_Estimator_BackwardDifference);
BENCHMARK(BM_Estimator_ESO);
BENCHMARK(BM_Estimator_Levant);

// The simulated robot alone: 1 ms of plant (10 RK4 sub-steps at the paper's 0.1 ms) and the
// encoders — the part of a simulated cycle a real robot does not have.
void BM_SimPlant_1ms(benchmark::State& state) {
    sim::SimRobot robot(paper_plant(), {});
    robot.set_torque(2.0, 1.5);
    double t = 0.0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        t += kDt;
        benchmark::DoNotOptimize(robot.advance_to(t));
    }
    alloc.finish();
}
BENCHMARK(BM_SimPlant_1ms);

// One full cycle (read → estimate → reference → control → limit → write → record) on the
// in-process simulated robot, 2TSM + Kanayama on the circle. Includes the plant's 1 ms
// (BM_SimPlant_1ms): subtract it for the firmware's share. Arg 1: the cycle also times itself
// on CLOCK_MONOTONIC (compute / I/O split, as in a real-time run); 0: no clock readings.
void BM_FullCycle_SimRobot(benchmark::State& state) {
    const bool timed = state.range(0) != 0;
    const fw::Model model(fw::RobotParams::paper());
    const fw::CircleTrajectory traj(0, 0, 5, 1, 0);
    const fw::KinematicController kin(fw::KinematicLaw::kanayama, {});
    fw::DynamicController dyn(fw::DynamicLaw::twotsm, model, paper_gains());
    const sim::PlantConfig pc = paper_plant();
    sim::SimRobot robot(pc, {});
    sim::SimWheelDrives drives(robot);
    sim::LockStepClock clock;
    linux_clock::MonotonicClock mono;
    fw::CycleConfig cc;
    cc.initial_pose = pc.initial_pose;
    fw::Cycle cycle(cc, model, drives, traj, kin, dyn, nullptr, timed ? static_cast<hal::Clock*>(&mono) : nullptr);
    drives.start();
    cycle.begin(clock.now_ns());
    std::int64_t t = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        t += 1'000'000;
        benchmark::DoNotOptimize(cycle.step(clock.wait_until(t), 0));
    }
    alloc.finish();
    state.counters["state_run"] = cycle.state() == fw::SupervisorState::run ? 1.0 : 0.0;
}
BENCHMARK(BM_FullCycle_SimRobot)->Arg(0)->Arg(1);

// ---- CAN: one cycle's frames through the pure codecs ----
// ODrive CAN Simple: host → 2 × Set_Input_Torque (encode), drives → 2 × Get_Encoder_Estimates
// (decode, incl. the node / command checks the driver does).
void BM_CanFrames_Odrive(benchmark::State& state) {
    const auto& recs = recorded_run();
    std::vector<can::CanFrame> est[2] = {std::vector<can::CanFrame>(kN), std::vector<can::CanFrame>(kN)};
    for (std::size_t k = 0; k < kN; ++k) {
        est[0][k] = odrive::encode_encoder_estimates(0, static_cast<float>(recs[k].wheel_angle_r / (2 * M_PI)),
                                                     static_cast<float>(recs[k].wheel_vel_r / (2 * M_PI)));
        est[1][k] = odrive::encode_encoder_estimates(1, static_cast<float>(-recs[k].wheel_angle_l / (2 * M_PI)),
                                                     static_cast<float>(-recs[k].wheel_vel_l / (2 * M_PI)));
    }
    std::size_t i = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const std::size_t k = i++ & (kN - 1);
        const fw::Record& r = recs[k];
        const can::CanFrame tr = odrive::encode_set_input_torque(0, static_cast<float>(r.tau_r));
        const can::CanFrame tl = odrive::encode_set_input_torque(1, static_cast<float>(-r.tau_l));
        benchmark::DoNotOptimize(tr);
        benchmark::DoNotOptimize(tl);
        const auto er = odrive::decode_encoder_estimates(est[0][k]);
        const auto el = odrive::decode_encoder_estimates(est[1][k]);
        benchmark::DoNotOptimize(er);
        benchmark::DoNotOptimize(el);
    }
    alloc.finish();
    state.counters["frames"] = 4;
}
BENCHMARK(BM_CanFrames_Odrive);

// CiA 402, cyclic synchronous torque, one node per wheel (the default layout): host → RPDO1
// [controlword, target torque] per node + SYNC (encode), drives → TPDO1 [position, velocity] and
// TPDO2 [statusword, torque actual] per node (decode, by the mapping tables).
void BM_CanFrames_Cia402(benchmark::State& state) {
    const auto& recs = recorded_run();
    cia402::Cia402Config cfg;
    cia402::Layout layout;
    if (!cia402::build_layout(cfg, layout)) {
        state.SkipWithError("default CiA 402 layout does not build");
        return;
    }
    std::vector<can::CanFrame> tpdos;  // per cycle: every node's TPDOs, in order
    int tpdos_per_cycle = 0;
    for (int n = 0; n < layout.node_count; ++n) tpdos_per_cycle += layout.node[n].tpdo_count;
    tpdos.reserve(kN * static_cast<std::size_t>(tpdos_per_cycle));
    for (std::size_t k = 0; k < kN; ++k) {
        cia402::TpdoValues v;
        v.statusword[0] = v.statusword[1] = 0x0627;  // operation enabled
        v.position[0] = static_cast<std::int32_t>(recs[k].wheel_angle_r / (2 * M_PI) * 4096.0);
        v.position[1] = static_cast<std::int32_t>(recs[k].wheel_angle_l / (2 * M_PI) * 4096.0);
        v.velocity[0] = static_cast<std::int32_t>(recs[k].wheel_vel_r / (2 * M_PI) * 4096.0);
        v.velocity[1] = static_cast<std::int32_t>(recs[k].wheel_vel_l / (2 * M_PI) * 4096.0);
        v.torque[0] = static_cast<std::int16_t>(recs[k].tau_r * 10.0);
        v.torque[1] = static_cast<std::int16_t>(recs[k].tau_l * 10.0);
        for (int n = 0; n < layout.node_count; ++n)
            for (int p = 0; p < layout.node[n].tpdo_count; ++p)
                tpdos.push_back(
                    cia402::encode_tpdo(cia402::tpdo_id(p, layout.node[n].node_id), layout.node[n].tpdo[p], v));
    }
    std::size_t i = 0;
    AllocCheck alloc(state);
    for (auto _ : state) {
        const std::size_t k = i++ & (kN - 1);
        const fw::Record& r = recs[k];
        cia402::RpdoValues rv;
        rv.controlword[0] = rv.controlword[1] = cia402::controlword::kEnableOperation;
        rv.target_torque[0] = static_cast<std::int16_t>(r.tau_r * 10.0);
        rv.target_torque[1] = static_cast<std::int16_t>(r.tau_l * 10.0);
        for (int n = 0; n < layout.node_count; ++n)
            for (int p = 0; p < layout.node[n].rpdo_count; ++p)
                benchmark::DoNotOptimize(
                    cia402::encode_rpdo(cia402::rpdo_id(p, layout.node[n].node_id), layout.node[n].rpdo[p], rv));
        benchmark::DoNotOptimize(cia402::encode_sync());
        const can::CanFrame* f = &tpdos[k * static_cast<std::size_t>(tpdos_per_cycle)];
        for (int n = 0; n < layout.node_count; ++n)
            for (int p = 0; p < layout.node[n].tpdo_count; ++p)
                benchmark::DoNotOptimize(
                    cia402::decode_tpdo(*f++, cia402::tpdo_id(p, layout.node[n].node_id), layout.node[n].tpdo[p]));
    }
    alloc.finish();
    int rpdos = 0;
    for (int n = 0; n < layout.node_count; ++n) rpdos += layout.node[n].rpdo_count;
    state.counters["frames"] = rpdos + 1 + tpdos_per_cycle;
}
BENCHMARK(BM_CanFrames_Cia402);

}  // namespace

BENCHMARK_MAIN();
