// ddmr/firmware/cycle.hpp — one period of the firmware: read → estimate → reference → control →
// limit → write → record.
//
// Contract (this is firmware, not a script): after construction and begin(), step() performs
// no heap allocation, takes no lock, throws nothing, has no unbounded loop and makes no system
// call other than the backend's read()/write() (the counting-allocator test proves it for every
// backend). Everything it touches exists before the first cycle. The reference time of cycle k
// is k·dt (the schedule), so a lock-step run is reproducible.
//
// dt has one source, CycleConfig::dt_s: the Cycle hands it to its Supervisor (constructor), to
// the DynamicController (every update()) and to the executive (period_ns(), which
// run_fixed_rate() schedules by), so the period cannot disagree between them.
//
// The reference is a seam (reference_source.hpp): each step asks a ReferenceSource for the
// reference at the cycle's time, next(t). The configured trajectory is one source (the
// constructor that takes a Trajectory wraps it in a TrajectorySource it holds); a source fed
// from outside the cycle (a live path, velocity commands) is passed as a ReferenceSource and
// plugs in without a change here. The Cycle calls next() once per step; allocation-free and
// lock-free on its side, and the source's contract requires the same of next().
//
// Latency compensation (CycleConfig::latency_compensation, on by default): the control law must
// see the robot's state and the reference at one instant. On a real-time loop the cycle wakes
// `lateness` after its slot and the drives' samples are `age` old when read (asynchronous CAN
// encoder messages: 0 to one message period); at 1 m/s every millisecond of mismatch is a
// millimetre of apparent along-track error that the controller then acts on. So the reference
// is sampled at k·dt + lateness (the cycle's actual time on the schedule's clock) and the pose is
// predicted to that instant from the last sample: each wheel's angle advanced by its velocity ×
// its sample's age, through the same exact arc as the odometry (not taken into the odometry).
// With zero lateness and age (lock-step, ideal sensors) both are the identity. Off: the
// uncompensated loop (reference at k·dt, pose at the sample time).
//
// Safety: the Supervisor (supervisor.hpp) is part of every step: a bad link, invalid, stale or
// faulted feedback, a non-finite number anywhere in the cycle's state, a torque demand beyond the
// limit for too long, or a runaway latches a fault, and the cycle that trips already writes zero
// torque. The trajectory's end or a stop request is a controlled stop: with
// SupervisorConfig::stop_decelerates the Cycle tells its ReferenceSource (request_stop(), once),
// which decelerates the reference along its path to rest (time_scaling.hpp); the controller keeps
// control through the deceleration and the supervisor's hold of the standstill, then zero torque
// and safe. Without it the torque is ramped to 0 (the paper scenario's stop). The state and reason
// are in every record, the transitions in the summary.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

#include "ddmr/firmware/dynamic.hpp"
#include "ddmr/firmware/estimator.hpp"
#include "ddmr/firmware/kinematic.hpp"
#include "ddmr/firmware/model.hpp"
#include "ddmr/firmware/odometry.hpp"
#include "ddmr/firmware/reference_source.hpp"
#include "ddmr/firmware/supervisor.hpp"
#include "ddmr/firmware/telemetry.hpp"
#include "ddmr/firmware/trajectory.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"

