// SPDX-License-Identifier: BSD-3-Clause
// SLCAN (hal/slcan): the line codec against lines written by hand from the Lawicel format (the header's
// table: kind letter, 3 or 8 ID digits, one DLC digit, two digits per data byte, optional 4-digit ms
// timestamp, CR), and SlcanBus over a byte stream: the open/close handshake, commands and their answers,
// frames both ways, lines split across reads, garbage (a random byte stream checked against an independent
// regular-expression reading of the format), overlong lines, bytes the UART lost, a full receive queue, a
// full transmit ring and a passed deadline.
#include "svfc/hal/slcan.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <random>
#include <regex>
#include <string>
#include <vector>

namespace svfc::hal::slcan {
namespace {

std::string text_of(const std::uint8_t* p, std::size_t n) { return std::string(reinterpret_cast<const char*>(p), n); }

std::string encoded(const CanFrame& f, bool stamp = false) {
  std::uint8_t buf[kMaxLineBytes];
  return text_of(buf, encode(f, buf, sizeof buf, stamp));
}

CanFrame frame(std::uint32_t id, std::vector<std::uint8_t> data, bool extended = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.len = static_cast<std::uint8_t>(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) f.data[i] = data[i];
  return f;
}

Status decode_text(const std::string& line, CanFrame& out) {
  return decode(reinterpret_cast<const std::uint8_t*>(line.data()), line.size(), out);
}

TEST(SlcanCodec, LinesWrittenByHandFromTheFormat) {
  // ACT_CMD of fin 1 as the bus carries it: ID 0x0A0, 5 bytes 25 03 6A 18 D4 -> 't', "0A0", '5', the ten
  // data digits, CR.
  EXPECT_EQ(encoded(frame(0x0A0, {0x25, 0x03, 0x6A, 0x18, 0xD4})), "t0A0525036A18D4\r");
  // Extended ID 0x1ABCD123 (8 digits), 2 bytes A0 A1.
  EXPECT_EQ(encoded(frame(0x1ABCD123, {0xA0, 0xA1}, true)), "T1ABCD1232A0A1\r");
  // No data: the DLC digit 0 and nothing after it.
  EXPECT_EQ(encoded(frame(0x123, {})), "t1230\r");
  // Remote requests carry a DLC but no data digits.
  CanFrame r = frame(0x7FF, {});
  r.rtr = true;
  EXPECT_EQ(encoded(r), "r7FF0\r");
  CanFrame rx = frame(0x1, {}, true);
  rx.rtr = true;
  rx.len = 3;
  EXPECT_EQ(encoded(rx), "R000000013\r");
  // The timestamp: 61 234 567 us is 61 234 ms, mod 60 000 = 1 234 = 0x04D2.
  CanFrame t = frame(0x123, {});
  t.timestamp_us = 61234567;
  EXPECT_EQ(encoded(t, true), "t123004D2\r");
  // The longest line: extended, 8 bytes, timestamp: 1 + 8 + 1 + 16 + 4 + 1 = 31 = kMaxLineBytes.
  EXPECT_EQ(encoded(frame(0x1FFFFFFF, {1, 2, 3, 4, 5, 6, 7, 8}, true), true).size(), kMaxLineBytes);
}

TEST(SlcanCodec, FramesWithoutAnSlcanLineAreNotEncoded) {
  std::uint8_t buf[kMaxLineBytes];
  CanFrame fd = frame(0x123, {1, 2});
  fd.fd = true;
  EXPECT_EQ(encode(fd, buf, sizeof buf), 0u) << "SLCAN has no FD frames";
  CanFrame err = frame(0x4, {0, 0, 0, 0, 0, 0, 0, 0});
  err.error = true;
  EXPECT_EQ(encode(err, buf, sizeof buf), 0u) << "an error frame is not transmitted";
  CanFrame bad = frame(0x123, {});
  bad.len = 9;
  EXPECT_EQ(encode(bad, buf, sizeof buf), 0u) << "not well formed";
  EXPECT_EQ(encode(frame(0x800, {}), buf, sizeof buf), 0u) << "a base ID above 0x7FF";
  EXPECT_EQ(encode(frame(0x123, {1}), buf, 6), 0u) << "'t1231' + 2 digits + CR is 8 bytes, not 6";
  EXPECT_EQ(encode(frame(0x123, {1}), buf, 8), 8u);
}

TEST(SlcanCodec, EveryHandWrittenLineDecodesBackAndLowerCaseIsRead) {
  CanFrame f;
  ASSERT_EQ(decode_text("t0A0525036a18d4", f), Status::ok);
  EXPECT_EQ(f.id, 0x0A0u);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.rtr);
  ASSERT_EQ(f.len, 5);
  EXPECT_EQ(f.data[0], 0x25);
  EXPECT_EQ(f.data[2], 0x6A);
  EXPECT_EQ(f.data[4], 0xD4);
  ASSERT_EQ(decode_text("T1ABCD1232A0A1", f), Status::ok);
  EXPECT_EQ(f.id, 0x1ABCD123u);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(f.data[1], 0xA1);
  ASSERT_EQ(decode_text("R000000013", f), Status::ok);
  EXPECT_TRUE(f.rtr);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.len, 3);
  ASSERT_EQ(decode_text("t123004D2", f), Status::ok) << "a frame with its timestamp";
  EXPECT_EQ(f.len, 0);
}

