// Test helpers: hand-written frames and frame comparison (bytes written out, never produced by
// the code under test).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <string>

#include "ddmr/can/frame.hpp"

namespace ddmr::test {

inline can::CanFrame raw(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, std::int64_t ts_ns = 0) {
    can::CanFrame f;
    f.id = id;
    f.dlc = static_cast<std::uint8_t>(bytes.size());
    int i = 0;
    for (auto b : bytes) f.data[i++] = b;
    f.timestamp_ns = ts_ns;
    return f;
}

inline can::CanFrame rtr(std::uint32_t id, std::uint8_t dlc) {
    can::CanFrame f;
    f.id = id;
    f.dlc = dlc;
    f.rtr = true;
    return f;
}

inline std::string hex(const can::CanFrame& f) {
    char b[64];
    int n = std::snprintf(b, sizeof b, "%03X%s%s#", f.id, f.extended ? "x" : "", f.rtr ? "R" : "");
    for (int i = 0; i < f.dlc && !f.rtr; ++i) n += std::snprintf(b + n, sizeof b - n, "%02X", f.data[i]);
    if (f.rtr) std::snprintf(b + n, sizeof b - n, "%d", f.dlc);
    return b;
}

// id, dlc, flags and the DLC bytes equal (bytes past the DLC are not compared).
inline ::testing::AssertionResult same_frame(const can::CanFrame& got, const can::CanFrame& want) {
    bool eq = got.id == want.id && got.dlc == want.dlc && got.extended == want.extended && got.rtr == want.rtr;
    for (int i = 0; eq && !want.rtr && i < want.dlc; ++i) eq = got.data[i] == want.data[i];
    if (eq) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "got " << hex(got) << ", want " << hex(want);
}

}  // namespace ddmr::test
