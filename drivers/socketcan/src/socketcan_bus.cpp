#include "ddmr/socketcan/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/socketcan/error_frame.hpp"

namespace ddmr::socketcan {

namespace {

std::string errno_text(int e) { return std::string(std::strerror(e)); }

std::string hex(std::uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%X", v);
    return b;
}

// Closes the fd if construction fails half way.
struct FdGuard {
    int fd;
    ~FdGuard() {
        if (fd >= 0) ::close(fd);
    }
    int release() {
        const int f = fd;
        fd = -1;
        return f;
    }
};

}  // namespace

bool to_kernel_frame(const can::CanFrame& in, struct can_frame& out) noexcept {
    if (in.dlc > 8) return false;
    if (in.extended ? in.id > CAN_EFF_MASK : in.id > CAN_SFF_MASK) return false;
    struct can_frame k {};
    k.can_id = in.id | (in.extended ? CAN_EFF_FLAG : 0u) | (in.rtr ? CAN_RTR_FLAG : 0u);
    k.can_dlc = in.dlc;
    if (!in.rtr) std::memcpy(k.data, in.data, in.dlc);
    out = k;
    return true;
}

can::CanFrame from_kernel_frame(const struct can_frame& in) noexcept {
    can::CanFrame f;
    f.extended = (in.can_id & CAN_EFF_FLAG) != 0;
    f.rtr = (in.can_id & CAN_RTR_FLAG) != 0;
    f.id = in.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    f.dlc = in.can_dlc > 8 ? 8 : in.can_dlc;
    if (!f.rtr) std::memcpy(f.data, in.data, f.dlc);
    return f;
}

RxControl parse_rx_control(const struct msghdr& msg) noexcept {
    RxControl r;
    // CMSG_NXTHDR takes a non-const msghdr in glibc; it does not modify it.
    auto* m = const_cast<struct msghdr*>(&msg);
    for (cmsghdr* c = CMSG_FIRSTHDR(m); c != nullptr; c = CMSG_NXTHDR(m, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
        if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
            timespec ts;
            std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
            r.has_timestamp = true;
            r.timestamp_realtime_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
        } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
            std::uint32_t n;
            std::memcpy(&n, CMSG_DATA(c), sizeof n);
            r.has_overflow = true;
            r.overflow_total = n;
        }
    }
    return r;
}