TEST(SlcanCodec, MalformedLinesAreRejectedByReason) {
  CanFrame f;
  ASSERT_EQ(decode_text("r7FF0", f), Status::ok);
  // Not a frame kind, a non-hex digit anywhere, too short to hold the ID and DLC: bad_format.
  EXPECT_EQ(decode_text("x1230", f), Status::bad_format);
  EXPECT_EQ(decode_text("t12G0", f), Status::bad_format);
  EXPECT_EQ(decode_text("t1232A0Z1", f), Status::bad_format);
  EXPECT_EQ(decode_text("t1232A0 1", f), Status::bad_format);
  EXPECT_EQ(decode_text("t123", f), Status::bad_format);
  EXPECT_EQ(decode_text("T1234567", f), Status::bad_format);
  EXPECT_EQ(decode_text("", f), Status::bad_format);
  // IDs beyond their format: 0x800 in a base frame, 0x20000000 in an extended one.
  EXPECT_EQ(decode_text("t8000", f), Status::out_of_range);
  EXPECT_EQ(decode_text("T200000000", f), Status::out_of_range);
  // DLC 9 and data digits that match neither the DLC nor the DLC and a timestamp: bad_length.
  EXPECT_EQ(decode_text("t1239", f), Status::bad_length);
  EXPECT_EQ(decode_text("t1232A0A", f), Status::bad_length);
  EXPECT_EQ(decode_text("t1232A0A1B", f), Status::bad_length);
  EXPECT_EQ(decode_text("t1232A0A1BCD", f), Status::bad_length);
  EXPECT_EQ(decode_text("r1232AB", f), Status::bad_length) << "a remote request has no data digits";
  EXPECT_EQ(f.id, 0x7FFu) << "a rejected line leaves the output alone (still the last good frame)";
}

/// A serial port as a test drives it: bytes to deliver (the host's side), bytes written (what the host would
/// read), room in the transmit ring, an overrun count and a clock.
class FakePort final : public SerialPort {
 public:
  std::deque<std::uint8_t> in;
  std::string out;
  std::size_t room = 4096;
  std::uint64_t lost = 0;
  std::uint64_t t_us = 1000;
  std::size_t read_chunk = 64;  ///< At most this many bytes per read() (a UART ring hands out what it has).

