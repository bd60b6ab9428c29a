// Simulated CANopen CiA 402 drives; see cia402_emulator.hpp for what they do.
#include "cia402_emulator.hpp"

#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "ddmr/sim/can_emulators.hpp"

namespace ddmr::sim {

using namespace ddmr::cia402;

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kTimeEps = 1e-9;  // [s] against rounding of accumulated tick times

std::uint8_t bit(int w) noexcept { return static_cast<std::uint8_t>(1u << w); }
int lowest_wheel(std::uint8_t mask) noexcept { return (mask & 1u) != 0 ? 0 : 1; }

std::int32_t saturate_i32(double v) noexcept {
    if (!std::isfinite(v)) return 0;
    const double r = std::nearbyint(v);
    if (r >= 2147483647.0) return 2147483647;
    if (r <= -2147483648.0) return static_cast<std::int32_t>(-2147483647 - 1);
    return static_cast<std::int32_t>(r);
}
std::int16_t saturate_i16(double v) noexcept {
    if (!std::isfinite(v)) return 0;
    const double r = std::nearbyint(v);
    if (r >= 32767.0) return 32767;
    if (r <= -32768.0) return -32768;
    return static_cast<std::int16_t>(r);
}
// int32 counter that wraps like a drive's position register.
std::int32_t wrap_i32(double counts, std::int32_t offset) noexcept {
    if (!std::isfinite(counts)) return offset;
    const double m = std::fmod(std::nearbyint(counts), 4294967296.0);  // exact for |counts| < 2^53
    const auto low = static_cast<std::uint32_t>(static_cast<std::int64_t>(m));
    return static_cast<std::int32_t>(low + static_cast<std::uint32_t>(offset));
}

// Per-channel objects: base index, SharedObject flag, kind, size, writable.
struct ChannelObject {
    std::uint16_t base;
    std::uint16_t shared_flag;
    int kind;  // Obj, as int (the enum is private to the class)
    std::uint8_t size;
    bool writable;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// construction, resets

std::uint16_t Cia402Emulator::statusword_of(DriveState s) noexcept {
    // bit 9 remote, bit 4 voltage enabled; bits 0..3, 5, 6 as CiA 402 (docs/can-protocols.md §2).
    switch (s) {
        case DriveState::not_ready_to_switch_on: return 0x0200;
        case DriveState::switch_on_disabled: return 0x0250;
        case DriveState::ready_to_switch_on: return 0x0231;
        case DriveState::switched_on: return 0x0233;
        case DriveState::operation_enabled: return 0x0237;
        case DriveState::quick_stop_active: return 0x0217;
        case DriveState::fault_reaction_active: return 0x021F;
        case DriveState::fault: return 0x0218;
        case DriveState::unknown: break;
    }
    return 0x0218;
}

Cia402Emulator::Cia402Emulator(const Cia402Config& cfg, const Cia402EmulatorOptions& opt) : cfg_(cfg), opt_(opt) {
    char why[200];
    if (!validate_cia402_config(cfg_, why, sizeof why))
        throw std::invalid_argument(std::string("cia402 emulator: ") + why);
    Layout lay;
    if (!build_layout(cfg_, lay))
        throw std::invalid_argument("cia402 emulator: the configuration does not fit four PDOs");
    supported_modes_ = opt_.supported_modes;
    if (supported_modes_ == 0) {
        supported_modes_ = static_cast<std::uint16_t>((1u << 1) | (1u << 3) | (1u << 4));
        if (cfg_.mode != OperationMode::profile_torque)
            supported_modes_ =
                static_cast<std::uint16_t>(supported_modes_ | (1u << 6) | (1u << 8) | (1u << 9) | (1u << 10));
    }
    if (opt_.rated_torque_mnm != 0) rated_default_mnm_ = opt_.rated_torque_mnm;
    else if (cfg_.rated_torque_nm > 0.0)
        rated_default_mnm_ = static_cast<std::uint32_t>(std::llround(cfg_.rated_torque_nm * 1000.0));
    if (rated_default_mnm_ == 0) rated_default_mnm_ = 1;
    node_count_ = lay.node_count;
    for (int n = 0; n < node_count_; ++n) {
        node_[n].id = lay.node[n].node_id;
        node_[n].wheels = lay.node[n].wheel_mask;
    }
    for (int w = 0; w < kChannels; ++w) axis_[w].node = lay.node_of_wheel[w];
    for (int n = 0; n < node_count_; ++n) {
        reset_application(node_[n]);
        reset_communication(node_[n]);
    }
    for (auto& a : axis_) a.state = DriveState::switch_on_disabled;  // power-on self-test is over
}

void Cia402Emulator::reset_application(Node& n) noexcept {
    n.error_register = 0;
    for (int w = 0; w < kChannels; ++w) {
        if ((n.wheels & bit(w)) == 0) continue;
        Axis& a = axis_[w];
        a.state = DriveState::not_ready_to_switch_on;  // → switch-on disabled at the next tick
        a.controlword = 0;
        a.mode = 0;
        a.target = 0;
        a.rated_mnm = rated_default_mnm_;
        a.emcy_code = 0;
        a.abort_connection = 1;
        a.fault_reaction = false;
        st_.error[w] = 0;
    }
}

void Cia402Emulator::reset_communication(Node& n) noexcept {
    n.heartbeat_ms = 0;
    n.heartbeat_armed = false;
    n.consumer = 0;
    n.consumer_armed = false;
    const int lw = lowest_wheel(n.wheels);
    for (int i = 0; i < kPdos; ++i) {
        n.rpdo[i] = Pdo{};
        n.tpdo[i] = Pdo{};
        n.rpdo[i].cob = rpdo_id(i, n.id) | (i == 0 ? 0u : kPdoDisabled);
        n.tpdo[i].cob = tpdo_id(i, n.id) | (i == 0 ? 0u : kPdoDisabled);
    }
    // Default mappings: RPDO1 = [controlword], TPDO1 = [statusword] of the node's first channel.
    const ObjectAddress cw = object_address(cfg_, lw, object::kControlword, kSharedControlword);
    const ObjectAddress sw = object_address(cfg_, lw, object::kStatusword, kSharedStatusword);
    MappingEntry e;
    if (map_entry(n, false, pdo_mapping_entry(cw.index, cw.sub, 16), e) == 0) {
        n.rpdo[0].entry[0] = e.encoded();
        n.rpdo[0].map.entry[0] = e;
        n.rpdo[0].map.count = 1;
    }
    if (map_entry(n, true, pdo_mapping_entry(sw.index, sw.sub, 16), e) == 0) {
        n.tpdo[0].entry[0] = e.encoded();
        n.tpdo[0].map.entry[0] = e;
        n.tpdo[0].map.count = 1;
    }
}

void Cia402Emulator::boot(Node& n, double t_s, FrameOut& out) noexcept {
    n.nmt = NmtState::pre_operational;
    out.push(encode_heartbeat(n.id, NmtState::boot_up));
    (void)t_s;  // heartbeat stays off until 0x1017 is written (reset value 0)
}

void Cia402Emulator::power_on(FrameOut& out) noexcept {
    if (powered_) return;
    powered_ = true;
    for (int n = 0; n < node_count_; ++n) boot(node_[n], 0.0, out);
}

std::vector<std::uint32_t> Cia402Emulator::rx_ids() const {
    std::vector<std::uint32_t> ids{kNmtId, kSyncId};
    for (int n = 0; n < node_count_; ++n) {
        for (int i = 0; i < kPdos; ++i) ids.push_back(rpdo_id(i, node_[n].id));
        ids.push_back(sdo_request_id(node_[n].id));
    }
    if (cfg_.host_heartbeat_ms != 0) ids.push_back(heartbeat_id(cfg_.host_node_id));  // the consumer's producer
    return ids;
}

// ---------------------------------------------------------------------------------------------
// frames in

void Cia402Emulator::on_frame(const can::CanFrame& f, double t_s, FrameOut& out) noexcept {
    power_on(out);
    if (f.extended || f.rtr) return;  // nothing of ours (no RTR-triggered PDOs here)
    if (f.id == kNmtId) {
        on_nmt(f, t_s, out);
        return;
    }
    if (f.id == kSyncId) {
        ++st_.rx_frames;
        on_sync(f, out);
        return;
    }
    if (f.id > heartbeat_id(0) && f.id <= heartbeat_id(127)) {
        on_host_heartbeat(f, t_s);
        return;
    }
    for (int i = 0; i < node_count_; ++i) {
        Node& n = node_[i];
        if (f.id == sdo_request_id(n.id)) {
            ++st_.rx_frames;
            ++sdo_requests_;
            if (n.nmt == NmtState::stopped) ++st_.rx_ignored;  // no SDO in stopped
            else on_sdo(n, f, t_s, out);
            return;
        }
        if (on_rpdo(n, f, out)) return;
    }
}

void Cia402Emulator::on_nmt(const can::CanFrame& f, double t_s, FrameOut& out) noexcept {
    const Decoded<NmtRequest> d = decode_nmt(f);
    if (!d.ok()) {
        ++st_.rx_frames;
        ++st_.rx_ignored;
        return;
    }
    bool addressed = false;
    for (int i = 0; i < node_count_; ++i) {
        Node& n = node_[i];
        if (d.value.node != 0 && d.value.node != n.id) continue;
        addressed = true;
        switch (d.value.command) {
            case NmtCommand::start:
                if (n.nmt != NmtState::operational) {
                    n.nmt = NmtState::operational;
                    for (Pdo& p : n.tpdo) {
                        p.send_request = true;  // event-driven TPDOs go out once on entering operational
                        p.sync_counter = 0;
                        p.sync_due = 0;
                    }
                    for (Pdo& p : n.rpdo) p.pending = false;
                }
                break;
            case NmtCommand::stop: n.nmt = NmtState::stopped; break;
            case NmtCommand::enter_pre_operational: n.nmt = NmtState::pre_operational; break;
            case NmtCommand::reset_node:
                reset_application(n);
                reset_communication(n);
                boot(n, t_s, out);
                break;
            case NmtCommand::reset_communication:
                reset_communication(n);
                boot(n, t_s, out);
                break;
        }
    }
    if (addressed) ++st_.rx_frames;
}

void Cia402Emulator::on_sync(const can::CanFrame& f, FrameOut& out) noexcept {
    if (!decode_sync(f).ok()) {
        ++st_.rx_ignored;
        return;
    }
    for (int i = 0; i < node_count_; ++i) {
        Node& n = node_[i];
        if (n.nmt != NmtState::operational) continue;
        for (Pdo& p : n.rpdo) {  // synchronous RPDOs are actuated now
            if (!p.pending) continue;
            p.pending = false;
            apply_rpdo(p, p.pending_values, out);
        }
        for (Pdo& p : n.tpdo) {
            if (!p.enabled() || p.type > 240) continue;
            if (p.type == 0) {
                p.sync_due = 1;  // acyclic synchronous: on this SYNC if changed
            } else if (++p.sync_counter >= p.type) {
                p.sync_counter = 0;
                ++p.sync_due;
            }
        }
    }
}

bool Cia402Emulator::on_rpdo(Node& n, const can::CanFrame& f, FrameOut& out) noexcept {
    Pdo* p = nullptr;
    bool default_id = false;
    for (int i = 0; i < kPdos; ++i) {
        if (n.rpdo[i].enabled() && n.rpdo[i].id() == f.id) p = &n.rpdo[i];
        if (f.id == rpdo_id(i, n.id)) default_id = true;
    }
    if (p == nullptr) {
        if (!default_id) return false;
        ++st_.rx_frames;  // our RPDO identifier, but that PDO is disabled
        ++st_.rx_ignored;
        return true;
    }
    ++st_.rx_frames;
    if (n.nmt != NmtState::operational) {
        ++st_.rx_ignored;  // PDOs only in operational
        return true;
    }
    const Decoded<RpdoValues> d = decode_rpdo(f, f.id, p->map);
    if (!d.ok()) {
        ++st_.rx_ignored;  // DLC does not match the mapping
        return true;
    }
    if (p->type <= 240) {
        p->pending = true;  // actuated at the next SYNC (the newest one wins)
        p->pending_values = d.value;
    } else {
        apply_rpdo(*p, d.value, out);
    }
    return true;
}

void Cia402Emulator::apply_rpdo(const Pdo& p, const RpdoValues& v, FrameOut& out) noexcept {
    // Controlwords first: a frame that enables and commands is judged in its new state.
    for (int i = 0; i < p.map.count; ++i) {
        const MappingEntry& e = p.map.entry[i];
        if (e.signal != Signal::controlword) continue;
        for (int w = 0; w < kChannels; ++w)
            if ((e.wheel_mask & bit(w)) != 0) apply_controlword(w, v.controlword[w], out);
    }
    for (int i = 0; i < p.map.count; ++i) {
        const MappingEntry& e = p.map.entry[i];
        if (e.signal != Signal::target_torque) continue;
        for (int w = 0; w < kChannels; ++w)
            if ((e.wheel_mask & bit(w)) != 0) set_target(w, v.target_torque[w]);
    }
}

// ---------------------------------------------------------------------------------------------
// CiA 402

bool Cia402Emulator::torque_mode(int wheel) const noexcept {
    const std::int8_t m = axis_[wheel].mode;
    return m == static_cast<std::int8_t>(OperationMode::profile_torque) ||
           m == static_cast<std::int8_t>(OperationMode::cyclic_sync_torque);
}

bool Cia402Emulator::applies_torque(int wheel) const noexcept {
    return axis_[wheel].state == DriveState::operation_enabled && torque_mode(wheel);
}

void Cia402Emulator::set_target(int wheel, std::int16_t raw) noexcept {
    axis_[wheel].target = raw;
    if (raw != 0 && !applies_torque(wheel)) ++st_.refused_torque;
}

void Cia402Emulator::apply_controlword(int wheel, std::uint16_t cw, FrameOut& out) noexcept {
    Axis& a = axis_[wheel];
    const bool rising_reset = (cw & 0x80u) != 0 && (a.controlword & 0x80u) == 0;
    a.controlword = cw;
    switch (a.state) {
        case DriveState::fault:
            if (rising_reset) {  // transition 15
                a.state = DriveState::switch_on_disabled;
                a.emcy_code = 0;
                st_.error[wheel] = 0;
                Node& n = node_[a.node];
                bool still = false;
                for (int w = 0; w < kChannels; ++w)
                    if ((n.wheels & bit(w)) != 0 && w != wheel &&
                        (axis_[w].state == DriveState::fault || axis_[w].state == DriveState::fault_reaction_active))
                        still = true;
                if (!still) n.error_register = 0;
                emit_emcy(n, 0x0000, n.error_register, out);  // error reset
            }
            return;
        case DriveState::fault_reaction_active:
        case DriveState::not_ready_to_switch_on:
        case DriveState::unknown: return;  // the drive leaves these by itself
        default: break;
    }
    const unsigned cmd =
        cw & 0x0Fu;  // bit 0 switch on, 1 enable voltage, 2 quick stop (low active), 3 enable operation
    DriveState& s = a.state;
    if ((cmd & 0x02u) == 0) {  // disable voltage: transitions 7, 9, 10, 12
        s = DriveState::switch_on_disabled;
    } else if ((cmd & 0x04u) == 0) {  // quick stop: 7, 10, 11
        if (s == DriveState::operation_enabled) s = DriveState::quick_stop_active;
        else if (s == DriveState::ready_to_switch_on || s == DriveState::switched_on)
            s = DriveState::switch_on_disabled;
    } else if ((cmd & 0x01u) == 0) {  // shutdown: 2, 6, 8
        if (s == DriveState::switch_on_disabled || s == DriveState::switched_on || s == DriveState::operation_enabled)
            s = DriveState::ready_to_switch_on;
    } else if ((cmd & 0x08u) == 0) {  // switch on: 3; disable operation: 5
        if (s == DriveState::ready_to_switch_on || s == DriveState::operation_enabled) s = DriveState::switched_on;
    } else {  // enable operation: 4 (3 + 4 from ready), 16 from quick stop active
        if (s == DriveState::ready_to_switch_on || s == DriveState::switched_on || s == DriveState::quick_stop_active)
            s = DriveState::operation_enabled;
    }
}

std::uint16_t Cia402Emulator::node_statusword(const Node& n, int wheel) const noexcept {
    if ((cfg_.shared_objects & kSharedStatusword) == 0) return statusword_of(axis_[wheel].state);
    // One statusword for the node: a channel in fault shows, else the first channel.
    for (int w = 0; w < kChannels; ++w) {
        if ((n.wheels & bit(w)) == 0) continue;
        const DriveState s = axis_[w].state;
        if (s == DriveState::fault || s == DriveState::fault_reaction_active) return statusword_of(s);
    }
    return statusword_of(axis_[lowest_wheel(n.wheels)].state);
}

void Cia402Emulator::emit_emcy(const Node& n, std::uint16_t code, std::uint8_t reg, FrameOut& out) noexcept {
    if (n.nmt == NmtState::stopped) return;  // no EMCY in stopped
    Emcy e;
    e.node = n.id;
    e.error_code = code;
    e.error_register = reg;
    out.push(encode_emcy(e));
}

void Cia402Emulator::inject_drive_error(int wheel, double /*t_s*/, FrameOut& out) noexcept {
    power_on(out);
    if (wheel < 0 || wheel >= kChannels) return;
    Axis& a = axis_[wheel];
    Node& n = node_[a.node];
    a.state = DriveState::fault_reaction_active;  // → Fault at the next tick
    a.fault_reaction = true;
    a.emcy_code = opt_.fault_emcy_code;
    st_.error[wheel] = opt_.fault_emcy_code;
    st_.state[wheel] = statusword_of(a.state);
    st_.torque_enabled[wheel] = false;
    n.error_register = static_cast<std::uint8_t>(n.error_register | opt_.fault_error_register);
    emit_emcy(n, opt_.fault_emcy_code, n.error_register, out);
}

// ---------------------------------------------------------------------------------------------
// units

double Cia402Emulator::wheel_nm_per_target_unit(int wheel) const noexcept {
    const double motor = cfg_.torque_unit == TorqueUnit::current
                             ? cfg_.target_current_a_per_unit * cfg_.torque_constant_nm_per_a
                             : static_cast<double>(axis_[wheel].rated_mnm) * 1e-6;  // ‰ of mNm → Nm
    return motor * cfg_.gear_ratio * cfg_.wheel[wheel].direction;
}

double Cia402Emulator::wheel_nm_per_actual_unit(int wheel) const noexcept {
    const double motor = cfg_.torque_unit == TorqueUnit::current
                             ? cfg_.actual_current_a_per_unit * cfg_.torque_constant_nm_per_a
                             : static_cast<double>(axis_[wheel].rated_mnm) * 1e-6;
    return motor * cfg_.gear_ratio * cfg_.wheel[wheel].direction;
}

// ---------------------------------------------------------------------------------------------
// the tick

void Cia402Emulator::tick(double t_s, SimRobot& robot, FrameOut& out) noexcept {
    power_on(out);
    for (auto& a : axis_) {
        if (a.fault_reaction) {  // the fault reaction (torque off) is done
            a.fault_reaction = false;
            a.state = DriveState::fault;
        } else if (a.state == DriveState::not_ready_to_switch_on) {
            a.state = DriveState::switch_on_disabled;
        }
    }
    for (int i = 0; i < node_count_; ++i) supervise_consumer(node_[i], t_s, out);  // before this tick's torque
    double tau[kChannels] = {0.0, 0.0};
    for (int w = 0; w < kChannels; ++w) {
        const bool on = applies_torque(w);
        tau[w] = on ? axis_[w].target * wheel_nm_per_target_unit(w) : 0.0;
        st_.torque_enabled[w] = on;
        st_.commanded_torque_nm[w] = tau[w];
    }
    robot.set_torque(tau[0], tau[1]);

    const double cpr = cfg_.encoder_counts_per_rev;
    for (int w = 0; w < kChannels; ++w) {
        Axis& a = axis_[w];
        const WheelSample s = robot.sample(w);
        const double dir_gear = cfg_.gear_ratio * cfg_.wheel[w].direction;
        const double motor_rad = s.angle_rad * dir_gear;
        const double motor_rad_s = s.velocity_rad_s * dir_gear;
        a.position = wrap_i32(motor_rad / kTwoPi * cpr, opt_.position_offset_counts[w]);
        double vel_units = 0.0;
        switch (cfg_.velocity_unit) {
            case VelocityUnit::counts_per_s: vel_units = motor_rad_s / kTwoPi * cpr; break;
            case VelocityUnit::rpm_0_1: vel_units = motor_rad_s / kTwoPi * 600.0; break;
            case VelocityUnit::custom: vel_units = motor_rad_s / kTwoPi / cfg_.velocity_rev_s_per_unit; break;
        }
        a.velocity = saturate_i32(vel_units);
        a.torque = saturate_i16(tau[w] / wheel_nm_per_actual_unit(w));
        st_.state[w] = statusword_of(a.state);
    }

    for (int i = 0; i < node_count_; ++i) {
        Node& n = node_[i];
        if (n.nmt == NmtState::operational) emit_tpdos(n, t_s, out);
        if (n.heartbeat_armed && t_s >= n.next_heartbeat_s - kTimeEps) {
            out.push(encode_heartbeat(n.id, n.nmt));
            const double period = n.heartbeat_ms * 1e-3;
            n.next_heartbeat_s += period;
            if (n.next_heartbeat_s <= t_s) n.next_heartbeat_s = t_s + period;  // never a burst
        }
    }
}

void Cia402Emulator::on_host_heartbeat(const can::CanFrame& f, double t_s) noexcept {
    const Decoded<Heartbeat> d = decode_heartbeat(f);
    bool consumed = false;
    for (int i = 0; i < node_count_; ++i) {
        Node& n = node_[i];
        if (n.id == f.id - heartbeat_id(0)) return;  // our own (a bus echo): not a consumer's business
        if (heartbeat_consumer_time_ms(n.consumer) == 0 ||
            heartbeat_consumer_node(n.consumer) != f.id - heartbeat_id(0))
            continue;
        consumed = true;
        if (!d.ok()) continue;
        n.consumer_armed = true;
        n.consumer_last_s = t_s;
    }
    if (!consumed) return;
    ++st_.rx_frames;
    if (!d.ok()) ++st_.rx_ignored;
}

void Cia402Emulator::supervise_consumer(Node& n, double t_s, FrameOut& out) noexcept {
    const std::uint16_t time_ms = heartbeat_consumer_time_ms(n.consumer);
    if (!n.consumer_armed || time_ms == 0 || n.nmt != NmtState::operational) return;
    if (t_s - n.consumer_last_s <= time_ms * 1e-3 + kTimeEps) return;
    n.consumer_armed = false;  // until the producer's next heartbeat
    ++heartbeat_losses_;
    n.error_register = static_cast<std::uint8_t>(n.error_register | 0x11u);  // generic + communication
    emit_emcy(n, kEmcyHeartbeatLost, n.error_register, out);
    for (int w = 0; w < kChannels; ++w) {
        if ((n.wheels & bit(w)) == 0) continue;
        Axis& a = axis_[w];
        a.target = 0;  // whatever comes next starts from torque 0
        if (a.state == DriveState::fault || a.state == DriveState::fault_reaction_active) continue;
        switch (a.abort_connection) {
            case 1:
                a.state = DriveState::fault_reaction_active;  // → Fault at the next tick
                a.fault_reaction = true;
                a.emcy_code = kEmcyHeartbeatLost;
                st_.error[w] = kEmcyHeartbeatLost;
                break;
            case 2: apply_controlword(w, controlword::kDisableVoltage, out); break;
            case 3: apply_controlword(w, controlword::kQuickStop, out); break;
            default: break;  // 0: no action (the target is 0 all the same)
        }
        st_.state[w] = statusword_of(a.state);
    }
}

void Cia402Emulator::emit_tpdos(Node& n, double t_s, FrameOut& out) noexcept {
    TpdoValues v;
    for (int w = 0; w < kChannels; ++w) {
        if ((n.wheels & bit(w)) == 0) continue;
        v.statusword[w] = node_statusword(n, w);
        v.position[w] = axis_[w].position;
        v.velocity[w] = axis_[w].velocity;
        v.torque[w] = axis_[w].torque;
    }
    for (Pdo& p : n.tpdo) {
        if (!p.enabled() || p.map.count == 0) continue;
        const can::CanFrame f = encode_tpdo(p.id(), p.map, v);
        const bool changed = !p.sent_once || f.dlc != p.last_dlc || std::memcmp(f.data, p.last_data, f.dlc) != 0;
        bool send = false;
        if (p.type <= 240) {
            if (p.sync_due > 0) send = p.type != 0 || changed;
            p.sync_due = 0;  // one frame per tick, however many SYNCs came in it
        } else {
            const double since = t_s - p.last_tx_s;
            const bool inhibited = p.sent_once && p.inhibit_100us != 0 && since < p.inhibit_100us * 1e-4 - kTimeEps;
            const bool timer = p.sent_once && p.event_timer_ms != 0 && since >= p.event_timer_ms * 1e-3 - kTimeEps;
            send = !inhibited && (changed || p.send_request || timer);
        }
        if (!send) continue;
        out.push(f);
        std::memcpy(p.last_data, f.data, sizeof p.last_data);
        p.last_dlc = f.dlc;
        p.last_tx_s = t_s;
        p.sent_once = true;
        p.send_request = false;
        ++tpdos_sent_;
    }
}

// ---------------------------------------------------------------------------------------------
// SDO server

Cia402Emulator::Ref Cia402Emulator::resolve(const Node& n, std::uint16_t index, std::uint8_t sub) const noexcept {
    Ref r;
    auto fixed = [&](Obj o, std::uint8_t size, bool writable) {
        if (sub != 0) {
            r.abort = abort_code::kNoSubIndex;
            return r;
        }
        r.obj = o;
        r.size = size;
        r.writable = writable;
        return r;
    };
    if (index == object::kDeviceType) return fixed(Obj::device_type, 4, false);
    if (index == 0x1001) return fixed(Obj::error_register, 1, false);
    if (index == object::kHeartbeatProducer) return fixed(Obj::heartbeat, 2, true);
    if (index == object::kHeartbeatConsumer) {
        if (sub > 1) {
            r.abort = abort_code::kNoSubIndex;
            return r;
        }
        r.obj = sub == 0 ? Obj::consumer_count : Obj::consumer;
        r.size = sub == 0 ? 1 : 4;
        r.writable = sub == 1;
        return r;
    }
    const bool rx_comm = index >= object::kRpdoComm && index < object::kRpdoComm + kPdos;
    const bool rx_map = index >= object::kRpdoMap && index < object::kRpdoMap + kPdos;
    const bool tx_comm = index >= object::kTpdoComm && index < object::kTpdoComm + kPdos;
    const bool tx_map = index >= object::kTpdoMap && index < object::kTpdoMap + kPdos;
    if (rx_comm || tx_comm) {
        r.pdo = index - (rx_comm ? object::kRpdoComm : object::kTpdoComm);
        r.sub = sub;
        r.obj = rx_comm ? Obj::rpdo_comm : Obj::tpdo_comm;
        switch (sub) {
            case 0:
                r.size = 1;
                r.writable = false;
                return r;  // highest sub-index
            case kPdoCobIdSub:
                r.size = 4;
                r.writable = true;
                return r;
            case kPdoTransmissionTypeSub:
                r.size = 1;
                r.writable = true;
                return r;
            case kPdoInhibitTimeSub:
            case kPdoEventTimerSub:
                if (tx_comm) {
                    r.size = 2;
                    r.writable = true;
                    return r;
                }
                break;
            default: break;
        }
        r.obj = Obj::none;
        r.abort = abort_code::kNoSubIndex;
        return r;
    }
    if (rx_map || tx_map) {
        r.pdo = index - (rx_map ? object::kRpdoMap : object::kTpdoMap);
        r.sub = sub;
        if (sub > kMaxPdoEntries) {
            r.abort = abort_code::kNoSubIndex;
            return r;
        }
        r.obj = rx_map ? Obj::rpdo_map : Obj::tpdo_map;
        r.size = sub == 0 ? 1 : 4;
        r.writable = true;
        return r;
    }
    static constexpr ChannelObject kChannelObjects[] = {
        {object::kControlword, kSharedControlword, static_cast<int>(Obj::controlword), 2, true},
        {object::kStatusword, kSharedStatusword, static_cast<int>(Obj::statusword), 2, false},
        {object::kModesOfOperation, kSharedModeOfOperation, static_cast<int>(Obj::mode), 1, true},
        {object::kModesOfOperationDisplay, kSharedModeOfOperation, static_cast<int>(Obj::mode_display), 1, false},
        {object::kPositionActual, 0, static_cast<int>(Obj::position), 4, false},
        {object::kVelocityActual, 0, static_cast<int>(Obj::velocity), 4, false},
        {object::kTargetTorque, 0, static_cast<int>(Obj::target_torque), 2, true},
        {object::kRatedTorque, kSharedRatedTorque, static_cast<int>(Obj::rated_torque), 4, true},
        {object::kAbortConnection, 0, static_cast<int>(Obj::abort_connection), 2, true},
        {object::kTorqueActual, 0, static_cast<int>(Obj::torque_actual), 2, false},
    };
    bool index_exists = false;
    bool shared = false;
    for (const ChannelObject& c : kChannelObjects) {
        for (int w = 0; w < kChannels; ++w) {
            if ((n.wheels & bit(w)) == 0) continue;
            const ObjectAddress a = object_address(cfg_, w, c.base, c.shared_flag);
            if (a.index != index) continue;
            index_exists = true;
            shared = shared || (cfg_.shared_objects & c.shared_flag) != 0;
            if (a.sub != sub) continue;
            r.obj = static_cast<Obj>(c.kind);
            r.size = c.size;
            r.writable = c.writable;
            r.wheels = static_cast<std::uint8_t>(r.wheels | bit(w));
        }
        if (r.obj != Obj::none) return r;
    }
    if (index_exists && sub == 0 && !shared && cfg_.addressing == Addressing::subindex) {
        r.obj = Obj::channel_count;
        r.size = 1;
        r.writable = false;
        return r;
    }
    r.abort = index_exists ? abort_code::kNoSubIndex : abort_code::kNoObject;
    return r;
}

std::uint32_t Cia402Emulator::read(const Node& n, const Ref& r, std::uint32_t& value) const noexcept {
    const int w = lowest_wheel(r.wheels);
    const Axis& a = axis_[w];
    switch (r.obj) {
        case Obj::none: return r.abort;
        case Obj::device_type: value = opt_.device_type; return 0;
        case Obj::error_register: value = n.error_register; return 0;
        case Obj::heartbeat: value = n.heartbeat_ms; return 0;
        case Obj::consumer_count: value = 1; return 0;
        case Obj::consumer: value = n.consumer; return 0;
        case Obj::abort_connection: value = static_cast<std::uint16_t>(a.abort_connection); return 0;
        case Obj::rpdo_comm:
        case Obj::tpdo_comm: {
            const Pdo& p = r.obj == Obj::rpdo_comm ? n.rpdo[r.pdo] : n.tpdo[r.pdo];
            switch (r.sub) {
                case 0: value = r.obj == Obj::rpdo_comm ? 2u : 5u; return 0;
                case kPdoCobIdSub: value = p.cob; return 0;
                case kPdoTransmissionTypeSub: value = p.type; return 0;
                case kPdoInhibitTimeSub: value = p.inhibit_100us; return 0;
                default: value = p.event_timer_ms; return 0;
            }
        }
        case Obj::rpdo_map:
        case Obj::tpdo_map: {
            const Pdo& p = r.obj == Obj::rpdo_map ? n.rpdo[r.pdo] : n.tpdo[r.pdo];
            value = r.sub == 0 ? p.map.count : p.entry[r.sub - 1];
            return 0;
        }
        case Obj::channel_count: {
            unsigned highest = 0;
            for (int k = 0; k < kChannels; ++k)
                if ((n.wheels & bit(k)) != 0 && cfg_.wheel[k].channel + 1u > highest)
                    highest = cfg_.wheel[k].channel + 1u;
            value = highest;
            return 0;
        }
        case Obj::controlword: value = a.controlword; return 0;
        case Obj::statusword: value = node_statusword(n, w); return 0;
        case Obj::mode:
        case Obj::mode_display: value = static_cast<std::uint8_t>(a.mode); return 0;
        case Obj::position: value = static_cast<std::uint32_t>(a.position); return 0;
        case Obj::velocity: value = static_cast<std::uint32_t>(a.velocity); return 0;
        case Obj::target_torque: value = static_cast<std::uint16_t>(a.target); return 0;
        case Obj::rated_torque: value = a.rated_mnm; return 0;
        case Obj::torque_actual: value = static_cast<std::uint16_t>(a.torque); return 0;
    }
    return abort_code::kGeneral;
}

std::uint32_t Cia402Emulator::map_entry(const Node& n, bool tx, std::uint32_t raw, MappingEntry& e) const noexcept {
    const auto index = static_cast<std::uint16_t>(raw >> 16);
    const auto sub = static_cast<std::uint8_t>(raw >> 8);
    const auto bits = static_cast<std::uint8_t>(raw);
    const Ref r = resolve(n, index, sub);
    if (r.obj == Obj::none) return r.abort;
    Signal s;
    switch (r.obj) {
        case Obj::controlword: s = Signal::controlword; break;
        case Obj::target_torque: s = Signal::target_torque; break;
        case Obj::statusword: s = Signal::statusword; break;
        case Obj::position: s = Signal::position_actual; break;
        case Obj::velocity: s = Signal::velocity_actual; break;
        case Obj::torque_actual: s = Signal::torque_actual; break;
        default: return abort_code::kNotMappable;
    }
    const bool rx_signal = s == Signal::controlword || s == Signal::target_torque;
    if (rx_signal == tx || bits != signal_bits(s)) return abort_code::kNotMappable;
    e = MappingEntry{{index, sub}, s, r.wheels};
    return 0;
}

std::uint32_t Cia402Emulator::set_map_count(Node& n, bool tx, Pdo& p, std::uint32_t count) noexcept {
    if (p.enabled()) return abort_code::kUnsupportedAccess;  // mapping only while the PDO is disabled
    if (count > static_cast<std::uint32_t>(kMaxPdoEntries)) return abort_code::kValueRange;
    PdoMap m;
    for (std::uint32_t j = 0; j < count; ++j) {
        if (p.entry[j] == 0) return abort_code::kNotMappable;
        const std::uint32_t code = map_entry(n, tx, p.entry[j], m.entry[j]);
        if (code != 0) return code;
        m.count = static_cast<std::uint8_t>(j + 1);
        if (m.bits() > 64) return abort_code::kPdoLength;
    }
    m.count = static_cast<std::uint8_t>(count);
    p.map = m;
    return 0;
}

std::uint32_t Cia402Emulator::write(Node& n, const Ref& r, std::uint32_t value, double t_s, FrameOut& out) noexcept {
    if (r.obj == Obj::none) return r.abort;
    if (!r.writable) return abort_code::kReadOnly;
    switch (r.obj) {
        case Obj::heartbeat:
            n.heartbeat_ms = static_cast<std::uint16_t>(value);
            n.heartbeat_armed = n.heartbeat_ms != 0;
            n.next_heartbeat_s = t_s + n.heartbeat_ms * 1e-3;
            return 0;
        case Obj::consumer:
            if ((value & 0xFF000000u) != 0 ||
                (heartbeat_consumer_time_ms(value) != 0 && !valid_node_id(heartbeat_consumer_node(value))))
                return abort_code::kValueRange;
            n.consumer = value;
            n.consumer_armed = false;  // armed by the producer's next heartbeat
            return 0;
        case Obj::abort_connection: {
            const auto code = static_cast<std::int16_t>(static_cast<std::uint16_t>(value));
            if (code < 0 || code > 3) return abort_code::kValueRange;  // no manufacturer-specific reactions here
            for (int w = 0; w < kChannels; ++w)
                if ((r.wheels & bit(w)) != 0) axis_[w].abort_connection = code;
            return 0;
        }
        case Obj::rpdo_comm:
        case Obj::tpdo_comm: {
            const bool tx = r.obj == Obj::tpdo_comm;
            Pdo& p = tx ? n.tpdo[r.pdo] : n.rpdo[r.pdo];
            if (r.sub == kPdoCobIdSub) {
                const bool valid = (value & kPdoDisabled) == 0;
                const std::uint32_t id = value & 0x7FFu;
                if ((value & (1u << 29)) != 0 || (value & 0x1FFFF800u) != 0) return abort_code::kValueRange;  // 29-bit
                if (valid && (id == 0 || id == kSyncId)) return abort_code::kValueRange;
                if (valid && p.enabled() && id != p.id()) return abort_code::kValueRange;  // disable first
                const bool enabling = valid && !p.enabled();
                p.cob = value;
                if (enabling) {
                    p.sent_once = false;
                    p.sync_counter = 0;
                    p.sync_due = 0;
                    p.send_request = tx && n.nmt == NmtState::operational;
                }
                if (!valid) p.pending = false;
                return 0;
            }
            if (r.sub == kPdoTransmissionTypeSub) {
                if (value > 240 && value != kTransmissionEventManufacturer && value != kTransmissionEventProfile)
                    return abort_code::kValueRange;
                p.type = static_cast<std::uint8_t>(value);
                p.sync_counter = 0;
                return 0;
            }
            if (r.sub == kPdoInhibitTimeSub) {
                if (p.enabled()) return abort_code::kValueRange;  // only while the PDO is disabled
                p.inhibit_100us = static_cast<std::uint16_t>(value);
                return 0;
            }
            p.event_timer_ms = static_cast<std::uint16_t>(value);
            return 0;
        }
        case Obj::rpdo_map:
        case Obj::tpdo_map: {
            const bool tx = r.obj == Obj::tpdo_map;
            Pdo& p = tx ? n.tpdo[r.pdo] : n.rpdo[r.pdo];
            if (r.sub == 0) return set_map_count(n, tx, p, value);
            if (p.enabled() || p.map.count != 0) return abort_code::kUnsupportedAccess;  // count must be 0 first
            if (value != 0) {
                MappingEntry e;
                const std::uint32_t code = map_entry(n, tx, value, e);
                if (code != 0) return code;
            }
            p.entry[r.sub - 1] = value;
            return 0;
        }
        case Obj::controlword:
            for (int w = 0; w < kChannels; ++w)
                if ((r.wheels & bit(w)) != 0) apply_controlword(w, static_cast<std::uint16_t>(value), out);
            return 0;
        case Obj::mode: {
            const auto m = static_cast<std::int8_t>(static_cast<std::uint8_t>(value));
            if (m < 1 || m > 15 || (supported_modes_ & (1u << m)) == 0) return abort_code::kValueRange;
            for (int w = 0; w < kChannels; ++w)
                if ((r.wheels & bit(w)) != 0) axis_[w].mode = m;
            return 0;
        }
        case Obj::target_torque:
            for (int w = 0; w < kChannels; ++w)
                if ((r.wheels & bit(w)) != 0)
                    set_target(w, static_cast<std::int16_t>(static_cast<std::uint16_t>(value)));
            return 0;
        case Obj::rated_torque:
            if (value == 0) return abort_code::kValueRange;
            for (int w = 0; w < kChannels; ++w)
                if ((r.wheels & bit(w)) != 0) axis_[w].rated_mnm = value;
            return 0;
        default: return abort_code::kReadOnly;
    }
}

void Cia402Emulator::on_sdo(Node& n, const can::CanFrame& f, double t_s, FrameOut& out) noexcept {
    const Decoded<SdoMessage> d = decode_sdo_request(f);
    if (d.error == DecodeError::wrong_dlc) {
        ++st_.rx_ignored;  // not an SDO frame
        return;
    }
    if (!d.ok()) {  // segmented / block / reserved command: this server does expedited only
        ++st_.rx_ignored;
        out.push(encode_sdo_server_abort(n.id, d.value.index, d.value.sub, abort_code::kCommandSpecifier));
        return;
    }
    const SdoMessage& m = d.value;
    if (m.kind == SdoKind::abort) return;  // the client gave up; no transfer is open here
    const Ref r = resolve(n, m.index, m.sub);
    if (m.kind == SdoKind::upload_request) {
        std::uint32_t value = 0;
        const std::uint32_t code = read(n, r, value);
        if (code != 0) out.push(encode_sdo_server_abort(n.id, m.index, m.sub, code));
        else out.push(encode_sdo_upload_response(n.id, m.index, m.sub, value, r.size));
        return;
    }
    // download
    std::uint32_t code = 0;
    if (r.obj == Obj::none) code = r.abort;
    else if (!r.writable) code = abort_code::kReadOnly;
    else if (m.size != 0 && m.size != r.size) code = abort_code::kTypeMismatch;
    if (code == 0) code = write(n, r, m.data, t_s, out);
    if (code != 0) out.push(encode_sdo_server_abort(n.id, m.index, m.sub, code));
    else out.push(encode_sdo_download_response(n.id, m.index, m.sub));
}

// ---------------------------------------------------------------------------------------------

std::unique_ptr<DriveEmulator> make_cia402_emulator(const drivers::CanBackendConfig& cfg) {
    return std::make_unique<Cia402Emulator>(drivers::settings_of<cia402::Cia402Config>(cfg));
}

}  // namespace ddmr::sim
