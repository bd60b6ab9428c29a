# The paper scenario (Section 5), with every choice the paper leaves open written down
# (docs/paper-notes.md N8). `ddmr run` with no arguments runs this file.
# Every key, its type, default, range and unit: docs/config.md (`ddmr config --list`); a key
# left out here takes its default there.

loop:
  rate_hz: 1000          # 1 kHz fixed step (N8: not given by the paper)
  duration_s: 40
  realtime: false        # lock-step simulation, as fast as possible

backend: sim

output:
  dir: out
  telemetry: true

# The controller's model: Table 1 (N2). m, I_w and I are derived: 80 kg, 0.03125 kg m², 11.7 kg m².
robot:
  m_c_kg: 70
  m_a_kg: 5
  m_w_kg: 1
  wheel_radius_m: 0.25
  half_track_m: 1.0      # L is half the track (N1)
  d_m: 0.15

# Reference: circle of radius 5 m at 1 m/s around the origin, starting at (5, 0) heading +y.
trajectory:
  type: circle
  circle: {center_x_m: 0, center_y_m: 0, radius_m: 5, speed_m_s: 1.0, phase_rad: 0}
  eight: {center_x_m: 0, center_y_m: 0, size_m: 5, period_s: 40}

# The robot starts off the path: 0.5 m inside the circle, 0.5 m behind, heading 60° — initial_pose
# left out takes that offset from the start of whichever trajectory runs (here (4.5, -0.5, π/3);
# `--trajectory eight` starts 0.5 m behind and left of the eight's start): docs/config.md.
# initial_pose: {x_m: 4.5, y_m: -0.5, theta_rad: 1.0471975511965976}

kinematic:
  law: kanayama          # pursuit = the paper's eq. 23 (N6)
  K_v: 2.0               # pursuit gains (not given by the paper)
  K_w: 4.0
  K_x: 2.0               # Kanayama gains
  K_y: 4.0
  K_theta: 4.0

dynamic:
  controller: 2tsm
  k: 0.8                 # ‖M⁻¹ρ̇‖ bound for the paper disturbance (N7)
  mu: 0.5
  lsm_lambda: 4
  tsm_lambda: 4
  tsm_power: 0.6
  gamma1: 4              # γ2 = 3.4972 from Theorem 1 (N4), computed
  alpha: 0.6             # β = 3/7
  accel_filter_hz: 100   # q̈ low-pass cut-off [Hz] of estimator.inner: backward_difference
  # Fast terminal form (docs/paper-notes.md N7, N4): s = ë + γ1 sig(ė)^α + κ1 dz(ė) + γ2 sig(e)^β + κ2 e,
  # dz(ė) = ė less the dead band. Linear terms that dominate far from the origin (exponential, not
  # slow terminal, convergence from large errors: 2 m off the path, a 20 Nm clamp) and vanish
  # against the terminal terms near it (finite time kept). 0, 0 = the paper's law exactly.
  kappa1: 4              # [1/s]  in [0, 1e4]; 4, 4 = a double pole at -2 (κ1 = 2p, κ2 = p²)
  kappa2: 4              # [1/s²] in [0, 1e6]
  kappa1_deadband: 0.02  # [m/s, rad/s] in [0, 10]: κ1 acts on |ė| beyond it only, so encoder
                         # noise on ė (mm/s) is not amplified by κ1

# The control law sees the pose and the reference at the cycle's actual time: reference at
# k·dt + wake-up lateness, pose predicted by each wheel's velocity × its sample's age (a no-op in
# lock-step with ideal sensors; on CAN it removes the along-track error of the timing jitter).
estimator:
  latency_compensation: true
  inner: backward_difference   # q̇ from the drives, q̈ low-passed backward difference (estimator.hpp);
                               # eso | levant: observers on the encoder angles (docs/estimation.md)
  # eso_bandwidth_v_rad_s: 30  # eso: ω0 of the v channel [rad/s] in [0.1, 1e4], the observer's triple
                               # pole; higher tracks the disturbance faster, passes more quantisation into q̇
  # eso_bandwidth_w_rad_s: 40  # eso: ω0 of the ω channel (its noise costs 6× less torque: B ≪ A)
  # levant_l_v_m_s3: 500       # levant: L [m/s³] in [1e-3, 1e6], bound on |d³s/dt³| (the v channel's jerk)
  # levant_l_w_rad_s3: 500     # levant: L [rad/s³] in [1e-3, 1e6], the same for the ω channel

