# The robot of config/cia402-vcan.yaml (the HIL scenario's drives on vcan0) driven over DDS instead
# of the paper's circle (docs/hil.md "Driven over DDS", docs/ros2.md): live reference, started
# disarmed, ROS 2 topics on loopback. With the simulated drives on vcan0:
#   build/tools/ddmr sim-node --config config/cia402-vcan-dds.yaml &
#   build/tools/ddmr run --config config/cia402-vcan-dds.yaml
#   build/tools/ddmr teleop --config config/cia402-vcan-dds.yaml --command arm
#   build/tools/ddmr teleop --config config/cia402-vcan-dds.yaml --v 0.3 --omega 0.2 --duration 4
#   build/tools/ddmr teleop --config config/cia402-vcan-dds.yaml --command stop
# (tests/hil/dds-run does this and checks it.) The live section, limits and initial pose are
# config/live.yaml's.
base: cia402-vcan.yaml
loop:
  duration_s: 60              # the longest the run lasts (the operator's stop ends it sooner)
initial_pose: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}   # the live reference starts at rest here
limits: {v_m_s: 1.0, omega_rad_s: 1.0, accel_m_s2: 0.5, alpha_rad_s2: 1.0, jerk_m_s3: 1.0, angular_jerk_rad_s3: 2.0}
supervisor: {stop_mode: decelerate}   # needed with live.enabled: a stop brings the reference to rest
live:
  enabled: true
  command_timeout_s: 0.5
  start_disarmed: true        # drives not started until an operator arm
dds:
  enabled: true               # needs live.enabled and loop.realtime (the vcan configuration's)
  domain_id: 0
  interface: lo               # loopback: nothing leaves the machine
