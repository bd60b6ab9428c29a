// Turns fuzzer bytes into a sequence of CAN frames: per frame 2 bytes id (11 bit), 1 byte flags/DLC
// (low nibble DLC 0..15 clamped to 8, bit 4 RTR, bit 5 extended), then up to 8 data bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "ddmr/can/frame.hpp"

namespace ddmr::fuzz {

inline bool next_frame(const std::uint8_t*& p, std::size_t& n, can::CanFrame& f) {
    if (n < 3) return false;
    f = can::CanFrame{};
    f.id = static_cast<std::uint32_t>(p[0] | (p[1] << 8)) & 0x7FF;
    const std::uint8_t flags = p[2];
    std::uint8_t dlc = flags & 0x0F;
    if (dlc > 8) dlc = 8;
    f.dlc = dlc;
    f.rtr = (flags & 0x10) != 0;
    f.extended = (flags & 0x20) != 0;
    if (f.extended) f.id |= static_cast<std::uint32_t>(p[1]) << 11;
    p += 3;
    n -= 3;
    const std::size_t take = n < dlc ? n : dlc;
    std::memcpy(f.data, p, take);
    p += take;
    n -= take;
    return true;
}

}  // namespace ddmr::fuzz