  void feed(const std::string& s) { in.insert(in.end(), s.begin(), s.end()); }
  std::size_t read(std::uint8_t* dst, std::size_t n) noexcept override {
    std::size_t k = 0;
    while (k < n && k < read_chunk && !in.empty()) {
      dst[k++] = in.front();
      in.pop_front();
    }
    return k;
  }
  [[nodiscard]] std::size_t writable() const noexcept override { return room; }
  std::size_t write(const std::uint8_t* src, std::size_t n) noexcept override {
    const std::size_t k = n < room ? n : room;
    out.append(reinterpret_cast<const char*>(src), k);
    room -= k;
    return k;
  }
  [[nodiscard]] std::uint64_t overruns() const noexcept override { return lost; }
  [[nodiscard]] std::uint64_t now_us() const noexcept override { return t_us; }
  /// What the host read: the ring's room comes back.
  std::string take() {
    std::string s;
    s.swap(out);
    room += s.size();
    return s;
  }
};

std::vector<CanFrame> drain(SlcanBus& bus) {
  std::vector<CanFrame> got;
  for (CanFrame f; bus.receive(f) == Status::ok;) got.push_back(f);
  return got;
}

/// The host's O, answered and taken away: the channel is open and the port's output empty.
void open_channel(FakePort& port, SlcanBus& bus) {
  port.feed("O\r");
  (void)drain(bus);
  EXPECT_TRUE(bus.is_open());
  EXPECT_EQ(port.take(), "\r");
}

TEST(SlcanBus, ClosedUntilTheHostOpensItAsAnAdapterIs) {
  FakePort port;
  SlcanBus bus(port);
  EXPECT_FALSE(bus.is_open());
  EXPECT_EQ(bus.send(frame(0x0A0, {1})), Status::interface_down);
  port.feed("t0A0101\r");
  EXPECT_TRUE(drain(bus).empty());
  EXPECT_EQ(port.take(), "\a") << "Lawicel refuses a frame on a closed channel with BEL";
  EXPECT_EQ(bus.slcan_counters().frames_while_closed, 1u);
  // slcand -o -s8 -c: close, set the bit rate, open; each answered with CR.
  port.feed("C\rS8\rO\r");
  (void)drain(bus);
  EXPECT_EQ(port.take(), "\a\r\r") << "C on a closed channel is refused; S8 and O are done";
  EXPECT_TRUE(bus.is_open());
  port.feed("S6\r");
  (void)drain(bus);
  EXPECT_EQ(port.take(), "\a") << "no bit-rate change while open";
  port.feed("C\r");
  (void)drain(bus);
  EXPECT_EQ(port.take(), "\r");
  EXPECT_FALSE(bus.is_open());
}

TEST(SlcanBus, FramesTravelBothWaysAsTheirLines) {
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  // Host to board: a line split over reads of one byte still makes one frame, stamped when its CR arrived.
  port.read_chunk = 1;
  port.feed("t0A0525036A18D4\r");
  port.t_us = 5000;
  CanFrame f;
  std::vector<CanFrame> got;
  for (int i = 0; i < 40 && got.empty(); ++i) {
    if (bus.receive(f) == Status::ok) got.push_back(f);
  }
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x0A0u);
  EXPECT_EQ(got[0].len, 5);
  EXPECT_EQ(got[0].data[4], 0xD4);
  EXPECT_EQ(got[0].timestamp_us, 5000u);
  EXPECT_EQ(bus.counters().rx_frames, 1u);
  EXPECT_TRUE(port.take().empty()) << "frame lines are not answered";
  // Board to host: exactly the frame's line.
  ASSERT_EQ(bus.send(frame(0x1F0, {0xDE, 0xAD})), Status::ok);
  EXPECT_EQ(port.take(), "t1F02DEAD\r");
  EXPECT_EQ(bus.counters().tx_frames, 1u);
  port.read_chunk = 64;
  // With timestamps on (Z1), the board's lines carry now_us in ms mod 60 000: 5 000 us -> 5 ms = 0x0005.
  port.feed("Z1\r");
  (void)drain(bus);
  EXPECT_EQ(port.take(), "\r");
  ASSERT_EQ(bus.send(frame(0x1F0, {})), Status::ok);
  EXPECT_EQ(port.take(), "t1F000005\r");
}

