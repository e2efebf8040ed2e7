/* SPDX-License-Identifier: BSD-3-Clause */
/* Sections of the svfc Cortex-M7 images; the MEMORY regions FLASH and RAM come from the including
 * script (selftest.ld: the board's 4 MiB SSRAMs; product.ld: the 64 KiB / 16 KiB budget). */
ENTRY(Reset_Handler)
_stack_size = DEFINED(_stack_size) ? _stack_size : 0x1000;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
  .init_array : {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  _sidata = LOADADDR(.data);
  .data : {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  .bss (NOLOAD) : {
    . = ALIGN(4);
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM
  .stack (NOLOAD) : {
    . = ALIGN(8);
    _sstack = .;
    . = . + _stack_size;
    _estack = .;
  } > RAM
  /DISCARD/ : { *(.ARM.attributes) *(.comment) }
}

/* Allocation and exception support must not be linked in: the images are proven heap- and
 * exception-free by the linker, not only by the host tests. (The link also wraps malloc, free,
 * operator new/delete and the exception entry points to undefined symbols, so any reference fails.) */
ASSERT(!DEFINED(malloc) && !DEFINED(_malloc_r) && !DEFINED(free) && !DEFINED(_free_r), "svfc: the heap (malloc/free) was linked in")
ASSERT(!DEFINED(_Znwj) && !DEFINED(_Znaj) && !DEFINED(_ZdlPv) && !DEFINED(_ZdlPvj), "svfc: operator new/delete was linked in")
ASSERT(!DEFINED(__cxa_allocate_exception) && !DEFINED(__cxa_throw) && !DEFINED(__gxx_personality_v0), "svfc: C++ exception support was linked in")
ASSERT(!DEFINED(_Unwind_Resume) && !DEFINED(__aeabi_unwind_cpp_pr0) && !DEFINED(__aeabi_unwind_cpp_pr1), "svfc: unwinding support was linked in")
