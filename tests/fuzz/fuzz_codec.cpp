// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the CAN protocol codec (hal/can). The input is a sequence of operations:
//   decode    an arbitrary frame (any ID, flags, length 0-255, payload, optionally a correct CRC) through all
//             seven decoders (the FD sample's requires the CAN FD format, every other one the classic). Each status
//             must be the one protocol.hpp documents, in its documented order (bad_format, unknown_id, bad_length,
//             bad_crc, reserved_bits, value_not_available, out_of_range), with the CRC computed independently here
//             (bitwise CRC-8 SAE J1850); a failed decode leaves the message and the counter untouched; at most one
//             decoder accepts a frame; an accepted frame holds exactly the scaled raw values, and encoding them again
//             gives the same frame back.
//   encode    any message (values anywhere: NaN, infinities, huge, at the rounding edges; any index, counter
//             and status byte): the status is the documented one, a failed encode writes nothing, and
//             decode(encode(x)) is x's quantised value (round to nearest LSB; sensors saturate at +-32767
//             LSB and say so), with the counter, the flags and a well-formed classic frame.
//   sequence  alive-counter checks (SequenceCheck) over arbitrary counter streams, commits and resets: the
//             first frame after a reset is accepted, a repeat never is, a +1 always is, a jump only after
//             the frame before it started the new sequence (a single stray frame never resyncs), and
//             resyncs() counts exactly the commits of such jumps.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "svfc/hal/can/protocol.hpp"

namespace {

namespace can = svfc::hal::can;
using svfc::Status;
using svfc::hal::CanFrame;

std::string describe(const CanFrame& f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "id=0x%X len=%u ext=%d rtr=%d fd=%d brs=%d esi=%d err=%d data=", f.id,
                static_cast<unsigned>(f.len), f.extended, f.rtr, f.fd, f.brs, f.esi, f.error);
  std::string s = buf;
  const std::size_t n = f.len < svfc::hal::kFdMaxData ? f.len : svfc::hal::kFdMaxData;
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%02X", static_cast<unsigned>(f.data[i]));
    s += buf;
  }
  return s;
}

std::string got(Status s, Status expected) {
  return std::string("got ") + svfc::to_string(s) + ", expected " + svfc::to_string(expected);
}

/// CRC-8 SAE J1850 written out bit by bit from its definition (poly 0x1D, init 0xFF, final XOR 0xFF), over
/// the data ID (CAN ID low byte, then high byte) and bytes 1..len-1 (len capped at the 64-byte payload).
std::uint8_t reference_crc(const CanFrame& f) {
  unsigned crc = 0xFF;
  const auto feed = [&crc](unsigned byte) {
    for (int bit = 7; bit >= 0; --bit) {
      const unsigned in = (byte >> static_cast<unsigned>(bit)) & 1U;
      const unsigned top = (crc >> 7U) & 1U;
      crc = (crc << 1U) & 0xFFU;
      if ((top ^ in) != 0U) crc ^= 0x1DU;
    }
  };
  feed(f.id & 0xFFU);
  feed((f.id >> 8U) & 0xFFU);
  const std::size_t len = f.len < svfc::hal::kFdMaxData ? f.len : svfc::hal::kFdMaxData;
  for (std::size_t i = 1; i < len; ++i) feed(f.data[i]);
  return static_cast<std::uint8_t>(crc ^ 0xFFU);
}

/// The header checks every frame passes, in the documented order. bad_format: not a classic base data frame
/// (an error frame, an extended ID, a remote request, CAN FD, or a classic frame with the FD-only BRS or ESI
/// flag: svfc::Status::bad_format's "classic/FD mismatch").
Status expected_header(const CanFrame& f, bool id_ok, std::uint8_t len, unsigned allowed_flags) {
  if (f.error || f.extended || f.rtr || f.fd || f.brs || f.esi) return Status::bad_format;
  if (!id_ok) return Status::unknown_id;
  if (f.len != len) return Status::bad_length;
  if (f.data[0] != reference_crc(f)) return Status::bad_crc;
  if (((static_cast<unsigned>(f.data[1]) >> 4U) & ~allowed_flags) != 0U) return Status::reserved_bits;
  return Status::ok;
}

/// A signal as protocol.hpp's table states it: start bit, width (little-endian, two's complement), LSB.
struct RefField {
  unsigned start, width;
  double lsb;
};
constexpr RefField kRefDeflection{16, 24, 1e-5};
constexpr RefField kRefAttitude[2] = {{16, 20, 1e-5}, {36, 20, 1e-5}};  // phi, theta; sample_seq at 56, 8 bits
constexpr RefField kRefRates[3] = {{16, 16, 1e-3}, {32, 16, 1e-3}, {48, 16, 1e-3}};
constexpr RefField kRefPsiVelocity[3] = {{16, 20, 1e-5}, {36, 14, 1e-2}, {50, 14, 1e-2}};  // psi, v, w
/// SENS_SAMPLE_FD (CAN FD, 20 bytes): phi theta psi p q r v w back to back from bit 16; sequence at bit 152.
constexpr RefField kRefSampleFd[8] = {{16, 20, 1e-5}, {36, 20, 1e-5},  {56, 20, 1e-5},  {76, 16, 1e-3},
                                      {92, 16, 1e-3}, {108, 16, 1e-3}, {124, 14, 1e-2}, {138, 14, 1e-2}};
