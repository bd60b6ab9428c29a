// Config → per-node PDO mapping tables; see layout.hpp.
#include "ddmr/cia402/layout.hpp"

namespace ddmr::cia402 {

ObjectAddress object_address(const Cia402Config& cfg, int wheel, std::uint16_t base,
                             std::uint16_t shared_flag) noexcept {
    if ((cfg.shared_objects & shared_flag) != 0) return {base, 0};
    const unsigned k = cfg.wheel[wheel].channel;
    if (cfg.addressing == Addressing::subindex) return {base, static_cast<std::uint8_t>(k + 1)};
    return {static_cast<std::uint16_t>(base + k * object::kChannelOffset), 0};
}

namespace {

struct Packer {
    PdoMap* pdos;
    int* count;
    bool ok = true;

    void add(const MappingEntry& e) noexcept {
        if (!ok) return;
        if (*count == 0 || pdos[*count - 1].bits() + e.bits() > 64 || pdos[*count - 1].count == kMaxPdoEntries) {
            if (*count == kMaxPdos) {
                ok = false;
                return;
            }
            pdos[*count] = PdoMap{};
            ++*count;
        }
        PdoMap& p = pdos[*count - 1];
        p.entry[p.count++] = e;
    }
};

void build_node(const Cia402Config& cfg, NodeLayout& n, bool& ok) noexcept {
    const std::uint8_t mask = n.wheel_mask;
    n.rpdo_count = 0;
    n.tpdo_count = 0;
    Packer rx{n.rpdo, &n.rpdo_count};
    Packer tx{n.tpdo, &n.tpdo_count};
    const bool shared_cw = (cfg.shared_objects & kSharedControlword) != 0;
    const bool shared_sw = (cfg.shared_objects & kSharedStatusword) != 0;

    bool cw_done = false;
    for (int w = 0; w < kChannels; ++w) {
        const std::uint8_t m = static_cast<std::uint8_t>(1u << w);
        if ((mask & m) == 0) continue;
        if (!(shared_cw && cw_done)) {
            rx.add({object_address(cfg, w, object::kControlword, kSharedControlword), Signal::controlword,
                    shared_cw ? mask : m});
            cw_done = true;
        }
        rx.add({object_address(cfg, w, object::kTargetTorque, 0), Signal::target_torque, m});
    }
    for (int w = 0; w < kChannels; ++w) {
        const std::uint8_t m = static_cast<std::uint8_t>(1u << w);
        if ((mask & m) == 0) continue;
        tx.add({object_address(cfg, w, object::kPositionActual, 0), Signal::position_actual, m});
        tx.add({object_address(cfg, w, object::kVelocityActual, 0), Signal::velocity_actual, m});
    }
    bool sw_done = false;
    for (int w = 0; w < kChannels; ++w) {
        const std::uint8_t m = static_cast<std::uint8_t>(1u << w);
        if ((mask & m) == 0) continue;
        if (!(shared_sw && sw_done)) {
            tx.add({object_address(cfg, w, object::kStatusword, kSharedStatusword), Signal::statusword,
                    shared_sw ? mask : m});
            sw_done = true;
        }
        if (cfg.torque_feedback) tx.add({object_address(cfg, w, object::kTorqueActual, 0), Signal::torque_actual, m});
    }
    ok = ok && rx.ok && tx.ok;
}

}  // namespace

bool build_layout(const Cia402Config& cfg, Layout& out) noexcept {
    out = Layout{};
    for (int w = 0; w < kChannels; ++w) {
        int found = -1;
        for (int i = 0; i < out.node_count; ++i)
            if (out.node[i].node_id == cfg.wheel[w].node_id) found = i;
        if (found < 0) {
            if (out.node_count == kMaxNodes) return false;
            found = out.node_count++;
            out.node[found].node_id = cfg.wheel[w].node_id;
        }
        out.node[found].wheel_mask = static_cast<std::uint8_t>(out.node[found].wheel_mask | (1u << w));
        out.node_of_wheel[w] = found;
    }
    bool ok = true;
    for (int i = 0; i < out.node_count; ++i) build_node(cfg, out.node[i], ok);
    return ok;
}

}  // namespace ddmr::cia402
