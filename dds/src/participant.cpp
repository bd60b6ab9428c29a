// Cyclone DDS plumbing (ddmr/dds/participant.hpp, docs/ros2.md "Network").
#include "ddmr/dds/participant.hpp"

#include <dds/security/dds_security_api_defs.h>

#include <arpa/inet.h>
#include <dirent.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "ddmr/dds/security.hpp"

namespace ddmr::dds {

namespace {
bool is_address(const std::string& a) {
    in_addr v4{};
    in6_addr v6{};
    return inet_pton(AF_INET, a.c_str(), &v4) == 1 || inet_pton(AF_INET6, a.c_str(), &v6) == 1 || a == "localhost";
}
std::string xml_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
            case '<': o += "&lt;"; break;
            case '>': o += "&gt;"; break;
            case '&': o += "&amp;"; break;
            case '"': o += "&quot;"; break;
            default: o += c;
        }
    }
    return o;
}
}  // namespace

std::string check_network_settings(const Settings& s) {
    if (s.interface.empty() || s.interface.size() > 15)
        return "dds.interface = '" + s.interface + "': must be a network interface name of 1 to 15 characters";
    if (if_nametoindex(s.interface.c_str()) == 0)
        return "dds.interface = '" + s.interface + "': no such network interface on this machine";
    const std::vector<std::string> peers = split_peers(s.peers);
    for (const std::string& p : peers) {
        if (!is_address(p)) return "dds.peers: '" + p + "' is not an IPv4 or IPv6 address";
        // Loopback means loopback: nothing may leave the machine unless an interface is named.
        if (s.interface == "lo" && !is_loopback_address(p))
            return "dds.peers: '" + p +
                   "' is not a loopback address, and dds.interface is lo (name the interface to reach it)";
    }
    if (peers.empty() && !s.multicast) return "dds.peers: empty with dds.multicast false: nothing could be discovered";
    if (s.domain_id > 232) return "dds.domain_id = " + std::to_string(s.domain_id) + ": must be in [0, 232]";
    return {};
}

std::uint64_t max_sample_bytes(const Settings& s) {
    // The largest path the node accepts (a pose: header, 7 doubles, a frame id), with room.
    return 65536 + static_cast<std::uint64_t>(s.path_max_poses) * (96 + s.max_string_bytes) + 4 * s.max_string_bytes;
}

std::string cyclone_config_xml(const Settings& s) {
    std::string x = "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"" +
                    xml_escape(s.interface) + "\"/></Interfaces><AllowMulticast>" + (s.multicast ? "true" : "false") +
                    "</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
                    "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers>";
    for (const std::string& p : split_peers(s.peers)) x += "<Peer address=\"" + xml_escape(p) + "\"/>";
    x += "</Peers></Discovery><Internal><MaxSampleSize>" + std::to_string(max_sample_bytes(s)) +
         "B</MaxSampleSize></Internal><Tracing><Verbosity>none</Verbosity></Tracing></Domain></CycloneDDS>";
    return x;
}

dds_entity_t check(dds_entity_t rc, const std::string& what) {
    if (rc < 0) throw DdsError(what + ": " + dds_strretcode(rc));
    return rc;
}

namespace {
// The domains (dds_create_domain) outlive the participants; their threads must stop before the
// process unloads its libraries: with DDS Security the handshake's timers otherwise run into
// the unloaded plugins at exit (a crash in 1 of ~10 `ddmr teleop` runs against a secured peer).
extern "C" void delete_all_dds() { dds_delete(DDS_CYCLONEDDS_HANDLE); }
}  // namespace

