// SPDX-License-Identifier: BSD-3-Clause
// Writes the fuzz targets' seed corpora and dictionaries: svfc_fuzz_corpus DIR writes DIR/corpus/NAME/* and
// DIR/dict/NAME.dict (the committed ones are tests/fuzz/corpus and tests/fuzz/dict; the test
// fuzz_corpus_current checks they are what this writes). Seeds are small valid and near-valid inputs in
// each target's input format: real frames from the codec, real TOML from profiles/ and scenarios/, the
// configuration keys with their defaults, CSV tables. Regression inputs (regress-*) are kept by hand.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "svfc/hal/can/protocol.hpp"
#include "svsim/config/sim_config.hpp"

namespace {

namespace can = svfc::hal::can;
namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;
using svfc::Status;
using svfc::hal::CanFrame;

fs::path g_out;

void write(const std::string& target, const std::string& name, const void* data, std::size_t n) {
  const fs::path dir = g_out / "corpus" / target;
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
  if (!out) {
    std::fprintf(stderr, "svfc_fuzz_corpus: cannot write %s\n", (dir / name).c_str());
    std::exit(1);
  }
}
void write(const std::string& target, const std::string& name, const Bytes& b) {
  write(target, name, b.data(), b.size());
}
void write(const std::string& target, const std::string& name, const std::string& s) {
  write(target, name, s.data(), s.size());
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;  // (not istreambuf_iterator: GCC 12 -O3 warns falsely of a null dereference there)
  os << in.rdbuf();
  return os.str();
}

void u8(Bytes& b, unsigned v) { b.push_back(static_cast<std::uint8_t>(v)); }
void u16(Bytes& b, unsigned v) {
  u8(b, v & 0xFFU);
  u8(b, (v >> 8U) & 0xFFU);
}
void i16(Bytes& b, int v) { u16(b, static_cast<unsigned>(static_cast<std::uint16_t>(static_cast<std::int16_t>(v)))); }
/// A value in fuzz_support.hpp's Input::value() encoding: exactly this double (the raw-bits selector).
void value(Bytes& b, double x) {
  u8(b, 207);  // >= 200 and % 8 == 7: the raw bit pattern follows
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  for (int i = 0; i < 8; ++i) u8(b, static_cast<unsigned>((bits >> (8U * static_cast<unsigned>(i))) & 0xFFU));
}

std::size_t protocol_index(std::uint32_t id) {
  // fuzz_support.hpp's kProtocolIds, in its order.
  const std::uint32_t ids[] = {0x0A0, 0x0A1, 0x0A2, 0x0A3, 0x0A4, 0x110, 0x111, 0x112,
                               0x1F0, 0x0B0, 0x0B1, 0x0B2, 0x0B3, 0x0B4, 0x113};
  for (std::size_t i = 0; i < sizeof ids / sizeof ids[0]; ++i) {
    if (ids[i] == id) return i;
  }
  return 0;
}

/// A protocol frame in frame_from()'s encoding: ID by index, no flags, its length, its payload (with its CRC).
void frame(Bytes& b, const CanFrame& f) {
  u8(b, 0);
  u8(b, static_cast<unsigned>(protocol_index(f.id)));
  u8(b, f.len == can::kActuatorLen ? 1 : 0);
  for (std::size_t i = 0; i < f.len; ++i) u8(b, f.data[i]);
}
/// A CAN FD protocol frame (SENS_SAMPLE_FD) in frame_from()'s encoding: ID by index, the FD and BRS flags, the
/// FD length 20 (frame_from()'s FD lengths {12, 16, 20, ...} indexed by the selector mod 7: 0x41 % 7 = 2),
/// its payload.
void fd_frame(Bytes& b, const CanFrame& f) {
  u8(b, 0x4U);
  u8(b, static_cast<unsigned>(protocol_index(f.id)));
  u8(b, 0x04U | 0x08U);
  u8(b, 0x41U);
  for (std::size_t i = 0; i < f.len; ++i) u8(b, f.data[i]);
}
/// Any frame in frame_from()'s encoding: raw ID, flags, any length (any_length), payload, optionally a CRC fix.
void raw_frame(Bytes& b, std::uint32_t id, unsigned flags, unsigned len, const Bytes& payload, bool fix_crc) {
  u8(b, 3U | 0x4U | (fix_crc ? 0x8U : 0U));
  u16(b, id & 0xFFFFU);
  u16(b, id >> 16U);
  u8(b, flags);
  u8(b, 0x80);
  u8(b, len);
  for (std::size_t i = 0; i < len && i < 64; ++i) u8(b, i < payload.size() ? payload[i] : 0);
}

CanFrame actuator(std::uint8_t i, double v, std::uint8_t ctr, bool keepalive = false) {
  CanFrame f;
  (void)can::encode(can::ActuatorCommand{i, v, keepalive}, ctr, f);
  return f;
}
CanFrame feedback(std::uint8_t i, double v, std::uint8_t ctr, bool at_travel = false, bool timed_out = false) {
  CanFrame f;
  (void)can::encode(can::ActuatorFeedback{i, v, at_travel, timed_out}, ctr, f);
  return f;
}
CanFrame attitude(double phi, double theta, std::uint8_t seq, std::uint8_t ctr) {
  CanFrame f;
  (void)can::encode(can::SensorAttitude{phi, theta, seq, false}, ctr, f);
  return f;
}
CanFrame rates(double a, double b, double c, std::uint8_t ctr) {
  CanFrame f;
  (void)can::encode(can::SensorRates{a, b, c, false}, ctr, f);
  return f;
}
CanFrame psi_velocity(double psi, double v, double w, std::uint8_t ctr) {
  CanFrame f;
  (void)can::encode(can::SensorPsiVelocity{psi, v, w, false}, ctr, f);
  return f;
}
CanFrame sample_fd(double phi, double theta, double psi, double p, std::uint8_t seq, std::uint8_t ctr) {
  CanFrame f;
  (void)can::encode(can::SensorSampleFd{{phi, theta, seq, false}, {p, -p, 0.5 * p, false}, {psi, 1.5, -0.25, false}},
                    ctr, f);
  return f;
}
CanFrame status(Status s, std::uint8_t mode, std::uint16_t events, std::uint16_t rejected, std::uint8_t ctr) {
  CanFrame f;
  (void)can::encode(can::FirmwareStatus{s, mode, events, rejected}, ctr, f);
  return f;
}

// --- codec ---------------------------------------------------------------------------------------------------

void codec() {
  const auto decode_op = [](Bytes& b, const CanFrame& f) {
    u8(b, 0);
    frame(b, f);
  };
  struct Named {
    const char* name;
    CanFrame f;
  };
  const Named frames[] = {
      {"cav", actuator(0, 0.1, 0)},
      {"fin1-negative", actuator(1, -0.436, 5)},
      {"fin4-keepalive", actuator(4, 0.002, 15, true)},
      {"fin2-max", actuator(2, 32.767, 7)},
      {"feedback-fin3", feedback(3, -0.2, 4)},
      {"feedback-cav-timed-out", feedback(0, 0.0, 11, false, true)},
      {"feedback-fin1-at-travel", feedback(1, 0.436, 0, true)},
      {"attitude", attitude(0.1, -0.05, 42, 3)},
      {"attitude-saturated", attitude(6.0, -6.0, 9, 9)},
      {"rates", rates(0.5, -1.25, 10.0, 1)},
      {"velocity", psi_velocity(3.1415, 1.5, -0.25, 12)},
      {"status-ok", status(Status::ok, 0x01, 17, 0, 2)},
      {"status-failsafe", status(Status::failsafe, 0x17, 65535, 1000, 14)},
  };
  for (const Named& n : frames) {
    Bytes b;
    decode_op(b, n.f);
    write("codec", std::string("decode-") + n.name, b);
    // Near-valid: one bit flipped in each payload byte, the CRC byte included.
    for (std::size_t byte = 0; byte < n.f.len; byte += 3) {
      CanFrame g = n.f;
      g.data[byte] = static_cast<std::uint8_t>(g.data[byte] ^ 0x10U);
      Bytes c;
      decode_op(c, g);
      write("codec", std::string("decode-") + n.name + "-flip" + std::to_string(byte), c);
    }
  }
  {  // The sample in one CAN FD frame: valid, saturated, bit-flipped, and as a classic frame.
    const CanFrame fd = sample_fd(0.1, -0.05, 3.1, 1.25, 42, 3);
    const CanFrame sat = sample_fd(6.0, -6.0, 0.0, 40.0, 9, 15);
    for (const auto& [name, f] : {std::pair<const char*, CanFrame>{"fd-sample", fd}, {"fd-sample-saturated", sat}}) {
      Bytes b;
      u8(b, 0);
      fd_frame(b, f);
      write("codec", std::string("decode-") + name, b);
    }
    for (std::size_t byte = 0; byte < fd.len; byte += 5) {
      CanFrame g = fd;
      g.data[byte] = static_cast<std::uint8_t>(g.data[byte] ^ 0x04U);
      Bytes c;
      u8(c, 0);
      fd_frame(c, g);
      write("codec", "decode-fd-sample-flip" + std::to_string(byte), c);
    }
    Bytes classic(fd.data.begin(), fd.data.begin() + fd.len);
    Bytes c;
    u8(c, 0);
    raw_frame(c, fd.id, 0, fd.len, classic, true);
    write("codec", "decode-fd-sample-as-classic", c);
    Bytes e;  // an FD-sample round trip (op 1, kind 5): values at the edges and not finite
    u8(e, 1);
    u8(e, 5);
    u8(e, 0x13);
    for (double v : {0.1, -3.2, 3.14159, 40.0, -32.7675, 0.0005, 1.23, std::numeric_limits<double>::infinity()})
      value(e, v);
    u16(e, 300);
    for (int i = 0; i < 3; ++i) u8(e, 1);
    write("codec", "encode-fd-sample", e);
  }
  {  // Near-valid: extended, remote, FD, BRS, ESI and error-frame variants; wrong lengths; not available.
    const CanFrame a = attitude(0.1, 0.2, 7, 4);
    Bytes payload(a.data.begin(), a.data.begin() + 8);
    const unsigned flags[] = {0x01, 0x02, 0x04, 0x08, 0x10, 0x20};
    const char* names[] = {"extended", "rtr", "fd", "brs", "esi", "error"};
    for (std::size_t i = 0; i < 6; ++i) {
      Bytes b;
      u8(b, 0);
      raw_frame(b, a.id, flags[i], 8, payload, true);
      write("codec", std::string("decode-attitude-") + names[i], b);
    }
    for (unsigned len : {0U, 1U, 7U, 9U, 64U, 255U}) {
      Bytes b;
      u8(b, 0);
      raw_frame(b, a.id, 0, len, payload, true);
      write("codec", "decode-attitude-len" + std::to_string(len), b);
    }
    CanFrame na = actuator(3, 0.0, 1);
    na.data[2] = 0x00;  // -2^23 in the 24-bit deflection field
    na.data[3] = 0x00;
    na.data[4] = 0x80;
    na.data[0] = can::frame_crc(na);
    Bytes b;
    decode_op(b, na);
    write("codec", "decode-fin3-not-available", b);
    CanFrame unknown = status(Status::ok, 0, 0, 0, 0);
    unknown.data[2] = 99;  // no such Status
    unknown.data[0] = can::frame_crc(unknown);
    Bytes c;
    decode_op(c, unknown);
    write("codec", "decode-status-unknown-status", c);
  }
  // Round trips: in range, at the rounding edges, beyond the range, not finite.
  const double values[] = {0.0,
                           0.1,
                           -0.4365,
                           0.0005,
                           0.0015,
                           32.767,
                           32.7675,
                           -32.7685,
                           1e300,
                           -0.0,
                           std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()};
  for (unsigned i = 0; i < sizeof values / sizeof values[0]; ++i) {
    Bytes b;
    u8(b, 1);
    u8(b, 0);             // actuator
    u8(b, i);             // counter
    u8(b, i % 6);         // index (5: invalid)
    value(b, values[i]);  // deflection
    u8(b, i & 1U);        // keepalive
    write("codec", "encode-actuator-" + std::to_string(i), b);
  }
  for (unsigned kind = 1; kind <= 3; ++kind) {
    Bytes b;
    u8(b, 1);
    u8(b, kind);
    u8(b, 0x1F);  // counter beyond 15 (masked)
    const double lsb = kind == 1 ? 1e-4 : kind == 2 ? 1e-3 : 1e-2;
    value(b, 0.12345);
    value(b, -32767.5 * lsb);
    value(b, 40000.0 * lsb);
    u16(b, 65535);
    u8(b, 1);
    write("codec", "encode-sensor-" + std::to_string(kind), b);
  }
  for (unsigned raw : {0U, 7U, 21U, 40U, 200U}) {
    Bytes b;
    u8(b, 1);
    u8(b, 4);  // status
    u8(b, 3);
    u8(b, 0x80);
    u8(b, raw);
    u8(b, 0x1B);
    u16(b, 1234);
    u16(b, 65535);
    write("codec", "encode-status-" + std::to_string(raw), b);
  }
  {  // Alive counters: in sequence, a repeat, a loss and resync, a stray frame, a reset.
    const Bytes runs[] = {
        {2, 20, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3},
        {2, 10, 0, 1, 1, 2, 5, 6, 7, 3, 0xC0, 9},
        {2, 12, 0, 1, 9, 2, 3, 10, 11, 12, 0x30, 0x31, 0x22, 0x23},
    };
    int i = 0;
    for (const Bytes& r : runs) write("codec", "sequence-" + std::to_string(i++), r);
  }
}

// --- control_node --------------------------------------------------------------------------------------------

/// One complete sample (op 0): its selector (order, no loss, +1), then three frames with small values.
void cn_sample(Bytes& b, int phi, int theta, int psi) {
  u8(b, 0);
  u8(b, 0);
  for (int kind = 0; kind < 3; ++kind) {
    u8(b, 0);  // small values
    if (kind == 0) {
      u8(b, static_cast<unsigned>(static_cast<std::uint8_t>(static_cast<std::int8_t>(phi))));
      u8(b, static_cast<unsigned>(static_cast<std::uint8_t>(static_cast<std::int8_t>(theta))));
      u8(b, static_cast<unsigned>(static_cast<std::uint8_t>(static_cast<std::int8_t>(psi))));
    } else {
      for (int i = 0; i < (kind == 2 ? 2 : 3); ++i) u8(b, 0);
    }
  }
}
void cn_step(Bytes& b, unsigned delta_sel = 0, unsigned deadline_sel = 0) {
  u8(b, 8);
  u8(b, delta_sel);
  u8(b, deadline_sel);
  if ((deadline_sel & 0x20U) != 0) u16(b, 1000);
}

void control_node() {
  struct Seed {
    const char* name;
    bool flt;
    Bytes config;
  };
  const Seed configs[] = {
      {"paper-double", false, {0x00}},
      {"paper-float", true, {0x00}},
      {"flyable-float", true, {0x01}},
      {"flyable-double-timing", false, {0x11, 10, 9, 19, 50}},
      {"travel-safe", false, {0x06, 40, 60, 60, 60, 60, 20, 236, 0, 100, 156}},
      {"travel-slew-gain", true, {0x4A, 10, 20, 30, 40, 50, 0, 1, 2, 3, 4, 6}},
      {"trigger-off", false, {0x20, 0, 0}},
      {"flyable-feedback", true, {0x21, 1, 1}},
  };
  for (const Seed& c : configs) {
    {  // Samples and steps: the normal flow.
      Bytes b;
      u8(b, c.flt ? 1 : 0);
      b.insert(b.end(), c.config.begin(), c.config.end());
      for (int k = 0; k < 40; ++k) {
        cn_sample(b, 100 - 5 * k, k % 7, -k);
        cn_step(b);
      }
      write("control_node", std::string(c.name) + "-flow", b);
    }
    {  // Silence into failsafe, then recovery; a bus-off period; a missed deadline; a jump of many periods.
      Bytes b;
      u8(b, c.flt ? 1 : 0);
      b.insert(b.end(), c.config.begin(), c.config.end());
      cn_sample(b, 10, 0, 0);
      cn_step(b);
      for (int k = 0; k < 12; ++k) cn_step(b, 199);
      cn_step(b, 230);
      for (int k = 0; k < 5; ++k) {
        cn_sample(b, 10, 0, 0);
        cn_step(b);
      }
      u8(b, 6);
      cn_sample(b, 10, 0, 0);
      cn_step(b);
      u8(b, 6);
      cn_sample(b, 10, 0, 0);
      cn_step(b, 0, 0xE0);
      cn_sample(b, 10, 0, 0);
      cn_step(b, 255);
      write("control_node", std::string(c.name) + "-failsafe", b);
    }
    {  // Samples arriving late and early, steps that skip periods, time moving on with deadlines.
      Bytes b;
      u8(b, c.flt ? 1 : 0);
      b.insert(b.end(), c.config.begin(), c.config.end());
      for (int k = 0; k < 30; ++k) {
        if (k % 3 != 2) cn_sample(b, k - 15, 15 - k, k % 4);
        cn_step(b, static_cast<unsigned>(k % 4 == 0 ? 5 : 0), k % 5 == 0 ? 0xA0U : 0x20U);
      }
      write("control_node", std::string(c.name) + "-timing", b);
    }
  }
  {  // Bad frames between samples: arbitrary, flipped, foreign IDs, direct on_frame with odd lengths.
    Bytes b;
    u8(b, 0);
    u8(b, 0);
    for (int k = 0; k < 10; ++k) {
      cn_sample(b, 5, 5, 5);
      u8(b, 3);  // arbitrary frame via the bus
      frame(b, actuator(static_cast<std::uint8_t>(k % 5), 0.1, 0));
      u8(b, 4);  // flipped sensor frame
      u8(b, static_cast<unsigned>(k % 3));
      u8(b, static_cast<unsigned>(k));
      u8(b, 0);
      for (int i = 0; i < 3; ++i) u8(b, 1);
      u8(b, 0);
      u8(b, static_cast<unsigned>(k * 8 + 3));
      u8(b, static_cast<unsigned>(k & 1));
      u8(b, 5);  // direct on_frame, any length
      u8(b, 1);
      raw_frame(b, 0x110, 0, static_cast<unsigned>(k * 25), {}, true);
      u8(b, 2);  // one sensor frame, any counter
      u8(b, static_cast<unsigned>(k % 3));
      u8(b, static_cast<unsigned>(k * 7));
      u8(b, 0xFF);
      for (int i = 0; i < 6; ++i) u8(b, 0x7F);
      cn_step(b);
    }
    write("control_node", "bad-frames", b);
  }
  {  // Attitude beyond pi (out_of_range), counter jumps, lost frames.
    Bytes b;
    u8(b, 1);
    u8(b, 0);
    for (int k = 0; k < 20; ++k) {
      u8(b, 0);
      u8(b, static_cast<unsigned>((k % 6) | ((k % 4 == 0) ? 0x18 : 0) | ((k % 5 == 0) ? 0x80 : 0)));
      for (int kind = 0; kind < 3; ++kind) {
        u8(b, kind == 0 ? 1 : 0);  // attitude anywhere in the frame's range
        for (int i = 0; i < (kind == 0 ? 3 : kind == 1 ? 3 : 2); ++i) {
          if (kind == 0) i16(b, 32000 - 1000 * k);
          else u8(b, 2);
        }
      }
      cn_step(b, static_cast<unsigned>(k));
    }
    write("control_node", "beyond-pi-jumps", b);
  }
  {  // Position reports (op 7) with the flyable profile using them: in sequence, timed out, out of sequence.
    Bytes b;
    u8(b, 0);
    for (unsigned x : {0x21U, 1U, 1U}) u8(b, x);
    for (int k = 0; k < 12; ++k) {
      u8(b, 7);
      u8(b, static_cast<unsigned>(k % 5) | (k == 6 ? 0x40U : 0U) | (k == 9 ? 0x20U : 0U));
      u8(b, static_cast<unsigned>(static_cast<std::uint8_t>(static_cast<std::int8_t>(k * 7 - 40))));
      cn_sample(b, k, -k, 0);
      cn_step(b);
    }
    u8(b, 7);
    u8(b, 0x83);  // fin 3, any counter
    u8(b, 0x10);
    u8(b, 5);
    cn_step(b);
    write("control_node", "feedback", b);
  }
  {  // Whole samples as one CAN FD frame (op 10): in sequence, then any counter, bit-flipped, as a classic frame.
    for (const bool flt : {false, true}) {
      Bytes b;
      u8(b, flt ? 1 : 0);
      u8(b, flt ? 1 : 0);  // the paper or the flyable profile
      for (int k = 0; k < 30; ++k) {
        u8(b, 10);
        const unsigned sel = k < 20 ? 0U : k == 22 ? 0x80U : k == 24 ? 0x08U : k == 26 ? 0x10U : k == 28 ? 0x20U : 0U;
        u8(b, sel);
        for (int i = 0; i < 8; ++i)
          u8(b, static_cast<unsigned>(static_cast<std::uint8_t>(static_cast<std::int8_t>(k - 15 + i))));
        if (sel == 0x80U) u8(b, 3);   // the counter
        if (sel == 0x08U) u8(b, 77);  // the bit to flip
        cn_step(b);
      }
      write("control_node", std::string("fd-samples-") + (flt ? "float" : "double"), b);
    }
  }
}

// --- nodes ---------------------------------------------------------------------------------------------------

void nodes() {
  const auto cmd = [](Bytes& b, unsigned index, int raw, bool keepalive) {
    u8(b, 0);
    u8(b, (index % 5U) | 0x40U | (keepalive ? 0x20U : 0U));
    i16(b, raw);
  };
  struct Cfg {
    const char* name;
    unsigned limit, timeout;
  };
  for (const Cfg& c : {Cfg{"limit-0.05", 4, 20}, Cfg{"limit-0.5", 49, 150}, Cfg{"limit-1", 99, 100},
                       Cfg{"limit-2.5", 249, 5}, Cfg{"limit-32", 250, 50}, Cfg{"limit-40", 255, 0}}) {
    const auto head = [&c](Bytes& b) {
      u8(b, c.limit);
      u8(b, c.timeout);
      for (int i = 0; i < 5; ++i) u8(b, static_cast<unsigned>(i * 3));
    };
    {  // Commands every millisecond with a keepalive every tenth, then silence: every actuator times out.
      Bytes b;
      head(b);
      for (int k = 0; k < 30; ++k) {
        for (unsigned i = 0; i < 5; ++i) cmd(b, i, (k * 37 - 400) * static_cast<int>(i + 1), k % 10 == 9);
        u8(b, 5);
        u16(b, 100);  // 1 ms
        u8(b, 4);     // tick
      }
      u8(b, 5);
      u16(b, 60000);  // 0.6 s
      u8(b, 4);
      write("nodes", std::string("commands-") + c.name, b);
    }
    {  // The frame's whole range: most beyond the accept limit.
      Bytes b;
      head(b);
      for (int k = 0; k < 20; ++k) {
        cmd(b, static_cast<unsigned>(k % 5), 32767 - 3449 * k, false);
        u8(b, 5);
        u16(b, 500);
        u8(b, 4);
      }
      write("nodes", std::string("range-") + c.name, b);
    }
    {  // One actuator only, keepalives only, slow: the others stay neutral, this one times out and returns.
      Bytes b;
      head(b);
      for (int k = 0; k < 12; ++k) {
        cmd(b, 2, 100, true);
        u8(b, 5);
        u16(b, static_cast<unsigned>(2000 * k));
        u8(b, 4);
      }
      write("nodes", std::string("keepalive-") + c.name, b);
    }
  }
  {  // Out of sequence, beyond the limit, foreign IDs, bit flips, extended, odd lengths.
    Bytes b;
    u8(b, 20);
    u8(b, 10);
    for (int i = 0; i < 5; ++i) u8(b, 0);
    for (int k = 0; k < 16; ++k) {
      u8(b, 0);
      u8(b, static_cast<unsigned>(0x90 | (k % 8)));  // any index 0-7, small value, random counter
      i16(b, k * 16 - 100);
      u8(b, static_cast<unsigned>(k * 5));
      u8(b, 3);  // mutated
      u8(b, static_cast<unsigned>(k % 5));
      i16(b, k * 3);
      u8(b, static_cast<unsigned>(k * 11));
      u8(b, 0);
      u8(b, static_cast<unsigned>(k));
      u8(b, 2);  // arbitrary
      raw_frame(b, 0xA0U + static_cast<unsigned>(k % 6), k % 3 == 0 ? 0x21U : 0U, static_cast<unsigned>(k * 3),
                {0, static_cast<std::uint8_t>(k), 1, 2}, true);
    }
    write("nodes", "rejections", b);
  }
  {  // Sensor samples: in range, angles to wrap, saturating values.
    const double states[][12] = {
        {0, 0, 0, 0.1, -0.05, 0.2, 0, 0.5, -0.25, 0.1, 0.2, 0.3},
        {10, -5, 2, 3.5, -7.0, 100.0, 0, 1, 2, 3, 4, 5},
        {0, 0, 0, 0, 0, 0, 0, 400.0, -400.0, 40.0, -40.0, 1e6},
    };
    Bytes b;
    u8(b, 100);
    u8(b, 100);
    for (int i = 0; i < 5; ++i) u8(b, 0);
    for (const auto& x : states) {
      u8(b, 7);
      for (double v : x) value(b, v);
    }
    write("nodes", "sensor-samples", b);
  }
}

// --- config_set and config_toml -------------------------------------------------------------------------------

std::set<std::string> g_words;  // dictionary words: key names and the values the keys take

void config() {
  const std::vector<svsim::ConfigKey> keys = svsim::list_keys();
  std::string all, firmware;
  std::map<std::string, std::string> sections;
  for (const svsim::ConfigKey& k : keys) {
    const std::string kv = k.key + "=" + k.default_value + "\n";
    all += kv;
    if (k.firmware) firmware += kv;
    sections[k.key.substr(0, k.key.find('.'))] += kv;
    g_words.insert(k.key);
    const auto open = k.help.rfind(" (");
    if (open != std::string::npos && k.help.back() == ')') {  // choice keys list their values: (a|b|c)
      std::stringstream ss(k.help.substr(open + 2, k.help.size() - open - 3));
      for (std::string v; std::getline(ss, v, '|');) {
        if (!v.empty() && v.find(' ') == std::string::npos) g_words.insert(v);
      }
    }
  }
  write("config_set", "all-defaults", all);
  write("config_set", "firmware-defaults", firmware);
  for (const auto& [section, kv] : sections) write("config_set", "defaults-" + section, kv);
  write("config_set", "flyable",
        "controller.p=30,40,40\ncontroller.q=1\ncontroller.chi2=30,40,40\ncontroller.chi3=0.05\ncontroller.chi1=0\n"
        "controller.switching=boundary-layer\ncontroller.event_gain=off\ncontroller.lag_target_s=0.01\n"
        "trigger.space=effect\ntrigger.g_effect=0.5,0.05,0.05,0.05\nobserver.input=applied\n"
        "allocation.mode=constrained\nallocation.priority=pitch,heave,roll,yaw\n"
        "limits.travel_rad=0.349,0.436,0.436,0.436,0.436\nlimits.slew_rad_s=10.5\nservo_model.lag_s=0.02\n"
        "heave.enabled=on\ngovernor.pitch=on\ngovernor.yaw=on\n");
  const char* near[] = {
      "controller.p=1,2",
      "controller.p=1,2,3,4",
      "controller.p= 1 , 2 ,3 ",
      "vehicle.mass_kg=-1",
      "vehicle.mass_kg=1e999",
      "vehicle.mass_kg=0x1p4",
      "vehicle.mass_kg=nan",
      "vehicle.mass_kg=",
      "vehicle.mass_kg",
      "=5",
      " = ",
      "no.such.key=1",
      "trigger.test=bogus",
      "trigger.a_et=1",
      "allocation.priority=roll,roll,yaw,heave",
      "allocation.priority=roll,pitch,yaw",
      "model.inertia=as-printed\nvehicle.jx_kg_m2=1",
      "node.failsafe_ms=1\nnode.sensor_timeout_ms=50",
      "controller.dt_s=1e-9\nnode.status_ms=1e9",
      "vehicle.cavitation_number=0.001",
      "vehicle.tail_radius_m=10",
      "reference.table= /tmp/x.csv ",
      "plant.scale.inertia=2\nplant.vehicle.mass_kg=30\nplant.dt_s=0.0003",
      "trigger.space=actuator",
      "heave.enabled=on",
      "node.safe_command_rad=0.5\nlimits.travel_rad=0.1",
      "observer.alpha=0.6",
      "controller.gamma1=10",
  };
  int i = 0;
  for (const char* s : near) write("config_set", "near-" + std::to_string(i++), std::string(s));

  for (const char* dir : {"profiles", "scenarios"}) {
    for (const fs::directory_entry& e : fs::directory_iterator(fs::path(SVFC_SOURCE_DIR) / dir)) {
      if (e.path().extension() == ".toml") {
        write("config_toml", std::string(dir) + "-" + e.path().stem().string(), read(e.path()));
      }
    }
  }
  const char* toml[] = {
      "[vehicle]\nmass_kg = 22\n",
      "vehicle.mass_kg = 22.5\ncontroller.p = [1, 2, 3]\n",
      "[controller]\np = [1.0, 2.0]\n",
      "[controller]\np = [1, true, 3]\n",
      "[controller]\np = \"1,2,3\"\n",
      "[trigger]\nenabled = false\ntest = 'norm'\n",
      "[trigger]\nenabled = 1\n",
      "[reference]\ntable = \"ref.csv\"\n",
      "[node]\nkeepalive_ms = 1e3\nstatus_ms = +inf\n",
      "[node]\nsafe_command_rad = [0, 0.1, -0.1, 0, 0]\n",
      "a = { b = 1, c = [2, 3] }\n",
      "[[vehicle]]\nmass_kg = 1\n",
      "[vehicle]\nmass_kg = 1\n[vehicle]\nmass_kg = 2\n",
      "x = 1979-05-27T07:32:00Z\n",
      "x = \"\"\"\nmulti\nline\"\"\"\n",
      "x = '''raw\\n'''\n",
      "\"quoted key\" = 1\n'' = 2\n",
      "x = 0x1F\ny = 0o17\nz = 0b101\nw = 1_000\n",
      "x = [[1, 2], [3]]\n",
      "x = \"\\u0041\\t\"\n",
      "[a.b.c]\nd = 1\n",
      "x = 1\r\ny = 2\r\n",
      "x = \"unterminated\n",
      "= 1\n",
      "[vehicle\nmass_kg = 1\n",
  };
  i = 0;
  for (const char* s : toml) write("config_toml", "snippet-" + std::to_string(i++), std::string(s));
}

// --- CSV -----------------------------------------------------------------------------------------------------

void csv() {
  const char* tables[] = {
      "t,phi,theta,psi\n0,0,0,0\n1,0.1,0,0\n",
      "t,phi,theta,psi\n0,0,0.1,0\n0.5,0,0.05,0.02\n1,0,0,0.04\n2,0.2,-0.1,0.04\n",
      "t, phi ,theta,psi\r\n0,0,0,0\r\n\r\n  \r\n1e-3,1,2,3\r\n",
      "t,phi,theta,psi\n0,0,0,0\n",
      "t,phi,theta\n0,0,0\n1,0,0\n",
      "t,phi,theta,psi\n0.1,0,0,0\n1,0,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n0,0,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n1,nan,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n1,1e999,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n1,0x1p-3,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n1,,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n1,0,0,0,0\n",
      "t,phi,theta,psi\n-0,0,0,0\n1e-300,1e300,-1e300,0\n2,0,0,0\n",
      "",
      "\n\n",
      "t,phi,theta,psi",
      "t,phi,theta,psi\n0,0,0,0\n0.001,0,0,0\n0.002,0.001,0,0\n0.003,0.002,0,0\n0.004,0.003,0,0\n",
      "t,phi,theta,psi\n0,3.14159,-3.14159,1\n10,-3.14159,3.14159,-1\n",
      "t,phi,theta,psi\n0,0,0,0\n1e308,1,1,1\n",
      "t,phi,theta,psi\n0,0,0,0\n5e-324,1,1,1\n",
      "t,phi,theta,psi\n0,0,0,0\n1,0,0,0\n0.5,0,0,0\n",
      "phi,t,theta,psi\n0,0,0,0\n1,0,0,0\n",
      "T,PHI,THETA,PSI\n0,0,0,0\n1,0,0,0\n",
      "t,phi,theta,psi,\n0,0,0,0,\n1,0,0,0,\n",
      "\tt\t,\tphi,theta\t,psi\n\t0,0\t, 0 ,0\n1 ,2, 3,4\n",
      "t,phi,theta,psi\n0,+0.1,-.5,1.e-2\n1,1E1,0,0\n",
      "t,phi,theta,psi\n0,0,0,0\n1,0 0,0,0\n",
      "t,phi,theta,psi\r\n0,0,0,0\r\n1,0,0,0",
  };
  int i = 0;
  for (const char* s : tables) write("reference_table", "table-" + std::to_string(i++), std::string(s));
  const char* schedules[] = {
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0.1,0,0,0,0\n0.5,0,0,0,0,0.2\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n",
      "t, delta_c ,delta_f1,delta_f2,delta_f3,delta_f4\r\n0,0,0,0,0,0\r\n\r\n0.01,0.349,-0.436,0.436,0,0\r\n",
      "t,delta_c\n0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0.1,0,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n0,0,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,x,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,inf,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,1e-320,0,0,0,0\n1,0x10,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n",
      "",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n1,0.1,0,0,0,0\n2,0,0.1,0,0,0\n3,0,0,0.1,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n1e308,1,1,1,1,1\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n1,0,0,0,0,0\n0.5,0,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4,extra\n0,0,0,0,0,0,0\n",
      "delta_c,t,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n",
      " t , delta_c , delta_f1 , delta_f2 , delta_f3 , delta_f4 \n 0 , 0 , 0 , 0 , 0 , 0 \n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,nan,0,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0,\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n-0,0,0,0,0,0\n1,1e-3,-1e-3,0,0,0\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n1,0 ,0,0,0,0x\n",
      "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\r\n0,0,0,0,0,0",
  };
  i = 0;
  for (const char* s : schedules) write("schedule", "schedule-" + std::to_string(i++), std::string(s));
}

// --- dictionaries --------------------------------------------------------------------------------------------

void dict(const std::string& name, const std::set<std::string>& words) {
  fs::create_directories(g_out / "dict");
  std::ofstream out(g_out / "dict" / (name + ".dict"), std::ios::trunc);
  out << "# Written by svfc_fuzz_corpus (tests/fuzz/make_corpus.cpp).\n";
  for (const std::string& w : words) {
    out << '"';
    for (char c : w) {  // libFuzzer's escapes: \\, \" and \xHH
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        out << '\\' << c;
      } else if (u < 0x20 || u >= 0x7F) {
        static const char* const kHex = "0123456789ABCDEF";
        out << "\\x" << kHex[u >> 4U] << kHex[u & 0xFU];
      } else {
        out << c;
      }
    }
    out << "\"\n";
  }
}