namespace ddmr::fw {

struct CycleConfig {
    double dt_s = 1e-3;                  // [s] fixed step: the one source of the period (above)
    Pose initial_pose{};                 // odometry starts here
    double torque_limit_nm = 100.0;      // [Nm] per wheel
    double slew_limit_nm_s = 0.0;        // [Nm/s] per wheel, 0 = off
    double transient_s = 5.0;            // [s] metrics ignore the start
    double converge_tol_v_m_s = 0.01;    // convergence tolerance on |v_e|
    double converge_tol_w_rad_s = 0.01;  // on |ω_e|
    bool stop_at_trajectory_end = true;
    bool latency_compensation = true;  // reference and pose at the cycle's actual time (above)
    InnerEstimator inner_estimator = InnerEstimator::backward_difference;  // q̇, q̈ for the inner loop (estimator.hpp)
    EstimatorGains estimator{};                                            // the estimators' gains (estimator.hpp)
    SupervisorConfig supervisor{};                                         // runs at dt_s
    std::uint32_t telemetry_every = 1;  // push one record every N cycles (metrics use every cycle)
};

// RMS and max of |x| over the samples it was given (allocation-free).
struct ErrorStat {
    double sum2 = 0.0, max = 0.0;
    void add(double x) noexcept {
        sum2 += x * x;
        max = std::fabs(x) > max ? std::fabs(x) : max;
    }
    double rms(std::uint64_t n) const noexcept;
};

// Run metrics, accumulated inside the cycle (allocation-free), so the summary never depends on
// the telemetry ring (docs/paper-notes.md N9). All after the transient, in the tracking phase.
// What the firmware sees: sum_d2/max_d the distance of its (odometry) pose to the reference,
// sum_ev2/… its measured velocities (the drives' estimates) minus the kinematic command. Where
// the backend knows the true state (`truth`, hal/ground_truth.hpp: the simulated robot) the
// robot's own figures too ("honest metrics"): the true distance, the odometry's error
// (estimated against true pose), and the true velocities against the kinematic command and
// against the trajectory's velocity. best_*(): the truth where there is one, else the estimate.
struct RunMetrics {
    std::uint64_t cycles = 0;
    std::uint64_t samples_after_transient = 0;
    double sum_d2 = 0.0, max_d = 0.0;                                 // estimated pose to the reference [m]
    double sum_ev2 = 0.0, sum_ew2 = 0.0, max_ev = 0.0, max_ew = 0.0;  // measured − command
    ErrorStat ev_traj, ew_traj;                                       // measured − trajectory's velocity [m/s, rad/s]
    bool truth = false;                                               // the true-state figures below are filled
    ErrorStat d_true;                                                 // true pose to the reference [m]
    ErrorStat odo_pos, odo_theta;          // odometry: |estimated − true position| [m], heading [rad]
    ErrorStat ev_true, ew_true;            // true − kinematic command [m/s, rad/s]
    ErrorStat ev_traj_true, ew_traj_true;  // true − trajectory's velocity
    double tv_nm = 0.0;                    // Σ|Δτ| over both wheels
    double tv_time_s = 0.0;
    double peak_torque_nm = 0.0;
    double last_violation_v_s = 0.0;  // last time |v_e| > tol
    double last_violation_w_s = 0.0;
    std::uint64_t guard_hits = 0;
    std::uint64_t saturated_cycles = 0;
    std::uint64_t telemetry_dropped = 0;
    std::uint32_t bus_rx_ignored = 0;  // backend's count of frames counted and ignored (bad id/DLC/value)
    std::uint32_t bus_tx_dropped = 0;  // backend's count of frames it could not send
    double max_lateness_s = 0.0;
    double sum_lateness_s = 0.0;