/// ACT_CRV (0x0A8-0x0AC, 8 bytes): age 16|6 unsigned, then u0 22|17 (1e-5 rad), delta_mid 39|12 and delta_end
/// 51|13 (1e-4 rad; 2.5e-5 rad with flag bit 5 of byte 1, the fine grid).
constexpr RefField kRefCurve[3] = {{22, 17, 1e-5}, {39, 12, 1e-4}, {51, 13, 1e-4}};
constexpr RefField kRefCurveFine[2] = {{39, 12, 2.5e-5}, {51, 13, 2.5e-5}};
constexpr std::uint32_t kRefSampleFdId = 0x113;
constexpr std::uint8_t kRefSampleFdLen = 20;

/// The field's raw value, bit by bit, sign-extended.
std::int64_t field_at(const CanFrame& f, const RefField& d) {
  std::int64_t raw = 0;
  for (unsigned b = 0; b < d.width; ++b) {
    const unsigned bit = d.start + b;
    raw |= static_cast<std::int64_t>((static_cast<unsigned>(f.data[bit / 8U]) >> (bit % 8U)) & 1U) << b;
  }
  if ((raw >> (d.width - 1U)) != 0) raw -= std::int64_t{1} << d.width;
  return raw;
}
std::uint16_t u16_at(const CanFrame& f, std::size_t at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8U));
}
/// The raw value "not available" and the largest raw value of a field.
std::int64_t not_available(const RefField& d) { return -(std::int64_t{1} << (d.width - 1U)); }
double raw_limit(const RefField& d) { return static_cast<double>((std::int64_t{1} << (d.width - 1U)) - 1); }
std::uint8_t counter_of(const CanFrame& f) { return static_cast<std::uint8_t>(f.data[1] & 0x0FU); }
bool flag_of(const CanFrame& f) { return ((static_cast<unsigned>(f.data[1]) >> 4U) & 0x1U) != 0; }

bool known_status(std::uint8_t raw) {
  for (Status s : svfc::kAllStatuses) {
    if (static_cast<std::uint8_t>(s) == raw) return true;
  }
  return false;
}

/// Same ID, length, classic base data frame and payload bytes [from, to).
bool same_bytes(const CanFrame& a, const CanFrame& b, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}
bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.extended == b.extended && a.rtr == b.rtr && a.fd == b.fd &&
         a.brs == b.brs && a.esi == b.esi && a.error == b.error && same_bytes(a, b, 0, a.len);
}

constexpr std::uint8_t kSentinelCounter = 0xAB;

