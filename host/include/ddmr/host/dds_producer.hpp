// ddmr/host/dds_producer.hpp — the live producer of `ddmr run` with dds.enabled (docs/ros2.md,
// "On the firmware side"): the DDS node (dds/) on one side, the live mailboxes
// (ddmr/firmware/live.hpp) on the other.
//
// - In: the node's communication thread calls the producer (a dds::InputSink) with validated
//   inputs; it converts them to the firmware's types (receive times on the LiveClock) and posts
//   them (post_velocity / post_path / post_operator). A path the firmware side refuses
//   (prepare_path's status) and an operator command the ring cannot take are counted and
//   reported on diagnostics, with the cycle's own refusals (the event ring).
// - Out: its own publishing thread takes the records from the telemetry writer thread (a
//   RecordTap, io.hpp: never from the cycle) and publishes odom / tf / joint_states at
//   dds.odom_rate_hz, diagnostics at dds.diagnostics_rate_hz and every dds.record_decimation-th
//   record. The node is made in start(), on the runner's thread, before the cycle thread raises
//   its priority (Cyclone's threads inherit their creator's policy: node.hpp).
// Linux application only; in a build without DDS make_dds_producer throws (dds.enabled is
// refused there already by the configuration).
#pragma once

#include <memory>

#include "ddmr/host/live.hpp"

namespace ddmr::host {

struct AppConfig;

// The fixed covariances of odom (diagonal, row-major 6x6: x, y, z, roll, pitch, yaw), as
// diff_drive_controller's pose_covariance_diagonal / twist_covariance_diagonal (docs/ros2.md).
inline constexpr double kOdomPoseCovarianceDiagonal[6] = {0.001, 0.001, 1e6, 1e6, 1e6, 0.01};
inline constexpr double kOdomTwistCovarianceDiagonal[6] = {0.001, 1e6, 1e6, 1e6, 1e6, 0.01};

// Throws dds::DdsError (as std::runtime_error) when the node cannot be made (at start()).
std::unique_ptr<LiveProducer> make_dds_producer(const AppConfig& cfg);

}  // namespace ddmr::host
