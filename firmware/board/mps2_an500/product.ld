/* SPDX-License-Identifier: BSD-3-Clause */
/* The product images within the target budget: 128 KiB of flash and 32 KiB of RAM (stack included; an
 * autopilot MCU has 1-2 MiB and 512 KiB-1 MiB). The link fails when an image does not fit. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 128K
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 32K
}
_stack_size = 0x1000;
INCLUDE sections.ld
