// ddmr/socketcan/socketcan_bus.hpp — can::CanBus on a raw Linux SocketCAN socket.
//
// One SocketCanBus owns one CAN_RAW socket bound to one interface (vcan0, can0, ...):
//   - kernel receive filters (CAN_RAW_FILTER) for exactly the identifiers given, so the cycle
//     never sees traffic it does not want (a filter list that is empty receives no data frame);
//   - error frames enabled (CAN_RAW_ERR_FILTER = all classes) and decoded by
//     apply_error_frame() into counters() and link_state(); receive() reports them as
//     RecvResult::error_frame;
//   - SO_RXQ_OVFL: the kernel's count of frames dropped because the socket queue was full is
//     copied into counters().rx_overflow (a running total since the socket was opened). Each
//     frame carries the count as it was when that frame was queued, so drops become visible
//     with the next frame received after them (checked over vcan in tests/socketcan/vcan_test);
//   - SO_TIMESTAMPNS: every received frame carries the kernel's receive time, converted from
//     CLOCK_REALTIME to CLOCK_MONOTONIC (the cycle's time base, hal::Clock) at receive() with the
//     offset between the two clocks at that moment, and never later than that moment. The offset
//     is read monotonic / realtime / monotonic; a reading whose gap shows the thread was
//     preempted in between is replaced by the last tight one (counted in rx_stamp_offset_reused):
//     unguarded, such readings misdated frames by up to 3 ms inside User-Mode Linux. Error left:
//     how far the realtime clock moved against the monotonic one while the frame was queued (µs
//     under NTP slewing; a realtime step shows in full);
//   - non-blocking: send() and receive() never wait. send() reports ENOBUFS / EAGAIN (the
//     interface's TX queue is full) as SendResult::queue_full and counts it.
//
// Cost: send() is one send(2); receive() is one recvmsg(2) with a fixed control buffer plus three
// clock_gettime (vDSO) for the timestamp conversion. send_batch() is one sendmmsg(2) for up to
// kBatchFrames frames (more only when a frame is refused); receive_batch() one recvmmsg(2) per
// kBatchFrames messages plus three clock_gettime once per call, not per frame. That matters
// where a system call is expensive: inside User-Mode Linux (the CI's CAN stack) every call,
// clock_gettime included (no vDSO), costs 50-150 us. No allocation, no exception, no lock: all
// may be called from the cycle. Not thread-safe (one owner thread).
//
// Construction is start-up only: it allocates and throws SocketCanError with a message naming
// the interface and the errno text, e.g.
//   "vcan0: no such CAN interface (No such device)"
//   "vcan0: AF_CAN not supported by this kernel (Address family not supported by protocol); ..."
// The link itself (bitrate, restart-ms) is configured apart, by CanLinkControl, before the
// socket is opened.
#pragma once

#include <linux/can.h>
#include <sys/socket.h>

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "ddmr/can/bus.hpp"
#include "ddmr/can/frame.hpp"

namespace ddmr::socketcan {

class SocketCanError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// An identifier in a receive-filter list: 11-bit by default; OR kExtendedId for a 29-bit one.
inline constexpr std::uint32_t kExtendedId = 0x80000000u;  // == CAN_EFF_FLAG

// Whether received frames carry the kernel's receive time (SO_TIMESTAMPNS). A peer that never
// looks at timestamp_ns (the simulated drives) saves the clock reads of the conversion.
enum class RxTimestamps : std::uint8_t { kernel, none };

// Size of the fixed control buffer receive() hands to recvmsg.
inline constexpr std::size_t kRxControlBytes = CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(std::uint32_t));

// The offset CLOCK_REALTIME − CLOCK_MONOTONIC from three reads, monotonic / realtime / monotonic:
// the realtime read lies between the two others, so the midpoint's error is at most half their
// gap. A gap far above the smallest one seen (more than twice it + 20 µs) means the thread was
// preempted between the reads (a higher-priority thread, an interrupt: up to 3 ms inside
// User-Mode Linux, where each read is a system call); such a reading would misdate every frame
// of the call by up to the gap, so the last tight offset is returned instead, if it is at most
// 1 s old (NTP slews the offset by < 0.5 ms/s). Pure: tested with hand-made readings.
class RealtimeOffsetFilter {
public:
    static constexpr std::int64_t kSlackNs = 20'000;            // [ns]
    static constexpr std::int64_t kMaxReuseNs = 1'000'000'000;  // [ns]
    std::int64_t update(std::int64_t mono1_ns, std::int64_t realtime_ns, std::int64_t mono2_ns) noexcept;
    std::uint64_t reused() const noexcept { return reused_; }  // readings replaced by the last tight one

private:
    std::int64_t min_gap_ns_ = -1;
    std::int64_t good_offset_ = 0;
    std::int64_t good_mono_ns_ = 0;
    bool have_good_ = false;
    std::uint64_t reused_ = 0;
};

