// SPDX-License-Identifier: BSD-3-Clause
// The project's one error vocabulary: every fallible call in firmware/ and hal/ returns a Status, and every
// receiver counts each rejection under its own value (RejectCounts below), so no receiver has to guess why
// a frame was refused. Values are stable: they go on the bus (FC_STATUS.Status, described by the value table
// in hal/can/svfc.dbc) and are static_asserted below. Never renumber; never reuse a retired number.
// Header-only, constexpr, no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace svfc {

enum class [[nodiscard]] Status : std::uint8_t{
    ok = 0,
    // Controller core and application (1-15).
    singular_attitude = 1,       ///< |cos(theta)| below the configured limit: H is (near) singular.
    non_finite_measurement = 2,  ///< A measured value or the reference is NaN or infinite; the command is held.
    non_finite_output = 3,       ///< The law produced a non-finite value; the command is held.
    invalid_config = 4,          ///< A configuration value is outside its documented range.
    not_initialised = 5,         ///< The unit was used before its first valid input.
    sample_stale = 6,            ///< No sensor sample fresh enough for this step (the failsafe timer runs).
    failsafe = 7,                ///< Sensor samples missing beyond the failsafe time: the safe command is out.
    // Bus and HAL (16-31).
    would_block = 16,        ///< Non-blocking operation found nothing to do (RX empty).
    tx_queue_full = 17,      ///< The transmit queue is full (EAGAIN/ENOBUFS); the frame was dropped.
    bus_off = 18,            ///< The controller is bus-off.
    interface_down = 19,     ///< The interface is absent or down.
    permission_denied = 20,  ///< Not allowed to open or configure the interface.
    // 21 was bad_frame: retired, split into the precise rejections below (32-47).
    bad_crc = 22,             ///< The frame's CRC-8 does not match its ID and payload.
    bad_counter = 23,         ///< Alive counter repeated or out of sequence.
    io_error = 24,            ///< Any other OS error.
    not_supported = 25,       ///< The backend does not implement this optional operation.
    timeout = 26,             ///< Nothing arrived within the allowed time.
    tx_deadline_missed = 27,  ///< The frame could not be sent before its transmit deadline; dropped.
    rx_overflow = 28,         ///< The receive queue overflowed: frames were lost (counted by the backend).
    invalid_argument = 29,    ///< A caller passed a value outside the documented domain (e.g. len > 64).
    // Frame rejections (32-47): why a receiver refused a frame, one value per reason.
    bad_length = 32,           ///< The DLC / payload length is not the one the protocol defines for this ID.
    unknown_id = 33,           ///< The ID is not one this receiver consumes.
    bad_format = 34,           ///< Extended ID, remote request, or classic/FD mismatch: not this protocol's frame.
    value_not_available = 35,  ///< A signal carries the raw "not available" value (0x8000).
    out_of_range = 36,         ///< A decoded value is outside the receiver's accept limit (e.g. actuator travel).
    reserved_bits = 37,        ///< A reserved (must-be-zero) flag bit is set.
    bad_sequence = 38,         ///< A sensor frame does not belong to the sample being assembled.
    bad_mac = 39,              ///< The truncated MAC of an authenticated frame does not verify.
    replayed = 40,             ///< The freshness value does not advance: a replayed or duplicated frame.
    spoofed = 41,              ///< On an ID only this receiver transmits: another transmitter uses it.
};

/// Short stable name, for logs, JSON and the DBC value table. Never returns null.
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::singular_attitude:
      return "singular_attitude";
    case Status::non_finite_measurement:
      return "non_finite_measurement";
    case Status::non_finite_output:
      return "non_finite_output";
    case Status::invalid_config:
      return "invalid_config";
    case Status::not_initialised:
      return "not_initialised";
    case Status::sample_stale:
      return "sample_stale";
    case Status::failsafe:
      return "failsafe";
    case Status::would_block:
      return "would_block";
    case Status::tx_queue_full:
      return "tx_queue_full";
    case Status::bus_off:
      return "bus_off";
    case Status::interface_down:
      return "interface_down";
    case Status::permission_denied:
      return "permission_denied";
    case Status::bad_crc:
      return "bad_crc";
    case Status::bad_counter:
      return "bad_counter";
    case Status::io_error:
      return "io_error";
    case Status::not_supported:
      return "not_supported";
    case Status::timeout:
      return "timeout";
    case Status::tx_deadline_missed:
      return "tx_deadline_missed";
    case Status::rx_overflow:
      return "rx_overflow";
    case Status::invalid_argument:
      return "invalid_argument";
    case Status::bad_length:
      return "bad_length";
    case Status::unknown_id:
      return "unknown_id";
    case Status::bad_format:
      return "bad_format";
    case Status::value_not_available:
      return "value_not_available";
    case Status::out_of_range:
      return "out_of_range";
    case Status::reserved_bits:
      return "reserved_bits";
    case Status::bad_sequence:
      return "bad_sequence";
    case Status::bad_mac:
      return "bad_mac";
    case Status::replayed:
      return "replayed";
    case Status::spoofed:
      return "spoofed";
  }
  return "unknown";
}

