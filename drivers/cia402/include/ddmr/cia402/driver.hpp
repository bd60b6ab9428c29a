// ddmr/cia402/driver.hpp — the two wheel drives as CANopen CiA 402 nodes on one CAN bus.
//
// Cia402WheelDrives implements hal::WheelDrives on a can::CanBus it is handed (protocol !=
// transport: it never opens a socket). Construction does no I/O and cannot fail; start() does
// the whole bring-up and returns the first failure as text; read()/write() are the cycle.
//
// Start-up (start(); bounded: every step has a timeout from the configuration):
//   0. The host becomes a heartbeat producer (0x700 + host_node_id, [05] operational; unless
//      host_heartbeat_ms = 0): one at once, then every host_heartbeat_ms while start() waits.
//   1. NMT reset communication to each node (000#82nn) and wait for its boot-up (7nn#00)
//      — or, with startup_nmt = pre_operational, NMT 000#80nn and an SDO upload of 0x1000:00.
//   2. Per node over SDO (expedited, with retries): modes of operation 0x6060 = 10 (CST) or 4
//      (profile torque); each TPDO: COB-ID disabled (bit 31), transmission type (1 = every
//      SYNC in CST; 255 = event in profile torque, plus inhibit time / event timer if
//      configured), mapping count 0, entries, count, COB-ID enabled; unused TPDOs disabled;
//      RPDO likewise; heartbeat producer 0x1017; heartbeat consumer 0x1016:01 = host_node_id
//      << 16 | drive_heartbeat_consumer_ms and abort connection option 0x6007 (per axis), each
//      read back (a drive that does not keep the value fails start() with node, object,
//      written and read values); rated torque 0x6076 read when it is needed
//      and not configured; target torque 0x6071 = 0 (so enabling cannot apply a stale torque).
//   3. NMT start (000#01nn).
//   4. CiA 402 state machine over SDO (write 0x6040, read 0x6041): shutdown 0x0006 → switch on
//      0x0007 → enable operation 0x000F, until Operation Enabled; a drive found in Fault gets
//      0x0000, a rising edge 0x0080, and then the normal walk; a drive that stays in Fault
//      fails start().
//   5. First feedback: RPDO with controlword 0x000F and torque 0 (in CST followed by a SYNC),
//      repeated every state_poll_ms, until every wheel's position and velocity have arrived
//      (bounded by state_timeout_ms), so that the cycle's first read() has valid feedback;
//      a fault reported meanwhile (EMCY, statusword, heartbeat) fails start().
//   A wheel OFF in enable_mask (`ddmr check --enable`, one wheel at a time; only where each wheel
//   has its own controlword, Cia402Config::enable_mask) is not walked in step 4: it is brought
//   to Switch On Disabled instead (a Fault reset as above, then controlword 0x0000 disable
//   voltage) and CONFIRMED there by its statusword over SDO before the other wheel is enabled.
//   Its node is booted, configured and started like the other's (heartbeat, consumer, PDOs).
//   While running it gets controlword 0x0000 and torque 0 in every RPDO (never an enable), its
//   TPDO statusword must stay Switch On Disabled (anything else but Fault latches
//   kFaultOffNotDisabled; Fault latches kFaultDriveFault), and heartbeat, EMCY and feedback
//   stay supervised as for an enabled wheel; a latched fault zeroes both wheels.
//   A failure message names the node, the wheel(s), the step and the abort code, e.g.
//     node 2 (left wheel): SDO download 0x6060:00 = 10 aborted: 0x06090030 value range of parameter exceeded
//
// Cycle (read() then write(), every period; noexcept, no allocation, no lock, bounded):
//   read(): drains at most kMaxRxPerRead frames (receive_batch: one recvmmsg for a cycle's
//     frames); decodes TPDOs (by the same mapping tables that
//     configured them), heartbeats (consumer: timeout or a state other than operational →
//     fault; the heartbeat and TPDO watchdogs are fed with each frame's receive stamp), EMCY (any code except 0x0000 → fault, code kept). A frame with an unknown id, a
//     wrong DLC or an impossible value is counted in LinkStatus::rx_ignored and never used.
//     Positions (int32 counts) are unwrapped into int64 (0x7FFFFFF0 → 0x80000010 is +32 counts).
//     Faults are latched until the next start().
//   write(): per node one RPDO (controlword 0x000F + target torque per wheel in the drive's
//     unit, clamped to ±max_torque_nm and to int16), then in CST one SYNC (080#), all in order in
//     one send_batch (one sendmmsg), followed by the host heartbeat in the first write() after
//     start() and then whenever host_heartbeat_ms have passed by now_ns. A NaN
//     command or any latched fault commands 0 to both wheels. A cycle in which the bus refused
//     any of these frames extends a run (drivers::TxDropStreak; the host heartbeat shares the
//     batch, so a cycle that lost only it counts too: at most one cycle per host_heartbeat_ms);
//     the max_consecutive_tx_drops-th such cycle in a row latches kFaultTxLost on both wheels.
//   stop() (outside the cycle, bounded by stop_timeout_ms, drivers::StopSequence): RPDO with
//     torque 0, RPDO with the stop controlword (quick stop 0x0002 / disable operation 0x0007 /
//     disable voltage 0x0000), each frame (and SYNC) retried while the bus refuses it (TX queue
//     full); then drains TPDOs until every wheel's statusword, received after the command, shows
//     the state the command leads to (Quick Stop Active or Switch On Disabled / Switched On /
//     Switch On Disabled; Fault counts as stopped) — CONFIRMED — resending the stop RPDO (+SYNC)
//     every state_poll_ms meanwhile; stop_settle_ms; then NMT pre-operational or stop (or
//     nothing) per node. After a start() that failed past NMT start: the controlword by SDO and
//     the statusword read back by SDO. The StopResult names per wheel the state reached, or the
//     one it stayed in, and counts the refused sends.
//
// Clock: start() and stop() read `clock.now_ns()` to bound their waits and call
// `clock.wait_until(now + ~50 µs)` whenever they wait for a frame (a real-time clock sleeps; a
// co-simulation clock steps the simulated drives meanwhile; a test clock advances its fake
// time). read()/write() never touch the clock: they use the cycle's now_ns argument.
//
// Supervision (stamps, heartbeat and feedback watchdogs, latched causes, the hal::DriveFault
// diagnosis, the zero-torque decision, the counters) is drivers::WheelSupervisor / Watchdog /
// DriveCounters (drivers/supervision), shared with every protocol; CiA 402 defines its causes
// (FaultCause) and their mapping (most specific first, over every latched cause).
//
// Feedback fields (hal::WheelFeedback): status = the wheel's last statusword; error =
//   (fault cause bits << 24) | (EMCY error register << 16) | EMCY error code, 0 = no fault;
//   age_ns = now_ns − the receive time of the TPDO that brought the newest position/velocity
//     (its kernel timestamp; now_ns of the read that took it in if the bus gave none).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ddmr/can/bus.hpp"
#include "ddmr/cia402/config.hpp"
#include "ddmr/cia402/layout.hpp"
#include "ddmr/cia402/protocol.hpp"
#include "ddmr/cia402/sdo_client.hpp"
#include "ddmr/drivers/supervision.hpp"
#include "ddmr/hal/clock.hpp"
#include "ddmr/hal/wheel_drives.hpp"

