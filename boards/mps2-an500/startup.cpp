// boards/mps2-an500/startup.cpp — reset and exceptions of the Cortex-M7 on QEMU's mps2-an500.
//
// The vector table (initial stack pointer, reset, the ten system exceptions; no peripheral
// interrupt is used), then the reset handler a bare-metal C++ image needs: .data copied from its
// load address, .bss zeroed, the FPU enabled (CPACR: full access to CP10/CP11, the double-precision
// FPv5-D16 the core computes on; before any floating-point instruction runs, so this file is built
// without FP in its prologue), the static constructors, board_main(), and the exit code to the host
// through semihosting. A fault prints its name and exits 3: a hard fault in the emulator ends the
// test with an error instead of hanging it.
#include <cstdint>

#include "board.hpp"

extern "C" {
extern std::uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end, _stack_top;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int board_main();  // main.cpp (ISO C++ forbids calling main itself)
[[noreturn]] void Reset_Handler();
}

namespace {
[[noreturn]] void fault(const char* name) {
    board::write("board: ");
    board::write(name);
    board::write(" exception: stopped\n");
    board::exit(3);
}
void nmi() { fault("NMI"); }
void hard_fault() { fault("HardFault"); }
void mem_manage() { fault("MemManage"); }
void bus_fault() { fault("BusFault"); }
void usage_fault() { fault("UsageFault"); }
void unexpected() { fault("unexpected"); }
}  // namespace

extern "C" [[gnu::naked, noreturn]] void Reset_Handler() {
    // No C++ before the FPU is on: the compiler may save FP registers in any prologue.
    asm volatile(
        "ldr r0, =0xE000ED88\n"  // CPACR
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n"  // CP10, CP11: full access
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        "b board_start\n");
}

extern "C" [[noreturn]] void board_start() {
    for (std::uint32_t *src = &_data_load, *dst = &_data_start; dst < &_data_end;) *dst++ = *src++;
    for (std::uint32_t* dst = &_bss_start; dst < &_bss_end;) *dst++ = 0;
    for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
    for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
    board::exit(board_main());
}

using Handler = void (*)();
extern "C" [[gnu::section(".isr_vector"), gnu::used]] const Handler g_vectors[16] = {
    reinterpret_cast<Handler>(&_stack_top),
    Reset_Handler,
    nmi,
    hard_fault,
    mem_manage,
    bus_fault,
    usage_fault,
    nullptr,
    nullptr,
    nullptr,
    nullptr,     // reserved
    unexpected,  // SVCall
    unexpected,  // DebugMonitor
    nullptr,     // reserved
    unexpected,  // PendSV
    unexpected,  // SysTick (counts, never interrupts: TICKINT off)
};
