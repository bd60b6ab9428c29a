// ddmr/can/frame.hpp — a classical CAN frame as the protocol codecs see it.
//
// Plain value type, no Linux header: codecs (drivers/odrive, drivers/cia402) are pure
// functions over CanFrame, shared by the firmware's drivers and by the simulated drives
// (sim-node), and tested byte for byte on the host. drivers/socketcan converts to and from
// struct can_frame at the socket edge.
#pragma once

#include <cstdint>
#include <cstring>

namespace ddmr::can {

struct CanFrame {
    std::uint32_t id = 0;   // 11-bit (or 29-bit if extended) identifier, no flag bits
    std::uint8_t dlc = 0;   // 0..8
    bool extended = false;  // 29-bit identifier
    bool rtr = false;       // remote transmission request
    std::uint8_t data[8] = {};
    std::int64_t timestamp_ns = 0;  // [ns] receive time (kernel timestamp where available), 0 if none
};

// Little-endian field access (CAN Simple and CANopen are little-endian everywhere).
// Callers guarantee offset + size <= 8.
inline std::uint16_t get_u16(const std::uint8_t* d, int off) noexcept {
    return static_cast<std::uint16_t>(d[off] | (d[off + 1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* d, int off) noexcept {
    return static_cast<std::uint32_t>(d[off]) | (static_cast<std::uint32_t>(d[off + 1]) << 8) |
           (static_cast<std::uint32_t>(d[off + 2]) << 16) | (static_cast<std::uint32_t>(d[off + 3]) << 24);
}
inline std::int16_t get_i16(const std::uint8_t* d, int off) noexcept {
    return static_cast<std::int16_t>(get_u16(d, off));
}
inline std::int32_t get_i32(const std::uint8_t* d, int off) noexcept {
    return static_cast<std::int32_t>(get_u32(d, off));
}
inline float get_f32(const std::uint8_t* d, int off) noexcept {
    const std::uint32_t u = get_u32(d, off);
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
}
inline void put_u16(std::uint8_t* d, int off, std::uint16_t v) noexcept {
    d[off] = static_cast<std::uint8_t>(v);
    d[off + 1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* d, int off, std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) d[off + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_i16(std::uint8_t* d, int off, std::int16_t v) noexcept {
    put_u16(d, off, static_cast<std::uint16_t>(v));
}
inline void put_i32(std::uint8_t* d, int off, std::int32_t v) noexcept {
    put_u32(d, off, static_cast<std::uint32_t>(v));
}
inline void put_f32(std::uint8_t* d, int off, float f) noexcept {
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    put_u32(d, off, u);
}

// Worst-case bits on the wire of one classical data frame with `dlc` bytes, bit stuffing and
// the 3-bit interframe space included (Davis et al. 2007): 55 + 10·s (11-bit id),
// 80 + 10·s (29-bit id). A remote frame counts as s = 0. See docs/can-protocols.md §3.
constexpr int worst_case_frame_bits(int dlc, bool extended = false) noexcept { return (extended ? 80 : 55) + 10 * dlc; }

}  // namespace ddmr::can
