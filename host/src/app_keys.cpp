// The application's rows of the key table (ddmr/settings/config_keys.hpp): one row per key, in the
// order of docs/config.md. The parser (app_config.cpp) takes ranges and choices from here; the
// defaults are the code's (the structs' initialisers, which configurations built in code use too),
// and each row's default is checked against them whenever a configuration leaves the key out.
// Adding a key: one row here, one read in app_config.cpp, regenerate docs/config.md.
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/config_keys.hpp"

namespace ddmr::host {

using namespace ddmr::settings;

namespace {

const Range kPos = Range::positive();
const Range kNonNeg = Range::non_negative();
const Range kAny{};

// The robot's rows under `prefix` ("robot" or "sim.true_robot"); `same` says the defaults are
// robot:'s (the true robot is the model unless given).
void robot_rows(std::vector<ConfigKey>& t, const std::string& prefix, bool same) {
    const auto d = [&](const char* key, const char* v) {
        return same ? "(= robot." + std::string(key) + ")" : std::string(v);
    };
    const std::string of = same ? "the simulated (true) robot: " : "the controller's model: ";
    t.push_back(num_key(prefix + ".m_c_kg", d("m_c_kg", "70"), kPos, "kg",
                        of + "body mass without the wheels and motors (Table 1)"));
    t.push_back(num_key(prefix + ".m_a_kg", d("m_a_kg", "5"), kPos, "kg", of + "mass of one wheel's motor (Table 1)"));
    t.push_back(num_key(prefix + ".m_w_kg", d("m_w_kg", "1"), kPos, "kg", of + "mass of one wheel (Table 1)"));
    t.push_back(
        num_key(prefix + ".wheel_radius_m", d("wheel_radius_m", "0.25"), kPos, "m",
                of + "wheel radius r of both wheels (Table 1); or wheel_radius_right_m and wheel_radius_left_m"));
    t.push_back(num_key(prefix + ".wheel_radius_right_m", "(= wheel_radius_m)", kPos, "m",
                        of + "the right wheel's own radius (calibration: `ddmr calibrate umbmark`, docs/deploy.md); "
                             "with wheel_radius_left_m, instead of wheel_radius_m (their mean is r)"));
    t.push_back(num_key(prefix + ".wheel_radius_left_m", "(= wheel_radius_m)", kPos, "m",
                        of + "the left wheel's own radius (with wheel_radius_right_m)"));
    t.push_back(num_key(prefix + ".half_track_m", d("half_track_m", "1"), kPos, "m",
                        of + "L, HALF the distance between the wheels' contact points (N1); or track_width_m"));
    t.push_back(num_key(prefix + ".track_width_m", "(= 2 half_track_m)", kPos, "m",
                        of + "the FULL distance between the wheels' contact points (ROS's wheel_separation), instead "
                             "of half_track_m: L = track_width_m / 2"));
    t.push_back(
        num_key(prefix + ".d_m", d("d_m", "0.15"), kNonNeg, "m", of + "centre of mass ahead of the axle (Table 1)"));
    t.push_back(num_key(prefix + ".mass_kg", "(derived, N2: 80)", kPos, "kg", of + "total mass m; must be >= m_c_kg"));
    t.push_back(
        num_key(prefix + ".wheel_inertia_kgm2", "(derived, N2: 0.03125)", kPos, "kg m²", of + "wheel inertia I_w"));
    t.push_back(num_key(prefix + ".body_inertia_kgm2", "(derived, N2: 11.7)", kPos, "kg m²",
                        of + "body inertia I about the vertical"));
}

std::vector<ConfigKey> rows() {
    std::vector<ConfigKey> t;
    t.push_back(str_key("base", "(none)",
                        "another configuration file (relative to this one) whose keys this file overrides, mapping by "
                        "mapping; at most 4 nested"));
    t.back().only = "read by the loader";
    // loop
    t.push_back(num_key("loop.rate_hz", "1000", Range::closed(1.0, 20000.0), "Hz",
                        "control loop rate; the period 1/rate_hz is the one dt of the cycle"));
    t.push_back(
        num_key("loop.duration_s", "40", Range{0.0, 86400.0, true, false}, "s", "run length (`ddmr run --duration`)"));
    t.push_back(bool_key(
        "loop.realtime", "false",
        "true: the real-time clock paces the loop; false: lock-step simulation, as fast as possible (`--realtime`)"));
    t.push_back(choice_key("backend", "sim", {"sim", "can"},
                           "the wheel drives: the simulated robot in-process, or CAN drives (the `can:` section)"));
    // output
    t.push_back(str_key("output.dir", "out", "folder of telemetry.csv and summary.txt (`--out`); must not be empty"));
    t.push_back(bool_key("output.telemetry", "true", "write telemetry.csv (one row per recorded cycle)"));
    t.push_back(int_key("output.telemetry_every", "1", 1, 1000000, "cycles",
                        "record one telemetry row every N cycles (the metrics use every cycle)"));
    robot_rows(t, "robot", false);
    const std::string pose_default = "(from the trajectory's start)";
    t.push_back(
        num_key("initial_pose.x_m", pose_default, kAny, "m",
                "the robot's start pose x (the odometry's and the simulated plant's). Left out: the paper's offset "
                "from the start of the trajectory that runs, 0.5 m behind, 0.5 m to the left, heading 30° to the right "
                "(the paper circle: (4.5, -0.5, π/3)); the reference's start itself when reference.max_start_offset_m "
                "> 0; 0 with reference.relative_to_start (runner.hpp, resolve_initial_pose)"));
    t.push_back(num_key("initial_pose.y_m", pose_default, kAny, "m", "start pose y (left out: as x_m)"));
    t.push_back(num_key("initial_pose.theta_rad", pose_default, Range::closed(-10.0, 10.0), "rad",
                        "start heading (left out: as x_m)"));
    // trajectory
    t.push_back(
        choice_key("trajectory.type", "circle", names_in(kTrajectoryTypeNames), "the reference path (`--trajectory`)"));
    t.push_back(num_key("trajectory.circle.center_x_m", "0", kAny, "m", "circle centre x"));
    t.push_back(num_key("trajectory.circle.center_y_m", "0", kAny, "m", "circle centre y"));
    t.push_back(num_key("trajectory.circle.radius_m", "5", kPos, "m", "circle radius"));
    t.push_back(num_key("trajectory.circle.speed_m_s", "1", Range::closed(-20.0, 20.0), "m/s",
                        "speed along the circle (< 0: clockwise)"));
    t.push_back(num_key("trajectory.circle.phase_rad", "0", Range::closed(-10.0, 10.0), "rad",
                        "angle of the start point about the centre"));
    t.push_back(num_key("trajectory.eight.center_x_m", "0", kAny, "m", "figure-eight (lemniscate of Gerono) centre x"));
    t.push_back(num_key("trajectory.eight.center_y_m", "0", kAny, "m", "figure-eight centre y"));
    t.push_back(num_key("trajectory.eight.size_m", "5", kPos, "m", "figure-eight half-width"));
    t.push_back(num_key("trajectory.eight.period_s", "40", kPos, "s", "time of one figure-eight"));
    t.push_back(num_key("trajectory.line.start_x_m", "0", kAny, "m", "straight line's start x"));
    t.push_back(num_key("trajectory.line.start_y_m", "0", kAny, "m", "straight line's start y"));
    t.push_back(
        num_key("trajectory.line.heading_rad", "0", Range::closed(-10.0, 10.0), "rad", "straight line's direction"));
    t.push_back(num_key("trajectory.line.speed_m_s", "1", Range::closed(-20.0, 20.0), "m/s",
                        "speed along the line (< 0: backwards)"));
    t.push_back(str_key("trajectory.waypoints.file", "",
                        "CSV of waypoints \"x,y\" [m], one per row (relative to the working directory); required when "
                        "type is waypoints (`--trajectory FILE.csv`)"));
    t.push_back(
        num_key("trajectory.waypoints.peak_speed_m_s", "1", kPos, "m/s", "the highest speed along the waypoint path"));
    // kinematic
    t.push_back(
        choice_key("kinematic.law", "kanayama", names_in(kKinematicLawNames),
                   "outer loop: the paper's pursuit law (eq. 23, N6) or Kanayama's tracking law (`--kinematic`)"));
    t.push_back(num_key("kinematic.K_v", "2", kPos, "1/s", "pursuit: speed gain"));
    t.push_back(num_key("kinematic.K_w", "4", kPos, "1/s", "pursuit: heading gain"));
    t.push_back(num_key("kinematic.K_x", "2", kPos, "1/s", "Kanayama: along-track gain"));
    t.push_back(num_key("kinematic.K_y", "4", kPos, "1/m²", "Kanayama: cross-track gain"));
    t.push_back(num_key("kinematic.K_theta", "4", kPos, "1/m", "Kanayama: heading gain"));
    t.push_back(num_key("kinematic.pursuit_min_distance_m", "0.001", kPos, "m",
                        "pursuit: below this distance the heading is held (the law is singular at 0)"));
    // dynamic
    t.push_back(choice_key("dynamic.controller", "2tsm", names_in(kDynamicLawNames),
                           "inner loop: linear (LSM), terminal (TSM), second-order terminal (2TSM) sliding mode, or "
                           "the PI velocity loop (`--controller`)"));
    t.push_back(num_key("dynamic.k", "0.8", kNonNeg, "", "sliding-mode switching gain: the disturbance bound (N7)"));
    t.push_back(num_key("dynamic.mu", "0.5", kPos, "", "sliding-mode reaching margin μ"));
    t.push_back(num_key("dynamic.lsm_lambda", "4", kPos, "1/s", "LSM: λ of s = ė + λe"));
    t.push_back(num_key("dynamic.tsm_lambda", "4", kPos, "", "TSM: λ of s = ė + λ sig(e)^p"));
    t.push_back(num_key("dynamic.tsm_power", "0.6", Range::open(0.0, 1.0), "", "TSM: the power p"));
    t.push_back(
        num_key("dynamic.tsm_e_floor", "0.0001", kPos, "m, rad",
                "TSM: |e| below this is held at it in p|e|^(p-1) (the singularity guard, counted in the summary)"));
    t.push_back(num_key("dynamic.gamma1", "4", kPos, "", "2TSM: γ1; γ2 follows from Theorem 1 (N4)"));
    t.push_back(num_key("dynamic.alpha", "0.6", Range::open(0.0, 1.0), "", "2TSM: α; β = α/(2-α) (N4)"));
    t.push_back(num_key("dynamic.kappa1", "0", Range::closed(0.0, 1e4), "1/s",
                        "2TSM fast-terminal linear gain on ė beyond the dead band (0 with kappa2 0: the paper's law; "
                        "config/paper.yaml: 4; docs/paper-notes.md N7)"));
    t.push_back(
        num_key("dynamic.kappa2", "0", Range::closed(0.0, 1e6), "1/s²",
                "2TSM fast-terminal linear gain on e (config/paper.yaml: 4; κ1 = 2p, κ2 = p² is a double pole at −p)"));
    t.push_back(
        num_key("dynamic.kappa1_deadband", "0", Range::closed(0.0, 10.0), "m/s, rad/s",
                "κ1 acts on |ė| beyond this only, so encoder noise on ė is not amplified (config/paper.yaml: 0.02)"));
    t.push_back(num_key("dynamic.pi_kp", "40", kPos, "1/s",
                        "PI velocity loop: q̈ command −K_p ė − K_i e on top of the model feed-forward (K_p = 2p, K_i = "
                        "p², p = 20 rad/s: fw::DynamicGains)"));
    t.push_back(num_key("dynamic.pi_ki", "400", kNonNeg, "1/s²", "PI velocity loop: integral gain K_i"));
    t.push_back(
        num_key("dynamic.accel_filter_hz", "100", kPos, "Hz", "cut-off of the low-pass on the q̈ estimate (N5)"));
    t.push_back(num_key("dynamic.un_limit_nm", "100", kPos, "Nm",
                        "2TSM: |u_n| bound per wheel (anti-windup of the integrated switching term)"));
    // estimator
    t.push_back(bool_key("estimator.latency_compensation", "true",
                         "the control law sees the reference at the cycle's actual time and the pose predicted by each "
                         "wheel sample's age"));
    t.push_back(choice_key(
        "estimator.inner", "backward_difference", names_in(kInnerEstimatorNames),
        "the inner loop's q̇, q̈ estimator: backward_difference (the drives' velocity, q̈ low-passed), eso "
        "(extended-state observer on the encoder angles), levant (Levant's differentiator) (docs/estimation.md)"));
    t.push_back(num_key("estimator.eso_bandwidth_v_rad_s", "30", Range::closed(0.1, 1e4), "rad/s",
                        "eso: observer bandwidth ω₀ of the v channel (all three poles at −ω₀; docs/estimation.md)"));
    t.push_back(num_key("estimator.eso_bandwidth_w_rad_s", "40", Range::closed(0.1, 1e4), "rad/s",
                        "eso: observer bandwidth ω₀ of the ω channel"));
    t.push_back(num_key("estimator.levant_l_v_m_s3", "500", Range::closed(1e-3, 1e6), "m/s³",
                        "levant: L, the bound on the v channel's jerk (Levant's differentiator gain)"));
    t.push_back(num_key("estimator.levant_l_w_rad_s3", "500", Range::closed(1e-3, 1e6), "rad/s³",
                        "levant: L, the bound on the ω channel's angular jerk"));
    // reference
    t.push_back(
        bool_key("reference.start_from_rest", "false",
                 "the path time is ramped in from rest (jerk-limited; the 2TSM's v_r', ω_r' by the chain rule)"));
    t.back().def_can = "true";
    t.push_back(bool_key("reference.relative_to_start", "false",
                         "the trajectory's coordinates are in the robot's start frame (initial_pose)"));
    t.push_back(num_key("reference.max_start_offset_m", "0", kNonNeg, "m",
                        "farther than this from the reference's start refuses to arm (0 = not checked)"));
    t.back().def_can = "0.1";
    t.push_back(num_key("reference.max_start_offset_rad", "0", Range::closed(0.0, 4.0), "rad",
                        "heading off the reference's start by more refuses to arm (0 = not checked)"));
    t.back().def_can = "0.3";
    const Range ramp = Range::closed(1e-3, 1e3);
    t.push_back(num_key("reference.start.accel_m_s2", "0.5", ramp, "m/s²",
                        "start ramp: |v̇_r| of the ramp term (within limits.accel_m_s2)"));
    t.push_back(num_key("reference.start.jerk_m_s3", "1", ramp, "m/s³", "start ramp: jerk"));
    t.push_back(num_key("reference.start.alpha_rad_s2", "1", ramp, "rad/s²", "start ramp: |ω̇_r| of the ramp term"));
    t.push_back(num_key("reference.start.angular_jerk_rad_s3", "2", ramp, "rad/s³", "start ramp: angular jerk"));
    t.push_back(num_key("reference.stop.decel_m_s2", "0.5", ramp, "m/s²", "decelerating stop: |v̇_r| of the ramp term"));
    t.push_back(num_key("reference.stop.jerk_m_s3", "1", ramp, "m/s³", "decelerating stop: jerk"));
    t.push_back(
        num_key("reference.stop.alpha_rad_s2", "1", ramp, "rad/s²", "decelerating stop: |ω̇_r| of the ramp term"));
    t.push_back(num_key("reference.stop.angular_jerk_rad_s3", "2", ramp, "rad/s³", "decelerating stop: angular jerk"));
    // limits
    t.push_back(num_key("limits.torque_nm", "100", kPos, "Nm",
                        "torque clamp per wheel (the supervisor's saturation check uses it)"));
    t.push_back(num_key("limits.slew_nm_s", "0", kNonNeg, "Nm/s", "torque slew-rate limit per wheel (0 = off)"));
    t.push_back(
        num_key("limits.v_m_s", "0", kNonNeg, "m/s",
                "|v_r| limit: a trajectory beyond it is refused at load (a waypoint path is slowed to fit); 0 = none"));
    t.push_back(num_key("limits.omega_rad_s", "0", kNonNeg, "rad/s", "|ω_r| limit (as v_m_s)"));
    t.push_back(num_key("limits.accel_m_s2", "0", kNonNeg, "m/s²",
                        "|v̇_r| limit: the trajectory's own plus its start / stop ramp"));
    t.push_back(num_key("limits.alpha_rad_s2", "0", kNonNeg, "rad/s²", "|ω̇_r| limit"));
    t.push_back(num_key("limits.jerk_m_s3", "0", kNonNeg, "m/s³",
                        "bounds the start / stop ramps' jerk (exact for line, circle; sampled for the others)"));
    t.push_back(num_key("limits.angular_jerk_rad_s3", "0", kNonNeg, "rad/s³", "bounds the ramps' angular jerk"));
    // live (docs/live.md): the live reference, bounded by limits.* above
    t.push_back(
        bool_key("live.enabled", "false",
                 "the reference comes from live inputs (velocity commands, paths, operator commands: DDS or `ddmr run "
                 "--commands`) instead of trajectory.*; starts at rest at initial_pose (left out: the origin); needs "
                 "all six limits.v_m_s ... angular_jerk_rad_s3 > 0 and supervisor.stop_mode decelerate"));
    t.push_back(num_key("live.command_timeout_s", "0.5", Range::closed(0.01, 60.0), "s",
                        "a velocity command older than this (from its receive time, on the cycle's clock) is replaced "
                        "by 0: the reference decelerates to rest within the limits"));
    t.push_back(num_key("live.path_speed_m_s", "0.5", kPos, "m/s",
                        "peak speed of a path whose poses have no stamps (within limits.v_m_s)"));
    t.push_back(
        num_key("live.path_join_max_m", "0.5", kPos, "m",
                "a path whose first point is farther than this from the current reference is refused (start_too_far)"));
    t.push_back(num_key(
        "live.path_max_slowdown", "2", Range::closed(1.0, 100.0), "",
        "a path beyond the limits is slowed to fit; slowed by more than this factor it is refused (beyond_limits)"));
    t.push_back(bool_key(
        "live.start_disarmed", "true",
        "wait with the drives not started until an operator `arm` (a restarted process never moves by itself)"));
    // supervisor (docs/safety.md: every trip and its default)
    t.push_back(int_key("supervisor.feedback_timeout_cycles", "10", 1, 100000, "cycles",
                        "feedback older than this trips (feedback_stale)"));
    t.push_back(bool_key("supervisor.trip_on_error_passive", "true", "CAN error-passive trips (bus-off always does)"));
    t.push_back(num_key("supervisor.saturation_time_s", "2", kNonNeg, "s",
                        "torque demand beyond limits.torque_nm for longer trips (0 = off)"));
    t.push_back(
        num_key("supervisor.max_wheel_speed_rad_s", "40", kNonNeg, "rad/s", "runaway: a wheel faster trips (0 = off)"));
    t.push_back(num_key("supervisor.max_tracking_error_m", "1", kNonNeg, "m",
                        "runaway: distance to the reference after metrics.transient_s beyond this trips (0 = off)"));
    t.push_back(num_key("supervisor.stop_ramp_s", "0.5", Range::closed(0.0, 10.0), "s",
                        "controlled stop (torque_ramp): the torque ramps to 0 over this"));
    t.push_back(
        choice_key("supervisor.stop_mode", "torque_ramp", {"decelerate", "torque_ramp"},
                   "controlled stop (signal, trajectory end, end of loop.duration_s): decelerate = the reference "
                   "decelerates along its path to rest (reference.stop), torque_ramp = the paper's ramp to 0 torque"));
    t.back().def_can = "decelerate";
    t.push_back(num_key("supervisor.stop_hold_s", "0.5", Range::closed(0.0, 60.0), "s",
                        "decelerate: the standstill held under control, then disabled"));
    t.push_back(num_key("supervisor.stop_timeout_s", "30", Range::closed(0.1, 3600.0), "s",
                        "decelerate: not at rest within this trips (stop_timeout)"));
    t.push_back(bool_key("supervisor.stop_at_trajectory_end", "true",
                         "a trajectory that ends (waypoints) starts the controlled stop"));
    t.push_back(int_key("supervisor.overrun_budget", "-1", -1, 1000000000, "periods",
                        "more overruns (periods missed) than this trips; -1 = no budget"));
    // realtime (host/realtime.hpp), applied when loop.realtime
    t.push_back(int_key("realtime.sched_fifo_priority", "0", 0, 99, "",
                        "SCHED_FIFO priority of the cycle thread (0 = not requested)"));
    ConfigKey aff;
    aff.path = "realtime.cpu_affinity";
    aff.type = KeyType::cpu_list;
    aff.def = "[]";
    aff.lo = 0;
    aff.hi = 1023;
    aff.meaning = "the CPU(s) of the cycle thread: one number or a list ([] = not requested)";
    t.push_back(aff);
    t.push_back(bool_key("realtime.mlockall", "false", "lock the process's memory (mlockall)"));
    t.push_back(int_key("realtime.prefault_stack_kb", "0", 0, 65536, "KiB",
                        "stack touched before the first cycle (0 = not requested)"));
    t.push_back(
        bool_key("realtime.required", "false", "a refused real-time setting is a start-up error (else a warning)"));
    // metrics
    t.push_back(
        num_key("metrics.transient_s", "5", kNonNeg, "s",
                "the summary's error metrics ignore the start; also when supervisor.max_tracking_error_m begins"));
    t.push_back(
        num_key("metrics.converge_tol_v_m_s", "0.01", kPos, "m/s", "convergence time: |v_e| within this for good"));
    t.push_back(
        num_key("metrics.converge_tol_w_rad_s", "0.01", kPos, "rad/s", "convergence time: |ω_e| within this for good"));
    // sim
    t.push_back(
        int_key("sim.seed", "1", 0, 0x7FFFFFFFFFFFFFFFLL, "",
                "seed of the disturbance noise (`--seed`): same seed and configuration, byte-identical telemetry"));
    t.push_back(num_key("sim.substep_s", "0.0001", Range::closed(1e-6, 1e-2), "s",
                        "RK4 sub-step of the plant; <= the loop period"));
    t.push_back(num_key("sim.torque_max_nm", "100", kPos, "Nm", "the simulated motors' saturation per wheel"));
    robot_rows(t, "sim.true_robot", true);
    t.push_back(bool_key("sim.disturbance.enabled", "true", "the disturbance ρ acts on the plant"));
    t.push_back(num_key("sim.disturbance.amplitude", "1", kNonNeg, "N, Nm", "A of ρ = A sin(Ωt) + n (N8)"));
    t.push_back(num_key("sim.disturbance.frequency_rad_s", "10", kNonNeg, "rad/s", "Ω"));
    t.push_back(num_key("sim.disturbance.noise", "0.1", kNonNeg, "N, Nm", "bound of the uniform noise n"));
    t.push_back(int_key("sim.encoder.counts_per_rev", "0", 0, 1LL << 32, "counts/rev",
                        "quantised wheel encoders (0 = ideal: exact angle and velocity)"));
    t.push_back(num_key(
        "sim.encoder.pll_bandwidth_rad_s", "1000", kPos, "rad/s",
        "bandwidth of the drive's PLL velocity estimate of a quantised encoder; × sim.substep_s must be <= 0.5"));
    t.push_back(num_key("sim.encoder.feedback_delay_s", "0", Range::closed(0.0, 0.05), "s",
                        "age of the wheel feedback the firmware reads"));
    t.push_back(
        num_key("sim.payload.time_s", "-1", Range::at_least(-1.0), "s", "when the payload changes (< 0: never)"));
    t.push_back(num_key("sim.payload.mass_factor", "1", Range::closed(0.1, 10.0), "",
                        "the true robot's mass and inertia are multiplied by this from payload.time_s on"));
    // dds (ROS 2 topics over Cyclone DDS: dds, docs/ros2.md)
    t.push_back(bool_key("dds.enabled", "false",
                         "the DDS interface: ROS 2 topics cmd_vel, path, command in; odom, tf, joint_states, "
                         "diagnostics, the record out; `ddmr run` makes the node the live producer (needs live.enabled "
                         "and loop.realtime; a build without Cyclone DDS refuses true)"));
    t.push_back(int_key("dds.domain_id", "0", 0, 232, "", "the DDS domain (ROS_DOMAIN_ID)"));
    t.push_back(
        str_key("dds.namespace", "",
                "ROS namespace of every topic (\"robot1\": /robot1/cmd_vel, DDS rt/robot1/cmd_vel); \"\" = none"));
    t.push_back(str_key("dds.interface", "lo",
                        "the network interface DDS uses: lo (loopback, nothing leaves the machine) unless another is "
                        "named explicitly"));
    t.push_back(
        str_key("dds.peers", "127.0.0.1",
                "unicast discovery peers, comma-separated addresses (with interface lo: loopback addresses only)"));
    t.push_back(bool_key("dds.multicast", "false", "multicast discovery and data (off: the peers only)"));
    t.push_back(bool_key(
        "dds.allow_insecure_network", "false",
        "without DDS security, an interface other than lo or a non-loopback peer is refused unless this is true; true: "
        "anyone on that network can command the robot, and the start-up line says INSECURE (docs/safety.md)"));
    t.push_back(str_key("dds.topic.cmd_vel", "cmd_vel",
                        "velocity commands in (geometry_msgs/TwistStamped, or Twist when cmd_vel_stamped is false)"));
    t.push_back(str_key("dds.topic.path", "path", "timed paths in (nav_msgs/Path)"));
    t.push_back(
        str_key("dds.topic.command", "command", "operator commands in (std_msgs/String: arm, stop, estop, reset)"));
    t.push_back(str_key("dds.topic.odom", "odom", "odometry out (nav_msgs/Odometry)"));
    t.push_back(str_key("dds.topic.tf", "tf", "odom -> base_link out (tf2_msgs/TFMessage)"));
    t.push_back(str_key("dds.topic.joint_states", "joint_states",
                        "wheel angles, velocities, torques out (sensor_msgs/JointState)"));
    t.push_back(str_key("dds.topic.diagnostics", "diagnostics",
                        "supervisor, cycle, bus, refusals out (diagnostic_msgs/DiagnosticArray)"));
    t.push_back(
        str_key("dds.topic.record", "ddmr/record",
                "the per-cycle record out (std_msgs/Float64MultiArray; column names latched on <record>/columns)"));
    t.push_back(str_key("dds.odom_frame", "odom", "frame of odom and of paths (header.frame_id)"));
    t.push_back(
        str_key("dds.base_frame", "base_link", "the robot's frame (odom child_frame_id, cmd_vel header.frame_id)"));
    t.push_back(str_key("dds.right_wheel_joint", "right_wheel_joint", "joint_states name of the right wheel"));
    t.push_back(str_key("dds.left_wheel_joint", "left_wheel_joint", "joint_states name of the left wheel"));
    t.push_back(
        bool_key("dds.cmd_vel_stamped", "true",
                 "cmd_vel is geometry_msgs/TwistStamped (false: Twist), as diff_drive_controller's use_stamped_vel"));
    t.push_back(
        bool_key("dds.publish_tf", "true", "publish odom -> base_link on tf (false: another node, e.g. an EKF, does)"));
    t.push_back(
        num_key("dds.odom_rate_hz", "50", Range::closed(0.1, 1000.0), "Hz", "rate of odom, tf and joint_states"));
    t.push_back(num_key("dds.diagnostics_rate_hz", "1", Range::closed(0.01, 100.0), "Hz", "rate of diagnostics"));
    t.push_back(int_key("dds.record_decimation", "10", 0, 1000000, "cycles",
                        "one per-cycle record in N on the record topic (0 = no record topic)"));
    t.push_back(
        num_key("dds.stamp_past_s", "0.5", Range{0.0, 3600.0, true, false}, "s",
                "a cmd_vel stamp, or a timed path's first pose, older than now minus this is refused (stamp_past)"));
    t.push_back(
        num_key("dds.stamp_future_s", "0.25", Range::closed(0.0, 3600.0), "s",
                "a cmd_vel stamp later than now plus this is refused (stamp_future; clock skew between machines)"));
    t.push_back(num_key("dds.path_future_s", "10", Range::closed(0.0, 86400.0), "s",
                        "a timed path whose first pose is later than now plus this is refused (stamp_future)"));
    t.push_back(int_key("dds.path_max_poses", "256", 2, 256, "poses", "a longer path is refused (oversize)"));
    t.push_back(int_key("dds.max_string_bytes", "256", 16, 65536, "bytes",
                        "a longer frame id or command word is refused (oversize)"));
    t.push_back(bool_key("dds.check_frames", "true",
                         "frame ids must be \"\" or the configured frames (cmd_vel: base_frame; path: odom_frame), "
                         "else refused (frame_id)"));
    t.push_back(
        str_key("dds.security.keystore", "",
                "DDS Security on: an SROS2 keystore folder (`ddmr keys`, or `ros2 security create_keystore`; relative "
                "to the working directory): public/identity_ca.cert.pem, public/permissions_ca.cert.pem, "
                "enclaves/<enclave>/{cert.pem,key.pem,governance.p7s,permissions.p7s}; every file checked at start-up "
                "(docs/ros2.md, Security); \"\" = no security"));
    t.push_back(str_key("dds.security.enclave", "",
                        "this node's enclave in the keystore (`ddmr run`: /ddmr/firmware; the tools: /ddmr/operator, "
                        "/ddmr/planner, /ddmr/viewer); required with a keystore"));
    t.push_back(str_key("dds.security.plugin_dir", "",
                        "folder of Cyclone DDS's security plugins libdds_security_{auth,ac,crypto}.so (\"\": Cyclone's "
                        "own search, which finds Debian's)"));
    // can
    ConfigKey can;
    can.path = "can";
    can.type = KeyType::mapping;
    can.def = "(none)";
    can.meaning = "the CAN backend's section (used when backend is can; keys can.* below, docs/can.md)";
    t.push_back(can);
    return t;
}

}  // namespace

KeyTable app_key_table() { return KeyTable(rows()); }

}  // namespace ddmr::host