Entity create_participant(const Settings& s) {
    if (const std::string why = check_network_settings(s); !why.empty()) throw DdsError(why);
    static const bool at_exit = std::atexit(delete_all_dds) == 0;
    (void)at_exit;
    static std::mutex m;
    static std::map<std::uint32_t, std::string> domains;  // created in this process, with their config
    const std::string xml = cyclone_config_xml(s);
    {
        const std::lock_guard<std::mutex> lock(m);
        const auto it = domains.find(s.domain_id);
        if (it == domains.end()) {
            check(dds_create_domain(s.domain_id, xml.c_str()), "DDS domain " + std::to_string(s.domain_id));
            domains.emplace(s.domain_id, xml);
        } else if (it->second != xml) {
            throw DdsError(
                "DDS domain " + std::to_string(s.domain_id) +
                ": already open in this process with other network settings (dds.interface, dds.peers, dds.multicast)");
        }
    }
    Entity pp;
    if (!s.security.enabled()) {
        pp = Entity(check(dds_create_participant(s.domain_id, nullptr, nullptr), "DDS participant"));
    } else {
        dds_qos_t* q = dds_create_qos();
        add_security_properties(q, s);
        const dds_entity_t h = dds_create_participant(s.domain_id, q, nullptr);
        dds_delete_qos(q);
        pp = Entity(check(h, "DDS participant with DDS Security (keystore " + s.security.keystore + ", enclave " +
                                 s.security.enclave + ")"));
    }
    if (s.interface == "lo") {
        const int n = pin_domain_sockets_to_loopback(s.domain_id);
        if (n < 0)
            throw DdsError("DDS domain " + std::to_string(s.domain_id) +
                           ": cannot restrict its sockets to lo: " + std::strerror(-n));
        // Discovery and data unicast at the least: fewer means Cyclone's sockets are not where the
        // port mapping puts them (another Cyclone, a merged CYCLONEDDS_URI), and they may still
        // listen on every interface: fail closed.
        if (n < 2)
            throw DdsError("DDS domain " + std::to_string(s.domain_id) + ": found " + std::to_string(n) +
                           " of its receiving sockets on the domain's ports " +
                           std::to_string(7400 + 250 * s.domain_id) + "..: cannot confirm they listen on lo only");
    }
    return pp;
}

// Cyclone DDS 0.10 binds its receiving sockets (discovery and data, unicast and multicast) to
// INADDR_ANY whatever General/Interfaces says (ddsi_udp.c: bind_to_any for the receive
// purposes); only its transmit socket is bound to the interface's address (127.0.0.1 here, so
// nothing is ever sent elsewhere). Bound to any address, a datagram sent to this machine's
// network address on one of the domain's ports would still be read. SO_BINDTODEVICE "lo" on
// each of those sockets makes the kernel deliver them only what arrived on lo (allowed without
// privilege on a socket not yet bound to a device, Linux >= 5.7). The window between Cyclone
// creating a socket and this call is the domain's start, before any reader exists.
int pin_domain_sockets_to_loopback(std::uint32_t domain_id) {
    // Every port of the domain: 7400 + 250 d + [0, 250) (the RTPS port mapping, docs/ros2.md).
    const unsigned first = 7400 + 250 * domain_id, last = first + 249;
    DIR* d = opendir("/proc/self/fd");
    if (d == nullptr) return -errno;
    int pinned = 0, error = 0;
    while (const dirent* e = readdir(d)) {
        if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
        const int fd = std::atoi(e->d_name);
        int type = 0;
        socklen_t len = sizeof type;
        if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0 || type != SOCK_DGRAM) continue;
        sockaddr_storage a{};
        socklen_t alen = sizeof a;
        if (getsockname(fd, reinterpret_cast<sockaddr*>(&a), &alen) != 0) continue;
        unsigned port = 0;
        if (a.ss_family == AF_INET) port = ntohs(reinterpret_cast<const sockaddr_in*>(&a)->sin_port);
        else if (a.ss_family == AF_INET6) port = ntohs(reinterpret_cast<const sockaddr_in6*>(&a)->sin6_port);
        else continue;
        if (port < first || port > last) continue;
        char dev[IFNAMSIZ] = {};
        socklen_t dlen = sizeof dev;
        if (getsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, dev, &dlen) == 0 && dlen > 0 && dev[0] != '\0') {
            if (std::strcmp(dev, "lo") == 0) ++pinned;  // done by an earlier participant
            else error = EADDRINUSE;                    // bound elsewhere: refuse
            continue;
        }
        if (setsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, "lo", 3) != 0) error = errno;
        else ++pinned;
    }
    closedir(d);
    return error != 0 ? -error : pinned;
}

