// cia402_emulator.hpp (private to sim/can and its tests) — CANopen CiA 402 drives, simulated.
//
// One emulator stands for every node of a `can.cia402:` configuration: one node per wheel, or
// one dual-channel node with per-channel objects (base + k·0x800, or sub-index k+1, exactly as
// the configuration's `addressing` / `shared_objects` say). Per node:
//   NMT slave      power-on boot-up (0x700+n [00]) at the first call; start / stop / enter
//                  pre-operational / reset node / reset communication, node 0 = all; boot-up
//                  again after either reset. Stopped: only NMT (and heartbeat) work.
//   heartbeat      producer at 0x1017 [ms] (0 = off, the default after a reset).
//   consumer       0x1016:01 = producer node << 16 | time [ms] (0 = off, the default after a
//                  reset; 0x1016:00 = 1, read-only). Armed by the first heartbeat of that node
//                  after it is written (CiA 301); while the node is operational, no heartbeat
//                  for `time` ms is a loss: EMCY 0x8130 (error register 0x11: generic +
//                  communication), target torque 0 on every channel of the node, and each
//                  channel's 0x6007 abort connection option (i16, reset value 1): 0 nothing,
//                  1 Fault (fault reaction, then Fault), 2 disable voltage (Switch On Disabled),
//                  3 quick stop (Quick Stop Active). Re-armed by the next heartbeat.
//   SDO server     expedited upload / download only (segmented → abort 0x05040001); unknown
//                  object 0x06020000, unknown sub-index 0x06090011, wrong size 0x06070010,
//                  read-only 0x06010002, value out of range (e.g. an unsupported mode)
//                  0x06090030; PDO mapping rules of CiA 301 (mapping only while the PDO is
//                  disabled and its count is 0: 0x06010000; object not mappable 0x06040041;
//                  more than 64 bits 0x06040042).
//   PDOs           decoded / encoded with the mapping written over SDO (the codecs of
//                  drivers/cia402: decode_rpdo, encode_tpdo). RPDO type 0..240 = actuated at the
//                  next SYNC, 254/255 = at once. TPDO type 1..240 every n-th SYNC, 0 = on SYNC if
//                  changed, 254/255 = on change (inhibit time 0x1800+i:03 [100 µs]) and at the
//                  event timer 0x1800+i:05 [ms], plus once on entering operational.
//                  Defaults after a reset: RPDO1 = [controlword], TPDO1 = [statusword] (both
//                  enabled, type 255), PDO2..4 disabled and empty.
//   CiA 402        state machine per channel, driven by the controlword (SDO or RPDO; a shared
//                  controlword drives every channel of its node): switch-on disabled → ready →
//                  switched on → operation enabled, quick stop (stays in quick stop active until
//                  disable voltage or enable operation), disable operation / voltage, fault and
//                  fault reset on the rising edge of bit 7 (then EMCY 0x0000 "error reset").
//                  Statusword (bit 9 remote always set; bit 4 voltage enabled in every state but
//                  not ready to switch on, where the drive is still initialising; the state
//                  itself is bits 0-3, 5, 6: docs/can-protocols.md, "Statusword and the drive
//                  states"):
//                    not ready 0x0200, switch-on disabled 0x0250, ready 0x0231, switched on
//                    0x0233, operation enabled 0x0237, quick stop active 0x0217,
//                    fault reaction active 0x021F, fault 0x0218.
//                  Torque is applied only in Operation Enabled with mode 4 or 10; a non-zero
//                  target torque received otherwise is refused (status().refused_torque) and
//                  0 is applied, as a real drive would.
//   units          target / actual torque in ‰ of 0x6076 (mNm) or in current units with the
//                  torque constant (as configured); wheel torque = motor torque × gear ×
//                  direction; 0x6064 = wheel angle × gear × counts/rev / 2π × direction (+ an
//                  offset; int32, wrapping); 0x606C in counts/s, 0.1 rpm or the custom unit.
//   fault switch   inject_drive_error(wheel): that channel goes to Fault (fault reaction
//                  active for one tick), EMCY 0x080+n with the configured code (default 0x2310
//                  over-current, error register 0x03), no torque until a fault reset.
// on_frame() / tick() / inject_drive_error() are noexcept and allocation-free (fixed tables).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ddmr/cia402/config.hpp"
#include "ddmr/cia402/layout.hpp"
#include "ddmr/cia402/protocol.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/sim/drive_emulator.hpp"