    double rms_distance() const noexcept;  // estimated (odometry) pose
    double rms_ev() const noexcept;        // measured − command
    double rms_ew() const noexcept;
    double rms(const ErrorStat& e) const noexcept { return e.rms(samples_after_transient); }
    // The robot's figures where known, else the firmware's: what the study reports and judges.
    double best_rms_distance() const noexcept { return truth ? rms(d_true) : rms_distance(); }
    double best_max_distance() const noexcept { return truth ? d_true.max : max_d; }
    double best_rms_ev() const noexcept { return truth ? rms(ev_true) : rms_ev(); }
    double best_rms_ew() const noexcept { return truth ? rms(ew_true) : rms_ew(); }
    double best_max_ev() const noexcept { return truth ? ev_true.max : max_ev; }
    double best_max_ew() const noexcept { return truth ? ew_true.max : max_ew; }
    double tv_per_s() const noexcept { return tv_time_s > 0.0 ? tv_nm / tv_time_s : 0.0; }
};

class Cycle;

// Inputs applied at the start of every step, before the read (operator commands of the live
// interface, live.hpp): a stop or an e-stop applied there already shapes that step's torque.
// Called on the cycle's thread: noexcept, allocation-free, bounded. Null: none (the default).
class StepHook {
public:
    virtual void before_step(Cycle& cycle) noexcept = 0;

protected:
    StepHook() = default;
    ~StepHook() = default;
};

class Cycle {
public:
    // The reference from `reference` (must outlive the Cycle). `model` is read here only (the
    // odometry's wheel radius and half track); `kinematic` is copied; `dynamic`, `drives`,
    // `ring` (may be null) and `clock` (may be null) must outlive the Cycle.
    Cycle(const CycleConfig& cfg, const Model& model, hal::WheelDrives& drives, ReferenceSource& reference,
          const KinematicController& kinematic, DynamicController& dynamic, TelemetryRing* ring,
          hal::Clock* clock = nullptr) noexcept;
    // The reference from a configured trajectory (must outlive the Cycle), through a TrajectorySource
    // the Cycle holds.
    Cycle(const CycleConfig& cfg, const Model& model, hal::WheelDrives& drives, const Trajectory& trajectory,
          const KinematicController& kinematic, DynamicController& dynamic, TelemetryRing* ring,
          hal::Clock* clock = nullptr) noexcept;
    // A temporary trajectory would dangle: refused at compile time.
    Cycle(const CycleConfig&, const Model&, hal::WheelDrives&, const Trajectory&&, const KinematicController&,
          DynamicController&, TelemetryRing*, hal::Clock* = nullptr) = delete;
    Cycle(const Cycle&) = delete;  // may refer to its own TrajectorySource
    Cycle& operator=(const Cycle&) = delete;

    // [s] the period (CycleConfig::dt_s) and the same in [ns] (rounded), the executive's schedule.
    double dt_s() const noexcept { return cfg_.dt_s; }
    std::int64_t period_ns() const noexcept { return period_ns_; }

    // First read; odometry zeroed on the current wheel angles at the initial pose.
    // Returns false (and latches the fault) if the feedback is not usable.
    bool begin(std::int64_t now_ns) noexcept;

    // One period. `lateness_ns` is how late this cycle started (from the executive), recorded.
    // Returns the supervisor state after the step.
    SupervisorState step(std::int64_t now_ns, std::int64_t lateness_ns) noexcept;

    // Skip `n` periods of the schedule (overrun re-phasing): the reference time moves on.
    void skip(std::uint64_t n) noexcept { k_ += n; }
    // The executive's overrun count so far (run_fixed_rate, at each overrun): carried in every
    // later Record (Record::overruns) for the live diagnostics.
    void set_overruns(std::uint32_t n) noexcept { overruns_ = n; }
    // The executive's overrun budget is spent: latch the fault (code = overruns so far). From the
    // next step on the cycle writes zero torque.
    void trip_overrun_budget(std::uint32_t overruns) noexcept {
        sup_.trip(k_, FaultReason::overrun_budget, -1, static_cast<double>(overruns), overruns);
    }
    // Controlled stop (signal, operator, the run's duration over): the reference decelerates to
    // rest and the standstill is held, or the torque ramps to 0 (above); then the state is safe.
    void request_stop(FaultReason why = FaultReason::stop_request) noexcept { sup_.request_stop(k_, why); }
    // Operator / external e-stop: zero torque from the next step, latched.
    void request_estop() noexcept { sup_.estop(k_); }
    // The owner disabled the drives (after the loop): safe.
    void drives_disabled() noexcept { sup_.disabled(k_); }
    // Leave a latched fault / e-stop (explicit reset); begin() must arm again.
    bool reset_fault() noexcept { return sup_.reset(k_); }
    // Arming: the drives are being brought up (before begin()).
    void arming() noexcept { sup_.arming(k_); }
    const Supervisor& supervisor() const noexcept { return sup_; }
    // The step hook (StepHook above; must outlive the Cycle; null: none).
    void set_step_hook(StepHook* hook) noexcept { hook_ = hook; }

