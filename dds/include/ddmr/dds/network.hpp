// ddmr/dds/network.hpp — the DDS interface's names and addresses, without Cyclone DDS: ROS 2's
// topic names on DDS, the peer list, what counts as loopback (docs/ros2.md "How ROS 2 names map
// onto DDS", "Network"). One definition for the configuration parser (every build), the
// participant and DDS Security's files.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>

#include <sstream>
#include <string>
#include <vector>

namespace ddmr::dds {

// The DDS topic of ROS 2 topic /<ns>/<name>: "rt/<ns>/<name>" ("rt/<name>" without a namespace).
inline std::string dds_topic_name(const std::string& ns, const std::string& name) {
    return ns.empty() ? "rt/" + name : "rt/" + ns + "/" + name;
}

// dds.peers: comma-separated, blanks around each trimmed, empty entries left out.
inline std::vector<std::string> split_peers(const std::string& list) {
    std::vector<std::string> out;
    std::stringstream in(list);
    for (std::string p; std::getline(in, p, ',');) {
        const auto b = p.find_first_not_of(" \t");
        const auto e = p.find_last_not_of(" \t");
        if (b != std::string::npos) out.push_back(p.substr(b, e - b + 1));
    }
    return out;
}

// 127.0.0.0/8, ::1 (in any spelling inet_pton reads), "localhost"; anything else (a name,
// another address) leaves the machine.
inline bool is_loopback_address(const std::string& a) {
    in_addr v4{};
    if (inet_pton(AF_INET, a.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
    in6_addr v6{};
    if (inet_pton(AF_INET6, a.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
    return a == "localhost";
}

}  // namespace ddmr::dds
