# The simulated robot driven over DDS (docs/ros2.md, "On the firmware side"): ROS 2 topics on
# loopback (dds.interface lo), real time (dds.enabled needs loop.realtime), started disarmed:
#   build/tools/ddmr run --config config/live-dds.yaml
#   build/tools/ddmr teleop --command arm                    # then, within the command timeout:
#   build/tools/ddmr teleop --v 0.3 --omega 0.2 --duration 3
#   build/tools/ddmr echo odom --count 5
# Everything else is config/live.yaml (limits, live.*), which is config/paper.yaml.
base: live.yaml
loop:
  realtime: true              # DDS peers keep wall-clock time
  duration_s: 600             # the longest the run lasts (an operator stop or a signal ends it sooner)
dds:
  enabled: true               # needs live.enabled (live.yaml) and loop.realtime
  domain_id: 0                # ROS_DOMAIN_ID
  interface: lo               # loopback: nothing leaves the machine
  odom_rate_hz: 50            # odom, tf, joint_states
  diagnostics_rate_hz: 1
  record_decimation: 10       # one per-cycle record in 10 on ddmr/record (100 Hz)