std::vector<std::pair<std::string, std::string>> security_properties(const Settings& s) {
    std::vector<std::pair<std::string, std::string>> p;
    if (!s.security.enabled()) return p;
    const SecurityFiles f = security_files(s.security);
    const auto uri = [](const std::string& file) { return "file:" + file; };
    // The plugins: Cyclone translates a bare name to lib<name>.so on its search path (Debian's
    // build looks in its private libddsc0debian folder); a plugin_dir gives the full path.
    const auto lib = [&s](const char* name) {
        return s.security.plugin_dir.empty() ? std::string(name) : s.security.plugin_dir + "/lib" + name + ".so";
    };
    p.emplace_back(DDS_SEC_PROP_AUTH_LIBRARY_PATH, lib("dds_security_auth"));
    p.emplace_back(DDS_SEC_PROP_AUTH_LIBRARY_INIT, "init_authentication");
    p.emplace_back(DDS_SEC_PROP_AUTH_LIBRARY_FINALIZE, "finalize_authentication");
    p.emplace_back(DDS_SEC_PROP_CRYPTO_LIBRARY_PATH, lib("dds_security_crypto"));
    p.emplace_back(DDS_SEC_PROP_CRYPTO_LIBRARY_INIT, "init_crypto");
    p.emplace_back(DDS_SEC_PROP_CRYPTO_LIBRARY_FINALIZE, "finalize_crypto");
    p.emplace_back(DDS_SEC_PROP_ACCESS_LIBRARY_PATH, lib("dds_security_ac"));
    p.emplace_back(DDS_SEC_PROP_ACCESS_LIBRARY_INIT, "init_access_control");
    p.emplace_back(DDS_SEC_PROP_ACCESS_LIBRARY_FINALIZE, "finalize_access_control");
    p.emplace_back(DDS_SEC_PROP_AUTH_IDENTITY_CA, uri(f.identity_ca));
    p.emplace_back(DDS_SEC_PROP_AUTH_IDENTITY_CERT, uri(f.certificate));
    p.emplace_back(DDS_SEC_PROP_AUTH_PRIV_KEY, uri(f.private_key));
    p.emplace_back(DDS_SEC_PROP_ACCESS_PERMISSIONS_CA, uri(f.permissions_ca));
    p.emplace_back(DDS_SEC_PROP_ACCESS_GOVERNANCE, uri(f.governance));
    p.emplace_back(DDS_SEC_PROP_ACCESS_PERMISSIONS, uri(f.permissions));
    return p;
}

void add_security_properties(dds_qos_t* qos, const Settings& s) {
    for (const auto& [name, value] : security_properties(s)) dds_qset_prop(qos, name.c_str(), value.c_str());
}

dds_qos_t* make_qos(Profile p) {
    dds_qos_t* q = dds_create_qos();
    const dds_duration_t block = DDS_MSECS(100);
    switch (p) {
        case Profile::default_10:
            dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
            dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
            dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
            break;
        case Profile::tf:
            dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
            dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 100);
            dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
            break;
        case Profile::diagnostics:
            dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
            dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
            dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
            break;
        case Profile::sensor_data:
            dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
            dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 5);
            dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
            break;
        case Profile::latched:
            dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
            dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
            dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
            break;
    }
    // ROS 2 writes plain CDR (XCDR1); Cyclone 0.10 uses it for these final types by default, and
    // says so explicitly here, so that a Fast DDS peer (XCDR1 only) and rmw_* match.
    const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(q, 1, &xcdr1);
    return q;
}

Entity create_topic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const Settings& s,
                    const std::string& name) {
    const std::string full = dds_topic_name(s.ns, name);
    return Entity(check(dds_create_topic(participant, desc, full.c_str(), nullptr, nullptr), "DDS topic " + full));
}

Entity create_reader(dds_entity_t participant, dds_entity_t topic, Profile p) {
    dds_qos_t* q = make_qos(p);
    const dds_entity_t r = dds_create_reader(participant, topic, q, nullptr);
    dds_delete_qos(q);
    return Entity(check(r, "DDS reader"));
}

Entity create_writer(dds_entity_t participant, dds_entity_t topic, Profile p) {
    dds_qos_t* q = make_qos(p);
    const dds_entity_t w = dds_create_writer(participant, topic, q, nullptr);
    dds_delete_qos(q);
    return Entity(check(w, "DDS writer"));
}

int wait_matched(dds_entity_t entity, bool is_writer, int n, double timeout_s) {
    const std::int64_t end = mono_now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    for (;;) {
        int count = 0;
        if (is_writer) {
            dds_publication_matched_status_t st{};
            if (dds_get_publication_matched_status(entity, &st) == DDS_RETCODE_OK)
                count = static_cast<int>(st.current_count);
        } else {
            dds_subscription_matched_status_t st{};
            if (dds_get_subscription_matched_status(entity, &st) == DDS_RETCODE_OK)
                count = static_cast<int>(st.current_count);
        }
        if (count >= n || mono_now_ns() >= end) return count;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

std::int64_t ros_now_ns() {
    timespec t{};
    clock_gettime(CLOCK_REALTIME, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}
std::int64_t mono_now_ns() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

}  // namespace ddmr::dds
