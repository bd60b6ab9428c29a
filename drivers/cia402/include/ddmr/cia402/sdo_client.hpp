// ddmr/cia402/sdo_client.hpp — one expedited SDO transfer at a time, as a steppable machine.
//
// The client does no I/O and never blocks: begin_*() returns the request frame for the caller
// to send; the caller feeds every received frame to on_frame() and calls poll() with the time.
// poll() returns a frame to send when the attempt timed out (the repeated request, or, after
// the last retry, an abort 0x05040000 to the server) and the transfer ends as timed_out.
// An abort from the server ends the transfer at once (no retry: it is an answer). A response
// whose index/sub-index differ from the request is not this transfer's and is ignored
// (on_frame() returns false); an upload response of a size other than the expected one ends
// the transfer as aborted with 0x06070010 (local, `local_abort()` true).
// O(1) per call, no allocation; used at start-up by Cia402WheelDrives.
#pragma once

#include <cstdint>

#include "ddmr/cia402/protocol.hpp"

namespace ddmr::cia402 {

class SdoClient {
public:
    enum class Status : std::uint8_t { idle, busy, done, aborted, timed_out };

    // `timeout_ns` per attempt; `retries` extra attempts after a timeout.
    void configure(std::int64_t timeout_ns, int retries) noexcept {
        timeout_ns_ = timeout_ns;
        retries_ = retries;
    }

    CanFrame begin_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                            std::uint8_t size, std::int64_t now_ns) noexcept;
    // `expected_size` 1..4, or 0 to accept any size.
    CanFrame begin_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t expected_size,
                          std::int64_t now_ns) noexcept;

    // True if `f` was this transfer's response (consumed).
    bool on_frame(const CanFrame& f) noexcept;
    // True if `out` must be sent (retry or final abort).
    bool poll(std::int64_t now_ns, CanFrame& out) noexcept;

    Status status() const noexcept { return status_; }
    bool busy() const noexcept { return status_ == Status::busy; }
    std::uint32_t value() const noexcept { return value_; }           // upload result
    std::uint8_t value_size() const noexcept { return value_size_; }  // 0 = not indicated
    std::uint32_t abort_code() const noexcept { return abort_code_; }
    bool local_abort() const noexcept { return local_abort_; }
    int attempts() const noexcept { return attempts_; }
    void reset() noexcept { status_ = Status::idle; }

private:
    CanFrame request_{};
    std::int64_t timeout_ns_ = 100'000'000;
    std::int64_t deadline_ns_ = 0;
    int retries_ = 2;
    int attempts_ = 0;
    std::uint8_t node_ = 0;
    std::uint16_t index_ = 0;
    std::uint8_t sub_ = 0;
    bool upload_ = false;
    std::uint8_t expected_size_ = 0;
    Status status_ = Status::idle;
    std::uint32_t value_ = 0;
    std::uint8_t value_size_ = 0;
    std::uint32_t abort_code_ = 0;
    bool local_abort_ = false;
};

}  // namespace ddmr::cia402
