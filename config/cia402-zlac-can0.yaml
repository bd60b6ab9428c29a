# FIRST MOTION on a real robot: one ZLAC8015D-style dual-channel CANopen drive (node 1) driving
# both hub motors on can0 at 500 kbit/s: sub-index addressing (:01 left, :02 right), one
# controlword / statusword / mode for both motors, profile torque (mode 4; this drive has no CST)
# with event-driven PDOs, target torque in mA, torque actual in 0.1 A, velocity actual in 0.1 rpm.
# Complete as it is (`ddmr check --config config/cia402-zlac-can0.yaml`, then `ddmr run --config
# config/cia402-zlac-can0.yaml`): real-time loop at 500 Hz, the reference starts from rest where
# the robot stands, a short slow straight line (0.15 m/s for 8 s, about 1 m, then a decelerating
# stop along it and a held standstill), torque limited to 4 Nm per wheel (the driver's clamp
# can.cia402.max_torque_nm 15 above it), motion limits a little above the line's. Replace the robot:
# section by your robot's values before the first run. Every cia402 key: docs/cia402.md.
#
# Checklist of drive settings (what a ZLAC8015D supports of it; the driver writes and reads back
# what CANopen lets it, and fails start() naming node, object and abort code otherwise):
#   node id, bit rate   set with the vendor tool / DIP switches: node 1, 500 kbit/s
#   heartbeat           0x1017 written by the driver (heartbeat_producer_ms)
#   host loss           0x1016:01 consumer of the host's heartbeat and 0x6007 abort-connection
#                       option, written and read back at start-up; if the unit lacks 0x6007 set
#                       abort_connection: keep and its loss reaction with the vendor tool
#   watchdog check      `ddmr check --enable` stops the host heartbeat once and times the
#                       EMCY 0x8130 and the reaction (statusword read back)
#   enable order        one shared controlword drives both motors: `ddmr check --enable` enables
#                       both wheels together (it says so; a two-node drive is enabled one wheel
#                       at a time): both wheels off the ground for it
#   torque constant     torque_constant_nm_per_a: PLACEHOLDER 1.0 below — take it from the hub
#                       motor's datasheet; the drive itself limits current (vendor tool: max
#                       current), max_torque_nm is the driver's clamp and must not exceed it
#   velocity limit      the drive's maximum speed (vendor tool, 0x6080 where supported); the
#                       firmware's supervisor.max_wheel_speed_rad_s trips above 3 rad/s
#   encoder             encoder_counts_per_rev (4096 assumed: confirm), direction per wheel by
#                       `ddmr check --enable` (forward must count positive)
#
# Loop rate from the bus budget (cia402_bus_load_bits_per_s, worst-case stuffed frames):
#   per cycle one RPDO of 6 B (controlword, 2 × target torque: 115 bits); TPDOs at most every
#   inhibit time (2 ms → 500/s each): 8 B + 8 B + 6 B = 385 bits; no SYNC; heartbeats 65 bits
#   × 10/s of the drive and of the host. At 500 Hz: 500 × 500 + 1,300 = 251,300 bit/s = 50.3 % of
#   500 kbit/s (limit 70 %: 350,000 bit/s, i.e. at most ≈ 697 Hz with the inhibit time shortened
#   to match). 1 kHz would need 501,300 bit/s = 100.3 %: it does not fit.
#
# Unconfirmed for a given unit (check the drive's manual / EDS before the first run):
#   shared_objects, the torque constant, the encoder resolution, whether 0x1800:03/:05 are
#   writable, whether the heartbeat consumer 0x1016:01 and the abort connection option 0x6007:01/:02
#   exist (written and read back at start-up; abort_connection: keep skips 0x6007 — then set the
#   drive's loss reaction with its own tool). The start-up names the node, object and abort code if
#   any of them is wrong.
loop:
  rate_hz: 500             # [Hz] 1 kHz does not fit this bus (above)
  duration_s: 8            # then the decelerating stop along the line, the held standstill, disable
  realtime: true           # real drives keep real time (a lock-step run is refused)
backend: can