void dictionaries() {
  const std::set<std::string> numbers{"0",   "-0",  "1e-3", "1e308",  "1e-308", "4.9e-324", "1e999",
                                      "nan", "inf", "-inf", "0x1p-3", "32",     "32.767",   "3.14159265358979"};
  std::set<std::string> set = g_words;
  set.insert(numbers.begin(), numbers.end());
  for (const char* w : {"=", ",", " ", "on", "off"}) set.insert(w);
  dict("config_set", set);

  std::set<std::string> toml = numbers;
  for (const std::string& k : g_words) {
    toml.insert(k);
    const auto dot = k.rfind('.');
    if (dot != std::string::npos) {
      std::string table = "[";  // appended, not "[" + ...: GCC 12 -O3 reports a false -Wrestrict on that
      table.append(k, 0, dot);
      table += ']';
      toml.insert(table);
      toml.insert(k.substr(dot + 1) + " = ");
    }
  }
  for (const char* w : {"[",        "]",
                        "[[",       "]]",
                        "{",        "}",
                        "=",        ",",
                        ".",        "\"",
                        "'",        "\"\"\"",
                        "'''",      "#",
                        "\n",       "\r\n",
                        "true",     "false",
                        "+inf",     "-nan",
                        "0x",       "0o",
                        "0b",       "_",
                        "e+",       "1979-05-27T07:32:00Z",
                        "07:32:00", "1979-05-27",
                        "\\u0041",  "\\U00000041",
                        "\\n",      "\\\\"}) {
    toml.insert(w);
  }
  dict("config_toml", toml);

  std::set<std::string> csv = numbers;
  for (const char* w : {"t,phi,theta,psi", "t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4", ",", "\n", "\r\n", " ",
                        "\t", "0,0,0,0\n", "1,0,0,0\n", "0,0,0,0,0,0\n"}) {
    csv.insert(w);
  }
  dict("reference_table", csv);
  dict("schedule", csv);
}

}  // namespace