TEST(SlcanBus, CommandsAreAnsweredAndUnknownOnesRefused) {
  FakePort port;
  SlcanBus bus(port);
  port.feed("V\rN\rS9\rQ\rZ2\rM00000000\rm000007FF\rs031C\rF\rO\rF\rO\rL\r");
  (void)drain(bus);
  // V, N: version and serial number; S9 (no such rate), Q (no such command), Z2: BEL; M, m, s: done;
  // F while closed: BEL; O: done; F: no flags; a second O and L while open: BEL.
  EXPECT_EQ(port.take(), "V1013\rNSVFC\r\a\a\a\r\r\r\a\rF00\r\a\a");
  EXPECT_EQ(bus.slcan_counters().commands_refused, 6u);
  EXPECT_EQ(bus.slcan_counters().commands, 7u);
  // L after C: listen only, the board receives but may not transmit.
  port.feed("C\rL\rt1230\r");
  const std::vector<CanFrame> got = drain(bus);
  EXPECT_EQ(port.take(), "\r\r");
  EXPECT_TRUE(bus.listen_only());
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(bus.send(frame(0x123, {})), Status::interface_down);
  EXPECT_TRUE(port.take().empty());
}

/// An independent reading of the format (the header's table as regular expressions) for the random stream:
/// the frame a line must give, or none.
bool reference_frame(const std::string& line, CanFrame& out) {
  static const std::regex base("^([tr])([0-7][0-9A-Fa-f]{2})([0-8])([0-9A-Fa-f]*)$");
  static const std::regex ext("^([TR])([01][0-9A-Fa-f]{7})([0-8])([0-9A-Fa-f]*)$");
  std::smatch m;
  if (!std::regex_match(line, m, base) && !std::regex_match(line, m, ext)) return false;
  const bool rtr = m[1] == "r" || m[1] == "R";
  const std::size_t dlc = std::stoul(m[3]);
  const std::string digits = m[4];
  const std::size_t want = rtr ? 0 : 2 * dlc;
  if (digits.size() != want && digits.size() != want + 4) return false;
  out = CanFrame{};
  out.id = static_cast<std::uint32_t>(std::stoul(m[2], nullptr, 16));
  out.extended = m[1] == "T" || m[1] == "R";
  out.rtr = rtr;
  out.len = static_cast<std::uint8_t>(dlc);
  for (std::size_t i = 0; i < want / 2; ++i)
    out.data[i] = static_cast<std::uint8_t>(std::stoul(digits.substr(2 * i, 2), nullptr, 16));
  return true;
}

