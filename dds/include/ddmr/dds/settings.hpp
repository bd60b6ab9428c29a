// ddmr/dds/settings.hpp — the DDS interface's settings (the `dds.*` keys, docs/config.md,
// docs/ros2.md). Plain data, no Cyclone DDS header: the configuration parser fills it in every
// build, also one without Cyclone DDS (the CMake option DDMR_DDS).
#pragma once

#include <cstdint>
#include <string>

namespace ddmr::dds {

// DDS Security (docs/ros2.md "Security"): an SROS2 keystore (`ddmr keys`, or `ros2 security
// create_keystore` + `create_enclave`). Off while keystore is "". The files, under the keystore:
//   public/identity_ca.cert.pem, public/permissions_ca.cert.pem                 the two CAs
//   enclaves/<enclave>/cert.pem, key.pem, governance.p7s, permissions.p7s       this node's
struct SecuritySettings {
    std::string keystore;    // the keystore folder (relative to the working directory); "" = no security
    std::string enclave;     // the enclave path, e.g. "/ddmr/firmware" (required with a keystore)
    std::string plugin_dir;  // folder of libdds_security_{auth,ac,crypto}.so ("" = Cyclone's own search)
    bool enabled() const { return !keystore.empty(); }
};

struct Settings {
    bool enabled = false;         // the interface runs (`ddmr run`)
    std::uint32_t domain_id = 0;  // ROS_DOMAIN_ID
    std::string ns;               // ROS namespace without slashes at the ends ("" = none): /<ns>/<topic>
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
    bool cmd_vel_stamped = true;  // geometry_msgs/TwistStamped (else Twist), as use_stamped_vel
    bool publish_tf = true;       // odom -> base_link on tf (false: another node, e.g. an EKF, does)
    double odom_rate_hz = 50.0;   // odom, tf, joint_states
    double diagnostics_rate_hz = 1.0;
    std::uint32_t record_decimation = 10;  // one per-cycle record in N on the record topic (0 = off)
    // Validation of what arrives (docs/ros2.md, "What is refused").
    double stamp_past_s = 0.5;             // a stamp older than now - this is refused (cmd_vel; a path's first pose)
    double stamp_future_s = 0.25;          // a stamp later than now + this is refused (cmd_vel)
    double path_future_s = 10.0;           // a timed path's first pose later than now + this is refused
    std::uint32_t path_max_poses = 256;    // longer paths are refused (fw::kMaxWaypoints)
    std::uint32_t max_string_bytes = 256;  // frame ids and command words longer are refused
    bool check_frames = true;              // frame ids must be "" or the configured ones
    SecuritySettings security;             // dds.security.*
};

}  // namespace ddmr::dds
