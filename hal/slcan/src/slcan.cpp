// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/hal/slcan.hpp"

namespace svfc::hal::slcan {

namespace {

constexpr std::uint8_t kHex[] = {'0', '1', '2', '3', '4', '5', '6', '7', '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

/// The value of one hex digit, or -1.
constexpr int hex_value(std::uint8_t c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// `digits` hex digits at `p` into `value`; false when one is not a hex digit.
constexpr bool parse_hex(const std::uint8_t* p, std::size_t digits, std::uint32_t& value) noexcept {
  value = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const int v = hex_value(p[i]);
    if (v < 0) return false;
    value = (value << 4U) | static_cast<std::uint32_t>(v);
  }
  return true;
}

void put_hex(std::uint8_t* out, std::uint32_t value, std::size_t digits) noexcept {
  for (std::size_t i = 0; i < digits; ++i) {
    out[digits - 1 - i] = kHex[value & 0xFU];
    value >>= 4U;
  }
}

}  // namespace

std::size_t encode(const CanFrame& f, std::uint8_t* out, std::size_t capacity, bool with_timestamp) noexcept {
  if (!is_well_formed(f) || f.fd || f.error) return 0;
  const std::size_t id_digits = f.extended ? 8 : 3;
  const std::size_t data_digits = f.rtr ? 0 : 2U * f.len;
  const std::size_t n = 1 + id_digits + 1 + data_digits + (with_timestamp ? 4 : 0) + 1;
  if (out == nullptr || capacity < n) return 0;
  std::uint8_t kind = f.rtr ? 'r' : 't';
  if (f.extended) kind = static_cast<std::uint8_t>(kind - ('a' - 'A'));
  out[0] = kind;
  put_hex(out + 1, f.id, id_digits);
  out[1 + id_digits] = kHex[f.len];
  std::size_t at = 2 + id_digits;
  for (std::size_t i = 0; i < data_digits / 2; ++i, at += 2) put_hex(out + at, f.data[i], 2);
  if (with_timestamp) {
    put_hex(out + at, static_cast<std::uint32_t>((f.timestamp_us / 1000U) % 60000U), 4);
    at += 4;
  }
  out[at] = kCr;
  return at + 1;
}

Status decode(const std::uint8_t* line, std::size_t n, CanFrame& out) noexcept {
  if (line == nullptr || n == 0) return Status::bad_format;
  const std::uint8_t kind = line[0];
  const bool extended = kind == 'T' || kind == 'R';
  const bool rtr = kind == 'r' || kind == 'R';
  if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') return Status::bad_format;
  const std::size_t id_digits = extended ? 8 : 3;
  if (n < 2 + id_digits) return Status::bad_format;  // the kind, the ID and the DLC at least
  std::uint32_t id = 0, dlc = 0;
  if (!parse_hex(line + 1, id_digits, id) || !parse_hex(line + 1 + id_digits, 1, dlc)) return Status::bad_format;
  if (id > (extended ? kMaxExtendedId : kMaxStandardId)) return Status::out_of_range;
  if (dlc > kClassicMaxData) return Status::bad_length;
  const std::size_t data_digits = n - 2 - id_digits;
  // Exactly the DLC's data (none for a remote request), or that and a 4-digit timestamp.
  const std::size_t want = rtr ? 0 : 2U * dlc;
  if (data_digits != want && data_digits != want + 4) {
    // A digit short or over is a length error; anything else is not an SLCAN frame.
    for (std::size_t i = 2 + id_digits; i < n; ++i) {
      if (hex_value(line[i]) < 0) return Status::bad_format;
    }
    return Status::bad_length;
  }
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.rtr = rtr;
  f.len = static_cast<std::uint8_t>(dlc);
  for (std::size_t i = 0; i < want / 2; ++i) {
    std::uint32_t byte = 0;
    if (!parse_hex(line + 2 + id_digits + 2 * i, 2, byte)) return Status::bad_format;
    f.data[i] = static_cast<std::uint8_t>(byte);
  }
  std::uint32_t stamp = 0;
  if (data_digits == want + 4 && !parse_hex(line + 2 + id_digits + want, 4, stamp)) return Status::bad_format;
  out = f;
  return Status::ok;
}

Status SlcanBus::send(const CanFrame& frame, std::uint64_t tx_deadline_us) noexcept {
  if (!open_ || listen_only_) return Status::interface_down;
  if (!is_well_formed(frame)) return Status::invalid_argument;
  if (frame.fd) return Status::not_supported;
  std::uint8_t line[kMaxLineBytes];
  CanFrame stamped = frame;
  stamped.timestamp_us = port_.now_us();
  const std::size_t n = encode(stamped, line, sizeof line, timestamps_);
  if (n == 0) return Status::invalid_argument;  // (an error frame: nothing a node transmits)
  if (tx_deadline_us != kNoDeadline && stamped.timestamp_us > tx_deadline_us) {
    ++counters_.tx_deadline_missed;
    return Status::tx_deadline_missed;
  }
  if (port_.writable() < n) {
    ++counters_.tx_dropped;
    return Status::tx_queue_full;
  }
  if (port_.write(line, n) != n) return Status::io_error;  // (writable() promised room: a driver fault)
  ++counters_.tx_frames;
  return Status::ok;
}

Status SlcanBus::receive(CanFrame& out) noexcept {
  poll();
  if (count_ == 0) return Status::would_block;
  out = rx_[head_];
  head_ = (head_ + 1) % kRxQueueDepth;
  --count_;
  return Status::ok;
}

Status SlcanBus::set_filters(const CanFilter* filters, std::size_t n) noexcept {
  if (n > kMaxFilters || (n > 0 && filters == nullptr)) return Status::invalid_argument;
  for (std::size_t i = 0; i < n; ++i) filters_[i] = filters[i];
  filter_count_ = n;
  return Status::ok;
}

void SlcanBus::poll() noexcept {
  std::uint8_t buf[64];
  for (;;) {
    const std::size_t n = port_.read(buf, sizeof buf);
    // Lost bytes break the line they belonged to, the one being assembled or one whose start they were:
    // whatever arrives up to the next CR is discarded, never taken. (The loss is seen after the read, so a
    // line read whole just before it may go too: a lost frame, which the protocol's counters report.)
    const std::uint64_t lost = port_.overruns();
    if (lost != seen_overruns_) {
      seen_overruns_ = lost;
      if (!discarding_) ++slcan_.lines_broken;
      discarding_ = true;
      line_len_ = 0;
    }
    for (std::size_t i = 0; i < n; ++i) on_byte(buf[i]);
    if (n < sizeof buf) return;
  }
}

void SlcanBus::on_byte(std::uint8_t b) noexcept {
  if (b == kCr) {
    if (!discarding_) on_line();
    discarding_ = false;
    line_len_ = 0;
    return;
  }
  if (discarding_) return;
  if (line_len_ == kMaxLineBytes - 1) {  // no room left for a valid line's last character and its CR
    ++slcan_.line_overruns;
    discarding_ = true;
    line_len_ = 0;
    return;
  }
  line_[line_len_++] = b;
}

void SlcanBus::reject(Status why) noexcept {
  ++slcan_.lines_rejected;
  if (why == Status::bad_length) ++slcan_.bad_length;
  else if (why == Status::out_of_range) ++slcan_.out_of_range;
  else ++slcan_.bad_format;
  answer(false);
}

void SlcanBus::on_line() noexcept {
  if (line_len_ == 0) return;  // an empty line (a lone CR, as hosts send to flush): nothing
  const std::uint8_t kind = line_[0];
  if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') {
    command(line_.data(), line_len_);
    return;
  }
  CanFrame f;
  if (const Status s = decode(line_.data(), line_len_, f); s != Status::ok) {
    reject(s);
    return;
  }
  if (!open_) {
    ++slcan_.frames_while_closed;
    answer(false);
    return;
  }
  f.timestamp_us = port_.now_us();
  if (!passes_filters(f, filters_.data(), filter_count_)) {
    ++counters_.rx_filtered;
    return;
  }
  if (count_ == kRxQueueDepth) {
    ++counters_.rx_overflow;
    return;
  }
  rx_[(head_ + count_) % kRxQueueDepth] = f;
  ++count_;
  ++counters_.rx_frames;
}

void SlcanBus::answer(bool done, const char* text) noexcept {
  if (done) ++slcan_.commands;
  std::uint8_t out[16];
  std::size_t n = 0;
  if (text != nullptr) {
    while (text[n] != '\0' && n < sizeof out - 1) {
      out[n] = static_cast<std::uint8_t>(text[n]);
      ++n;
    }
  }
  out[n++] = done ? kCr : kBel;
  if (port_.writable() < n || port_.write(out, n) != n) ++slcan_.answers_dropped;
}

void SlcanBus::command(const std::uint8_t* line, std::size_t n) noexcept {
  const std::uint8_t c = line[0];
  const auto refuse = [this] {
    ++slcan_.commands_refused;
    answer(false);
  };
  std::uint32_t v = 0;
  switch (c) {
    case 'O':
    case 'L':
      if (n != 1 || open_) return refuse();
      open_ = true;
      listen_only_ = c == 'L';
      return answer(true);
    case 'C':
      if (n != 1 || !open_) return refuse();
      open_ = false;
      listen_only_ = false;
      return answer(true);
    case 'S':
      if (n != 2 || open_ || !parse_hex(line + 1, 1, v) || v > 8) return refuse();
      bitrate_code_ = static_cast<std::uint8_t>(v);
      return answer(true);
    case 's':
      if (n != 5 || open_ || !parse_hex(line + 1, 4, v)) return refuse();
      return answer(true);
    case 'Z':
      if (n != 2 || (line[1] != '0' && line[1] != '1')) return refuse();
      timestamps_ = line[1] == '1';
      return answer(true);
    case 'M':
    case 'm':
      if (n != 9 || !parse_hex(line + 1, 8, v)) return refuse();
      return answer(true);
    case 'V':
      if (n != 1) return refuse();
      return answer(true, "V1013");
    case 'v':
      if (n != 1) return refuse();
      return answer(true, "v1013");
    case 'N':
      if (n != 1) return refuse();
      return answer(true, "NSVFC");
    case 'F': {
      if (n != 1 || !open_) return refuse();
      // Lawicel's status flags: bit 3 data overrun (frames lost to the receive queue); the others are a CAN
      // controller's (error warning, passive, bus error), which a serial line has not.
      return answer(true, counters_.rx_overflow > 0 ? "F08" : "F00");
    }
    default:
      return refuse();
  }
}

}  // namespace svfc::hal::slcan