TEST(SlcanBus, GarbageIsCountedAndNeverTakenAsAFrame) {
  // A random stream of valid lines (random frames' lines), the same lines damaged (a character replaced,
  // dropped or added) and runs of garbage (SLCAN's own characters, CRs and any byte): every frame the bus
  // delivers must be one the reference finds, in order, and every other line must be counted (rejected,
  // refused as a command, or overrun).
  std::mt19937 rng(20261225);
  const std::string alphabet = "tTrR0123456789ABCDEFabcdef\r\x07 zGSFVMms\xff\x80";
  const auto any_char = [&] { return rng() % 4 == 0 ? static_cast<char>(rng()) : alphabet[rng() % alphabet.size()]; };
  std::string stream;
  while (stream.size() < 200000) {
    const auto kind = static_cast<unsigned>(rng() % 10);
    if (kind < 7) {
      CanFrame f;
      f.extended = rng() % 3 == 0;
      f.id = static_cast<std::uint32_t>(rng()) & (f.extended ? kMaxExtendedId : kMaxStandardId);
      f.rtr = rng() % 8 == 0;
      f.len = static_cast<std::uint8_t>(rng() % 9);
      for (std::size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
      std::string line = encoded(f, rng() % 4 == 0);
      if (kind >= 4) {  // damaged: one character replaced, dropped or added (the CR may be the one)
        const std::size_t at = rng() % line.size();
        const auto how = static_cast<unsigned>(rng() % 3);
        if (how == 0) line[at] = any_char();
        else if (how == 1) line.erase(at, 1);
        else line.insert(at, 1, any_char());
      }
      stream += line;
    } else {
      for (unsigned i = 0, n = 1 + static_cast<unsigned>(rng() % 40); i < n; ++i) stream.push_back(any_char());
    }
  }
  std::string clean;  // (no C, L or O: the channel stays open; no Z: no timestamps on the board's answers)
  for (char c : stream) {
    if (c != 'C' && c != 'L' && c != 'O' && c != 'Z') clean.push_back(c);
  }
  // The reference's line assembly: a line reaching kMaxLineBytes - 1 characters is discarded to its CR.
  std::vector<CanFrame> want, got;
  std::size_t lines = 0, overlong = 0;
  std::string line;
  bool skipping = false;
  for (char ch : clean) {
    const auto c = static_cast<std::uint8_t>(ch);
    if (c == kCr) {
      if (!skipping && !line.empty()) {
        ++lines;
        CanFrame f;
        if (reference_frame(line, f)) want.push_back(f);
      }
      skipping = false;
      line.clear();
    } else if (!skipping) {
      if (line.size() == kMaxLineBytes - 1) {
        skipping = true;
        ++overlong;
        line.clear();
      } else {
        line.push_back(ch);
      }
    }
  }
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  for (std::size_t at = 0; at < clean.size(); at += 48) {
    port.feed(clean.substr(at, 48));
    for (CanFrame f; bus.receive(f) == Status::ok;) got.push_back(f);
    (void)port.take();
  }
  ASSERT_GT(want.size(), 2000u) << "the stream should hold valid lines among the garbage";
  ASSERT_GT(lines, want.size() + 2000u) << "... and invalid ones";
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].id, want[i].id) << "frame " << i;
    EXPECT_EQ(got[i].extended, want[i].extended) << "frame " << i;
    EXPECT_EQ(got[i].rtr, want[i].rtr) << "frame " << i;
    ASSERT_EQ(got[i].len, want[i].len) << "frame " << i;
    for (std::size_t b = 0; b < got[i].len; ++b) EXPECT_EQ(got[i].data[b], want[i].data[b]) << "frame " << i;
  }
  const SlcanCounters& c = bus.slcan_counters();
  EXPECT_EQ(c.line_overruns, overlong);
  EXPECT_EQ(c.bad_format + c.bad_length + c.out_of_range, c.lines_rejected);
  EXPECT_EQ(bus.counters().rx_frames + c.lines_rejected + c.commands_refused + (c.commands - 1), lines)
      << "every complete line is a frame, a rejected frame line, or a command (the opening O aside)";
  EXPECT_GT(c.bad_format, 0u);
  EXPECT_GT(c.bad_length, 0u);
  EXPECT_GT(c.line_overruns, 0u);
  EXPECT_EQ(bus.counters().rx_overflow, 0u) << "(the test drains after every 48 bytes)";
}

TEST(SlcanBus, AnOverlongLineIsDiscardedToItsCrAndTheNextLineIsRead) {
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  port.feed("t123" + std::string(40, 'A') + "\rt1230\r");
  const std::vector<CanFrame> got = drain(bus);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x123u);
  EXPECT_EQ(got[0].len, 0);
  EXPECT_EQ(bus.slcan_counters().line_overruns, 1u);
  EXPECT_EQ(bus.slcan_counters().lines_rejected, 0u) << "an overrun line is not also a rejected one";
}

