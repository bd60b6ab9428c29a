// ddmr/dds/seam.hpp — what the DDS node hands to the firmware side and takes from it.
//
// In: the node's communication thread calls an InputSink with inputs already decoded and
// VALIDATED (bad input from the network is refused here, counted, and never reaches the sink:
// docs/ros2.md "What is refused"). Limits on v, ω, accelerations are the firmware side's job.
// Out: RobotState and DiagnosticsReport are plain structs the coordinator fills from the
// telemetry ring; Node::publish_* turn them into ROS 2 messages. Nothing here is for the cycle:
// the sink's implementation must hand the inputs to the cycle through lock-free mailboxes.
// Clocks: "ROS time" is CLOCK_REALTIME in ns since the epoch (builtin_interfaces/Time);
// receive times are given on both clocks so that a stamp maps onto CLOCK_MONOTONIC as
//   mono = receive_mono_ns + (stamp_ns - receive_ros_ns).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ddmr::dds {

// A velocity command from cmd_vel (geometry_msgs/TwistStamped or Twist).
struct VelocityCommand {
    double v_m_s = 0.0;                    // twist.linear.x [m/s]
    double omega_rad_s = 0.0;              // twist.angular.z [rad/s]
    std::optional<std::int64_t> stamp_ns;  // header.stamp [ns ROS time]; none: Twist or a zero stamp
    std::int64_t receive_mono_ns = 0;      // CLOCK_MONOTONIC when the node took it [ns]
    std::int64_t receive_ros_ns = 0;       // CLOCK_REALTIME at the same moment [ns]
};

// One pose of a path (nav_msgs/Path's PoseStamped), in the odom frame.
struct PathPose {
    std::optional<std::int64_t> stamp_ns;  // when the robot should be there [ns ROS time]; none: untimed
    double x_m = 0.0;
    double y_m = 0.0;
    double yaw_rad = 0.0;  // from the orientation quaternion, in (-π, π]
};

// A path: at least one pose; either every pose has a stamp, strictly increasing, or none has
// (untimed: the firmware side gives it its configured speed).
struct PathInput {
    std::vector<PathPose> poses;
    bool timed = false;
    std::int64_t receive_mono_ns = 0;
    std::int64_t receive_ros_ns = 0;
};

enum class OperatorCommand { arm, stop, estop, reset };
const char* to_string(OperatorCommand c) noexcept;

struct OperatorInput {
    OperatorCommand command = OperatorCommand::stop;
    std::int64_t receive_mono_ns = 0;
    std::int64_t receive_ros_ns = 0;
};

// Which input a refusal was about.
enum class InputKind : std::uint8_t { cmd_vel = 0, path = 1, command = 2 };
inline constexpr std::size_t kInputKinds = 3;
const char* to_string(InputKind k) noexcept;

// Why an input was refused.
enum class Refusal : std::uint8_t {
    non_finite = 0,        // NaN or Inf in a field
    oversize = 1,          // a path longer than dds.path_max_poses, a string longer than dds.max_string_bytes
    empty_path = 2,        // no pose
    unordered_stamps = 3,  // pose stamps not strictly increasing, or some stamped and some not
    stamp_past = 4,        // older than now - dds.stamp_past_s
    stamp_future = 5,      // later than now + dds.stamp_future_s (a path's first pose: dds.path_future_s)
    frame_id = 6,          // a frame other than "" / base_frame (cmd_vel) / odom_frame (path)
    bad_orientation = 7,   // a path pose's quaternion is not of unit length
    unknown_command = 8,   // not one of arm, stop, estop, reset
};
inline constexpr std::size_t kRefusalKinds = 9;
const char* to_string(Refusal r) noexcept;  // "non_finite", ...

// What the node accepted and refused since it started (Node::counters()).
struct InputCounters {
    std::array<std::uint64_t, kInputKinds> accepted{};
    std::array<std::uint64_t, kInputKinds> refused{};
    std::array<std::uint64_t, kRefusalKinds> by_reason{};
    std::string last_refusal;  // "cmd_vel: stamp_past: stamp 0.82 s old (dds.stamp_past_s 0.5)", "" = none yet
};

// The node's calls, from its communication thread, one at a time. Implementations must not
// block for long (the thread also serves discovery of the node's readers).
class InputSink {
public:
    virtual ~InputSink() = default;
    virtual void on_velocity(const VelocityCommand& cmd) = 0;
    virtual void on_path(const PathInput& path) = 0;
    virtual void on_command(const OperatorInput& cmd) = 0;
    // An input refused (already counted in Node::counters()); `why` names the field and value.
    virtual void on_refused(InputKind, Refusal, const std::string& /*why*/) {}
};

// The robot's state, published on odom, tf and joint_states (publish_state) and summarised on
// diagnostics (publish_diagnostics). Wheel index 0 = right, 1 = left (the firmware's).
struct RobotState {
    std::int64_t stamp_ns = 0;                   // [ns ROS time] of the state; 0: the node takes the time of publishing
    double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;  // odometry pose in the odom frame
    double v_m_s = 0.0, omega_rad_s = 0.0;       // body twist in the base frame
    std::array<double, 36> pose_covariance{};    // row-major (x, y, z, roll, pitch, yaw)
    std::array<double, 36> twist_covariance{};
    std::array<double, 2> wheel_angle_rad{};
    std::array<double, 2> wheel_velocity_rad_s{};
    std::array<double, 2> wheel_torque_nm{};  // measured (the drives' report)
    // For diagnostics:
    std::string supervisor_state;  // "run", "safe", "fault", ... (fw::to_string)
    std::string last_fault;        // "" or "none" = no fault
    int last_fault_wheel = -1;     // 0 right, 1 left, -1 none / not a wheel's
    // The backend's link counters of the latest cycle (Record::bus_*): ("rx_ignored", n),
    // ("tx_dropped", n), ("link_down", 0/1), ("error_passive", 0/1), ("bus_off", 0/1).
    std::vector<std::pair<std::string, std::uint64_t>> bus_counters;
    double cycle_p50_us = 0.0, cycle_p99_us = 0.0, cycle_max_us = 0.0;  // cycle lateness (the records')
    std::uint64_t overruns = 0;        // as the executive counts them (wake-ups >= 1 period late)
    std::uint64_t allocations = 0;     // heap allocations on the cycle's thread since its loop began
    bool allocations_counted = false;  // the allocation counter is built in (else "not counted")
};

// Further diagnostics statuses (diagnostic_msgs/DiagnosticStatus), e.g. the firmware side's
// refusals of commands ("arm refused: not in safe").
struct DiagnosticsReport {
    enum class Level : std::uint8_t { ok = 0, warn = 1, error = 2, stale = 3 };
    struct Status {
        Level level = Level::ok;
        std::string name;     // "ddmr: live commands"
        std::string message;  // one line
        std::vector<std::pair<std::string, std::string>> values;
    };
    std::vector<Status> status;
};

}  // namespace ddmr::dds
