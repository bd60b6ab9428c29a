// The DDS Security audit (ddmr/dds/audit.hpp, docs/ros2.md "Audit: what was refused").
#include "ddmr/dds/audit.hpp"

#include <dds/dds.h>
#include <dds/ddsrt/log.h>
#include <atomic>

#include <cstdio>
#include <mutex>

namespace ddmr::dds {

const char* to_string(SecurityRefusalKind k) {
    switch (k) {
        case SecurityRefusalKind::participant: return "participant";
        case SecurityRefusalKind::writer: return "writer";
        case SecurityRefusalKind::reader: return "reader";
        case SecurityRefusalKind::topic: return "topic";
    }
    return "?";
}

namespace {

bool is_hex(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }

// The first GUID Cyclone prints (PGUIDFMT "%x:%x:%x:%x") after `from`: its prefix (3 groups).
std::string guid_prefix_after(std::string_view line, std::size_t from) {
    for (std::size_t i = from; i < line.size(); ++i) {
        if (!is_hex(line[i]) || (i > 0 && (is_hex(line[i - 1]) || line[i - 1] == ':'))) continue;
        std::size_t j = i, groups = 0, end_prefix = 0;
        while (groups < 4) {
            const std::size_t g = j;
            while (j < line.size() && is_hex(line[j]) && j - g < 8) ++j;
            if (j == g) break;
            ++groups;
            if (groups == 3) end_prefix = j;
            if (groups < 4 && j < line.size() && line[j] == ':') ++j;
            else break;
        }
        if (groups == 4) return std::string(line.substr(i, end_prefix - i));
    }
    return {};
}

std::string word_after(std::string_view line, std::size_t from) {
    std::size_t e = from;
    while (e < line.size() && line[e] != ' ' && line[e] != '\n' && line[e] != ',' && line[e] != ')' && line[e] != '"')
        ++e;
    return std::string(line.substr(from, e - from));
}

// A DDS topic named in the line ("rt/..."), if any.
std::string topic_in(std::string_view line) {
    const std::size_t at = line.find("rt/");
    return at == std::string_view::npos ? std::string() : word_after(line, at);
}

bool has(std::string_view l, std::string_view s) { return l.find(s) != std::string_view::npos; }

struct State {
    std::mutex m;
    AuditSnapshot s;
    bool installed = false;
};
State& state() {
    static State st;
    return st;
}

// Cyclone's log sink: every warning and error of the process (dds_set_log_mask's default).
void sink(void*, const dds_log_data_t* d) {
    const std::string_view line(d->message, d->size);
    if (const auto r = classify_security_log(line)) {
        SecurityAudit::instance().record(*r);
        // The first few still on stderr as Cyclone wrote them (one may be about our own
        // handshake, not a remote's); a flood of them only in the audit's counts.
        static std::atomic<unsigned> shown{0};
        const unsigned n = shown.fetch_add(1, std::memory_order_relaxed);
        if (n < 3) std::fwrite(d->message, 1, d->size, stderr);
        if (n == 2)
            std::fputs("ddmr: further DDS Security refusals are counted (diagnostics, summary), not printed\n", stderr);
        return;
    }
    std::fwrite(d->message, 1, d->size, stderr);  // as Cyclone's own sink would
}

}  // namespace

std::optional<SecurityRefusal> classify_security_log(std::string_view line) {
    SecurityRefusal r;
    // Access control on a remote endpoint (ddsi_security_omg.c):
    //   "Access control does not allow remote writer %x:%x:%x:%x" / "... remote reader ..."
    //   "Access control does not allow remote topic %s"
    //   "Non secure remote writer %x:%x:%x:%x is not allowed." / "... reader ..."
    static constexpr std::string_view ac = "Access control does not allow remote ";
    if (const std::size_t at = line.find(ac); at != std::string_view::npos) {
        const std::string_view rest = line.substr(at + ac.size());
        if (rest.rfind("writer", 0) == 0) r.kind = SecurityRefusalKind::writer;
        else if (rest.rfind("reader", 0) == 0) r.kind = SecurityRefusalKind::reader;
        else if (rest.rfind("topic ", 0) == 0) {
            r.kind = SecurityRefusalKind::topic;
            r.topic = word_after(line, at + ac.size() + 6);
            return r;
        } else return std::nullopt;
        r.who = guid_prefix_after(line, at);
        r.topic = topic_in(line);
        return r;
    }
    for (const char* what : {"Non secure remote writer ", "Non secure remote reader "}) {
        if (const std::size_t at = line.find(what); at != std::string_view::npos && has(line, "is not allowed")) {
            r.kind = what[18] == 'w' ? SecurityRefusalKind::writer : SecurityRefusalKind::reader;
            r.who = guid_prefix_after(line, at);
            r.topic = topic_in(line);
            return r;
        }
    }
    // Authentication (ddsi_handshake.c): "Begin handshake request failed", "Begin handshake
    // reply failed", "Process handshake failed", "FSM: handshake failed (lguid=... rguid=...)",
    // and the plugin's exception on validate_remote_identity / begin / process handshake.
    // The plugin's exception names the certificate's subject: "Begin handshake reply failed:
    // Certificate not valid: error: unable to get local issuer certificate; subject:
    // /CN=\/ddmr\/planner(code: 200)" — then that is who (its "\/" unescaped), else the rguid.
    const bool handshake = has(line, "handshake") || has(line, "validate_remote_identity");
    if (handshake && (has(line, "failed") || has(line, "Failed") || has(line, "invalid"))) {
        r.kind = SecurityRefusalKind::participant;
        if (const std::size_t sj = line.find("subject: "); sj != std::string_view::npos) {
            std::size_t e = line.find("(code", sj);
            if (e == std::string_view::npos) e = line.find('\n', sj);
            if (e == std::string_view::npos) e = line.size();
            for (std::size_t k = sj + 9; k < e; ++k)
                if (!(line[k] == '\\' && k + 1 < e && line[k + 1] == '/')) r.who += line[k];
            return r;
        }
        const std::size_t rg = line.find("rguid=");
        if (rg != std::string_view::npos) r.who = guid_prefix_after(line, rg);
        return r;
    }
    return std::nullopt;
}

SecurityAudit& SecurityAudit::instance() {
    static SecurityAudit a;
    return a;
}

void SecurityAudit::install() {
    State& st = state();
    const std::lock_guard<std::mutex> l(st.m);
    if (st.installed) return;
    dds_set_log_sink(&sink, nullptr);
    st.installed = true;
}

void SecurityAudit::record(const SecurityRefusal& in) {
    SecurityRefusal r = in;
    if (r.who.size() > kFieldChars) r.who.resize(kFieldChars);
    if (r.topic.size() > kFieldChars) r.topic.resize(kFieldChars);
    State& st = state();
    const std::lock_guard<std::mutex> l(st.m);
    (r.kind == SecurityRefusalKind::participant ? st.s.participants : st.s.endpoints) += 1;
    for (AuditEntry& e : st.s.entries)
        if (e.refusal.kind == r.kind && e.refusal.who == r.who && e.refusal.topic == r.topic) {
            ++e.count;
            return;
        }
    if (st.s.entries.size() < kEntries) st.s.entries.push_back({r, 1});
    else ++st.s.dropped_entries;
}

AuditSnapshot SecurityAudit::snapshot() const {
    State& st = state();
    const std::lock_guard<std::mutex> l(st.m);
    return st.s;
}

}  // namespace ddmr::dds
