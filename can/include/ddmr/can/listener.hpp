// ddmr/can/listener.hpp — a receive-only view of a whole bus: what the preflight (`ddmr check`)
// listens with. It has no send path at all, so a listen phase cannot transmit.
//
// drivers/socketcan implements it on a raw socket with no filter (socketcan::ListenSocket: every
// data frame, every error frame, kernel receive times); the tests implement it over scripted
// frames and a manual clock. Start-up and preflight use only: it may block (until a deadline).
#pragma once

#include <cstdint>

#include "ddmr/can/bus.hpp"
#include "ddmr/can/frame.hpp"

namespace ddmr::can {

enum class ListenResult : std::uint8_t {
    none,         // the deadline passed with nothing received
    frame,        // a data frame, in `out`, its timestamp_ns the arrival time on now_ns()'s base
    error_frame,  // an error frame: decoded into counters(), state(), tec() / rec()
};

class CanListener {
public:
    virtual ~CanListener() = default;
    // Waits at most until `deadline_ns` (now_ns()'s time base) for one message; a deadline in the
    // past returns what is already queued, or none.
    virtual ListenResult next(std::int64_t deadline_ns, CanFrame& out) = 0;
    // [ns] the listener's clock (CLOCK_MONOTONIC on Linux): the base of deadlines and stamps.
    virtual std::int64_t now_ns() = 0;
    virtual LinkState state() const = 0;
    virtual const BusCounters& counters() const = 0;
    // The controller's transmit / receive error counters from the last error frame that carried
    // them; -1 while none did.
    virtual int tec() const = 0;
    virtual int rec() const = 0;
    // Frames lost because the listener's queue was full, since it was opened.
    virtual std::uint32_t dropped() const = 0;
};

}  // namespace ddmr::can
