// ddmr/firmware/live_mailbox.hpp — lock-free hand-over of live inputs from a producer thread (a
// communication thread, an interrupt) to the cycle (docs/live.md).
//
//  - LatestValue<T>: a latest-value mailbox (triple buffer). publish() and take() are wait-free:
//    each is one copy of T and one atomic exchange, whatever the other side does; the consumer
//    never spins. take() returns the newest value published since its last take() (older ones
//    are overwritten: a velocity command is only worth its newest value), never a torn one.
//  - SlotExchange<T, Slots>: large values (a path of up to kMaxLivePathPoints points) built in
//    place by the producer and handed over by an atomic state per slot, never copied. A slot is
//    free, being written (the producer's), ready (published, not yet taken) or taken (the
//    consumer's, until it releases it). The producer writes only a slot it moved from free to
//    writing, so it never writes a slot the consumer may be reading. Publishing supersedes an
//    older ready slot (frees it) unless the consumer took it first. With 3 slots the consumer
//    holds at most two (the one it follows and, within one take, the new one), so acquire()
//    fails only while the consumer is between take() and release() in the same cycle: the
//    producer retries (it is not the real-time side). take() is bounded: one pass over the slots
//    and one compare-exchange, which may fail only when the producer superseded that slot at the
//    same instant (a newer one is then ready: taken at the next cycle).
//
// Portable (32-bit atomics only: lock-free on a Cortex-M7 as on x86-64), noexcept, no allocation:
// the storage is inside the object, made before the first cycle.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace ddmr::fw {

static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "the mailboxes need lock-free 32-bit atomics");

template <typename T>
class LatestValue {
public:
    // Producer side (one thread).
    void publish(const T& v) noexcept {
        buf_[back_] = v;
        const std::uint32_t old = mid_.exchange(back_ | kFresh, std::memory_order_acq_rel);
        back_ = old & kIndex;
        published_.fetch_add(1, std::memory_order_relaxed);
    }
    // Consumer side (one thread): the newest value since the last take(), or false if none.
    bool take(T& out) noexcept {
        if ((mid_.load(std::memory_order_acquire) & kFresh) == 0) return false;
        const std::uint32_t old = mid_.exchange(front_, std::memory_order_acq_rel);
        front_ = old & kIndex;
        out = buf_[front_];
        return true;
    }
    // Values published so far (either side; diagnostics).
    std::uint32_t published() const noexcept { return published_.load(std::memory_order_relaxed); }

private:
    static constexpr std::uint32_t kIndex = 3u;
    static constexpr std::uint32_t kFresh = 4u;
    std::array<T, 3> buf_{};
    alignas(64) std::atomic<std::uint32_t> mid_{1u};
    alignas(64) std::uint32_t back_ = 0u;   // the producer's
    alignas(64) std::uint32_t front_ = 2u;  // the consumer's
    std::atomic<std::uint32_t> published_{0u};
};

template <typename T, std::size_t Slots = 3>
class SlotExchange {
    static_assert(Slots >= 3, "three slots: one followed, one ready, one being written");

public:
    static constexpr std::size_t slots = Slots;

    // Producer: a free slot to build the next value in (null: none free at this instant, retry).
    T* acquire() noexcept {
        if (writing_ < Slots) return &slot_[writing_].value;  // still ours from an earlier acquire
        for (std::size_t i = 0; i < Slots; ++i) {
            std::uint32_t expected = kFree;
            if (slot_[i].state.compare_exchange_strong(expected, kWriting, std::memory_order_acquire,
                                                       std::memory_order_relaxed)) {
                writing_ = i;
                return &slot_[i].value;
            }
        }
        return nullptr;
    }
    // Producer: hand the acquired slot over. Returns its sequence number (1, 2, ...; 0: nothing
    // acquired). An older value still ready is superseded (counted).
    std::uint32_t publish() noexcept {
        if (writing_ >= Slots) return 0;
        const std::uint32_t seq = ++seq_;
        // The older ready value withdrawn first, then the new one made ready: never two ready at
        // once. The other order let a consumer that ran between the two steps (the cycle
        // preempting this lower-priority thread) take the new value and then, a cycle later, the
        // older one still ready, replacing the newer path by a stale one.
        for (std::size_t i = 0; i < Slots; ++i) {
            if (i == writing_) continue;
            std::uint32_t expected = kReady;
            if (slot_[i].state.compare_exchange_strong(expected, kFree, std::memory_order_acq_rel,
                                                       std::memory_order_relaxed))
                superseded_.fetch_add(1, std::memory_order_relaxed);
        }
        Slot& s = slot_[writing_];
        s.seq.store(seq, std::memory_order_relaxed);
        s.state.store(kReady, std::memory_order_release);
        writing_ = Slots;
        return seq;
    }
    // Producer: give the acquired slot back unpublished (a value that failed its checks).
    void abandon() noexcept {
        if (writing_ >= Slots) return;
        slot_[writing_].state.store(kFree, std::memory_order_release);
        writing_ = Slots;
    }

    // Consumer: the newest ready value, now the consumer's until release() (null: none).
    T* take() noexcept {
        std::size_t best = Slots;
        std::uint32_t best_seq = 0;
        for (std::size_t i = 0; i < Slots; ++i) {
            if (slot_[i].state.load(std::memory_order_acquire) != kReady) continue;
            const std::uint32_t q = slot_[i].seq.load(std::memory_order_relaxed);
            if (best == Slots || static_cast<std::int32_t>(q - best_seq) > 0) {
                best = i;
                best_seq = q;
            }
        }
        if (best == Slots) return nullptr;
        std::uint32_t expected = kReady;
        if (!slot_[best].state.compare_exchange_strong(expected, kTaken, std::memory_order_acquire,
                                                       std::memory_order_relaxed))
            return nullptr;  // superseded this instant: the newer one is taken next cycle
        return &slot_[best].value;
    }
    // Consumer: the sequence number of a taken value.
    std::uint32_t sequence_of(const T* v) const noexcept {
        for (std::size_t i = 0; i < Slots; ++i)
            if (&slot_[i].value == v) return slot_[i].seq.load(std::memory_order_relaxed);
        return 0;
    }
    // Consumer: done with a taken value (null: nothing).
    void release(const T* v) noexcept {
        for (std::size_t i = 0; i < Slots; ++i)
            if (&slot_[i].value == v) slot_[i].state.store(kFree, std::memory_order_release);
    }

    std::uint32_t superseded() const noexcept { return superseded_.load(std::memory_order_relaxed); }

private:
    static constexpr std::uint32_t kFree = 0, kWriting = 1, kReady = 2, kTaken = 3;
    struct Slot {
        std::atomic<std::uint32_t> state{kFree};
        std::atomic<std::uint32_t> seq{0};
        T value{};
    };
    std::array<Slot, Slots> slot_{};
    std::size_t writing_ = Slots;  // the producer's slot (Slots: none)
    std::uint32_t seq_ = 0;        // the producer's count
    std::atomic<std::uint32_t> superseded_{0};
};

}  // namespace ddmr::fw
