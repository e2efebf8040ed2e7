// SPDX-License-Identifier: BSD-3-Clause
// SocketCAN backend (Linux, CAN_RAW, non-blocking). EAGAIN/ENOBUFS never block the caller: the frame is
// dropped and counted. Error frames are received (all error classes) and reported with frame.error.
// Extended and remote frames keep their flags; CAN FD frames need open(..., fd = true) (CAN_RAW_FD_FRAMES,
// the interface's MTU must be CANFD_MTU). Receive filters are the kernel's CAN_RAW_FILTER; frames the
// kernel dropped because the socket's receive queue was full are counted from SO_RXQ_OVFL (the kernel reports
// its count with the next frame it queues, so drops show in the counters once a frame after them is received). The
// clock of deadlines and timestamps is CLOCK_MONOTONIC (deadlines) and the kernel's SO_TIMESTAMP (receive).
#pragma once

#include <cstddef>

#include "svfc/hal/can_bus.hpp"

namespace svfc::hal {

/// How this backend names an OS error (`errno` of a socket call) in the one status vocabulary: EAGAIN
/// would_block; ENOBUFS tx_queue_full (the interface's transmit queue is full); ENETDOWN, ENODEV, ENXIO
/// interface_down; EPERM, EACCES permission_denied; EAFNOSUPPORT, EPROTONOSUPPORT, ENOPROTOOPT not_supported
/// (no CAN in the kernel, or an option the interface lacks); anything else io_error. Pure, O(1).
[[nodiscard]] Status status_of_errno(int os_errno) noexcept;

class SocketCanBus final : public CanBus {
 public:
  SocketCanBus() = default;
  ~SocketCanBus();
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  /// Open and bind `ifname` (e.g. "vcan0", "can0"); `fd` enables CAN FD frames (the interface must have the
  /// CAN FD MTU). ok; interface_down (no such interface, or down); permission_denied; not_supported (the
  /// kernel has no CAN, or fd requested on a classic-only interface); io_error. `os_errno` receives errno.
  [[nodiscard]] Status open(const char* ifname, int* os_errno = nullptr, bool fd = false) noexcept;
  void close() noexcept;

  using CanBus::send;
  /// As CanBus::send; the deadline is checked against CLOCK_MONOTONIC when the frame is handed to the kernel
  /// (the kernel queue has no per-frame deadline).
  [[nodiscard]] Status send(const CanFrame& frame, std::uint64_t tx_deadline_us) noexcept override;

  /// Up to kMaxBatch frames in one sendmmsg(2) (one system call and, for a receiver waiting on the bus, one
  /// wake-up instead of n), in order; each frame is checked as send() checks it. `status` (may be null) gets
  /// each frame's result, the same values as send(): a failure in the kernel (queue full, interface down)
  /// stops the batch there and every frame not taken gets it. Frames past kMaxBatch are not looked at.
  /// Returns the number sent. O(n), no heap.
  static constexpr std::size_t kMaxBatch = 16;
  std::size_t send_batch(const CanFrame* frames, std::size_t n, Status* status,
                         std::uint64_t tx_deadline_us = kNoDeadline) noexcept;
  [[nodiscard]] Status receive(CanFrame& out) noexcept override;
  [[nodiscard]] Status set_filters(const CanFilter* filters, std::size_t n) noexcept override;
  /// poll(2) on the socket. ok; timeout; io_error.
  [[nodiscard]] Status wait_readable(std::uint32_t timeout_us) noexcept override;
  [[nodiscard]] std::uint64_t now_us() const noexcept override;
  [[nodiscard]] BusCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] bool fd_enabled() const noexcept { return fd_frames_; }

 private:
  /// send()'s checks before the kernel: open, well formed, FD allowed, deadline not past (counted).
  Status check_send(const CanFrame& f, std::uint64_t tx_deadline_us) noexcept;

  int fd_ = -1;
  int ifindex_ = 0;
  bool fd_frames_ = false;
  std::uint32_t kernel_drops_ = 0;  ///< Last SO_RXQ_OVFL value (cumulative in the kernel).
  BusCounters counters_{};
};

}  // namespace svfc::hal
