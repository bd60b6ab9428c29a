// boards/mps2-an500/board.hpp — what differs on this board: output to the host (Arm
// semihosting: QEMU -semihosting prints to its stdout and takes the exit code), the SysTick as the
// instruction counter (below), the start-up heap's lock (sbrk.cpp), and number formatting without
// printf (newlib's printf of a double allocates: _dtoa_r uses the heap).
//
// SysTick on QEMU's mps2 boards counts the processor clock (CLKSOURCE = 1), which QEMU gives as
// SYSCLK = 25 MHz, i.e. one count per 40 ns of virtual time. With -icount shift=0 the virtual
// clock advances exactly 1 ns per guest instruction, so one SysTick count is 40 instructions:
// board::instructions() = counts x 40, checked at start-up on a loop of known length (main.cpp).
#pragma once

#include <cstdint>

namespace board {

void write(const char* s) noexcept;         // semihosting SYS_WRITE0
[[noreturn]] void exit(int code) noexcept;  // semihosting SYS_EXIT_EXTENDED: QEMU exits with it

// Formatting into a small line buffer (no heap).
class Line {
public:
    Line& str(const char* s) noexcept;
    Line& u64(std::uint64_t v) noexcept;
    Line& i64(std::int64_t v) noexcept;
    Line& fixed(double v, int decimals) noexcept;  // like printf %.Nf (rounded half away from 0), |v| < 9.2e18/10^N
    Line& hex64(std::uint64_t v) noexcept;         // 16 hex digits
    Line& bits(double v) noexcept;                 // the IEEE-754 bits of v, hex: exact for the comparison
    void print() noexcept;                         // writes and clears
private:
    char buf_[256];
    unsigned n_ = 0;
};

// SysTick as a free-running 24-bit down counter at the processor clock.
void systick_start() noexcept;
inline std::uint32_t systick_now() noexcept { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E018); }
// Counts elapsed from `earlier` to `later` (two systick_now() readings less than 2^24 counts apart).
inline std::uint32_t systick_elapsed(std::uint32_t earlier, std::uint32_t later) noexcept {
    return (earlier - later) & 0x00FFFFFFu;
}
inline constexpr std::uint32_t kInstructionsPerCount = 40;  // 25 MHz SysTick, 1 ns per instruction

// Stack high-water mark: paint_stack() fills the free stack below the caller with a pattern,
// stack_used() finds the deepest word overwritten since.
void paint_stack() noexcept;
std::uint32_t stack_used() noexcept;
std::uint32_t stack_size() noexcept;

// Start-up heap: served until lock_heap(), refused (and counted) after (sbrk.cpp).
void lock_heap() noexcept;
std::uint32_t heap_refusals() noexcept;
// The guard itself checked (after the runs): a request once locked is refused (ENOMEM) and counted.
bool heap_guard_check() noexcept;
std::uint32_t heap_bytes_at_init() noexcept;

}  // namespace board