SocketCanBus::SocketCanBus(const std::string& interface, std::span<const std::uint32_t> rx_ids, RxTimestamps timestamps)
    : interface_(interface) {
    for (std::size_t i = 0; i < can::kBatchFrames; ++i) {
        rx_iov_[i] = iovec{&rx_[i].frame, sizeof(struct can_frame)};
        rx_msg_[i] = mmsghdr{};
        rx_msg_[i].msg_hdr.msg_iov = &rx_iov_[i];
        rx_msg_[i].msg_hdr.msg_iovlen = 1;
        tx_iov_[i] = iovec{&tx_[i], sizeof(struct can_frame)};
        tx_msg_[i] = mmsghdr{};
        tx_msg_[i].msg_hdr.msg_iov = &tx_iov_[i];
        tx_msg_[i].msg_hdr.msg_iovlen = 1;
    }
    const std::string& n = interface_;
    if (n.empty() || n.size() >= IFNAMSIZ)
        throw SocketCanError("'" + n + "': invalid CAN interface name (1 to " + std::to_string(IFNAMSIZ - 1) +
                             " characters)");

    FdGuard g{::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW)};
    if (g.fd < 0) {
        const int e = errno;
        if (e == EAFNOSUPPORT)
            throw SocketCanError(n + ": AF_CAN not supported by this kernel (" + errno_text(e) +
                                 "); load the can and can_raw modules, or run inside the User-Mode Linux test VM");
        if (e == EPROTONOSUPPORT)
            throw SocketCanError(n + ": CAN_RAW not supported by this kernel (" + errno_text(e) +
                                 "); load the can_raw module");
        throw SocketCanError(n + ": cannot create a CAN socket (" + errno_text(e) + ")");
    }

    ifreq ifr{};
    std::memcpy(ifr.ifr_name, n.c_str(), n.size() + 1);
    if (::ioctl(g.fd, SIOCGIFINDEX, &ifr) < 0) {
        const int e = errno;
        if (e == ENODEV) throw SocketCanError(n + ": no such CAN interface (" + errno_text(e) + ")");
        throw SocketCanError(n + ": cannot look up the interface (" + errno_text(e) + ")");
    }
    const int ifindex = ifr.ifr_ifindex;

    ifreq hw{};
    std::memcpy(hw.ifr_name, n.c_str(), n.size() + 1);
    if (::ioctl(g.fd, SIOCGIFHWADDR, &hw) == 0 && hw.ifr_hwaddr.sa_family != ARPHRD_CAN)
        throw SocketCanError(n + ": not a CAN interface (link type " + std::to_string(hw.ifr_hwaddr.sa_family) + ")");

    ifreq fl{};
    std::memcpy(fl.ifr_name, n.c_str(), n.size() + 1);
    if (::ioctl(g.fd, SIOCGIFFLAGS, &fl) == 0 && (fl.ifr_flags & IFF_UP) == 0)
        throw SocketCanError(n + ": interface is down (ip link set " + n + " up)");

    std::vector<can_filter> filters;
    filters.reserve(rx_ids.size());
    for (const std::uint32_t id : rx_ids) {
        const bool ext = (id & kExtendedId) != 0;
        const std::uint32_t raw = id & ~kExtendedId;
        if (ext ? raw > CAN_EFF_MASK : raw > CAN_SFF_MASK)
            throw SocketCanError(n + ": receive filter id " + hex(raw) + " out of range");
        can_filter f{};
        // Match the id, the frame format (EFF flag) and data frames only (RTR flag clear).
        f.can_id = raw | (ext ? CAN_EFF_FLAG : 0u);
        f.can_mask = (ext ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
        filters.push_back(f);
    }
    if (filters.size() > CAN_RAW_FILTER_MAX)
        throw SocketCanError(n + ": too many receive filters (" + std::to_string(filters.size()) + ")");
    if (::setsockopt(g.fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.empty() ? nullptr : filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0)
        throw SocketCanError(n + ": cannot set receive filters (" + errno_text(errno) + ")");

    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if (::setsockopt(g.fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
        throw SocketCanError(n + ": cannot enable error frames (" + errno_text(errno) + ")");

    const int one = 1;
    if (timestamps == RxTimestamps::kernel && ::setsockopt(g.fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0)
        throw SocketCanError(n + ": cannot enable receive timestamps (" + errno_text(errno) + ")");
    if (::setsockopt(g.fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        throw SocketCanError(n + ": cannot enable the dropped-frame count (" + errno_text(errno) + ")");

    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (::bind(g.fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0)
        throw SocketCanError(n + ": cannot bind the CAN socket (" + errno_text(errno) + ")");

    fd_ = g.release();
}

SocketCanBus::~SocketCanBus() {
    if (fd_ >= 0) ::close(fd_);
}

can::SendResult SocketCanBus::send(const can::CanFrame& frame) noexcept {
    struct can_frame k;
    if (!to_kernel_frame(frame, k)) {
        ++counters_.tx_errors;
        return can::SendResult::error;
    }
    const ssize_t n = ::send(fd_, &k, sizeof k, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof k)) {
        ++counters_.tx_frames;
        return can::SendResult::ok;
    }
    const int e = n < 0 ? errno : EMSGSIZE;  // a short write: the frame did not go out whole
    return count_send_errno(e) ? can::SendResult::queue_full : can::SendResult::error;
}

bool SocketCanBus::count_send_errno(int e) noexcept {
    if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK) {
        ++counters_.tx_queue_full;
        return true;
    }
    if (e == ENETDOWN) state_ = can::LinkState::down;
    ++counters_.tx_errors;
    return false;
}

std::size_t SocketCanBus::send_batch(const can::CanFrame* frames, std::size_t n) noexcept {
    std::size_t sent = 0;
    std::size_t i = 0;
    // Bounded: every pass either sends at least one frame or skips the refused one.
    while (i < n) {
        // Convert the next run of sendable frames (an unsendable one is refused on its own).
        std::size_t m = 0;
        while (i + m < n && m < can::kBatchFrames && to_kernel_frame(frames[i + m], tx_[m])) ++m;
        if (m == 0) {
            ++counters_.tx_errors;  // dlc / id out of range, as send() counts it
            ++i;
            continue;
        }
        int r = ::sendmmsg(fd_, tx_msg_, static_cast<unsigned>(m), MSG_DONTWAIT);
        if (r < 0 && errno == EINTR) r = ::sendmmsg(fd_, tx_msg_, static_cast<unsigned>(m), MSG_DONTWAIT);
        if (r > 0) {
            counters_.tx_frames += static_cast<std::uint64_t>(r);
            sent += static_cast<std::size_t>(r);
            i += static_cast<std::size_t>(r);
            continue;  // a partial batch: the next pass meets the refused frame's errno
        }
        count_send_errno(r < 0 ? errno : EMSGSIZE);  // frames[i] refused: skipped, the rest go on
        ++i;
    }
    return sent;
}

// The realtime → monotonic offset of the kernel stamps, read (two clock_gettime) at the first
// stamped frame of a receive call and used for the rest of it.
struct SocketCanBus::StampOffset {
    bool have = false;
    std::int64_t mono_now = 0;
    std::int64_t offset = 0;  // CLOCK_REALTIME - CLOCK_MONOTONIC
};

std::int64_t RealtimeOffsetFilter::update(std::int64_t mono1_ns, std::int64_t realtime_ns,
                                          std::int64_t mono2_ns) noexcept {
    const std::int64_t gap = mono2_ns - mono1_ns;
    if (min_gap_ns_ < 0 || gap < min_gap_ns_) min_gap_ns_ = gap;
    const std::int64_t offset = realtime_ns - (mono1_ns + gap / 2);
    if (gap <= 2 * min_gap_ns_ + kSlackNs) {
        good_offset_ = offset;
        good_mono_ns_ = mono2_ns;
        have_good_ = true;
        return offset;
    }
    if (have_good_ && mono2_ns - good_mono_ns_ <= kMaxReuseNs) {
        ++reused_;
        return good_offset_;
    }
    return offset;  // nothing tight recently: the loose reading is the best there is
}

SocketCanBus::StampOffset SocketCanBus::stamp_offset() noexcept {
    const std::int64_t m1 = linux_clock::monotonic_now_ns();
    const std::int64_t rt = linux_clock::realtime_now_ns();
    const std::int64_t m2 = linux_clock::monotonic_now_ns();
    StampOffset o;
    o.have = true;
    o.mono_now = m2;
    o.offset = offset_filter_.update(m1, rt, m2);
    counters_.rx_stamp_offset_reused = offset_filter_.reused();
    return o;
}

can::RecvResult SocketCanBus::accept(const struct can_frame& k, const struct msghdr& msg, StampOffset& off,
                                     can::CanFrame& out) noexcept {
    const RxControl rc = parse_rx_control(msg);
    if (rc.has_overflow) counters_.rx_overflow = rc.overflow_total;

    if ((k.can_id & CAN_ERR_FLAG) != 0) {
        const ErrorFrameInfo info = decode_error_frame(k);
        count_error_frame(info, counters_);
        state_ = next_link_state(state_, info);
        if (info.counters_present) {
            tec_ = info.tx_error_count;
            rec_ = info.rx_error_count;
        }
        return can::RecvResult::error_frame;
    }

    out = from_kernel_frame(k);
    if (rc.has_timestamp) {
        // realtime → monotonic: shift by the current offset between the two clocks. The frame
        // was received before now: a stamp that comes out later (the realtime clock was slewed
        // or stepped since) is clamped to now.
        if (!off.have) {
            off = stamp_offset();
        }
        const std::int64_t stamp = rc.timestamp_realtime_ns - off.offset;
        out.timestamp_ns = stamp < off.mono_now ? stamp : off.mono_now;
    }
    ++counters_.rx_frames;
    if (state_ == can::LinkState::down) state_ = can::LinkState::error_active;
    return can::RecvResult::frame;
}

can::RecvResult SocketCanBus::receive(can::CanFrame& out) noexcept {
    struct can_frame k {};
    iovec iov{&k, sizeof k};
    alignas(cmsghdr) unsigned char control[kRxControlBytes];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;

    ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0 && errno == EINTR) n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return can::RecvResult::empty;
        if (errno == ENETDOWN) state_ = can::LinkState::down;
        return can::RecvResult::error;
    }
    if (n != static_cast<ssize_t>(sizeof k)) return can::RecvResult::error;  // not a classical frame
    StampOffset off;
    return accept(k, msg, off, out);
}

std::size_t SocketCanBus::receive_batch(can::CanFrame* out, std::size_t max, can::RecvResult& end) noexcept {
    std::size_t frames = 0;
    std::size_t taken = 0;
    StampOffset off;
    while (taken < max) {  // bounded: each pass takes at least one message or returns
        const std::size_t ask = max - taken < can::kBatchFrames ? max - taken : can::kBatchFrames;
        for (std::size_t i = 0; i < ask; ++i) {
            rx_msg_[i].msg_hdr.msg_control = rx_[i].control;
            rx_msg_[i].msg_hdr.msg_controllen = sizeof rx_[i].control;
            rx_msg_[i].msg_hdr.msg_flags = 0;
            rx_msg_[i].msg_len = 0;
        }
        int r = ::recvmmsg(fd_, rx_msg_, static_cast<unsigned>(ask), MSG_DONTWAIT, nullptr);
        if (r < 0 && errno == EINTR) r = ::recvmmsg(fd_, rx_msg_, static_cast<unsigned>(ask), MSG_DONTWAIT, nullptr);
        if (r < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
                end = can::RecvResult::empty;
            } else {
                if (errno == ENETDOWN) state_ = can::LinkState::down;
                end = can::RecvResult::error;
            }
            return frames;
        }
        bool malformed = false;
        for (int i = 0; i < r; ++i) {
            if (rx_msg_[i].msg_len != sizeof(struct can_frame)) {  // not a classical frame: skipped,
                malformed = true;                                  // the batch's others still count
                continue;
            }
            if (accept(rx_[i].frame, rx_msg_[i].msg_hdr, off, out[frames]) == can::RecvResult::frame) ++frames;
        }
        taken += static_cast<std::size_t>(r);
        if (malformed || static_cast<std::size_t>(r) < ask) {  // reported as receive() would / ran dry
            end = malformed ? can::RecvResult::error : can::RecvResult::empty;
            return frames;
        }
    }
    end = can::RecvResult::frame;
    return frames;
}

}  // namespace ddmr::socketcan
