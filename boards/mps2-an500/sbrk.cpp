// boards/mps2-an500/sbrk.cpp — the heap of this image: start-up only.
//
// newlib's malloc takes its memory from _sbrk. This one serves the linker script's 16 KB heap
// region until board::lock_heap() (main.cpp calls it when the objects of the run are made, before
// the first cycle), and from then on refuses every request: returns -1 (ENOMEM, so malloc returns
// null) and counts it. The summary prints the count and main.cpp fails the run unless it is 0:
// nothing in the cycle can take heap memory and go unseen. (Today nothing takes any at all: the
// image's symbol check in CMakeLists.txt finds no malloc in it; this is the proof at run time.)
#include <cerrno>
#include <cstddef>
#include <cstdint>

#include "board.hpp"

extern "C" char _heap_start, _heap_end;

namespace {
char* g_brk = &_heap_start;
bool g_locked = false;
std::uint32_t g_refused = 0;
}  // namespace

extern "C" [[gnu::used]] void* _sbrk(std::ptrdiff_t incr) {
    if (g_locked || incr > &_heap_end - g_brk || incr < &_heap_start - g_brk) {
        if (g_locked) ++g_refused;
        errno = ENOMEM;
        return reinterpret_cast<void*>(-1);
    }
    char* old = g_brk;
    g_brk += incr;
    return old;
}

namespace board {
void lock_heap() noexcept { g_locked = true; }
std::uint32_t heap_refusals() noexcept { return g_refused; }
bool heap_guard_check() noexcept {
    const std::uint32_t before = g_refused;
    const bool refused = g_locked && _sbrk(8) == reinterpret_cast<void*>(-1) && errno == ENOMEM;
    const bool counted = g_refused == before + 1;
    g_refused = before;  // the check's own request is not the cycle's
    return refused && counted;
}
std::uint32_t heap_bytes_at_init() noexcept { return static_cast<std::uint32_t>(g_brk - &_heap_start); }
}  // namespace board
