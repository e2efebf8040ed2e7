// SPDX-License-Identifier: BSD-3-Clause
// Cortex-M7 start-up for the MPS2 AN500 (qemu -M mps2-an500): vector table, .data copy, .bss zero, FPU
// enable, static constructors, svfc_image_main(). A fault ends the run through semihosting with a failure status.
#include <cstdint>

#include "semihosting.hpp"

extern "C" {
extern std::uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int svfc_image_main();  // each image's entry point (ISO C++ forbids calling main)
[[noreturn]] void Reset_Handler();
[[noreturn]] void Fault_Handler();
void Default_Handler();
}

namespace {
constexpr std::uintptr_t kCpacr = 0xE000ED88U;  // Coprocessor Access Control Register
}

extern "C" [[noreturn]] void Reset_Handler() {
  for (std::uint32_t *src = _sidata, *dst = _sdata; dst < _edata;) *dst++ = *src++;
  for (std::uint32_t* dst = _sbss; dst < _ebss;) *dst++ = 0;
  // Full access to CP10/CP11 (the FPU) before any floating-point instruction runs.
  *reinterpret_cast<volatile std::uint32_t*>(kCpacr) |= (0xFU << 20U);
  asm volatile("dsb\n isb" ::: "memory");
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  svfc::board::semihost_exit(svfc_image_main());
}

extern "C" [[noreturn]] void Fault_Handler() {
  svfc::board::semihost_write("svfc: fault\n");
  svfc::board::semihost_exit(1);
}

extern "C" void Default_Handler() {}

using Handler = void (*)();
// The interrupts the images use: SysTick and the CAN path's UART (qemu's mps2-an500: UART0 RX/TX on NVIC lines
// 0/1); the product images define their handlers.
extern "C" void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
extern "C" void UART0RX_Handler() __attribute__((weak, alias("Default_Handler")));
extern "C" void UART0TX_Handler() __attribute__((weak, alias("Default_Handler")));

__attribute__((section(".isr_vector"), used)) const Handler kVectorTable[16 + 2] = {
    reinterpret_cast<Handler>(_estack),
    Reset_Handler,
    Fault_Handler,  // NMI
    Fault_Handler,  // HardFault
    Fault_Handler,  // MemManage
    Fault_Handler,  // BusFault
    Fault_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    SysTick_Handler,
    UART0RX_Handler,  // IRQ 0
    UART0TX_Handler,  // IRQ 1
};

// Run-time hooks the toolchain libraries would otherwise bring in with their dependencies (printf,
// malloc, exception support): an assertion or a pure virtual call ends the run with a failure status.
extern "C" [[noreturn]] void __assert_func(const char* file, int line, const char* func, const char* expr) {
  (void)line;
  (void)func;
  svfc::board::semihost_write("svfc: assertion failed: ");
  svfc::board::semihost_write(expr);
  svfc::board::semihost_write(" in ");
  svfc::board::semihost_write(file);
  svfc::board::semihost_write("\n");
  svfc::board::semihost_exit(1);
}

extern "C" [[noreturn]] void __cxa_pure_virtual() {
  svfc::board::semihost_write("svfc: pure virtual call\n");
  svfc::board::semihost_exit(1);
}