class SocketCanBus final : public can::CanBus {
public:
    // Opens a raw CAN socket on `interface` that receives data frames with exactly the
    // identifiers in `rx_ids` (and all error frames). Throws SocketCanError.
    SocketCanBus(const std::string& interface, std::span<const std::uint32_t> rx_ids,
                 RxTimestamps timestamps = RxTimestamps::kernel);
    ~SocketCanBus() override;
    SocketCanBus(const SocketCanBus&) = delete;
    SocketCanBus& operator=(const SocketCanBus&) = delete;

    can::SendResult send(const can::CanFrame& frame) noexcept override;
    can::RecvResult receive(can::CanFrame& out) noexcept override;
    std::size_t send_batch(const can::CanFrame* frames, std::size_t n) noexcept override;
    std::size_t receive_batch(can::CanFrame* out, std::size_t max, can::RecvResult& end) noexcept override;
    can::LinkState link_state() const noexcept override { return state_; }
    const can::BusCounters& counters() const noexcept override { return counters_; }

    // The controller was restarted from outside (CanLinkControl::restart()): back to error_active.
    void note_restarted() noexcept { state_ = can::LinkState::error_active; }
    // Last TX / RX error counters reported with an error frame (CAN_ERR_CNT), 0 if never.
    std::uint8_t tx_error_count() const noexcept { return tec_; }
    std::uint8_t rx_error_count() const noexcept { return rec_; }
    // For poll(2) by a caller that wants to wait for traffic outside the cycle.
    int fd() const noexcept { return fd_; }
    const std::string& interface() const noexcept { return interface_; }

private:
    // One received message: a data frame (stored in out, stamped with `rt_to_mono`, computed at
    // most once per call) or an error frame (counted).
    struct StampOffset;
    can::RecvResult accept(const struct can_frame& k, const struct msghdr& msg, StampOffset& off,
                           can::CanFrame& out) noexcept;
    bool count_send_errno(int e) noexcept;  // a refused frame: counted; true if the link is down
    StampOffset stamp_offset() noexcept;    // realtime → monotonic, guarded against preemption

    std::string interface_;
    int fd_ = -1;
    RealtimeOffsetFilter offset_filter_;
    // recvmmsg / sendmmsg buffers, sized once (no allocation in the cycle).
    struct RxSlot {
        struct can_frame frame;
        alignas(cmsghdr) unsigned char control[kRxControlBytes];
    };
    RxSlot rx_[can::kBatchFrames];
    struct iovec rx_iov_[can::kBatchFrames];
    struct mmsghdr rx_msg_[can::kBatchFrames];
    struct can_frame tx_[can::kBatchFrames];
    struct iovec tx_iov_[can::kBatchFrames];
    struct mmsghdr tx_msg_[can::kBatchFrames];
    can::LinkState state_ = can::LinkState::error_active;
    can::BusCounters counters_{};
    std::uint8_t tec_ = 0;
    std::uint8_t rec_ = 0;
};

// ---- pure helpers at the socket edge (unit-tested without a kernel) ----

// CanFrame → struct can_frame. False (and `out` untouched) for a frame the socket cannot send:
// dlc > 8, an 11-bit frame with an id above 0x7FF, a 29-bit one above 0x1FFFFFFF.
bool to_kernel_frame(const can::CanFrame& in, struct can_frame& out) noexcept;
// struct can_frame (data or remote frame, not an error frame) → CanFrame; timestamp_ns = 0.
can::CanFrame from_kernel_frame(const struct can_frame& in) noexcept;

// What recvmsg's control messages carried.
struct RxControl {
    bool has_timestamp = false;
    std::int64_t timestamp_realtime_ns = 0;  // SCM_TIMESTAMPNS [ns since the epoch]
    bool has_overflow = false;
    std::uint32_t overflow_total = 0;  // SO_RXQ_OVFL: frames dropped since socket open
};
// Walks the control messages of a received msghdr (SOL_SOCKET: SCM_TIMESTAMPNS, SO_RXQ_OVFL;
// others ignored).
RxControl parse_rx_control(const struct msghdr& msg) noexcept;

}  // namespace ddmr::socketcan