// --- secure_link ---------------------------------------------------------------------------------------------

/// Seeds for fuzz_secure_link.cpp: a genuine exchange on a classic and on a CAN FD bus, then one with foreign,
/// flipped and replayed frames, losses and sync exchanges between the genuine ones.
void secure_link() {
  for (const bool fd : {false, true}) {
    Bytes b;
    u8(b, fd ? 1 : 0);
    for (int k = 0; k < 12; ++k) {
      u8(b, 0);  // a genuine command
      u8(b, static_cast<unsigned>(k % 5));
      i16(b, 1000 * (k - 6));
      u8(b, static_cast<unsigned>(k % 2));
      u8(b, 2);  // a genuine position report
      u8(b, static_cast<unsigned>(k % 5));
      i16(b, -500 * k);
      u8(b, 0);
      u8(b, static_cast<unsigned>(k % 3 == 0));
      u8(b, 3);  // a genuine sample
      for (int v : {100 * k, -50 * k}) i16(b, v);
      u8(b, static_cast<unsigned>(k));
      for (int v : {10 * k, 30 * k}) i16(b, v);
    }
    write("secure_link", fd ? "exchange-fd" : "exchange-classic", b);
  }
  Bytes b;
  u8(b, 0);
  for (int k = 0; k < 10; ++k) {
    u8(b, 0);
    u8(b, static_cast<unsigned>(k % 5));
    i16(b, 77 * k);
    u8(b, 0);
    u8(b, 4);  // foreign frame to the firmware: a report ID, secured length, correct CRC over it
    raw_frame(b, 0xB0U + static_cast<unsigned>(k % 5), 0, 8, {0, static_cast<std::uint8_t>(k), 1, 2, 3, 4, 5}, true);
    u8(b, 5);  // foreign frame to the nodes: a command ID
    raw_frame(b, 0xA0U + static_cast<unsigned>(k % 5), 0, 8, {0, static_cast<std::uint8_t>(k), 9, 9}, false);
    u8(b, 6);  // a genuine frame again, flipped or as it was
    u8(b, static_cast<unsigned>(k));
    u8(b, static_cast<unsigned>(k % 2));
    u8(b, static_cast<unsigned>(k * 7));
    u8(b, 7);  // a command lost on the bus
    u8(b, static_cast<unsigned>(k % 5));
    i16(b, 5);
    u8(b, 0);
    if (k % 4 == 3) u8(b, 8);  // a sync exchange
  }
  write("secure_link", "foreign-replays-losses", b);
  Bytes syncs;
  u8(syncs, 0);
  for (unsigned k = 0; k < 6; ++k) {
    u8(syncs, 5);  // a sync request for a command, from a stranger
    raw_frame(syncs, 0x18D01000U | (0xA0U + k % 5), 1, 8, {1, 2, 3, 4, 5, 6, 7, static_cast<std::uint8_t>(k)}, false);
    u8(syncs, 0);
    u8(syncs, k % 5);
    i16(syncs, 9);
    u8(syncs, 0);
  }
  write("secure_link", "sync-requests", syncs);
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: svfc_fuzz_corpus DIR (writes DIR/corpus/NAME/* and DIR/dict/NAME.dict)\n");
    return 2;
  }
  g_out = argv[1];
  codec();
  control_node();
  nodes();
  secure_link();
  config();
  csv();
  dictionaries();
  return 0;
}