    const RunMetrics& metrics() const noexcept { return m_; }
    SupervisorState state() const noexcept { return sup_.state(); }
    // The latest trip / stop reason, its wheel (−1: none), the drive's code.
    FaultReason fault() const noexcept { return sup_.reason(); }
    int fault_wheel() const noexcept { return sup_.wheel(); }
    std::uint32_t fault_code() const noexcept { return sup_.code(); }
    const Record& last() const noexcept { return rec_; }
    std::uint64_t cycle_index() const noexcept { return k_; }

private:
    CycleConfig cfg_;
    hal::WheelDrives& drives_;
    std::optional<TrajectorySource> own_source_;  // engaged by the Trajectory constructor
    ReferenceSource& ref_;
    KinematicController kin_;
    DynamicController& dyn_;
    TelemetryRing* ring_;
    hal::Clock* clock_;              // only to time the cycle's I/O and compute parts (may be null)
    const hal::GroundTruth* truth_;  // the backend's true state (null: none; metrics only)
    Odometry odo_;
    Odometry odo_est_;  // eso / levant: the pose integrated from the estimator's filtered positions
    // the estimate step's q̇, q̈ (estimator.hpp): the configured one runs, the others stay idle
    BackwardDifference bd_;
    ExtendedStateObserver eso_;
    LevantDifferentiator levant_;
    std::uint32_t seen_seq_[2] = {0, 0};  // the wheels' sequence numbers at the last good read
    hal::DriveFeedback fb_{};
    hal::TorqueCommand cmd_{};
    Record rec_{};
    RunMetrics m_{};
    std::uint64_t k_ = 0;
    Supervisor sup_;
    void record_feedback(Record& r) const noexcept;  // the read's wheel fields into the record
    // step()'s steps (cycle.cpp), in order; each bounded, noexcept, allocation-free.
    struct ReadOut {
        bool fb_ok = false;              // the link and both wheels' feedback passed the supervisor
        std::int64_t t_read_end_ns = 0;  // [ns] with a clock: when the read returned
        std::int64_t io_ns = 0;          // [ns] with a clock: the read's time, then + the write's
    };
    struct Estimate {
        double t_ref = 0.0;  // [s] the reference's time (+ the lateness with latency compensation)
        Pose pose{};         // the pose the kinematic law sees
        StateEstimate est;   // q̇, q̈ (and the disturbance) for the laws
    };
    ReadOut read_step(std::int64_t now_ns, Record& r) noexcept;
    Estimate estimate_step(std::int64_t now_ns, std::int64_t lateness_ns, double t, bool fb_ok,
                           const Record& r) noexcept;
    Reference reference_step(double t_ref) noexcept;
    // The supervisor's checks on the demand, then the torque limit and slew into cmd_; true while
    // the run is tracking (the metrics' phase).
    bool limit_step(double t, const Pose& pose, const Reference& ref, const KinematicOutput& ko,
                    const DynamicOutput& dyn) noexcept;
    // Writes cmd_; returns when the write started [ns] (0 without a clock), adds its time to io_ns.
    std::int64_t write_step(std::int64_t now_ns, std::int64_t& io_ns) noexcept;
    void metrics_step(double t, bool active, const Pose& pose, const Vec2& qd, const Reference& ref,
                      const KinematicOutput& ko, const DynamicOutput& dyn, Record& r) noexcept;
    void record_step(const Pose& pose, const Vec2& qd, const Reference& ref, const KinematicOutput& ko,
                     const DynamicOutput& dyn, Record& r) noexcept;
    int saturated_[2] = {0, 0};
    std::uint32_t overruns_ = 0;  // set_overruns
    double prev_tau_[2] = {0.0, 0.0};
    bool have_prev_tau_ = false;
    // latency compensation: the previous velocity sample's time
    std::int64_t period_ns_ = 0;
    std::int64_t prev_sample_ns_ = 0;
    bool have_prev_sample_ = false;
    bool ref_stop_sent_ = false;  // the source was told of the decelerating stop
    StepHook* hook_ = nullptr;
};

}  // namespace ddmr::fw
