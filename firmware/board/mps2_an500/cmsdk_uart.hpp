// SPDX-License-Identifier: BSD-3-Clause
// The MPS2's CMSDK APB UART as an slcan::SerialPort: interrupt-driven, one receive and one transmit ring.
// The UART holds one byte each way (no FIFO): its RX interrupt moves the byte into the receive ring (a full
// ring, or a byte the UART itself overran, is counted in overruns()); write() queues into the transmit ring
// and the TX interrupt feeds the UART the next byte. Registers (ARM DDI 0479, CMSDK): DATA 0x00, STATE
// 0x04 (bit 0 TX full, 1 RX full, 2 TX overrun, 3 RX overrun; write 1 to clear an overrun), CTRL 0x08 (bits
// 0/1 TX/RX enable, 2/3 TX/RX interrupt enable), INTSTATUS/INTCLEAR 0x0C, BAUDDIV 0x10 (>= 16).
// One interrupt handler per direction calls on_rx_interrupt() / on_tx_interrupt(); everything else runs in
// the main loop, which masks the UART's interrupts only around the few instructions that touch both ends of
// a ring. Fixed size, no heap; every call O(bytes).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "svfc/hal/slcan.hpp"

namespace svfc::board {

/// The board's clock for deadlines and timestamps (the SysTick count, product_main.cpp).
std::uint64_t board_now_us() noexcept;

class CmsdkUart final : public hal::slcan::SerialPort {
 public:
  static constexpr std::size_t kRingBytes = 1024;  ///< Each way: 30 SLCAN lines, two lockstep ticks.

  /// `base`: the UART's registers (UART0 0x40004000, UART1 0x40005000); `rx_irq` / `tx_irq`: its NVIC lines
  /// (UART0 0 / 1, UART1 2 / 3 on qemu's mps2-an500); `bauddiv`: the core clock's divider (>= 16).
  constexpr CmsdkUart(std::uintptr_t base, std::uint32_t rx_irq, std::uint32_t tx_irq, std::uint32_t bauddiv) noexcept
      : base_(base), rx_irq_(rx_irq), tx_irq_(tx_irq), bauddiv_(bauddiv) {}

  /// Enable the UART, its interrupts and their NVIC lines.
  void start() noexcept;
  void on_rx_interrupt() noexcept;
  void on_tx_interrupt() noexcept;

  [[nodiscard]] std::size_t read(std::uint8_t* dst, std::size_t n) noexcept override;
  [[nodiscard]] std::size_t writable() const noexcept override;
  [[nodiscard]] std::size_t write(const std::uint8_t* src, std::size_t n) noexcept override;
  [[nodiscard]] std::uint64_t overruns() const noexcept override { return overruns_; }
  [[nodiscard]] std::uint64_t now_us() const noexcept override { return board_now_us(); }

  /// Blocking, for the lockstep channel: wait (wfi) until all `n` bytes are queued / have been read.
  void write_all(const void* src, std::size_t n) noexcept;
  void read_all(void* dst, std::size_t n) noexcept;

 private:
  [[nodiscard]] volatile std::uint32_t& reg(std::uintptr_t offset) const noexcept;
  void kick() noexcept;  ///< Start a transmission when the UART is idle and bytes wait.
  void mask() const noexcept;
  void unmask() const noexcept;

  std::uintptr_t base_;
  std::uint32_t rx_irq_, tx_irq_, bauddiv_;
  std::array<std::uint8_t, kRingBytes> rx_{}, tx_{};
  volatile std::size_t rx_head_ = 0, rx_tail_ = 0;  ///< head: written by the RX interrupt; tail: by read().
  volatile std::size_t tx_head_ = 0, tx_tail_ = 0;  ///< head: written by write(); tail: by the TX interrupt.
  volatile bool tx_busy_ = false;                   ///< A byte is in the UART (its TX interrupt will follow).
  volatile std::uint64_t overruns_ = 0;
};

}  // namespace svfc::board