namespace ddmr::sim {

// What the configuration does not say about the simulated drives.
struct Cia402EmulatorOptions {
    // Modes 0x6060 accepts, bit m = mode m (1..10). 0 = from the configuration: a profile-torque
    // configuration describes a ZLAC8015D-style drive without CST ({1, 3, 4}); otherwise
    // {1, 3, 4, 6, 8, 9, 10}.
    std::uint16_t supported_modes = 0;
    // 0x6076 [mNm] per channel after a reset; 0 = the configuration's rated_torque_nm, or 1 Nm.
    std::uint32_t rated_torque_mnm = 0;
    std::uint32_t device_type = 0x00020192;           // 0x1000: CiA 402, servo drive
    std::int32_t position_offset_counts[2] = {0, 0};  // 0x6064 at wheel angle 0, per wheel
    std::uint16_t fault_emcy_code = 0x2310;           // inject_drive_error(): continuous over-current
    std::uint8_t fault_error_register = 0x03;         // generic + current
};

class Cia402Emulator final : public DriveEmulator {
public:
    static constexpr int kMaxNodes = cia402::kMaxNodes;
    static constexpr int kPdos = 4;

    // Throws std::invalid_argument (start-up only) for a configuration the driver would refuse.
    explicit Cia402Emulator(const cia402::Cia402Config& cfg, const Cia402EmulatorOptions& opt = {});

    void on_frame(const can::CanFrame& f, double t_s, FrameOut& out) noexcept override;
    void tick(double t_s, SimRobot& robot, FrameOut& out) noexcept override;
    void inject_drive_error(int wheel, double t_s, FrameOut& out) noexcept override;
    const EmulatorStatus& status() const noexcept override { return st_; }
    const char* protocol() const noexcept override { return "cia402"; }
    bool is_feedback_frame(const can::CanFrame& f) const noexcept override { return cia402::is_feedback_frame(f); }
    std::vector<std::uint32_t> rx_ids() const override;

    // --- inspection (tests) ---
    int node_count() const noexcept { return node_count_; }
    std::uint8_t node_id(int n) const noexcept { return node_[n].id; }
    cia402::NmtState nmt_state(int n) const noexcept { return node_[n].nmt; }
    cia402::DriveState drive_state(int wheel) const noexcept { return axis_[wheel].state; }
    std::uint16_t statusword(int wheel) const noexcept { return statusword_of(axis_[wheel].state); }
    std::int8_t mode_of_operation(int wheel) const noexcept { return axis_[wheel].mode; }
    std::int16_t target_torque_raw(int wheel) const noexcept { return axis_[wheel].target; }
    // The mapping a PDO has now (as written over SDO), pdo 0..3.
    const cia402::PdoMap& rpdo_map(int n, int pdo) const noexcept { return node_[n].rpdo[pdo].map; }
    const cia402::PdoMap& tpdo_map(int n, int pdo) const noexcept { return node_[n].tpdo[pdo].map; }
    std::uint16_t heartbeat_ms(int n) const noexcept { return node_[n].heartbeat_ms; }
    std::uint32_t heartbeat_consumer(int n) const noexcept { return node_[n].consumer; }
    std::int16_t abort_connection(int wheel) const noexcept { return axis_[wheel].abort_connection; }
    std::uint64_t heartbeat_losses() const noexcept { return heartbeat_losses_; }
    std::uint64_t sdo_requests() const noexcept { return sdo_requests_; }
    std::uint64_t tpdos_sent() const noexcept { return tpdos_sent_; }

