// ddmr/dds/settings.hpp — the DDS interface's settings (the `dds.*` keys, docs/config.md,
// docs/ros2.md). Plain data, no Cyclone DDS header: the configuration parser fills it in every
// build, also one without Cyclone DDS (the CMake option DDMR_DDS).
#pragma once

#include <cstdint>
#include <string>

namespace ddmr::dds {

struct Settings {
    bool enabled = false;          // the interface runs (`ddmr run`)
    std::uint32_t domain_id = 0;   // ROS_DOMAIN_ID
    std::string ns;                // ROS namespace without slashes at the ends ("" = none): /<ns>/<topic>
    // Network: "lo" (loopback) unless another interface is named explicitly; the peers are the
    // unicast discovery addresses (comma-separated), multicast stays off unless asked for.
    std::string interface = "lo";
    std::string peers = "127.0.0.1";
    bool multicast = false;
    // Safe by default (docs/safety.md "The network"): without DDS security, an interface other
    // than lo or a non-loopback peer is refused unless this is true (then the start-up line says
    // the interface is insecure: anyone on that network can command the robot).
    bool allow_insecure_network = false;
    // Topic names (ROS 2 names relative to the namespace) and frames, as diff_drive_controller.
    std::string cmd_vel_topic = "cmd_vel";
    std::string path_topic = "path";
    std::string command_topic = "command";
    std::string odom_topic = "odom";
    std::string tf_topic = "tf";
    std::string joint_states_topic = "joint_states";
    std::string diagnostics_topic = "diagnostics";
    std::string record_topic = "ddmr/record";
    std::string odom_frame = "odom";
    std::string base_frame = "base_link";
    std::string right_wheel_joint = "right_wheel_joint";
    std::string left_wheel_joint = "left_wheel_joint";
    bool cmd_vel_stamped = true;   // geometry_msgs/TwistStamped (else Twist), as use_stamped_vel
    bool publish_tf = true;        // odom -> base_link on tf (false: another node, e.g. an EKF, does)
    double odom_rate_hz = 50.0;    // odom, tf, joint_states
    double diagnostics_rate_hz = 1.0;
    std::uint32_t record_decimation = 10;  // one per-cycle record in N on the record topic (0 = off)
    // Validation of what arrives (docs/ros2.md, "What is refused").
    double stamp_past_s = 0.5;     // a stamp older than now - this is refused (cmd_vel; a path's first pose)
    double stamp_future_s = 0.25;  // a stamp later than now + this is refused (cmd_vel)
    double path_future_s = 10.0;   // a timed path's first pose later than now + this is refused
    std::uint32_t path_max_poses = 256;    // longer paths are refused (fw::kMaxWaypoints)
    std::uint32_t max_string_bytes = 256;  // frame ids and command words longer are refused
    bool check_frames = true;      // frame ids must be "" or the configured ones
};

}  // namespace ddmr::dds
