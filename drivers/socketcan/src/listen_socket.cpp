// socketcan::ListenSocket (ddmr/socketcan/listen_socket.hpp).
#include "ddmr/socketcan/listen_socket.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/socketcan/error_frame.hpp"

namespace ddmr::socketcan {

ListenSocket::ListenSocket(const std::string& iface) {
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd_ < 0) throw SocketCanError(iface + ": CAN socket: " + std::strerror(errno));
    struct ifreq ifr {};
    std::snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface.c_str());
    if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
        const int e = errno;
        ::close(fd_);
        throw SocketCanError(iface + ": no such CAN interface (" + std::strerror(e) + ")");
    }
    const can_err_mask_t err = CAN_ERR_MASK;
    ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err, sizeof err);
    const int one = 1;
    if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0 ||
        ::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) {
        const int e = errno;
        ::close(fd_);
        throw SocketCanError(iface + ": cannot enable receive timestamps / drop counts (" + std::strerror(e) + ")");
    }
    struct sockaddr_can a {};
    a.can_family = AF_CAN;
    a.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd_, reinterpret_cast<struct sockaddr*>(&a), sizeof a) < 0) {
        const int e = errno;
        ::close(fd_);
        throw SocketCanError(iface + ": bind: " + std::strerror(e));
    }
}

ListenSocket::~ListenSocket() { ::close(fd_); }

std::int64_t ListenSocket::now_ns() { return linux_clock::monotonic_now_ns(); }

can::ListenResult ListenSocket::next(std::int64_t deadline_ns, can::CanFrame& out) {
    for (;;) {
        struct can_frame k {};
        struct iovec iov {
            &k, sizeof k
        };
        alignas(struct cmsghdr) char control[kRxControlBytes];
        struct msghdr msg {};
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control;
        msg.msg_controllen = sizeof control;
        const ssize_t n = ::recvmsg(fd_, &msg, 0);
        if (n == static_cast<ssize_t>(sizeof k)) {
            const RxControl rc = parse_rx_control(msg);
            if (rc.has_overflow) dropped_ = rc.overflow_total;
            if ((k.can_id & CAN_ERR_FLAG) != 0) {
                state_ = apply_error_frame(k, state_, counters_);
                const ErrorFrameInfo info = decode_error_frame(k);
                if (info.counters_present) {
                    tec_ = info.tx_error_count;
                    rec_ = info.rx_error_count;
                }
                return can::ListenResult::error_frame;
            }
            out = from_kernel_frame(k);
            out.timestamp_ns = stamp(rc);
            return can::ListenResult::frame;
        }
        const std::int64_t now = now_ns();
        if (now >= deadline_ns) return can::ListenResult::none;
        struct pollfd p {
            fd_, POLLIN, 0
        };
        const std::int64_t wait = std::min<std::int64_t>(deadline_ns - now, 1'000'000'000);
        struct timespec ts {
            0, static_cast<long>(wait)
        };
        if (wait >= 1'000'000'000) ts = {1, 0};
        ::ppoll(&p, 1, &ts, nullptr);
    }
}

std::int64_t ListenSocket::stamp(const RxControl& rc) {
    const std::int64_t now = now_ns();
    if (!rc.has_timestamp) return now;
    if (!have_offset_ || now - offset_at_ns_ > 100'000'000) {
        const std::int64_t rt = linux_clock::realtime_now_ns();
        const std::int64_t m2 = now_ns();
        offset_ns_ = offset_filter_.update(now, rt, m2);
        offset_at_ns_ = m2;
        have_offset_ = true;
    }
    const std::int64_t t = rc.timestamp_realtime_ns - offset_ns_;
    return t < now ? t : now;
}

}  // namespace ddmr::socketcan