    static std::uint16_t statusword_of(cia402::DriveState s) noexcept;

private:
    enum class Obj : std::uint8_t {
        none,
        device_type,
        error_register,
        heartbeat,
        consumer_count,  // 0x1016:00
        consumer,        // 0x1016:01
        abort_connection,
        rpdo_comm,
        rpdo_map,
        tpdo_comm,
        tpdo_map,
        channel_count,  // sub 0 of a per-channel object under sub-index addressing
        controlword,
        statusword,
        mode,
        mode_display,
        position,
        velocity,
        target_torque,
        rated_torque,
        torque_actual,
    };
    struct Ref {
        Obj obj = Obj::none;
        std::uint32_t abort = cia402::abort_code::kNoObject;  // when obj == none
        int pdo = 0;
        std::uint8_t sub = 0;
        std::uint8_t wheels = 0;  // channel objects: the wheels this address belongs to
        std::uint8_t size = 0;    // bytes
        bool writable = false;
    };
    struct Pdo {
        std::uint32_t cob = cia402::kPdoDisabled;  // :01 (bit 31 = disabled)
        std::uint8_t type = cia402::kTransmissionEventProfile;
        std::uint16_t inhibit_100us = 0;                   // TPDO :03
        std::uint16_t event_timer_ms = 0;                  // TPDO :05
        std::uint32_t entry[cia402::kMaxPdoEntries] = {};  // as written
        cia402::PdoMap map{};                              // resolved, valid for map.count entries
        // TPDO runtime
        std::uint32_t sync_counter = 0;
        int sync_due = 0;
        bool send_request = false;
        bool sent_once = false;
        double last_tx_s = 0.0;
        std::uint8_t last_data[8] = {};
        std::uint8_t last_dlc = 0;
        // RPDO runtime: synchronous data waiting for the next SYNC
        bool pending = false;
        cia402::RpdoValues pending_values{};
        bool enabled() const noexcept { return (cob & cia402::kPdoDisabled) == 0; }
        std::uint32_t id() const noexcept { return cob & 0x7FFu; }
    };
    struct Node {
        std::uint8_t id = 0;
        std::uint8_t wheels = 0;  // bit 0 right, bit 1 left
        cia402::NmtState nmt = cia402::NmtState::pre_operational;
        std::uint16_t heartbeat_ms = 0;
        double next_heartbeat_s = 0.0;
        bool heartbeat_armed = false;
        std::uint32_t consumer = 0;    // 0x1016:01
        bool consumer_armed = false;   // a heartbeat of the consumed node came since
        double consumer_last_s = 0.0;  // [s] its last heartbeat
        std::uint8_t error_register = 0;
        Pdo rpdo[kPdos]{};
        Pdo tpdo[kPdos]{};
    };
    struct Axis {
        int node = 0;
        cia402::DriveState state = cia402::DriveState::switch_on_disabled;
        std::uint16_t controlword = 0;
        std::int8_t mode = 0;
        std::int16_t target = 0;
        std::uint32_t rated_mnm = 1000;
        std::uint16_t emcy_code = 0;
        std::int16_t abort_connection = 1;  // 0x6007
        bool fault_reaction = false;        // until the next tick
        // actual values of the last tick
        std::int32_t position = 0;
        std::int32_t velocity = 0;
        std::int16_t torque = 0;
    };

    void power_on(FrameOut& out) noexcept;
    void reset_communication(Node& n) noexcept;
    void reset_application(Node& n) noexcept;
    void boot(Node& n, double t_s, FrameOut& out) noexcept;
    void on_nmt(const can::CanFrame& f, double t_s, FrameOut& out) noexcept;
    void on_sync(const can::CanFrame& f, FrameOut& out) noexcept;
    void on_sdo(Node& n, const can::CanFrame& f, double t_s, FrameOut& out) noexcept;
    bool on_rpdo(Node& n, const can::CanFrame& f, FrameOut& out) noexcept;  // true = an RPDO id of this node

    Ref resolve(const Node& n, std::uint16_t index, std::uint8_t sub) const noexcept;
    std::uint32_t read(const Node& n, const Ref& r, std::uint32_t& value) const noexcept;  // abort code or 0
    std::uint32_t write(Node& n, const Ref& r, std::uint32_t value, double t_s, FrameOut& out) noexcept;
    std::uint32_t map_entry(const Node& n, bool tx, std::uint32_t raw, cia402::MappingEntry& e) const noexcept;
    std::uint32_t set_map_count(Node& n, bool tx, Pdo& p, std::uint32_t count) noexcept;

    void apply_rpdo(const Pdo& p, const cia402::RpdoValues& v, FrameOut& out) noexcept;
    void apply_controlword(int wheel, std::uint16_t cw, FrameOut& out) noexcept;
    void set_target(int wheel, std::int16_t raw) noexcept;
    bool torque_mode(int wheel) const noexcept;
    bool applies_torque(int wheel) const noexcept;
    std::uint16_t node_statusword(const Node& n, int wheel) const noexcept;
    void emit_emcy(const Node& n, std::uint16_t code, std::uint8_t reg, FrameOut& out) noexcept;
    void emit_tpdos(Node& n, double t_s, FrameOut& out) noexcept;
    void on_host_heartbeat(const can::CanFrame& f, double t_s) noexcept;   // consumers fed
    void supervise_consumer(Node& n, double t_s, FrameOut& out) noexcept;  // loss → EMCY 0x8130 + 0x6007

    double wheel_nm_per_target_unit(int wheel) const noexcept;
    double wheel_nm_per_actual_unit(int wheel) const noexcept;

    cia402::Cia402Config cfg_;
    Cia402EmulatorOptions opt_;
    std::uint16_t supported_modes_ = 0;
    std::uint32_t rated_default_mnm_ = 1000;
    int node_count_ = 0;
    Node node_[kMaxNodes]{};
    Axis axis_[cia402::kChannels]{};
    bool powered_ = false;
    EmulatorStatus st_{};
    std::uint64_t sdo_requests_ = 0;
    std::uint64_t tpdos_sent_ = 0;
    std::uint64_t heartbeat_losses_ = 0;
};

}  // namespace ddmr::sim
