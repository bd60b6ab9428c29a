// ddmr/socketcan/listen_socket.hpp — can::CanListener on a raw SocketCAN socket: no receive
// filter (every data frame of the bus) and every error frame, for the preflight (`ddmr check`).
//
// Each frame is dated by the kernel when it arrived (SO_TIMESTAMPNS, converted to
// CLOCK_MONOTONIC), not when this process read it: a loaded host reads in batches, which would
// squeeze the heartbeat gaps and delay the host-loss reports. The socket's queue keeps the
// system's size (an 8 MiB queue made a loaded User-Mode Linux guest stall the check past the
// drives' 0.3 s heartbeat consumer); frames it lost are counted (SO_RXQ_OVFL) and reported by
// dropped(). Construction throws SocketCanError naming the interface; next() never throws.
#pragma once

#include <cstdint>
#include <string>

#include "ddmr/can/listener.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"

namespace ddmr::socketcan {

class ListenSocket : public can::CanListener {
public:
    explicit ListenSocket(const std::string& iface);
    ~ListenSocket() override;
    ListenSocket(const ListenSocket&) = delete;
    ListenSocket& operator=(const ListenSocket&) = delete;

    // Polls until `deadline_ns` in steps of at most 1 s (ppoll with a nanosecond timeout: a
    // caller's loop keeps its rate).
    can::ListenResult next(std::int64_t deadline_ns, can::CanFrame& out) override;
    std::int64_t now_ns() override;
    can::LinkState state() const override { return state_; }
    const can::BusCounters& counters() const override { return counters_; }
    int tec() const override { return tec_; }
    int rec() const override { return rec_; }
    std::uint32_t dropped() const override { return dropped_; }

private:
    // The kernel's arrival time on CLOCK_MONOTONIC, never later than now; the read time where the
    // kernel gave none. The clocks' offset is read again every 100 ms, not per frame (a clock
    // read is a system call inside User-Mode Linux; NTP slews the offset by < 0.05 ms in that time).
    std::int64_t stamp(const RxControl& rc);

    int fd_ = -1;
    std::uint32_t dropped_ = 0;
    RealtimeOffsetFilter offset_filter_;
    bool have_offset_ = false;
    std::int64_t offset_ns_ = 0, offset_at_ns_ = 0;  // [ns] CLOCK_REALTIME - CLOCK_MONOTONIC, and when read
    can::LinkState state_ = can::LinkState::error_active;
    can::BusCounters counters_{};
    int tec_ = -1, rec_ = -1;
};

}  // namespace ddmr::socketcan
