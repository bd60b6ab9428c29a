// ddmr/dds/node.hpp — the firmware's DDS node on Cyclone DDS (docs/ros2.md).
//
// One participant on Settings::domain_id (loopback unless another interface is configured),
// readers of cmd_vel, the path topic and the operator command topic, writers of odom, tf,
// joint_states, diagnostics and the per-cycle record, with ROS 2's type names
// (`pkg::msg::dds_::Type_`), topic names (`rt/<ns>/<name>`) and default QoS per topic.
// Its own communication thread waits on the readers, validates each sample (seam.hpp, Refusal)
// and calls the InputSink with what passed. The publish functions may be called from any
// thread but the cycle (they serialise and send); the caller paces them: publish_state at
// Settings::odom_rate_hz, publish_diagnostics at diagnostics_rate_hz, publish_record every
// record_decimation-th cycle; publish_diagnostics from one thread at a time. No Cyclone DDS
// header here: the firmware side includes it freely.
// Priorities: the communication thread sets itself SCHED_OTHER (below a SCHED_FIFO cycle);
// Cyclone's own threads (receive, timed events) inherit the policy of the thread that creates
// the node: create it before the cycle thread raises its own priority, or from a normal thread.
#pragma once

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddmr/dds/seam.hpp"
#include "ddmr/dds/settings.hpp"

namespace ddmr::dds {

// Cyclone DDS refused to create or use an entity (the message names what and why).
class DdsError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class Node {
public:
    // Creates the participant, the readers and writers, and starts the communication thread.
    // `sink` may be null (inputs then only counted); it must outlive the node. `record_columns`
    // names the values of publish_record (telemetry.csv's columns), published once, latched, on
    // <record_topic>/columns. Throws DdsError.
    Node(const Settings& s, InputSink* sink, std::vector<std::string> record_columns = {});
    ~Node();  // stops the thread (no sink call after it returns), deletes the participant
    Node(const Node&) = delete;
    Node& operator=(const Node&) = delete;

    // odom (nav_msgs/Odometry), tf (tf2_msgs/TFMessage odom -> base_link, when publish_tf),
    // joint_states (sensor_msgs/JointState).
    void publish_state(const RobotState& s);
    // diagnostics (diagnostic_msgs/DiagnosticArray): supervisor, cycle, bus, DDS inputs (this
    // node's counters and last refusal), then `extra`'s statuses.
    void publish_diagnostics(const RobotState& s, const DiagnosticsReport& extra = {});
    // The record topic (std_msgs/Float64MultiArray): `n` values, n = record_columns.size()
    // (else DdsError).
    void publish_record(const double* values, std::size_t n);

    InputCounters counters() const;
    const Settings& settings() const;
    // Readers and writers on the other side that the node has matched (tests, tools).
    int matched_cmd_vel_writers() const;
    int matched_odom_readers() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace ddmr::dds
