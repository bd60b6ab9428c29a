// tests/support/alloc_counter.hpp — counts every heap allocation in the process.
//
// Link `ddmr_alloc_counter` into a test (or benchmark) binary and every malloc / calloc /
// realloc / aligned allocation (and so every operator new, which goes through malloc) is
// counted, per thread and in total. Normal builds interpose the C allocator and forward to
// glibc; sanitizer builds use the sanitizer's malloc hooks instead (the sanitizer owns malloc).
// Used to prove the cycle's contract: after initialisation, zero allocations per cycle.
#pragma once

#include <atomic>
#include <cstdint>

namespace ddmr::test {

// Allocations made by the calling thread since it started.
std::uint64_t allocations_this_thread() noexcept;
// Allocations made by all threads.
std::uint64_t allocations_total() noexcept;
// From now on every allocation of the calling thread also adds 1 to *mirror (relaxed, lock-free),
// which any other thread may read while this one runs; null ends it. The runner points the cycle
// thread's allocations at the live diagnostics' counter this way (RunHooks::mirror_allocations);
// the caller keeps *mirror alive until it has ended the mirroring.
void mirror_this_thread(std::atomic<std::uint64_t>* mirror) noexcept;
// True when the counter is linked in and hooked (a sanity check a test must assert first,
// so that a zero count can never come from a counter that is not counting).
bool alloc_counter_active() noexcept;

}  // namespace ddmr::test
