// SPDX-License-Identifier: BSD-3-Clause
// SLCAN (the Lawicel serial-line CAN protocol that USB-CAN adapters speak, and Linux's slcan driver with
// slcand): a CAN bus over a byte stream, for a board with a UART and no CAN controller. The board is the
// adapter's side: the host (Linux slcan) sends it the frames to put on "its" bus and commands, and the
// board sends the host the frames it transmits. Classic CAN only (the protocol has no FD frames).
//
// Lines, each ended by CR (0x0D); hex digits upper or lower case on input, upper case on output:
//   tIIILDD..   base frame: 3 hex ID digits (<= 0x7FF), DLC 0-8, 2 x DLC data digits
//   TIIIIIIIILDD..  extended frame: 8 hex ID digits (<= 0x1FFFFFFF)
//   rIIIL, RIIIIIIIIL  remote request (no data)
//   O, L (listen only), C: open, close; Sn (n 0-8) the bit rate, sxxyy the bit timing (closed only);
//   V, v, N: version, serial number; F: status flags; Z0/Z1 timestamps off/on; M, m acceptance code/mask
//   (accepted, not applied: set_filters() filters).
// Commands are answered with CR (done) or BEL (0x07, refused); frame lines are not answered (Linux's slcan
// reads neither). SLCAN carries no checksum: a flipped digit is another valid frame, which the protocol's own
// CRC-8 (hal/can) rejects; what is not a valid line is rejected here and counted by reason (SlcanCounters),
// never taken as a frame. Fixed sizes, no heap, no exceptions; every call O(line) or O(bytes available).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "svfc/hal/can_bus.hpp"

namespace svfc::hal::slcan {

/// The longest valid line, CR included: 'T' + 8 ID + 1 DLC + 16 data + 4 timestamp digits + CR.
inline constexpr std::size_t kMaxLineBytes = 31;
inline constexpr std::uint8_t kCr = 0x0D;
inline constexpr std::uint8_t kBel = 0x07;

/// The line of `f` into `out` (CR included; `with_timestamp`: the Lawicel 4-digit millisecond timestamp of
/// f.timestamp_us mod 60 000 ms before the CR). Returns its length, or 0 when the frame has no SLCAN line
/// (not is_well_formed, FD, an error frame) or `capacity` is too small. O(len), no heap.
[[nodiscard]] std::size_t encode(const CanFrame& f, std::uint8_t* out, std::size_t capacity,
                                 bool with_timestamp = false) noexcept;

/// One frame line (without its CR) into `out` (timestamp_us 0). ok; bad_format (not t/T/r/R, a character
/// that is not a hex digit, or a length that fits no frame of that kind); out_of_range (an ID beyond its
/// format); bad_length (a DLC above 8, or data digits that do not match the DLC). O(n), no heap.
[[nodiscard]] Status decode(const std::uint8_t* line, std::size_t n, CanFrame& out) noexcept;

/// The serial line under the bus: a UART driver (interrupt- or poll-fed rings) or a test's byte stream.
/// Non-blocking; the driver owns its buffers.
class SerialPort {
 public:
  /// Copy up to `n` received bytes into `dst`; returns how many (0: none waiting). O(n).
  [[nodiscard]] virtual std::size_t read(std::uint8_t* dst, std::size_t n) noexcept = 0;
  /// Bytes write() would take now, all of them.
  [[nodiscard]] virtual std::size_t writable() const noexcept = 0;
  /// Queue `n` bytes for transmission; returns how many were taken (the caller asks writable() first, so
  /// that a line is never split). O(n).
  [[nodiscard]] virtual std::size_t write(const std::uint8_t* src, std::size_t n) noexcept = 0;
  /// Received bytes the UART lost (its receive register overran, or the driver's ring was full); monotonic.
  [[nodiscard]] virtual std::uint64_t overruns() const noexcept { return 0; }
  /// The clock of transmit deadlines and receive timestamps, us.
  [[nodiscard]] virtual std::uint64_t now_us() const noexcept = 0;

