// ddmr/dds/participant.hpp — Cyclone DDS plumbing shared by the node, `ddmr teleop / send-path /
// echo` and the tests: the domain's XML configuration (loopback by default), the participant,
// ROS 2's topic names and QoS profiles. Includes Cyclone DDS's C API (dds/dds.h).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <dds/dds.h>

#include "ddmr/dds/network.hpp"
#include "ddmr/dds/node.hpp"
#include "ddmr/dds/settings.hpp"

namespace ddmr::dds {

// The Cyclone DDS configuration (XML, Cyclone 0.10 schema) of `s`: General/Interfaces/
// NetworkInterface = s.interface, AllowMulticast = s.multicast, Discovery/Peers = s.peers,
// ParticipantIndex auto (so that peers are found by unicast on the well-known ports),
// Internal/MaxSampleSize = max_sample_bytes(s): a larger sample is dropped by Cyclone before it
// is decoded (bad input cannot make the node allocate without bound; it is not counted then).
std::string cyclone_config_xml(const Settings& s);
std::uint64_t max_sample_bytes(const Settings& s);

// Checks the network settings (interface name, peer addresses) without creating anything.
// Returns "" or what is wrong, naming the key ("dds.interface: ...").
std::string check_network_settings(const Settings& s);

// ROS 2's QoS profiles, as the ROS 2 publishers of each topic use them.
enum class Profile {
    default_10,  // rmw_qos_profile_default: reliable, keep last 10, volatile (cmd_vel, odom, joint_states, path, command)
    tf,          // tf2_ros::DynamicBroadcasterQoS: reliable, keep last 100, volatile
    diagnostics,  // diagnostic_updater: reliable, keep last 1, volatile
    sensor_data,  // rclcpp::SensorDataQoS: best effort, keep last 5, volatile (the record)
    latched,      // reliable, keep last 1, transient local (the record's columns)
};
dds_qos_t* make_qos(Profile p);  // the caller deletes it (dds_delete_qos)

// An owned entity handle (deleted with the object).
class Entity {
public:
    Entity() = default;
    explicit Entity(dds_entity_t h) : h_(h) {}
    ~Entity() { reset(); }
    Entity(Entity&& o) noexcept : h_(o.h_) { o.h_ = 0; }
    Entity& operator=(Entity&& o) noexcept {
        if (this != &o) {
            reset();
            h_ = o.h_;
            o.h_ = 0;
        }
        return *this;
    }
    Entity(const Entity&) = delete;
    Entity& operator=(const Entity&) = delete;
    dds_entity_t get() const { return h_; }
    void reset() {
        if (h_ > 0) dds_delete(h_);
        h_ = 0;
    }

private:
    dds_entity_t h_ = 0;
};

// A participant on s.domain_id with cyclone_config_xml(s). The domain is created once per
// process and domain id; a second participant with other network settings on the same domain
// in one process is a DdsError. Throws DdsError (with Cyclone's reason).
// With s.security enabled, the participant's QoS carries add_security_properties(s) (the files
// are checked before, by the configuration parser or the tool: check_security, security.hpp).
// With dds.interface lo, the domain's receiving sockets are then restricted to lo
// (pin_domain_sockets_to_loopback): Cyclone binds them to any address.
Entity create_participant(const Settings& s);

// SO_BINDTODEVICE "lo" on every UDP socket of this process bound to a port of `domain_id`
// (7400 + 250 d + [0, 250)). Returns how many are bound to lo now, or -errno.
int pin_domain_sockets_to_loopback(std::uint32_t domain_id);

// DDS Security (docs/ros2.md "Security"): Cyclone's dds.sec.* properties for s.security: the
// three plugins (auth, ac, crypto) and the six files as file: URIs. None when security is off.
std::vector<std::pair<std::string, std::string>> security_properties(const Settings& s);
void add_security_properties(dds_qos_t* qos, const Settings& s);

// Throws DdsError("what: <Cyclone's error text>") when rc < 0; returns rc.
dds_entity_t check(dds_entity_t rc, const std::string& what);

// A topic (ROS 2 name `name` under s.ns) of the type `desc`, a reader and a writer on it.
Entity create_topic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const Settings& s,
                    const std::string& name);
Entity create_reader(dds_entity_t participant, dds_entity_t topic, Profile p);
Entity create_writer(dds_entity_t participant, dds_entity_t topic, Profile p);

// Waits until `entity` (reader or writer) has matched at least `n` remote endpoints, or the
// timeout passed. Returns the number matched.
int wait_matched(dds_entity_t entity, bool is_writer, int n, double timeout_s);

// The clocks (ns): CLOCK_REALTIME (ROS time) and CLOCK_MONOTONIC.
std::int64_t ros_now_ns();
std::int64_t mono_now_ns();

}  // namespace ddmr::dds
