// ddmr/drivers/preflight_check.hpp — the preflight's judging (`ddmr check`, docs/safety.md
// "Preflight: ddmr check"): what was heard on the bus, compared with what the configuration
// expects, as rows of a table. Protocol-agnostic: every frame is read through the protocol's
// PreflightProtocol (ddmr/drivers/preflight.hpp), every message comes from a can::CanListener, so
// the whole judging runs against scripted frames in the tests. The executable (tools/) only opens
// the listener and the drives, runs the phases and prints the tables.
//
// Preflight only (allocates, may block in a listener until a deadline); never in the cycle.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "ddmr/can/listener.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/drivers/preflight.hpp"

namespace ddmr::drivers::preflight {

inline constexpr const char* kWheelName[2] = {"right", "left"};

// What one node sent.
struct NodeSeen {
    std::uint64_t frames = 0;
    std::uint64_t heartbeats = 0;
    std::int64_t first_hb_ns = 0, last_hb_ns = 0;  // [ns] listener time
    bool boot_up = false;
    bool have_state = false;
    std::uint32_t state = 0;
    bool state_idle = true;
    std::uint32_t last_error = 0;   // last heartbeat error / EMCY code
    std::uint32_t drive_error = 0;  // a drive error seen and not reset since
    bool host_lost = false;
    std::int64_t host_lost_ns = 0;         // [ns] the first host-loss report
    bool host_lost_idle = false;           // ... in a heartbeat saying idle (or an EMCY)
    std::vector<std::int64_t> hb_gaps_ns;  // [ns] between consecutive heartbeats
    // [Hz] 1 / the median gap: an extra heartbeat on an NMT state change (CiA 301 producers send
    // one) or a late one does not move it, a wrong producer period does. 0 below two gaps.
    double rate_hz() const;
};

// Everything heard on the bus in one phase.
struct Heard {
    std::map<int, NodeSeen> nodes;
    std::uint64_t frames = 0, foreign = 0;
    std::uint64_t powered[2] = {0, 0}, unpowered[2] = {0, 0};  // per wheel: reports of its state (wheel_powered)
    bool witness = true;  // count them (off while start() brings the previous phase's states down)
    double bits = 0.0;    // worst-case stuffed bits of every frame
    void take(const PreflightProtocol& p, const CanBackendConfig& cfg, const can::CanFrame& f);
};

// Until `until_ns` (listener time). A bus that never falls silent (a dual-channel drive's
// event-driven TPDOs every 2 ms) must not hold a caller's zero-torque cycle past its deadline (the
// host heartbeat rides on it), so the clock is read every 16 messages too.
void drain(can::CanListener& l, std::int64_t until_ns, Heard& h, const PreflightProtocol& p,
           const CanBackendConfig& cfg);
// Everything already queued on the listener, however many frames: a phase's boundary. Bounded
// by kMaxQueued, more than a default receive buffer holds (a flood refills it).
void drain_queued(can::CanListener& l, Heard& h, const PreflightProtocol& p, const CanBackendConfig& cfg);

// One verdict per row: ok, a mismatch (FAIL: the check exits 1), a note.
enum class Verdict : std::uint8_t { ok, fail, note };
struct CheckTable {
    struct Row {
        std::string item, expected, found;
        Verdict verdict;
    };
    std::vector<Row> rows;
    void add(std::string item, std::string expected, std::string found, Verdict v);
    int failures() const;
    // The row whose item is `item`, or nullptr (tests).
    const Row* find(const std::string& item) const;
};

std::string fmt(const char* printf_format, double a);
std::string hex(std::uint32_t v);

// The expected node ids, each once, with the wheels they serve ("right", "left", "right+left").
std::vector<std::pair<int, std::string>> expected_nodes(const PreflightExpect& e);
// The expected nodes that serve an enabled wheel (on[w]).
std::vector<std::pair<int, std::string>> tested_nodes(const PreflightExpect& e, const bool on[2]);

// The listen phase's rows: every expected node heard, its heartbeat rate, state and errors, no
// node the configuration does not name, the bus state and errors, the load heard and the load
// when running, traffic of no drive; then whether the host-loss reaction is configured
// (`enable_follows`: it is tested next, a note otherwise).
struct ListenFacts {
    double window_s = 0.0;                                     // [s] how long the phase listened
    bool link_virtual = false;                                 // vcan: no controller state
    can::LinkState link_state = can::LinkState::error_active;  // the kernel's, over netlink
    BusBudget budget;                                          // the configuration at the loop rate
    bool enable_follows = false;                               // --enable
};
void judge_listen(const Heard& h, const PreflightExpect& e, const PreflightProtocol& p, const CanBackendConfig& cfg,
                  const can::CanListener& l, const ListenFacts& facts, CheckTable& t);
// The check's own evidence: a listener that lost frames cannot vouch for "every report".
void add_listener_row(CheckTable& t, const std::string& pre, std::uint32_t lost);

// --enable, one phase per enable mask (`on` the enabled wheels), rows prefixed with `pre`:
// - the drives' heartbeat rate the driver set at start-up (heartbeat_set_at_start);
void judge_start_heartbeats(const Heard& during, const PreflightExpect& e, const std::string& pre, CheckTable& t);
// - the bus as witness: an enabled wheel reported in torque control, one held off never;
void judge_witness(const Heard& during, const bool on[2], const std::string& pre, CheckTable& t);
// - the direction: each enabled wheel turned forward by hand at least `min_rad` ([rad], angles
//   as the driver reports them, direction and gear applied);
void judge_direction(const double turned_rad[2], const bool on[2], double min_rad, const std::string& pre,
                     CheckTable& t);
// - the host loss: after the host went silent, listens until every tested node reported the
//   loss in an idle state, `deadline_ns` or `stop`; then judges each tested node's report
//   against the configured timeout. The silence starts at `last_write_ns` (the host's last
//   frame), or at the host's own last heartbeat where the protocol has one (host_node).
Heard listen_for_host_loss(can::CanListener& l, std::int64_t deadline_ns,
                           const std::vector<std::pair<int, std::string>>& tested, const PreflightProtocol& p,
                           const CanBackendConfig& cfg, const std::atomic<bool>& stop);
// [s] the reporting slack allowed beyond the timeout: the report rides on the next heartbeat / EMCY.
double host_loss_slack_s(const PreflightExpect& e);
void judge_host_loss(const Heard& during, const Heard& silent, std::int64_t last_write_ns, const PreflightExpect& e,
                     const std::vector<std::pair<int, std::string>>& tested, const std::string& pre, CheckTable& t);

}  // namespace ddmr::drivers::preflight