# PLACEHOLDER: the paper's robot (80 kg, 0.25 m wheels, 2 m track). Put yours here (hub motors:
# the wheel radius of the hub).
robot: {m_c_kg: 70, m_a_kg: 5, m_w_kg: 1, wheel_radius_m: 0.25, half_track_m: 1.0, d_m: 0.15}

# A straight line ahead of wherever the robot stands, slow.
trajectory:
  type: line
  line: {start_x_m: 0, start_y_m: 0, heading_rad: 0, speed_m_s: 0.15}
initial_pose: {x_m: 0, y_m: 0, theta_rad: 0}
reference:
  start_from_rest: true            # ramped in from 0 (jerk-limited)
  relative_to_start: true          # the line starts at the robot's start pose, heading as it stands
  max_start_offset_m: 0.05         # anything else refuses to arm
  max_start_offset_rad: 0.1
  start: {accel_m_s2: 0.2, jerk_m_s3: 0.5, alpha_rad_s2: 0.5, angular_jerk_rad_s3: 1.0}
  stop:  {decel_m_s2: 0.3, jerk_m_s3: 0.8, alpha_rad_s2: 0.5, angular_jerk_rad_s3: 1.0}

limits:
  torque_nm: 4             # [Nm] per wheel: low for the first motion (≤ can.cia402.max_torque_nm)
  v_m_s: 0.3               # reference limits: a trajectory beyond them is refused at load
  omega_rad_s: 0.5
  accel_m_s2: 0.4
  alpha_rad_s2: 1.0
  jerk_m_s3: 1.0
  angular_jerk_rad_s3: 2.0

supervisor:
  stop_mode: decelerate    # stops along the path (signal, the duration's end), holds, disables
  stop_hold_s: 0.5
  stop_timeout_s: 5
  saturation_time_s: 1.0   # torque demand beyond 4 Nm for 1 s trips
  max_wheel_speed_rad_s: 3 # runaway: 0.75 m/s at the rim, five times the line's speed
  max_tracking_error_m: 0.2

metrics:
  transient_s: 2

can:
  interface: can0
  protocol: cia402
  bitrate_bit_s: 500000
  virtual: false
  restart_ms: 100
  max_bus_load: 0.7
  cia402:
    mode: profile_torque
    wheels:
      right: {node: 1, channel: 1, direction: 1}    # motor 2 = sub-index :02
      left:  {node: 1, channel: 0, direction: -1}   # motor 1 = sub-index :01, mirror-mounted
    addressing: subindex
    shared_objects: {controlword: true, statusword: true, modes_of_operation: true, rated_torque: false}
    encoder_counts_per_rev: 4096       # [counts / motor turn] (hub motor encoder; to confirm)
    gear_ratio: 1.0                    # hub motor: no gearbox
    velocity_unit: rpm_0_1             # 0x606C in 0.1 rpm
    torque_unit: current
    torque_constant_nm_per_a: 1.0      # [Nm/A] PLACEHOLDER: take it from the motor's datasheet
    target_current_a_per_unit: 0.001   # 0x6071 in mA
    actual_current_a_per_unit: 0.1     # 0x6077 in 0.1 A
    max_torque_nm: 15.0                # [Nm] at the wheel (15 A with the placeholder constant)
    torque_feedback: true
    tpdo_inhibit_100us: 20             # [100 µs] each TPDO at most every 2 ms (= one per 500 Hz cycle)
    tpdo_event_timer_ms: 10            # [ms] and at least every 10 ms when nothing changes
    heartbeat_producer_ms: 100
    heartbeat_timeout_ms: 300
    host_node_id: 127                  # the host's heartbeat 0x77F every 100 ms; the drive quick-stops
    host_heartbeat_ms: 100             # when it misses it for 300 ms (docs/safety.md)
    drive_heartbeat_consumer_ms: 300
    abort_connection: quick_stop
    feedback_timeout_ms: 50            # > event timer: a silent drive is a fault
    boot_timeout_ms: 3000
    sdo_timeout_ms: 100
    sdo_retries: 2
    state_timeout_ms: 1000
    fault_reset_attempts: 2
    startup_nmt: reset_communication
    stop_command: quick_stop
    stop_nmt: pre_operational