TEST(SlcanBus, ALineUnderBytesTheUartLostIsDiscarded) {
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  // "t1232A0" arrives, then the UART loses bytes (its overrun count moves), then the rest of some line.
  port.feed("t1232A0");
  EXPECT_TRUE(drain(bus).empty());
  port.lost = 3;
  port.feed("A1\rt4560\r");
  std::vector<CanFrame> got = drain(bus);
  ASSERT_EQ(got.size(), 1u) << "the broken line is dropped, the next one read";
  EXPECT_EQ(got[0].id, 0x456u);
  EXPECT_EQ(bus.slcan_counters().lines_broken, 1u);
  // Bytes lost between lines may have been a line's start: what follows, up to its CR, is not read either
  // (its tail "32A0A1" would be refused as a command anyway, but the tail of an ID could read as a frame).
  port.lost = 5;
  port.feed("2A0A1\rt7890\r");
  got = drain(bus);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x789u);
  EXPECT_EQ(bus.slcan_counters().lines_broken, 2u);
  EXPECT_EQ(bus.slcan_counters().lines_rejected, 0u);
  EXPECT_EQ(bus.slcan_counters().commands_refused, 0u);
}

TEST(SlcanBus, AFullReceiveQueueLosesTheNewestFramesAndCountsThem) {
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  std::string s;
  for (std::size_t i = 0; i < kRxQueueDepth + 3; ++i) s += encoded(frame(static_cast<std::uint32_t>(0x100 + i), {}));
  port.read_chunk = s.size();
  port.feed(s);
  bus.poll();
  EXPECT_EQ(bus.pending(), kRxQueueDepth);
  EXPECT_EQ(bus.counters().rx_overflow, 3u);
  const std::vector<CanFrame> got = drain(bus);
  ASSERT_EQ(got.size(), kRxQueueDepth);
  EXPECT_EQ(got.front().id, 0x100u);
  EXPECT_EQ(got.back().id, 0x100u + kRxQueueDepth - 1) << "the oldest are kept, in order";
  (void)port.take();
  port.feed("F\r");
  (void)drain(bus);
  EXPECT_EQ(port.take(), "F08\r") << "Lawicel's data-overrun flag";
}

TEST(SlcanBus, TransmitRefusalsLeaveNoPartialLine) {
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  port.room = 9;  // "t1F02DEAD\r" is 10 bytes
  EXPECT_EQ(bus.send(frame(0x1F0, {0xDE, 0xAD})), Status::tx_queue_full);
  EXPECT_TRUE(port.take().empty()) << "never half a line";
  EXPECT_EQ(bus.counters().tx_dropped, 1u);
  port.room = 100;
  port.t_us = 2000;
  EXPECT_EQ(bus.send(frame(0x1F0, {1}), 1999), Status::tx_deadline_missed);
  EXPECT_EQ(bus.counters().tx_deadline_missed, 1u);
  EXPECT_EQ(bus.send(frame(0x1F0, {1}), 2000), Status::ok) << "a deadline not yet passed is met";
  CanFrame fd = frame(0x1F0, {1});
  fd.fd = true;
  EXPECT_EQ(bus.send(fd), Status::not_supported);
  CanFrame bad = frame(0x1F0, {});
  bad.len = 9;
  EXPECT_EQ(bus.send(bad), Status::invalid_argument);
  EXPECT_EQ(port.take(), "t1F0101\r");
  EXPECT_EQ(bus.counters().tx_frames, 1u);
}

TEST(SlcanBus, SoftwareFiltersPassTheirIdsAndCountTheRest) {
  FakePort port;
  SlcanBus bus(port);
  open_channel(port, bus);
  const CanFilter only{0x0A0, 0x7F8, false};  // base 0x0A0-0x0A7
  ASSERT_EQ(bus.set_filters(&only, 1), Status::ok);
  port.feed("t0A00\rt0A70\rt0A80\rT000000A00\r");
  const std::vector<CanFrame> got = drain(bus);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, 0x0A0u);
  EXPECT_EQ(got[1].id, 0x0A7u);
  EXPECT_EQ(bus.counters().rx_filtered, 2u) << "0x0A8, and the extended 0x0A0 (the format is part of the filter)";
  CanFilter many[kMaxFilters + 1]{};
  EXPECT_EQ(bus.set_filters(many, kMaxFilters + 1), Status::invalid_argument);
  EXPECT_EQ(bus.set_filters(nullptr, 1), Status::invalid_argument);
}

}  // namespace
}  // namespace svfc::hal::slcan
