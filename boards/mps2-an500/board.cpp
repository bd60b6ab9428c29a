// boards/mps2-an500/board.cpp — semihosting output, SysTick, number formatting (board.hpp).
#include "board.hpp"

#include <cmath>
#include <cstring>

namespace board {

namespace {
// Arm semihosting: operation in r0, argument in r1, BKPT 0xAB on M-profile (QEMU -semihosting).
std::uint32_t semihost(std::uint32_t op, const void* arg) noexcept {
    register std::uint32_t r0 asm("r0") = op;
    register const void* r1 asm("r1") = arg;
    asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
constexpr std::uint32_t kSysWrite0 = 0x04;
constexpr std::uint32_t kSysExitExtended = 0x20;
constexpr std::uint32_t kApplicationExit = 0x20026;  // ADP_Stopped_ApplicationExit
}  // namespace

void write(const char* s) noexcept { semihost(kSysWrite0, s); }

void exit(int code) noexcept {
    const std::uint32_t block[2] = {kApplicationExit, static_cast<std::uint32_t>(code)};
    semihost(kSysExitExtended, block);
    for (;;) asm volatile("wfi");
}

void systick_start() noexcept {
    volatile std::uint32_t* st = reinterpret_cast<volatile std::uint32_t*>(0xE000E010);
    st[1] = 0x00FFFFFFu;  // SYST_RVR: the full 24 bits
    st[2] = 0;            // SYST_CVR: clear
    st[0] = 0x5;          // SYST_CSR: ENABLE | CLKSOURCE (processor clock), no interrupt
}

extern "C" std::uint32_t _stack_bottom, _stack_top;
namespace {
constexpr std::uint32_t kPaint = 0xC0DEF00Du;
}

void paint_stack() noexcept {
    std::uint32_t* sp;
    asm volatile("mov %0, sp" : "=r"(sp));
    for (std::uint32_t* w = &_stack_bottom; w < sp - 64; ++w) *w = kPaint;  // 256 bytes below sp spared
}

std::uint32_t stack_used() noexcept {
    const std::uint32_t* w = &_stack_bottom;
    while (w < &_stack_top && *w == kPaint) ++w;
    return static_cast<std::uint32_t>(reinterpret_cast<const char*>(&_stack_top) - reinterpret_cast<const char*>(w));
}

std::uint32_t stack_size() noexcept {
    return static_cast<std::uint32_t>(reinterpret_cast<const char*>(&_stack_top) -
                                      reinterpret_cast<const char*>(&_stack_bottom));
}

Line& Line::str(const char* s) noexcept {
    while (*s && n_ + 1 < sizeof buf_) buf_[n_++] = *s++;
    return *this;
}

Line& Line::u64(std::uint64_t v) noexcept {
    char d[21];
    int k = 0;
    do {
        d[k++] = static_cast<char>('0' + v % 10);
        v /= 10;
    } while (v);
    while (k && n_ + 1 < sizeof buf_) buf_[n_++] = d[--k];
    return *this;
}

Line& Line::i64(std::int64_t v) noexcept {
    if (v < 0) {
        str("-");
        return u64(static_cast<std::uint64_t>(-(v + 1)) + 1);
    }
    return u64(static_cast<std::uint64_t>(v));
}

Line& Line::fixed(double v, int decimals) noexcept {
    if (!std::isfinite(v)) return str(std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
    if (std::signbit(v)) {
        str("-");
        v = -v;
    }
    std::uint64_t scale = 1;
    for (int i = 0; i < decimals; ++i) scale *= 10;
    const auto q = static_cast<std::uint64_t>(std::floor(v * static_cast<double>(scale) + 0.5));
    u64(q / scale);
    if (decimals > 0) {
        str(".");
        std::uint64_t frac = q % scale;
        char d[20];
        for (int i = decimals - 1; i >= 0; --i) {
            d[i] = static_cast<char>('0' + frac % 10);
            frac /= 10;
        }
        for (int i = 0; i < decimals && n_ + 1 < sizeof buf_; ++i) buf_[n_++] = d[i];
    }
    return *this;
}

Line& Line::hex64(std::uint64_t v) noexcept {
    static constexpr char kHex[] = "0123456789abcdef";
    for (int i = 15; i >= 0 && n_ + 1 < sizeof buf_; --i) buf_[n_++] = kHex[(v >> (4 * i)) & 0xF];
    return *this;
}

Line& Line::bits(double v) noexcept {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return str("0x").hex64(b);
}

void Line::print() noexcept {
    buf_[n_] = '\0';
    write(buf_);
    n_ = 0;
}

}  // namespace board
