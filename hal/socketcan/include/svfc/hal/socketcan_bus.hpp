// SPDX-License-Identifier: BSD-3-Clause
// SocketCAN backend (Linux, CAN_RAW, non-blocking). EAGAIN/ENOBUFS never block the caller: the frame is
// dropped and counted. Error frames are received (all error classes) and reported with frame.error.
// Extended and remote frames keep their flags; CAN FD frames need open(..., fd = true) (CAN_RAW_FD_FRAMES,
// the interface's MTU must be CANFD_MTU). Receive filters are the kernel's CAN_RAW_FILTER; frames the
// kernel dropped because the socket's receive queue was full are counted from SO_RXQ_OVFL (the kernel reports
// its count with the next frame it queues, so drops show in the counters once a frame after them is received). The
// clock of deadlines and timestamps is CLOCK_MONOTONIC (deadlines) and the kernel's SO_TIMESTAMP (receive).
// Under an emulator that does not translate these socket options (qemu-user 7.2 answers every SOL_CAN_RAW one
// and SO_RXQ_OVFL with ENOPROTOOPT), RxOptions::if_granted lets open() go on without them: the receive filters
// then run in user space (counted in rx_filtered), no error frames arrive, overflows go uncounted and CAN FD is
// unavailable.
#pragma once

#include <cstddef>
#include <cstdint>

#include "svfc/hal/can_bus.hpp"

namespace svfc::hal {

/// How this backend names an OS error (`errno` of a socket call) in the one status vocabulary: EAGAIN
/// would_block; ENOBUFS tx_queue_full (the interface's transmit queue is full); ENETDOWN, ENODEV, ENXIO
/// interface_down; EPERM, EACCES permission_denied; EAFNOSUPPORT, EPROTONOSUPPORT, ENOPROTOOPT not_supported
/// (no CAN in the kernel, or an option the interface lacks); anything else io_error. Pure, O(1).
[[nodiscard]] Status status_of_errno(int os_errno) noexcept;

/// Whether open() asks for the receive-side socket options: error frames (CAN_RAW_ERR_FILTER), filters in the
/// kernel (CAN_RAW_FILTER) and the count of frames lost to a full receive queue (SO_RXQ_OVFL).
enum class RxOptions : std::uint8_t {
  required,    ///< Every one must be granted; a refusal fails open().
  if_granted,  ///< Where one is refused with ENOPROTOOPT (no real kernel with CAN_RAW does; an emulator that
               ///< does not translate them does), go on without any: as `none`.
  none,        ///< Not asked for: no error frames, receive filters in user space (counted in rx_filtered), no
               ///< overflow count (rx_overflow stays 0).
};

/// How open() sets the socket up.
struct SocketCanOptions {
  bool fd = false;  ///< CAN FD frames (CAN_RAW_FD_FRAMES, asked for whatever `rx` says; the interface must
                    ///< have the CAN FD MTU).
  RxOptions rx = RxOptions::required;
};

class SocketCanBus final : public CanBus {
 public:
  SocketCanBus() = default;
  ~SocketCanBus();
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  /// Open and bind `ifname` (e.g. "vcan0", "can0") as `options` say. ok; interface_down (no such interface,
  /// or down); permission_denied; not_supported (the kernel has no CAN, fd requested on a classic-only
  /// interface, or a socket option refused); io_error. `os_errno` receives errno and failed_call() names the
  /// call that failed. No heap; a few system calls.
  [[nodiscard]] Status open(const char* ifname, int* os_errno = nullptr, const SocketCanOptions& options = {}) noexcept;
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
  /// As CanBus::receive. Frames are read ahead: when none is held, one recvmmsg(2) takes up to kMaxBatch
  /// frames from the kernel and each call hands out one, so draining n waiting frames costs two system calls,
  /// not n + 1. A frame's timestamp, flags and the overflow count it carries are as a single recvmsg would
  /// give them, and the counters count a frame when it is handed out. wait_readable() is ok while frames are
  /// held; a caller that polls fd() itself must first drain receive() to would_block. O(1) per frame, no heap.
  [[nodiscard]] Status receive(CanFrame& out) noexcept override;
  [[nodiscard]] Status set_filters(const CanFilter* filters, std::size_t n) noexcept override;
  /// ok at once while read-ahead frames are held, else poll(2) on the socket. ok; timeout; io_error.
  [[nodiscard]] Status wait_readable(std::uint32_t timeout_us) noexcept override;
  [[nodiscard]] std::uint64_t now_us() const noexcept override;
  [[nodiscard]] BusCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] bool fd_enabled() const noexcept { return fd_frames_; }
  /// The system call (with its option) that made the last open() fail, "" after a successful one. A static
  /// string.
  [[nodiscard]] const char* failed_call() const noexcept { return failed_call_; }
  /// false when open() went on without the receive-side options (RxOptions::if_granted refused, or none):
  /// filters in user space, no error frames, no overflow count.
  [[nodiscard]] bool rx_options() const noexcept { return rx_options_; }

 private:
  /// send()'s checks before the kernel: open, well formed, FD allowed, deadline not past (counted).
  Status check_send(const CanFrame& f, std::uint64_t tx_deadline_us) noexcept;

  /// One read-ahead message as recvmmsg left it: the kernel's frame (struct canfd_frame, CANFD_MTU bytes, or
  /// can_frame in its first CAN_MTU), the length read, and its control messages (SO_TIMESTAMP, SO_RXQ_OVFL).
  /// Sizes checked against the kernel's structures in the .cpp; kept opaque here so that this header needs
  /// no Linux header.
  static constexpr std::size_t kRawFrameBytes = 72;
  static constexpr std::size_t kRawControlBytes = 64;
  struct RxSlot {
    alignas(8) unsigned char frame[kRawFrameBytes];
    alignas(8) unsigned char control[kRawControlBytes];
    std::size_t len;
    std::size_t control_len;
  };
  /// Fill the read-ahead slots with one recvmmsg: ok (at least one), or the socket's error (would_block, ...).
  Status read_ahead() noexcept;
  /// One slot as a CanFrame (an error frame is counted here, a data frame by receive()).
  Status take(const RxSlot& slot, CanFrame& out) noexcept;

  int fd_ = -1;
  int ifindex_ = 0;
  bool fd_frames_ = false;
  bool rx_options_ = true;
  const char* failed_call_ = "";
  CanFilter filters_[kMaxFilters]{};  ///< The filters in force, when they run in user space.
  std::size_t filter_count_ = 0;
  std::uint32_t kernel_drops_ = 0;  ///< Last SO_RXQ_OVFL value (cumulative in the kernel).
  RxSlot rx_[kMaxBatch]{};
  std::size_t rx_count_ = 0;  ///< Slots filled by the last read_ahead().
  std::size_t rx_next_ = 0;   ///< The next slot to hand out (== rx_count_: none held).
  BusCounters counters_{};
};

}  // namespace svfc::hal
