# The live reference on the simulated robot (docs/live.md): velocity commands, paths and operator
# commands from a producer thread (DDS, or `ddmr run --config config/live.yaml --commands
# config/live/demo.csv`) instead of the configured trajectory. Everything else is config/paper.yaml.
base: paper.yaml
loop:
  duration_s: 60              # the longest the run lasts (a stop from the operator ends it sooner)
initial_pose: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}   # the reference starts at rest here
limits:                       # the live reference's bounds (all six needed with live.enabled)
  v_m_s: 1.0
  omega_rad_s: 1.0
  accel_m_s2: 0.5
  alpha_rad_s2: 1.0
  jerk_m_s3: 1.0
  angular_jerk_rad_s3: 2.0
supervisor:
  stop_mode: decelerate       # a stop brings the live reference to rest (needed with live.enabled)
live:
  enabled: true
  command_timeout_s: 0.5      # a velocity command older than this: decelerate to rest
  path_speed_m_s: 0.5         # peak speed of a path without stamps
  path_join_max_m: 0.5        # a path starting farther from the reference is refused
  path_max_slowdown: 2.0      # a path slowed by more than this to fit the limits is refused
  start_disarmed: true        # wait, drives not started, for an operator arm
