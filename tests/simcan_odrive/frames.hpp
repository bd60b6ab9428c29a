// Test helpers: frames written out byte by byte (never produced by the code under test), the
// frame comparison, and a float's little-endian bytes computed here (memcpy), not by a codec.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

#include "ddmr/can/frame.hpp"

namespace ddmr::simtest {

inline can::CanFrame raw(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
    can::CanFrame f;
    f.id = id;
    f.dlc = static_cast<std::uint8_t>(bytes.size());
    int i = 0;
    for (auto b : bytes) f.data[i++] = b;
    return f;
}

inline can::CanFrame rtr(std::uint32_t id, std::uint8_t dlc) {
    can::CanFrame f;
    f.id = id;
    f.dlc = dlc;
    f.rtr = true;
    return f;
}

// IEEE-754 single, little-endian, by memcpy.
inline std::array<std::uint8_t, 4> le(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, sizeof u);
    return {static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(u >> 8), static_cast<std::uint8_t>(u >> 16),
            static_cast<std::uint8_t>(u >> 24)};
}
inline can::CanFrame two_floats(std::uint32_t id, float a, float b) {
    const auto x = le(a), y = le(b);
    return raw(id, {x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3]});
}

inline std::string hex(const can::CanFrame& f) {
    char b[64];
    int n = std::snprintf(b, sizeof b, "%03X%s%s#", f.id, f.extended ? "x" : "", f.rtr ? "R" : "");
    for (int i = 0; i < f.dlc && !f.rtr; ++i)
        n += std::snprintf(b + n, sizeof b - static_cast<std::size_t>(n), "%02X", f.data[i]);
    if (f.rtr) std::snprintf(b + n, sizeof b - static_cast<std::size_t>(n), "%d", f.dlc);
    return b;
}

// id, dlc, flags and the DLC bytes equal.
inline ::testing::AssertionResult same_frame(const can::CanFrame& got, const can::CanFrame& want) {
    bool eq = got.id == want.id && got.dlc == want.dlc && got.extended == want.extended && got.rtr == want.rtr;
    for (int i = 0; eq && !want.rtr && i < want.dlc; ++i) eq = got.data[i] == want.data[i];
    if (eq) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "got " << hex(got) << ", want " << hex(want);
}

}  // namespace ddmr::simtest