namespace ddmr::cia402 {

// Fault causes, the top byte of WheelFeedback::error.
enum FaultCause : std::uint32_t {
    kFaultEmcy = 1u << 0,              // EMCY with a non-zero error code
    kFaultHeartbeatTimeout = 1u << 1,  // no heartbeat for heartbeat_timeout_ms
    kFaultNmtState = 1u << 2,          // heartbeat reports a state other than operational
    kFaultDriveFault = 1u << 3,        // statusword Fault / Fault reaction active
    kFaultNotEnabled = 1u << 4,        // statusword left Operation Enabled
    kFaultFeedbackTimeout = 1u << 5,   // no TPDO for feedback_timeout_ms
    kFaultTxLost = 1u << 6,            // the cycle's frames refused by the bus max_consecutive_tx_drops cycles in a row
    kFaultOffNotDisabled = 1u << 7,    // a wheel held off (enable_mask) left Switch On Disabled
};

// Bus load [bits/s] of this configuration's cyclic traffic at `loop_rate_hz`, with worst-case
// stuffed frame lengths (can::worst_case_frame_bits): per cycle every RPDO and (CST) one SYNC;
// the TPDOs (CST: every cycle; profile torque: at most every inhibit time, else assumed once
// per cycle, or the event timer if that is faster); heartbeats at 1000/heartbeat_producer_ms
// per node, and the host's heartbeat at 1000/host_heartbeat_ms. Pure; O(1).
double cia402_bus_load_bits_per_s(const Cia402Config& cfg, double loop_rate_hz) noexcept;

class Cia402WheelDrives final : public hal::WheelDrives {
public:
    static constexpr int kMaxRxPerRead = 64;                          // frames drained per read() at most
    static constexpr int kMaxCycleFrames = kMaxNodes * kMaxPdos + 2;  // RPDOs of every node + SYNC + host heartbeat