void decode_all(const CanFrame& f) {
  const std::string what = describe(f);
  int accepted = 0;

  {  // Actuator command.
    const can::ActuatorCommand sentinel{7, 123.25, true};
    can::ActuatorCommand m = sentinel;
    std::uint8_t ctr = kSentinelCounter;
    const Status s = can::decode(f, m, ctr);
    Status e = expected_header(f, can::is_actuator_id(f.id), can::kActuatorLen, can::kFlagKeepalive);
    if (e == Status::ok && field_at(f, kRefDeflection) == not_available(kRefDeflection))
      e = Status::value_not_available;
    FUZZ_CHECK(s == e, "actuator decode: " + got(s, e) + " for " + what);
    if (s != Status::ok) {
      FUZZ_CHECK(m.index == sentinel.index && m.deflection_rad == sentinel.deflection_rad &&
                     m.keepalive == sentinel.keepalive && ctr == kSentinelCounter,
                 "a failed actuator decode wrote its output: " + what);
    } else {
      ++accepted;
      FUZZ_CHECK(m.index == f.id - can::kActuatorBaseId, what);
      FUZZ_CHECK(m.deflection_rad == static_cast<double>(field_at(f, kRefDeflection)) * kRefDeflection.lsb, what);
      FUZZ_CHECK(m.keepalive == flag_of(f) && ctr == counter_of(f), what);
      CanFrame g;
      FUZZ_CHECK(can::encode(m, ctr, g) == Status::ok, "an accepted command does not encode again: " + what);
      FUZZ_CHECK(same_frame(f, g), "re-encoding an accepted command changes it: " + what + " -> " + describe(g));
    }
  }

  {  // Actuator curve (the predicted hold): the keepalive flag, the age, three signed values.
    const can::ActuatorCurve sentinel{7, 123.25, -4.5, 9.0, 99, true};
    can::ActuatorCurve m = sentinel;
    std::uint8_t ctr = kSentinelCounter;
    const Status s = can::decode(f, m, ctr);
    Status e = expected_header(f, f.id >= 0x0A8 && f.id <= 0x0AC, 8, 0x1U | 0x2U);
    const bool fine = (f.data[1] & 0x20U) != 0;
    const RefField points[2] = {fine ? kRefCurveFine[0] : kRefCurve[1], fine ? kRefCurveFine[1] : kRefCurve[2]};
    for (const RefField& d : kRefCurve) {
      if (e == Status::ok && field_at(f, d) == not_available(d)) e = Status::value_not_available;
    }
    FUZZ_CHECK(s == e, "curve decode: " + got(s, e) + " for " + what);
    if (s != Status::ok) {
      FUZZ_CHECK(m.index == sentinel.index && m.deflection_rad == sentinel.deflection_rad &&
                     m.age_periods == sentinel.age_periods && ctr == kSentinelCounter,
                 "a failed curve decode wrote its output: " + what);
    } else {
      ++accepted;
      FUZZ_CHECK(m.index == f.id - 0x0A8U, what);
      const std::int64_t raw_mid = field_at(f, points[0]), raw_end = field_at(f, points[1]);
      FUZZ_CHECK(m.deflection_rad == static_cast<double>(field_at(f, kRefCurve[0])) * kRefCurve[0].lsb &&
                     m.delta_mid_rad == static_cast<double>(raw_mid) * points[0].lsb &&
                     m.delta_end_rad == static_cast<double>(raw_end) * points[1].lsb,
                 what);
      FUZZ_CHECK(m.age_periods == (f.data[2] & 0x3FU) && m.keepalive == flag_of(f) && ctr == counter_of(f), what);
      CanFrame g;
      FUZZ_CHECK(can::encode(m, ctr, g) == Status::ok, "an accepted curve does not encode again: " + what);
      // The encoder puts the points on the fine grid whenever they fit it (4 x the coarse raw value within the
      // fields); a coarse frame of such points is another sender's valid choice, re-encoded on the fine grid to
      // the same values.
      const bool canonical = fine || std::llabs(4 * raw_mid) > 2047 || std::llabs(4 * raw_end) > 4095;
      if (canonical) {
        FUZZ_CHECK(same_frame(f, g), "re-encoding an accepted curve changes it: " + what + " -> " + describe(g));
      } else {
        can::ActuatorCurve again;
        std::uint8_t c2 = 0;
        FUZZ_CHECK((g.data[1] & 0x20U) != 0 && can::decode(g, again, c2) == Status::ok &&
                       again.delta_mid_rad == 4.0 * static_cast<double>(raw_mid) * 2.5e-5 &&
                       again.delta_end_rad == 4.0 * static_cast<double>(raw_end) * 2.5e-5,
                   "a coarse curve that fits the fine grid does not re-encode there: " + what + " -> " + describe(g));
      }
    }
  }

  {  // Actuator feedback (position report): flags at travel (bit 4) and timed out (bit 5).
    const can::ActuatorFeedback sentinel{7, 123.25, true, true};
    can::ActuatorFeedback m = sentinel;
    std::uint8_t ctr = kSentinelCounter;
    const Status s = can::decode(f, m, ctr);
    Status e = expected_header(f, f.id >= 0x0B0 && f.id <= 0x0B4, can::kActuatorLen, 0x3U);
    if (e == Status::ok && field_at(f, kRefDeflection) == not_available(kRefDeflection))
      e = Status::value_not_available;
    FUZZ_CHECK(s == e, "feedback decode: " + got(s, e) + " for " + what);
    if (s != Status::ok) {
      FUZZ_CHECK(m.index == sentinel.index && m.deflection_rad == sentinel.deflection_rad &&
                     m.at_travel == sentinel.at_travel && m.timed_out == sentinel.timed_out && ctr == kSentinelCounter,
                 "a failed feedback decode wrote its output: " + what);
    } else {
      ++accepted;
      FUZZ_CHECK(m.index == f.id - 0x0B0, what);
      FUZZ_CHECK(m.deflection_rad == static_cast<double>(field_at(f, kRefDeflection)) * kRefDeflection.lsb, what);
      FUZZ_CHECK(m.at_travel == flag_of(f) && m.timed_out == (((static_cast<unsigned>(f.data[1]) >> 5U) & 1U) != 0) &&
                     ctr == counter_of(f),
                 what);
      CanFrame g;
      FUZZ_CHECK(can::encode(m, ctr, g) == Status::ok, "accepted feedback does not encode again: " + what);
      FUZZ_CHECK(same_frame(f, g), "re-encoding accepted feedback changes it: " + what + " -> " + describe(g));
    }
  }

  const auto sensor = [&](std::uint32_t id, std::size_t n, const RefField* fields, auto decoded, const char* name) {
    std::uint8_t ctr = kSentinelCounter;
    double v[3] = {0, 0, 0};
    bool sat = false;
    std::uint16_t seq = 0;
    bool untouched = false;
    CanFrame again;
    const Status s = decoded(ctr, v, sat, seq, untouched, again);
    Status e = expected_header(f, f.id == id, can::kSensorLen, can::kFlagSaturated);
    for (std::size_t i = 0; i < n && e == Status::ok; ++i) {
      if (field_at(f, fields[i]) == not_available(fields[i])) e = Status::value_not_available;
    }
    FUZZ_CHECK(s == e, std::string(name) + " decode: " + got(s, e) + " for " + what);
    if (s != Status::ok) {
      FUZZ_CHECK(untouched && ctr == kSentinelCounter, std::string("a failed ") + name + " decode wrote: " + what);
      return;
    }
    ++accepted;
    for (std::size_t i = 0; i < n; ++i) {
      FUZZ_CHECK(v[i] == static_cast<double>(field_at(f, fields[i])) * fields[i].lsb, std::string(name) + ": " + what);
    }
    FUZZ_CHECK(sat == flag_of(f) && ctr == counter_of(f), std::string(name) + ": " + what);
    if (id == can::kSensorAttitudeId) FUZZ_CHECK(seq == f.data[7], "sample_seq: " + what);
    // Encoding the decoded values gives the same signals and counter (the saturated flag is the encoder's to set).
    FUZZ_CHECK(
        again.id == f.id && again.len == f.len && same_bytes(f, again, 2, 8) && counter_of(again) == counter_of(f),
        std::string("re-encoding an accepted ") + name + " changes it: " + what + " -> " + describe(again));
    if (!sat) FUZZ_CHECK(same_frame(f, again), std::string(name) + " re-encoded: " + what + " -> " + describe(again));
  };

  sensor(
      can::kSensorAttitudeId, 2, kRefAttitude,
      [&f](std::uint8_t& ctr, double* v, bool& sat, std::uint16_t& seq, bool& untouched, CanFrame& again) {
        const can::SensorAttitude sentinel{1.5, -2.5, 77, true};
        can::SensorAttitude m = sentinel;
        const Status s = can::decode(f, m, ctr);
        untouched = m.phi_rad == sentinel.phi_rad && m.theta_rad == sentinel.theta_rad &&
                    m.sample_seq == sentinel.sample_seq && m.saturated == sentinel.saturated;
        v[0] = m.phi_rad, v[1] = m.theta_rad, seq = m.sample_seq, sat = m.saturated;
        if (s == Status::ok) FUZZ_CHECK(can::encode(m, ctr, again) == Status::ok, "attitude encode");
        return s;
      },
      "attitude");
  sensor(
      can::kSensorRatesId, 3, kRefRates,
      [&f](std::uint8_t& ctr, double* v, bool& sat, std::uint16_t&, bool& untouched, CanFrame& again) {
        const can::SensorRates sentinel{1.5, -2.5, 3.0, true};
        can::SensorRates m = sentinel;
        const Status s = can::decode(f, m, ctr);
        untouched = m.p_rad_s == sentinel.p_rad_s && m.q_rad_s == sentinel.q_rad_s && m.r_rad_s == sentinel.r_rad_s &&
                    m.saturated == sentinel.saturated;
        v[0] = m.p_rad_s, v[1] = m.q_rad_s, v[2] = m.r_rad_s, sat = m.saturated;
        if (s == Status::ok) FUZZ_CHECK(can::encode(m, ctr, again) == Status::ok, "rates encode");
        return s;
      },
      "rates");
  sensor(
      can::kSensorPsiVelocityId, 3, kRefPsiVelocity,
      [&f](std::uint8_t& ctr, double* v, bool& sat, std::uint16_t&, bool& untouched, CanFrame& again) {
        const can::SensorPsiVelocity sentinel{1.5, -2.5, 3.0, true};
        can::SensorPsiVelocity m = sentinel;
        const Status s = can::decode(f, m, ctr);
        untouched = m.psi_rad == sentinel.psi_rad && m.v_m_s == sentinel.v_m_s && m.w_m_s == sentinel.w_m_s &&
                    m.saturated == sentinel.saturated;
        v[0] = m.psi_rad, v[1] = m.v_m_s, v[2] = m.w_m_s, sat = m.saturated;
        if (s == Status::ok) FUZZ_CHECK(can::encode(m, ctr, again) == Status::ok, "psi/velocity encode");
        return s;
      },
      "psi/velocity");

  {  // The sample in one CAN FD frame: the FD format is required (BRS and ESI are the sender's business).
    const can::SensorSampleFd sentinel{{1.5, -2.5, 77, true}, {1.5, -2.5, 3.0, true}, {1.5, -2.5, 3.0, true}};
    can::SensorSampleFd m = sentinel;
    std::uint8_t ctr = kSentinelCounter;
    const Status s = can::decode(f, m, ctr);
    Status e = Status::ok;
    if (f.error || f.extended || f.rtr || !f.fd) e = Status::bad_format;
    else if (f.id != kRefSampleFdId) e = Status::unknown_id;
    else if (f.len != kRefSampleFdLen) e = Status::bad_length;
    else if (f.data[0] != reference_crc(f)) e = Status::bad_crc;
    else if (((static_cast<unsigned>(f.data[1]) >> 4U) & ~1U) != 0U) e = Status::reserved_bits;
    for (const RefField& d : kRefSampleFd) {
      if (e == Status::ok && field_at(f, d) == not_available(d)) e = Status::value_not_available;
    }
    FUZZ_CHECK(s == e, "FD sample decode: " + got(s, e) + " for " + what);
    const double got_v[8] = {m.attitude.phi_rad, m.attitude.theta_rad, m.velocity.psi_rad, m.rates.p_rad_s,
                             m.rates.q_rad_s,    m.rates.r_rad_s,      m.velocity.v_m_s,   m.velocity.w_m_s};
    if (s != Status::ok) {
      const double was[8] = {1.5, -2.5, 1.5, 1.5, -2.5, 3.0, -2.5, 3.0};
      bool untouched = ctr == kSentinelCounter && m.attitude.sample_seq == 77 && m.attitude.saturated &&
                       m.rates.saturated && m.velocity.saturated;
      for (std::size_t i = 0; i < 8; ++i) untouched = untouched && got_v[i] == was[i];
      FUZZ_CHECK(untouched, "a failed FD sample decode wrote its output: " + what);
    } else {
      ++accepted;
      for (std::size_t i = 0; i < 8; ++i) {
        FUZZ_CHECK(got_v[i] == static_cast<double>(field_at(f, kRefSampleFd[i])) * kRefSampleFd[i].lsb,
                   "FD sample field " + std::to_string(i) + ": " + what);
      }
      const bool sat = flag_of(f);
      FUZZ_CHECK(m.attitude.saturated == sat && m.rates.saturated == sat && m.velocity.saturated == sat &&
                     ctr == counter_of(f) && m.attitude.sample_seq == f.data[19],
                 "FD sample flags, counter or sequence: " + what);
      CanFrame again;
      FUZZ_CHECK(can::encode(m, ctr, again) == Status::ok, "FD sample encode");
      FUZZ_CHECK(again.id == f.id && again.len == f.len && again.fd && again.brs && !again.esi &&
                     same_bytes(f, again, 2, kRefSampleFdLen) && counter_of(again) == counter_of(f),
                 "re-encoding an accepted FD sample changes it: " + what + " -> " + describe(again));
      if (!sat && f.brs && !f.esi) FUZZ_CHECK(same_frame(f, again), "FD sample re-encoded: " + what);
    }
  }

  {  // Firmware status.
    const can::FirmwareStatus sentinel{Status::io_error, 0xEE, 0xBEEF, 0xCAFE, 5};
    can::FirmwareStatus m = sentinel;
    std::uint8_t ctr = kSentinelCounter;
    const Status s = can::decode(f, m, ctr);
    // The flags nibble's bits 0-2 are ActuatorFailed (0-5 and 7 are codes, 6 is none), bit 3 is reserved.
    const unsigned failed = static_cast<unsigned>(f.data[1]) >> 4U;
    Status e = expected_header(f, f.id == can::kFirmwareStatusId, can::kStatusLen, 0x07U);
    if (e == Status::ok && !known_status(f.data[2])) e = Status::out_of_range;
    if (e == Status::ok && failed == 6U) e = Status::out_of_range;
    FUZZ_CHECK(s == e, "status decode: " + got(s, e) + " for " + what);
    if (s != Status::ok) {
      FUZZ_CHECK(m.last_status == sentinel.last_status && m.mode == sentinel.mode && m.events == sentinel.events &&
                     m.rx_rejected == sentinel.rx_rejected && m.failed_actuator == sentinel.failed_actuator &&
                     ctr == kSentinelCounter,
                 "a failed status decode wrote its output: " + what);
    } else {
      ++accepted;
      FUZZ_CHECK(static_cast<std::uint8_t>(m.last_status) == f.data[2] && m.mode == f.data[3] &&
                     m.events == u16_at(f, 4) && m.rx_rejected == u16_at(f, 6) && m.failed_actuator == failed &&
                     ctr == counter_of(f),
                 what);
      CanFrame g;
      FUZZ_CHECK(can::encode(m, ctr, g) == Status::ok, "status encode");
      FUZZ_CHECK(same_frame(f, g), "re-encoding an accepted status changes it: " + what + " -> " + describe(g));
    }
  }
  FUZZ_CHECK(accepted <= 1, "more than one decoder accepted " + what);
}

