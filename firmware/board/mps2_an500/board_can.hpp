// SPDX-License-Identifier: BSD-3-Clause
// The board's CAN path. The MPS2 AN500 has no CAN controller, so the board speaks SLCAN (hal/slcan: the
// Lawicel serial-line protocol of USB-CAN adapters) over its CMSDK UART0, and the host on the other end of the
// line puts the frames on a real CAN interface: Linux's slcan driver (slcand, or svsim hil --target m7) makes it
// a CAN interface (canN). A port to an autopilot MCU replaces this file with a CanBus over its CAN controller
// (FDCAN/bxCAN: send() into the TX FIFO with the deadline armed as a TX abort, set_filters() onto the filter banks,
// now_us() the timer that stamps received frames); the node above it does not change.
#pragma once

#include <cstdint>

#include "cmsdk_uart.hpp"
#include "svfc/hal/slcan.hpp"

namespace svfc::board {

inline constexpr std::uintptr_t kUart0Base = 0x40004000U;  ///< NVIC lines 0 (RX) and 1 (TX) on mps2-an500
/// The fastest divider the CMSDK UART allows: 25 MHz / 16 = 1.5625 Mbit/s (qemu moves the bytes as fast as
/// its character device takes them; a real line at this rate carries about 9 800 SLCAN actuator lines/s).
inline constexpr std::uint32_t kUartBaudDiv = 16;

/// UART0 and the SLCAN bus over it.
struct BoardCan {
  CmsdkUart uart{kUart0Base, 0, 1, kUartBaudDiv};
  hal::slcan::SlcanBus bus{uart};
};

}  // namespace svfc::board