/// Every value, in numeric order (the DBC value table and the tests iterate over it).
inline constexpr std::array<Status, 31> kAllStatuses{
    Status::ok,
    Status::singular_attitude,
    Status::non_finite_measurement,
    Status::non_finite_output,
    Status::invalid_config,
    Status::not_initialised,
    Status::sample_stale,
    Status::failsafe,
    Status::would_block,
    Status::tx_queue_full,
    Status::bus_off,
    Status::interface_down,
    Status::permission_denied,
    Status::bad_crc,
    Status::bad_counter,
    Status::io_error,
    Status::not_supported,
    Status::timeout,
    Status::tx_deadline_missed,
    Status::rx_overflow,
    Status::invalid_argument,
    Status::bad_length,
    Status::unknown_id,
    Status::bad_format,
    Status::value_not_available,
    Status::out_of_range,
    Status::reserved_bits,
    Status::bad_sequence,
    Status::bad_mac,
    Status::replayed,
    Status::spoofed,
};

/// The reasons a receiver rejects a frame, in the order RejectCounts keeps them.
inline constexpr std::array<Status, 12> kFrameRejections{
    Status::bad_length,   Status::unknown_id,    Status::bad_format,
    Status::bad_crc,      Status::bad_counter,   Status::value_not_available,
    Status::out_of_range, Status::reserved_bits, Status::bad_sequence,
    Status::bad_mac,      Status::replayed,      Status::spoofed,
};

/// True for the values a frame receiver may report as its reason to reject.
[[nodiscard]] constexpr bool is_frame_rejection(Status s) noexcept {
  for (Status r : kFrameRejections) {
    if (r == s) return true;
  }
  return false;
}

/// One counter per rejection reason: the mapping from Status to counter is one to one by construction.
struct RejectCounts {
  std::array<std::uint32_t, kFrameRejections.size()> count{};

  /// Count one rejection; a value that is not a frame rejection is counted nowhere and returns false.
  constexpr bool add(Status s) noexcept {
    for (std::size_t i = 0; i < kFrameRejections.size(); ++i) {
      if (kFrameRejections[i] == s) {
        ++count[i];
        return true;
      }
    }
    return false;
  }
  [[nodiscard]] constexpr std::uint32_t of(Status s) const noexcept {
    for (std::size_t i = 0; i < kFrameRejections.size(); ++i) {
      if (kFrameRejections[i] == s) return count[i];
    }
    return 0;
  }
  [[nodiscard]] constexpr std::uint32_t total() const noexcept {
    std::uint32_t t = 0;
    for (std::uint32_t c : count) t += c;
    return t;
  }
};

// The numbers on the bus (FC_STATUS.Status) and in logs: fixed forever.
static_assert(static_cast<int>(Status::ok) == 0 && static_cast<int>(Status::singular_attitude) == 1 &&
              static_cast<int>(Status::non_finite_measurement) == 2 &&
              static_cast<int>(Status::non_finite_output) == 3 && static_cast<int>(Status::invalid_config) == 4 &&
              static_cast<int>(Status::not_initialised) == 5 && static_cast<int>(Status::sample_stale) == 6 &&
              static_cast<int>(Status::failsafe) == 7);
static_assert(static_cast<int>(Status::would_block) == 16 && static_cast<int>(Status::tx_queue_full) == 17 &&
              static_cast<int>(Status::bus_off) == 18 && static_cast<int>(Status::interface_down) == 19 &&
              static_cast<int>(Status::permission_denied) == 20 && static_cast<int>(Status::bad_crc) == 22 &&
              static_cast<int>(Status::bad_counter) == 23 && static_cast<int>(Status::io_error) == 24 &&
              static_cast<int>(Status::not_supported) == 25 && static_cast<int>(Status::timeout) == 26 &&
              static_cast<int>(Status::tx_deadline_missed) == 27 && static_cast<int>(Status::rx_overflow) == 28 &&
              static_cast<int>(Status::invalid_argument) == 29);
static_assert(static_cast<int>(Status::bad_length) == 32 && static_cast<int>(Status::unknown_id) == 33 &&
              static_cast<int>(Status::bad_format) == 34 && static_cast<int>(Status::value_not_available) == 35 &&
              static_cast<int>(Status::out_of_range) == 36 && static_cast<int>(Status::reserved_bits) == 37 &&
              static_cast<int>(Status::bad_sequence) == 38 && static_cast<int>(Status::bad_mac) == 39 &&
              static_cast<int>(Status::replayed) == 40 && static_cast<int>(Status::spoofed) == 41);

}  // namespace svfc