/// The frame an encoder produced: a classic base data frame of this ID and length, its CRC and counter.
void check_encoded(const CanFrame& f, std::uint32_t id, std::uint8_t len, std::uint8_t counter, bool flag) {
  const std::string what = describe(f);
  FUZZ_CHECK(svfc::hal::is_well_formed(f) && !f.extended && !f.rtr && !f.fd && !f.brs && !f.esi && !f.error, what);
  FUZZ_CHECK(f.id == id && f.len == len, what);
  FUZZ_CHECK(f.data[0] == reference_crc(f), "encoded CRC: " + what);
  FUZZ_CHECK(counter_of(f) == (counter & 0x0FU) && flag_of(f) == flag && (static_cast<unsigned>(f.data[1]) >> 5U) == 0U,
             what);
}

CanFrame poisoned() {
  CanFrame f;
  f.id = 0x5A5A;
  f.len = 0x5A;
  f.data.fill(0x5A);
  return f;
}
bool is_poisoned(const CanFrame& f) {
  const CanFrame p = poisoned();
  return f.id == p.id && f.len == p.len && f.data == p.data;
}

/// The quantised raw value: nearest LSB, ties to even (the codec's rounding); saturated at the field's largest
/// raw value when `clamp`.
double quantised(double v, const RefField& d, bool clamp, bool& saturated) {
  const double r = std::nearbyint(v / d.lsb);
  const double max = raw_limit(d);
  if (clamp && (r > max || r < -max)) {
    saturated = true;
    return r > 0 ? max : -max;
  }
  return r;
}

