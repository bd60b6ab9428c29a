// tests/support/can_frame_text.hpp — a CAN frame from candump/cansend text ("601#2F60600003000000",
// "123#R" for a remote frame; more than 3 hex digits before '#' = 29-bit id), so tests state the
// expected frames exactly as the protocol documents print them.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

#include "ddmr/can/frame.hpp"

namespace ddmr::test {

inline can::CanFrame frame_from_text(const std::string& s) {
    can::CanFrame f;
    const auto hash = s.find('#');
    f.id = static_cast<std::uint32_t>(std::strtoul(s.substr(0, hash).c_str(), nullptr, 16));
    f.extended = hash > 3;
    const std::string data = s.substr(hash + 1);
    if (data == "R") {
        f.rtr = true;
        return f;
    }
    f.dlc = static_cast<std::uint8_t>(data.size() / 2);
    for (std::size_t i = 0; i < f.dlc; ++i)
        f.data[i] = static_cast<std::uint8_t>(std::strtoul(data.substr(2 * i, 2).c_str(), nullptr, 16));
    return f;
}

}  // namespace ddmr::test
