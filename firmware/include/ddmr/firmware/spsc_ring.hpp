// ddmr/firmware/spsc_ring.hpp — lock-free single-producer / single-consumer ring of fixed capacity.
//
// The cycle (producer) pushes fixed-size records; a writer thread (consumer) pops them. push()
// never blocks: on a full ring it returns false and the caller counts the drop. Capacity is a
// compile-time power of two; storage is inside the object (allocate the ring once, before the
// first cycle). Wait-free, O(1), no allocation; std::atomic with acquire/release only.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace ddmr::fw {

template <typename T, std::size_t N>
class SpscRing {
    static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");
    static_assert(std::atomic<std::size_t>::is_always_lock_free, "ring indices must be lock-free");

public:
    static constexpr std::size_t capacity = N;

    bool push(const T& v) noexcept {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        const std::size_t tail = tail_.load(std::memory_order_acquire);
        if (head - tail >= N) return false;
        buf_[head & (N - 1)] = v;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    bool pop(T& out) noexcept {
        const std::size_t tail = tail_.load(std::memory_order_relaxed);
        const std::size_t head = head_.load(std::memory_order_acquire);
        if (tail == head) return false;
        out = buf_[tail & (N - 1)];
        tail_.store(tail + 1, std::memory_order_release);
        return true;
    }

    std::size_t size() const noexcept {
        return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
    }
    std::size_t free_slots() const noexcept { return N - size(); }

private:
    alignas(64) std::atomic<std::size_t> head_{0};
    alignas(64) std::atomic<std::size_t> tail_{0};
    std::array<T, N> buf_{};
};

}  // namespace ddmr::fw