 protected:
  SerialPort() = default;
  ~SerialPort() = default;
  SerialPort(const SerialPort&) = default;
  SerialPort& operator=(const SerialPort&) = default;
};

/// What SlcanBus counts beyond BusCounters; monotonic from construction.
struct SlcanCounters {
  std::uint64_t lines_rejected = 0;       ///< Frame lines refused by decode(), all reasons (below).
  std::uint64_t bad_format = 0;           ///< ... not a frame line's characters or length.
  std::uint64_t bad_length = 0;           ///< ... DLC above 8 or data digits not matching it.
  std::uint64_t out_of_range = 0;         ///< ... an ID beyond its format.
  std::uint64_t frames_while_closed = 0;  ///< Frame lines before O / after C (refused with BEL, as Lawicel does).
  std::uint64_t line_overruns = 0;        ///< Lines longer than kMaxLineBytes: discarded up to the next CR.
  std::uint64_t lines_broken = 0;         ///< Lines discarded because the UART lost bytes while they arrived.
  std::uint64_t commands = 0;             ///< Commands answered with CR.
  std::uint64_t commands_refused = 0;     ///< Commands answered with BEL (unknown, malformed, or not now).
  std::uint64_t answers_dropped = 0;      ///< CR/BEL answers the serial port had no room for.
};

inline constexpr std::size_t kRxQueueDepth = 16;

/// A CanBus over SLCAN on `port`. Starts closed, as an adapter does: the host's O (slcand -o) opens it.
/// send() checks, encodes and hands the whole line to the port (tx_queue_full when it has no room: dropped,
/// counted, never split); receive() first parses every byte waiting on the port. One instance per port;
/// single-threaded (an interrupt handler fills the port's ring, never this object).
class SlcanBus final : public CanBus {
 public:
  explicit SlcanBus(SerialPort& port) noexcept : port_(port) {}

  using CanBus::send;
  /// As CanBus::send: ok; interface_down (closed, or open listen-only); invalid_argument (not
  /// is_well_formed); not_supported (FD: SLCAN has none); tx_deadline_missed (the deadline passed before the
  /// line was handed to the port); tx_queue_full. O(line).
  [[nodiscard]] Status send(const CanFrame& frame, std::uint64_t tx_deadline_us) noexcept override;
  /// As CanBus::receive, after poll(). ok; would_block. O(bytes waiting).
  [[nodiscard]] Status receive(CanFrame& out) noexcept override;
  /// Software acceptance filters (passes_filters); refused frames counted in rx_filtered. O(n).
  [[nodiscard]] Status set_filters(const CanFilter* filters, std::size_t n) noexcept override;
  [[nodiscard]] std::uint64_t now_us() const noexcept override { return port_.now_us(); }
  [[nodiscard]] BusCounters counters() const noexcept override { return counters_; }

  /// Parse every byte waiting on the port: frames into the receive queue (full: the frame is lost and
  /// counted in rx_overflow), commands answered. O(bytes waiting).
  void poll() noexcept;
  [[nodiscard]] bool is_open() const noexcept { return open_; }
  [[nodiscard]] bool listen_only() const noexcept { return listen_only_; }
  [[nodiscard]] bool timestamps() const noexcept { return timestamps_; }
  [[nodiscard]] const SlcanCounters& slcan_counters() const noexcept { return slcan_; }
  /// Frames waiting in the receive queue.
  [[nodiscard]] std::size_t pending() const noexcept { return count_; }

 private:
  void on_byte(std::uint8_t b) noexcept;
  void on_line() noexcept;
  void command(const std::uint8_t* line, std::size_t n) noexcept;
  void answer(bool done, const char* text = nullptr) noexcept;
  void reject(Status why) noexcept;

  SerialPort& port_;
  std::array<std::uint8_t, kMaxLineBytes> line_{};
  std::size_t line_len_ = 0;
  bool discarding_ = false;          ///< An overlong or broken line: skip to the next CR.
  std::uint64_t seen_overruns_ = 0;  ///< port_.overruns() when last looked at.
  std::array<CanFrame, kRxQueueDepth> rx_{};
  std::size_t head_ = 0, count_ = 0;
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
  bool open_ = false, listen_only_ = false, timestamps_ = false;
  std::uint8_t bitrate_code_ = 8;  ///< Sn as last set (S8: 1 Mbit/s); recorded, not applied.
  BusCounters counters_{};
  SlcanCounters slcan_{};
};

}  // namespace svfc::hal::slcan