    // No I/O. `cfg` is copied and validated in start(). `bus` and `clock` must outlive the driver.
    Cia402WheelDrives(const Cia402Config& cfg, can::CanBus& bus, hal::Clock& clock) noexcept;

    hal::StartResult start() override;
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override;
    void write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept override;
    hal::StopResult stop() noexcept override;

    // --- inspection (tests, diagnostics; any time) ---
    bool started() const noexcept { return started_; }
    const Cia402Config& config() const noexcept { return cfg_; }
    // The wheel is enabled by start() (enable_mask), else held in Switch On Disabled.
    bool enabled(int wheel) const noexcept { return ((cfg_.enable_mask >> wheel) & 1u) != 0; }
    const Layout& layout() const noexcept { return layout_; }
    double rated_torque_nm(int wheel) const noexcept { return rated_torque_nm_[wheel]; }
    std::uint32_t fault_causes(int wheel) const noexcept { return sup_[wheel].causes(); }
    std::uint32_t rx_ignored() const noexcept { return counters_.rx_ignored(); }

private:
    struct WheelState {
        bool have_position = false;
        bool have_velocity = false;
        bool have_torque = false;
        bool have_statusword = false;
        std::int32_t last_position_raw = 0;
        std::int64_t position_counts = 0;  // unwrapped
        std::int32_t velocity_raw = 0;
        std::int16_t torque_raw = 0;
        std::uint16_t statusword = 0;
        std::uint32_t statuswords = 0;  // statuswords received (stop() waits for one after its command)
        std::uint16_t emcy_code = 0;
        std::uint8_t emcy_register = 0;
    };
    struct NodeState {
        bool baseline_set = false;  // supervision timers start at the first read() after start()
        drivers::Watchdog heartbeat;
        bool tpdo_seen = false;
        drivers::Watchdog tpdo;
        std::uint16_t startup_emcy_code = 0;  // last EMCY seen during start(), for messages
        std::uint8_t startup_emcy_register = 0;
        bool booted = false;
    };