limits:
  torque_nm: 100
  # Limits on the reference (0 or absent = none). A trajectory beyond one is refused at load with the
  # time and the value (a waypoint path is slowed to fit); the start / stop ramps below stay within them.
  # v_m_s: 0               # |v_r|
  # omega_rad_s: 0         # |omega_r|
  # accel_m_s2: 0          # |dv_r/dt|: the trajectory's own plus its start / stop ramp
  # alpha_rad_s2: 0        # |domega_r/dt|
  # jerk_m_s3: 0           # the ramps' jerk (exact for line, circle; checked by sampling for the others)
  # angular_jerk_rad_s3: 0

# How the reference starts and stops (firmware/include/ddmr/firmware/time_scaling.hpp, docs/safety.md).
# Defaults depend on the backend: on `can` a real robot starts from rest, must stand on the
# reference's start to arm, and stops along its path; on `sim` (this file) none of it: the paper's
# off-path start at full speed and the torque-ramp stop.
# reference:
#   start_from_rest: false     # can: true. The path time is ramped in (jerk-limited), the 2TSM's
#                              # v_r', omega_r' by the chain rule
#   relative_to_start: false   # the trajectory's coordinates are in the robot's start frame (initial_pose)
#   max_start_offset_m: 0      # can: 0.1. Farther from the reference's start refuses to arm (0 = no check)
#   max_start_offset_rad: 0    # can: 0.3
#   start: {accel_m_s2: 0.5, jerk_m_s3: 1.0, alpha_rad_s2: 1.0, angular_jerk_rad_s3: 2.0}
#   stop:  {decel_m_s2: 0.5, jerk_m_s3: 1.0, alpha_rad_s2: 1.0, angular_jerk_rad_s3: 2.0}

supervisor:                    # docs/safety.md: every trip and its default
  feedback_timeout_cycles: 10    # feedback older than 10 cycles (10 ms) trips
  trip_on_error_passive: true    # CAN error-passive trips (bus-off always does)
  saturation_time_s: 2.0         # torque demand beyond limits.torque_nm for longer trips
  max_wheel_speed_rad_s: 40      # runaway: 10 m/s at the wheel rim
  max_tracking_error_m: 1.0      # runaway: distance to the reference after metrics.transient_s
  stop_ramp_s: 0.5               # controlled stop (SIGINT/SIGTERM, trajectory end): torque ramp to 0
  # stop_mode: torque_ramp       # can: decelerate = the reference decelerates along its path to rest
  #                              # (reference.stop), also at the end of loop.duration_s
  # stop_hold_s: 0.5             # decelerate: the standstill held under control, then disabled
  # stop_timeout_s: 30           # decelerate: not at rest within this trips (stop_timeout)
  # overrun_budget: N            # more than N overruns (periods missed) trips; default: no budget

# Real-time settings of the cycle thread, applied when loop.realtime (docs/benchmarks.md), e.g.
# realtime: {sched_fifo_priority: 80, cpu_affinity: [1], mlockall: true, prefault_stack_kb: 256, required: false}

metrics:
  transient_s: 5

sim:
  seed: 1
  substep_s: 0.0001      # RK4 at 10 kHz
  torque_max_nm: 100
  disturbance: {amplitude: 1.0, frequency_rad_s: 10, noise: 0.1}   # ρ = sin(10t) + n, |n| ≤ 0.1 (N8)
  encoder: {counts_per_rev: 0, feedback_delay_s: 0}                # ideal encoders, as in the paper