void round_trip(svfc::fuzz::Input& in) {
  const std::uint8_t which = static_cast<std::uint8_t>(in.u8() % 6U);
  const std::uint8_t counter = in.u8();
  CanFrame f = poisoned();
  switch (which) {
    case 0: {
      const can::ActuatorCommand m{static_cast<std::uint8_t>(in.u8() & 0x7U), in.value(can::kDeflectionLsbRad),
                                   in.flag()};
      const Status s = can::encode(m, counter, f);
      bool sat = false;
      const double r = quantised(m.deflection_rad, kRefDeflection, false, sat);
      const Status e = m.index >= can::kActuatorCount || !std::isfinite(m.deflection_rad) ? Status::invalid_argument
                       : std::abs(r) > raw_limit(kRefDeflection)                          ? Status::out_of_range
                                                                                          : Status::ok;
      FUZZ_CHECK(s == e, "actuator encode of " + std::to_string(m.deflection_rad) + ": " + got(s, e));
      if (s != Status::ok) {
        FUZZ_CHECK(is_poisoned(f), "a failed encode wrote the frame");
        return;
      }
      check_encoded(f, can::kActuatorBaseId + m.index, can::kActuatorLen, counter, m.keepalive);
      can::ActuatorCommand d;
      std::uint8_t c = 0;
      FUZZ_CHECK(can::decode(f, d, c) == Status::ok, "decode(encode(command)) fails: " + describe(f));
      FUZZ_CHECK(d.index == m.index && d.keepalive == m.keepalive && c == (counter & 0x0FU), describe(f));
      FUZZ_CHECK(d.deflection_rad == r * can::kDeflectionLsbRad,
                 "decode(encode(x)) is not x quantised: x = " + std::to_string(m.deflection_rad));
      FUZZ_CHECK(std::abs(d.deflection_rad - m.deflection_rad) <= 0.5 * can::kDeflectionLsbRad + 1e-12,
                 "quantisation error beyond half an LSB: x = " + std::to_string(m.deflection_rad));
      return;
    }
    case 1:
    case 2:
    case 3: {
      static constexpr std::uint32_t kIds[] = {can::kSensorAttitudeId, can::kSensorRatesId, can::kSensorPsiVelocityId};
      static constexpr const RefField* kFields[] = {kRefAttitude, kRefRates, kRefPsiVelocity};
      const std::size_t k = which - 1U;
      const std::size_t n = k == 0 ? 2 : 3;
      const RefField* fields = kFields[k];
      double v[3];
      for (std::size_t i = 0; i < 3; ++i) v[i] = in.value(fields[i < n ? i : 0].lsb);
      const auto seq = static_cast<std::uint8_t>(in.u16() & 0xFFU);
      Status s = Status::ok;
      if (k == 0) s = can::encode(can::SensorAttitude{v[0], v[1], seq, in.flag()}, counter, f);
      if (k == 1) s = can::encode(can::SensorRates{v[0], v[1], v[2], in.flag()}, counter, f);
      if (k == 2) s = can::encode(can::SensorPsiVelocity{v[0], v[1], v[2], in.flag()}, counter, f);
      bool finite = true;
      for (std::size_t i = 0; i < n; ++i) finite = finite && std::isfinite(v[i]);
      const Status e = finite ? Status::ok : Status::invalid_argument;
      FUZZ_CHECK(s == e, "sensor encode: " + got(s, e));
      if (s != Status::ok) {
        FUZZ_CHECK(is_poisoned(f), "a failed encode wrote the frame");
        return;
      }
      bool sat = false;
      double r[3];
      for (std::size_t i = 0; i < n; ++i) r[i] = quantised(v[i], fields[i], true, sat);
      check_encoded(f, kIds[k], can::kSensorLen, counter, sat);
      std::uint8_t c = 0;
      double d[3] = {0, 0, 0};
      bool dsat = false;
      Status ds = Status::ok;
      if (k == 0) {
        can::SensorAttitude m;
        ds = can::decode(f, m, c);
        d[0] = m.phi_rad, d[1] = m.theta_rad, dsat = m.saturated;
        FUZZ_CHECK(m.sample_seq == seq, "sample_seq round trip");
      } else if (k == 1) {
        can::SensorRates m;
        ds = can::decode(f, m, c);
        d[0] = m.p_rad_s, d[1] = m.q_rad_s, d[2] = m.r_rad_s, dsat = m.saturated;
      } else {
        can::SensorPsiVelocity m;
        ds = can::decode(f, m, c);
        d[0] = m.psi_rad, d[1] = m.v_m_s, d[2] = m.w_m_s, dsat = m.saturated;
      }
      FUZZ_CHECK(ds == Status::ok, "decode(encode(sensor)) fails: " + describe(f));
      FUZZ_CHECK(dsat == sat && c == (counter & 0x0FU), "saturated flag or counter: " + describe(f));
      for (std::size_t i = 0; i < n; ++i) {
        FUZZ_CHECK(d[i] == r[i] * fields[i].lsb, "decode(encode(x)) is not x quantised: x = " + std::to_string(v[i]));
      }
      return;
    }
    case 5: {  // SENS_SAMPLE_FD: eight values anywhere, a sequence; a CAN FD frame with BRS.
      double v[8];
      for (std::size_t i = 0; i < 8; ++i) v[i] = in.value(kRefSampleFd[i].lsb);
      const auto seq = static_cast<std::uint8_t>(in.u16() & 0xFFU);
      const can::SensorSampleFd m{
          {v[0], v[1], seq, in.flag()}, {v[3], v[4], v[5], in.flag()}, {v[2], v[6], v[7], in.flag()}};
      const Status s = can::encode(m, counter, f);
      bool finite = true;
      for (double x : v) finite = finite && std::isfinite(x);
      const Status e = finite ? Status::ok : Status::invalid_argument;
      FUZZ_CHECK(s == e, "FD sample encode: " + got(s, e));
      if (s != Status::ok) {
        FUZZ_CHECK(is_poisoned(f), "a failed encode wrote the frame");
        return;
      }
      bool sat = false;
      double r[8];
      for (std::size_t i = 0; i < 8; ++i) r[i] = quantised(v[i], kRefSampleFd[i], true, sat);
      FUZZ_CHECK(svfc::hal::is_well_formed(f) && f.fd && f.brs && !f.esi && !f.extended && !f.rtr && !f.error &&
                     f.id == kRefSampleFdId && f.len == kRefSampleFdLen && f.data[0] == reference_crc(f) &&
                     counter_of(f) == (counter & 0x0FU) && flag_of(f) == sat &&
                     (static_cast<unsigned>(f.data[1]) >> 5U) == 0U && f.data[19] == seq,
                 "encoded FD sample: " + describe(f));
      can::SensorSampleFd d;
      std::uint8_t c = 0;
      FUZZ_CHECK(can::decode(f, d, c) == Status::ok, "decode(encode(FD sample)) fails: " + describe(f));
      const double dv[8] = {d.attitude.phi_rad, d.attitude.theta_rad, d.velocity.psi_rad, d.rates.p_rad_s,
                            d.rates.q_rad_s,    d.rates.r_rad_s,      d.velocity.v_m_s,   d.velocity.w_m_s};
      for (std::size_t i = 0; i < 8; ++i) {
        FUZZ_CHECK(dv[i] == r[i] * kRefSampleFd[i].lsb,
                   "FD decode(encode(x)) is not x quantised: x = " + std::to_string(v[i]));
      }
      FUZZ_CHECK(d.attitude.saturated == sat && c == (counter & 0x0FU) && d.attitude.sample_seq == seq, describe(f));
      return;
    }
    default: {
      const std::uint8_t sel = in.u8();
      const std::uint8_t raw = (sel & 0x80U) != 0 ? in.u8() : static_cast<std::uint8_t>(svfc::kAllStatuses[sel % svfc::kAllStatuses.size()]);
      const std::uint8_t mode = in.u8();
      const std::uint16_t events = in.u16();
      const std::uint16_t rejected = in.u16();
      const std::uint8_t failed = in.u8();  // encode sends its low 3 bits
      const can::FirmwareStatus m{static_cast<Status>(raw), mode, events, rejected, failed};
      FUZZ_CHECK(can::encode(m, counter, f) == Status::ok, "status encode");
      FUZZ_CHECK((static_cast<unsigned>(f.data[1]) >> 4U) == (failed & 0x07U), "status encode: ActuatorFailed");
      CanFrame g = f;  // the rest as every encoder's: the frame without ActuatorFailed, its CRC recomputed
      g.data[1] = static_cast<std::uint8_t>(g.data[1] & 0x0FU);
      g.data[0] = reference_crc(g);
      check_encoded(g, can::kFirmwareStatusId, can::kStatusLen, counter, false);
      FUZZ_CHECK(f.data[0] == reference_crc(f), "status encode: CRC over ActuatorFailed too");
      can::FirmwareStatus d;
      std::uint8_t c = 0;
      const Status ds = can::decode(f, d, c);
      const bool decodable = known_status(raw) && (failed & 0x07U) != 6U;
      FUZZ_CHECK(ds == (decodable ? Status::ok : Status::out_of_range), "status round trip: " + describe(f));
      if (ds == Status::ok) {
        FUZZ_CHECK(d.last_status == m.last_status && d.mode == mode && d.events == events &&
                       d.rx_rejected == rejected && d.failed_actuator == (failed & 0x07U) && c == (counter & 0x0FU),
                   "status round trip: " + describe(f));
      }
      return;
    }
  }
}

