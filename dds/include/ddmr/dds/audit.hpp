// ddmr/dds/audit.hpp — the refusals of DDS Security, counted (docs/ros2.md "Audit: what was
// refused"). Cyclone DDS 0.10.2 has no listener for a failed handshake or a refused remote
// endpoint; what it has is its log: the security code writes a warning for each, and
// dds_set_log_sink hands every warning (and error) of the process to one callback, on the
// Cyclone thread that made it (receive, handshake or discovery threads: never the cycle's). The
// audit is that sink: it classifies the line (classify_security_log, against Cyclone 0.10.2's own
// format strings), counts it, and keeps who (the remote's GUID prefix) and which topic, in a
// fixed number of entries. Every other line goes to stderr as Cyclone's default sink did.
//
// What it counts: one per warning Cyclone writes. A refused remote writer or reader ("Access
// control does not allow remote writer/reader <guid>", "... remote topic <name>", "Non secure
// remote writer/reader <guid> is not allowed") is one each time it is discovered, so a peer that
// re-joins counts again. A participant whose authentication fails ("Begin handshake reply
// failed: Certificate not valid: ...; subject: /CN=...") is one per failed handshake step
// Cyclone reports — Cyclone retries, so one peer gives one or more (2 seen per wrong-CA peer);
// who is the subject of the certificate it presented (the entry counts them per subject).
// What it cannot: a peer without any certificate (no security at all) — Cyclone ignores such
// a participant without a warning, and its endpoints are never matched, so nothing is counted;
// a datagram dropped before discovery (a bad signature or MAC) — Cyclone counts nothing there.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ddmr::dds {

enum class SecurityRefusalKind : std::uint8_t { participant, writer, reader, topic };
const char* to_string(SecurityRefusalKind k);

struct SecurityRefusal {
    SecurityRefusalKind kind = SecurityRefusalKind::participant;
    std::string who;    // a participant: its certificate's subject ("/CN=/ddmr/planner") or GUID prefix;
                        // an endpoint: the GUID prefix "xxxxxxxx:xxxxxxxx:xxxxxxxx" ("" = not in the line)
    std::string topic;  // the DDS topic ("rt/cmd_vel"), "" = not in the line
};

// One line of Cyclone's log -> the refusal it reports, or nothing. Pure (tested on lines made
// with Cyclone 0.10.2's format strings).
std::optional<SecurityRefusal> classify_security_log(std::string_view line);

struct AuditEntry {
    SecurityRefusal refusal;
    std::uint64_t count = 0;
};
struct AuditSnapshot {
    std::uint64_t participants = 0;     // refused participants (authentication)
    std::uint64_t endpoints = 0;        // refused writers, readers, topics (access control)
    std::uint64_t dropped_entries = 0;  // refusals of a (who, topic) beyond the kept entries: counted above, not kept
    std::vector<AuditEntry> entries;    // at most SecurityAudit::kEntries, oldest first
};

class SecurityAudit {
public:
    static constexpr std::size_t kEntries = 16;     // distinct (kind, who, topic) kept
    static constexpr std::size_t kFieldChars = 96;  // who and topic are cut to this

    // The one process-wide audit, installed as Cyclone's log sink (idempotent; before the
    // first participant: the node's constructor).
    static SecurityAudit& instance();
    void install();
    AuditSnapshot snapshot() const;
    void record(const SecurityRefusal& r);  // also the sink's path (tests feed it directly)

private:
    SecurityAudit() = default;
};

}  // namespace ddmr::dds
