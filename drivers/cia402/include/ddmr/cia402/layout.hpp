// ddmr/cia402/layout.hpp — which nodes, which PDOs, which objects: derived from the config.
//
// build_layout() turns a Cia402Config into per-node PDO mapping tables (pure, no allocation).
// The driver uses them to configure the drives and to encode/decode the cycle's PDOs; the bus
// load function counts their frames; a simulated drive can use them as its default mapping.
//
// Packing (greedy, in this order, into PDOs of at most 64 bits):
//   RPDOs: per wheel on the node: controlword (once if shared), target torque
//          → one node per wheel: RPDO1 = [cw, tt] (4 bytes); dual: RPDO1 = [cw0, tt0, cw1, tt1].
//   TPDOs: per wheel position actual, velocity actual; then per wheel statusword (once if
//          shared) and torque actual (if torque_feedback)
//          → one node per wheel: TPDO1 = [pos, vel] (8 bytes), TPDO2 = [sw, torque] (4 bytes);
//            dual: TPDO1 = [pos0, vel0], TPDO2 = [pos1, vel1], TPDO3 = [sw0, tq0, sw1, tq1].
#pragma once

#include <cstdint>

#include "ddmr/cia402/config.hpp"
#include "ddmr/cia402/protocol.hpp"

namespace ddmr::cia402 {

inline constexpr int kMaxPdos = 4;  // standard COB-IDs exist for PDO1..4

struct NodeLayout {
    std::uint8_t node_id = 0;
    std::uint8_t wheel_mask = 0;  // wheels on this node (bit 0 right, bit 1 left)
    int rpdo_count = 0;
    PdoMap rpdo[kMaxPdos]{};
    int tpdo_count = 0;
    PdoMap tpdo[kMaxPdos]{};
};

struct Layout {
    int node_count = 0;
    NodeLayout node[kMaxNodes]{};
    int node_of_wheel[kChannels] = {0, 0};  // index into node[]
};

// Address of `base` for `wheel` under the config's addressing; `shared_flag` is the
// SharedObject bit of that object (0 = never shared).
ObjectAddress object_address(const Cia402Config& cfg, int wheel, std::uint16_t base,
                             std::uint16_t shared_flag) noexcept;

// False (and `out` unspecified) if the mapping does not fit the four standard PDOs.
bool build_layout(const Cia402Config& cfg, Layout& out) noexcept;

}  // namespace ddmr::cia402