void sequence(svfc::fuzz::Input& in) {
  can::SequenceCheck sc;
  bool primed = false;
  std::uint8_t last = 0;
  bool jumped[16] = {};  // counters seen as jumps since the last commit, reset or +1
  int prev_jump = -1;    // the counter of the immediately preceding check, when it was a jump
  bool accepted_jump = false;
  std::uint32_t resyncs = 0;
  const unsigned n = in.u8() % 64U;
  for (unsigned op_i = 0; op_i < n && !in.empty(); ++op_i) {
    const std::uint8_t op = in.u8();
    if ((op & 0xC0U) == 0xC0U) {
      sc.reset();
      primed = false;
      for (bool& j : jumped) j = false;
      prev_jump = -1;
      accepted_jump = false;
      continue;
    }
    const auto c = static_cast<std::uint8_t>(op & 0x0FU);
    const std::uint8_t raw = (op & 0x10U) != 0 ? static_cast<std::uint8_t>(c | 0xF0U) : c;  // check() masks
    const Status s = sc.check(raw);
    const std::string where = "counter " + std::to_string(c) + " after " + std::to_string(last);
    accepted_jump = false;
    if (!primed) {
      FUZZ_CHECK(s == Status::ok, "the first frame after a reset is refused: " + where);
      prev_jump = -1;
    } else {
      const unsigned d = (static_cast<unsigned>(c) - last) & 0x0FU;
      if (d == 1) {
        FUZZ_CHECK(s == Status::ok, "the next counter is refused: " + where);
        for (bool& j : jumped) j = false;
        prev_jump = -1;
      } else if (d == 0) {
        FUZZ_CHECK(s == Status::bad_counter, "a repeated counter is accepted: " + where);
        prev_jump = -1;
      } else {
        const auto before = static_cast<std::uint8_t>((c + 15U) & 0x0FU);
        if (s == Status::ok) {
          FUZZ_CHECK(jumped[before], "a jump accepted without the frame before it (a stray frame resyncs): " + where);
          accepted_jump = true;
          jumped[c] = true;  // the new sequence's latest frame (it continues if this one is not committed)
          prev_jump = c;
        } else {
          FUZZ_CHECK(s == Status::bad_counter, "a jump refused with " + std::string(svfc::to_string(s)));
          FUZZ_CHECK(prev_jump != before, "a new sequence continued by the next frame is not followed: " + where);
          jumped[c] = true;
          prev_jump = c;
        }
      }
    }
    if (s == Status::ok && (op & 0x20U) == 0) {
      sc.commit(raw);
      if (accepted_jump) ++resyncs;
      primed = true;
      last = c;
      for (bool& j : jumped) j = false;
      prev_jump = -1;
    }
    FUZZ_CHECK(sc.resyncs() == resyncs,
               "resyncs() = " + std::to_string(sc.resyncs()) + ", expected " + std::to_string(resyncs));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  svfc::fuzz::Input in(data, size);
  while (!in.empty()) {
    switch (in.u8() % 3U) {
      case 0:
        decode_all(svfc::fuzz::frame_from(in, true));
        break;
      case 1:
        round_trip(in);
        break;
      default:
        sequence(in);
        break;
    }
  }
  return 0;
}