    // start()/stop() helpers; the bool ones return false after writing the failure into result_.
    bool boot_nodes() noexcept;
    bool configure_node(int n) noexcept;
    bool configure_pdo(int n, bool tx, int pdo, const PdoMap& map) noexcept;
    // Walks the axis' CiA 402 state machine up to `target` (switched_on or operation_enabled), or
    // down to switch_on_disabled (a wheel held off).
    bool enable_axis(int n, int wheel, DriveState target) noexcept;
    bool await_first_feedback() noexcept;
    bool sdo_download(int n, ObjectAddress a, std::uint32_t value, std::uint8_t size, const char* what) noexcept;
    bool sdo_upload(int n, ObjectAddress a, std::uint8_t size, std::uint32_t& value, const char* what) noexcept;
    // Download, upload the same object, compare (low `size` bytes); a mismatch fails start().
    bool sdo_download_verified(int n, ObjectAddress a, std::uint32_t value, std::uint8_t size,
                               const char* what) noexcept;
    bool write_controlword(int n, int wheel, std::uint16_t cw) noexcept;
    bool read_statusword(int n, int wheel, std::uint16_t& sw) noexcept;
    bool run_sdo(int n, const char* op, ObjectAddress a, const char* value_text, const char* what) noexcept;
    void send_startup(const can::CanFrame& f) noexcept;
    void pump_startup() noexcept;  // drain frames while waiting: SDO → client; boot-up and EMCY noted
    void idle() noexcept;          // also sends the host heartbeat when due (waiting_heartbeat)
    void waiting_heartbeat(bool now_please) noexcept;
    bool cycle_heartbeat_due(std::int64_t now_ns) noexcept;  // write(): the host heartbeat goes with this cycle
    std::int64_t now() noexcept { return clock_.now_ns(); }
    void fail(int n, const char* fmt, ...) noexcept __attribute__((format(printf, 3, 4)));
    int node_of_id(std::uint32_t node_id) const noexcept;
    void reset_runtime() noexcept;

    // cycle helpers
    bool handle_frame(std::int64_t now_ns, const can::CanFrame& f) noexcept;      // true = accepted
    void apply_tpdo(int n, std::int64_t stamp_ns, const TpdoValues& v) noexcept;  // stamp_ns: frame_stamp_ns
    void supervise(std::int64_t now_ns) noexcept;
    void latch_node_fault(int n, std::uint32_t cause) noexcept;
    std::int16_t torque_to_raw(int wheel, double torque_nm) const noexcept;
    // The cycle's frames: RPDOs (+ SYNC) with `controlword` and the raw torques (+ the host
    // heartbeat, last); returns the count.
    std::size_t cycle_frames(std::uint16_t controlword, const std::int16_t raw[kChannels],
                             can::CanFrame (&out)[kMaxCycleFrames], bool host_heartbeat = false) const noexcept;
    // RPDOs (+ SYNC) (+ host heartbeat); true when every frame went out.
    bool send_cycle(std::uint16_t controlword, const std::int16_t raw[kChannels], bool host_heartbeat = false) noexcept;
    void send_nmt_stop(drivers::StopSequence& seq) noexcept;

    Cia402Config cfg_;
    can::CanBus& bus_;
    hal::Clock& clock_;

    Layout layout_{};
    NodeState node_state_[kMaxNodes]{};
    WheelState wheel_[kChannels]{};
    drivers::WheelSupervisor sup_[kChannels]{};
    double rated_torque_nm_[kChannels] = {0.0, 0.0};
    // precomputed conversions per wheel (direction and gear ratio included)
    double rad_per_count_[kChannels] = {0.0, 0.0};
    double rad_s_per_velocity_unit_[kChannels] = {0.0, 0.0};
    double nm_per_torque_unit_[kChannels] = {0.0, 0.0};  // torque actual → wheel Nm
    double torque_unit_per_nm_[kChannels] = {0.0, 0.0};  // wheel Nm → target torque unit

    SdoClient sdo_;
    hal::StartResult result_{};
    bool layout_ok_ = false;
    bool nmt_started_ = false;                  // NMT start was sent by the last start()
    bool started_ = false;                      // start() succeeded and stop() has not run
    std::int64_t wait_heartbeat_next_ns_ = 0;   // [ns, start-up clock] next host heartbeat while waiting
    bool cycle_heartbeat_based_ = false;        // write() has sent its first host heartbeat
    std::int64_t cycle_heartbeat_next_ns_ = 0;  // [ns, cycle's now_ns] next host heartbeat from write()
    bool stopping_ = false;  // inside stop(): a statusword out of Operation Enabled is the answer, no fault
    drivers::DriveCounters counters_;
    drivers::TxDropStreak tx_streak_;
};

}  // namespace ddmr::cia402
