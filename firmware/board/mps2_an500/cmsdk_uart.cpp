// SPDX-License-Identifier: BSD-3-Clause
#include "cmsdk_uart.hpp"

namespace svfc::board {

namespace {
constexpr std::uintptr_t kData = 0x00, kState = 0x04, kCtrl = 0x08, kIntClear = 0x0C, kBaudDiv = 0x10;
constexpr std::uint32_t kTxFull = 1U << 0U, kRxFull = 1U << 1U, kRxOverrun = 1U << 3U;
constexpr std::uint32_t kTxEnable = 1U << 0U, kRxEnable = 1U << 1U, kTxIntEnable = 1U << 2U, kRxIntEnable = 1U << 3U;
constexpr std::uint32_t kTxInt = 1U << 0U, kRxInt = 1U << 1U;
constexpr std::uintptr_t kNvicIser = 0xE000E100U, kNvicIcer = 0xE000E180U;

volatile std::uint32_t& word(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);  // NOLINT(performance-no-int-to-ptr): MMIO
}
}  // namespace

volatile std::uint32_t& CmsdkUart::reg(std::uintptr_t offset) const noexcept { return word(base_ + offset); }

void CmsdkUart::mask() const noexcept {
  word(kNvicIcer) = (1U << rx_irq_) | (1U << tx_irq_);
  asm volatile("dsb\n isb" ::: "memory");
}

void CmsdkUart::unmask() const noexcept { word(kNvicIser) = (1U << rx_irq_) | (1U << tx_irq_); }

void CmsdkUart::start() noexcept {
  reg(kBaudDiv) = bauddiv_;
  reg(kCtrl) = kTxEnable | kRxEnable | kTxIntEnable | kRxIntEnable;
  unmask();
}

void CmsdkUart::on_rx_interrupt() noexcept {
  reg(kIntClear) = kRxInt;
  while ((reg(kState) & kRxFull) != 0U) {
    const auto byte = static_cast<std::uint8_t>(reg(kData));
    const std::size_t next = (rx_head_ + 1) % kRingBytes;
    if (next == rx_tail_) {
      overruns_ = overruns_ + 1;  // the ring is full: this byte is lost
    } else {
      rx_[rx_head_] = byte;
      rx_head_ = next;
    }
  }
  if ((reg(kState) & kRxOverrun) != 0U) {
    reg(kState) = kRxOverrun;  // (write one to clear)
    overruns_ = overruns_ + 1;
  }
}

void CmsdkUart::on_tx_interrupt() noexcept {
  reg(kIntClear) = kTxInt;
  if (tx_tail_ == tx_head_) {
    tx_busy_ = false;
    return;
  }
  reg(kData) = tx_[tx_tail_];
  tx_tail_ = (tx_tail_ + 1) % kRingBytes;
}

std::size_t CmsdkUart::read(std::uint8_t* dst, std::size_t n) noexcept {
  std::size_t k = 0;
  while (k < n && rx_tail_ != rx_head_) {
    dst[k++] = rx_[rx_tail_];
    rx_tail_ = (rx_tail_ + 1) % kRingBytes;
  }
  return k;
}

std::size_t CmsdkUart::writable() const noexcept { return (tx_tail_ + kRingBytes - tx_head_ - 1) % kRingBytes; }

void CmsdkUart::kick() noexcept {
  mask();
  if (!tx_busy_ && tx_tail_ != tx_head_ && (reg(kState) & kTxFull) == 0U) {
    tx_busy_ = true;
    reg(kData) = tx_[tx_tail_];
    tx_tail_ = (tx_tail_ + 1) % kRingBytes;
  }
  unmask();
}

std::size_t CmsdkUart::write(const std::uint8_t* src, std::size_t n) noexcept {
  std::size_t k = 0;
  while (k < n && writable() > 0) {
    tx_[tx_head_] = src[k++];
    tx_head_ = (tx_head_ + 1) % kRingBytes;
  }
  kick();
  return k;
}

void CmsdkUart::write_all(const void* src, std::size_t n) noexcept {
  const auto* p = static_cast<const std::uint8_t*>(src);
  while (n > 0) {
    const std::size_t k = write(p, n);
    p += k;
    n -= k;
    if (n > 0) asm volatile("wfi");  // the TX interrupt frees room
  }
}

void CmsdkUart::read_all(void* dst, std::size_t n) noexcept {
  auto* p = static_cast<std::uint8_t*>(dst);
  while (n > 0) {
    const std::size_t k = read(p, n);
    p += k;
    n -= k;
    if (n > 0) asm volatile("wfi");  // the RX interrupt brings bytes
  }
}

}  // namespace svfc::board
