// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/hal/can/protocol.hpp"

#include <cmath>

#include "svfc/hal/crc8.hpp"

namespace svfc::hal::can {
namespace {

void put_u16(CanFrame& f, std::size_t at, std::uint16_t u) noexcept {
  f.data[at] = static_cast<std::uint8_t>(u & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(u >> 8U);
}
std::uint16_t get_u16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8U));
}

void begin(CanFrame& f, std::uint32_t id, std::uint8_t len) noexcept {
  f = CanFrame{};
  f.id = id;
  f.len = len;
}

void seal(CanFrame& f, std::uint8_t counter, std::uint8_t flags) noexcept {
  f.data[1] = static_cast<std::uint8_t>((counter & 0x0FU) | ((flags & 0x0FU) << 4U));
  f.data[0] = frame_crc(f);
}

/// The checks every frame of this protocol passes, in order: a base data frame in the frame's format (classic,
/// or CAN FD for SENS_SAMPLE_FD; BRS and ESI exist in CAN FD only: on a classic frame they are a classic/FD
/// mismatch), the expected ID and length, the CRC, and no reserved flag bit set (`allowed_flags` are the flag
/// bits this frame may carry).
Status verify(const CanFrame& f, std::uint32_t id, std::uint8_t len, std::uint8_t allowed_flags,
              bool fd = false) noexcept {
  if (f.error || f.extended || f.rtr || f.fd != fd || (!f.fd && (f.brs || f.esi))) return Status::bad_format;
  if (f.id != id) return Status::unknown_id;
  if (f.len != len) return Status::bad_length;
  if (f.data[0] != frame_crc(f)) return Status::bad_crc;
  if ((static_cast<unsigned>(f.data[1] >> 4U) & ~static_cast<unsigned>(allowed_flags)) != 0U)
    return Status::reserved_bits;
  return Status::ok;
}

std::uint8_t counter_of(const CanFrame& f) noexcept { return static_cast<std::uint8_t>(f.data[1] & 0x0FU); }
std::uint8_t flags_of(const CanFrame& f) noexcept { return static_cast<std::uint8_t>(f.data[1] >> 4U); }

/// A field of a sensor frame: start bit and width (little-endian, as the DBC's @1), LSB, signed.
struct Field {
  unsigned start, width;
  double lsb;
};

void put_field(CanFrame& f, unsigned start, unsigned width, std::uint32_t raw) noexcept {
  for (unsigned b = 0; b < width; ++b) {
    const unsigned bit = start + b;
    if (((raw >> b) & 1U) != 0U) f.data[bit / 8U] = static_cast<std::uint8_t>(f.data[bit / 8U] | (1U << (bit % 8U)));
  }
}
std::uint32_t get_field(const CanFrame& f, unsigned start, unsigned width) noexcept {
  std::uint32_t raw = 0;
  for (unsigned b = 0; b < width; ++b) {
    const unsigned bit = start + b;
    const unsigned byte = f.data[bit / 8U];
    raw |= ((byte >> (bit % 8U)) & 1U) << b;
  }
  return raw;
}
std::int32_t get_signed(const CanFrame& f, const Field& d) noexcept {
  const std::uint32_t raw = get_field(f, d.start, d.width);
  const std::uint32_t sign = 1U << (d.width - 1U);
  return static_cast<std::int32_t>(raw ^ sign) - static_cast<std::int32_t>(sign);  // sign-extend
}

/// Round to the nearest raw value of a `width`-bit field; out of range saturates (flagged).
bool to_field(double value, const Field& d, std::int32_t& raw, bool& saturated) noexcept {
  if (!std::isfinite(value)) return false;
  const double r = std::nearbyint(value / d.lsb);
  const auto max = static_cast<double>(raw_max(d.width));
  if (r > max || r < -max) {
    saturated = true;
    raw = static_cast<std::int32_t>(r > 0 ? max : -max);
    return true;
  }
  raw = static_cast<std::int32_t>(r);
  return true;
}

/// Encode N signed fields (saturating, flagged) and an optional unsigned extra field into a sensor frame.
/// `len` and `fd`: the frame's length and format (the classic sensor frames, or SENS_SAMPLE_FD with BRS).
template <std::size_t N> Status encode_fields(std::uint32_t id, const double (&v)[N], const Field (&d)[N],
                                              std::uint8_t counter, CanFrame& out, unsigned extra_start = 0,
                                              unsigned extra_width = 0, std::uint32_t extra = 0,
                                              std::uint8_t len = kSensorLen, bool fd = false) noexcept {
  std::int32_t raw[N];
  bool sat = false;
  for (std::size_t i = 0; i < N; ++i) {
    if (!to_field(v[i], d[i], raw[i], sat)) return Status::invalid_argument;
  }
  begin(out, id, len);
  out.fd = fd;
  out.brs = fd;
  for (std::size_t i = 0; i < N; ++i) {
    put_field(out, d[i].start, d[i].width, static_cast<std::uint32_t>(raw[i]) & ((1U << d[i].width) - 1U));
  }
  if (extra_width != 0) put_field(out, extra_start, extra_width, extra & ((1U << extra_width) - 1U));
  seal(out, counter, sat ? kFlagSaturated : 0);
  return Status::ok;
}

template <std::size_t N> Status decode_fields(const CanFrame& f, std::uint32_t id, const Field (&d)[N], double (&v)[N],
                                              bool& sat, std::uint8_t& counter, std::uint8_t len = kSensorLen,
                                              bool fd = false) noexcept {
  const Status s = verify(f, id, len, kFlagSaturated, fd);
  if (s != Status::ok) return s;
  for (std::size_t i = 0; i < N; ++i) {
    const std::int32_t raw = get_signed(f, d[i]);
    if (raw == -raw_max(d[i].width) - 1) return Status::value_not_available;
    v[i] = static_cast<double>(raw) * d[i].lsb;
  }
  sat = (flags_of(f) & kFlagSaturated) != 0;
  counter = counter_of(f);
  return Status::ok;
}

// The sensor frames' layouts (protocol.hpp's table; hal/can/svfc.dbc).
constexpr Field kAttitudeFields[2] = {{16, kAttitudeBits, kAttitudeLsbRad}, {36, kAttitudeBits, kAttitudeLsbRad}};
constexpr unsigned kSampleSeqStart = 56;
constexpr Field kRateFields[3] = {
    {16, kRateBits, kRateLsbRadS}, {32, kRateBits, kRateLsbRadS}, {48, kRateBits, kRateLsbRadS}};
constexpr Field kPsiVelocityFields[3] = {
    {16, kAttitudeBits, kAttitudeLsbRad}, {36, kVelocityBits, kVelocityLsbMS}, {50, kVelocityBits, kVelocityLsbMS}};
static_assert(kSampleSeqStart + kSampleSeqBits == 64 && 36 + kAttitudeBits == kSampleSeqStart, "attitude frame full");
static_assert(50 + kVelocityBits == 64 && 16 + kAttitudeBits == 36 && 36 + kVelocityBits == 50, "psi/velocity full");
// SENS_SAMPLE_FD: the same fields at the same resolution, one after the other (phi theta psi p q r v w, then
// the sequence), so that a sample decodes to exactly the values of the classic three frames.
constexpr Field kSampleFdFields[8] = {{16, kAttitudeBits, kAttitudeLsbRad}, {36, kAttitudeBits, kAttitudeLsbRad},
                                      {56, kAttitudeBits, kAttitudeLsbRad}, {76, kRateBits, kRateLsbRadS},
                                      {92, kRateBits, kRateLsbRadS},        {108, kRateBits, kRateLsbRadS},
                                      {124, kVelocityBits, kVelocityLsbMS}, {138, kVelocityBits, kVelocityLsbMS}};
constexpr unsigned kSampleFdSeqStart = 152;
static_assert(138 + kVelocityBits == kSampleFdSeqStart && kSampleFdSeqStart + kSampleSeqBits == 8U * kSensorSampleFdLen,
              "SENS_SAMPLE_FD full");
static_assert(is_valid_fd_length(kSensorSampleFdLen), "SENS_SAMPLE_FD has a CAN FD length");

}  // namespace

std::uint8_t frame_crc(const CanFrame& f) noexcept {
  const std::uint8_t data_id[2] = {static_cast<std::uint8_t>(f.id & 0xFFU),
                                   static_cast<std::uint8_t>((f.id >> 8U) & 0xFFU)};
  std::uint8_t crc = crc8_j1850_update(0xFF, data_id, 2);
  const std::size_t len = f.len > kFdMaxData ? kFdMaxData : f.len;  // never past the payload buffer
  if (len > 1) crc = crc8_j1850_update(crc, f.data.data() + 1, len - 1);
  return static_cast<std::uint8_t>(crc ^ 0xFFU);
}

constexpr Field kDeflectionField{16, kDeflectionBits, kDeflectionLsbRad};

Status deflection_lsb(double deflection_rad, std::int32_t& lsb) noexcept {
  if (!std::isfinite(deflection_rad)) return Status::invalid_argument;
  const double r = std::nearbyint(deflection_rad / kDeflectionLsbRad);
  const auto max = static_cast<double>(raw_max(kDeflectionBits));
  if (r > max || r < -max) return Status::out_of_range;  // commands never saturate: refused
  lsb = static_cast<std::int32_t>(r);
  return Status::ok;
}

Status encode(const ActuatorCommand& m, std::uint8_t counter, CanFrame& out) noexcept {
  std::int32_t raw = 0;
  if (m.index >= kActuatorCount || !std::isfinite(m.deflection_rad)) return Status::invalid_argument;
  if (deflection_lsb(m.deflection_rad, raw) != Status::ok) return Status::out_of_range;
  begin(out, kActuatorBaseId + m.index, kActuatorLen);
  put_field(out, kDeflectionField.start, kDeflectionField.width,
            static_cast<std::uint32_t>(raw) & ((1U << kDeflectionBits) - 1U));
  seal(out, counter, m.keepalive ? kFlagKeepalive : 0);
  return Status::ok;
}

Status decode(const CanFrame& f, ActuatorCommand& m, std::uint8_t& counter) noexcept {
  const Status s = verify(f, is_actuator_id(f.id) ? f.id : kActuatorBaseId, kActuatorLen, kFlagKeepalive);
  if (s != Status::ok) return s;
  const std::int32_t raw = get_signed(f, kDeflectionField);
  if (raw == -raw_max(kDeflectionBits) - 1) return Status::value_not_available;
  m.index = static_cast<std::uint8_t>(f.id - kActuatorBaseId);
  m.deflection_rad = static_cast<double>(raw) * kDeflectionLsbRad;
  m.keepalive = (flags_of(f) & kFlagKeepalive) != 0;
  counter = counter_of(f);
  return Status::ok;
}

namespace {
constexpr unsigned kCurveAgeStart = 16;
constexpr Field kCurveFields[3] = {
    {kCurveAgeStart + kCurveAgeBits, kCurveDeflectionBits, kDeflectionLsbRad},
    {kCurveAgeStart + kCurveAgeBits + kCurveDeflectionBits, kCurveMidBits, kCurvePointLsbRad},
    {64 - kCurveEndBits, kCurveEndBits, kCurvePointLsbRad}};
static_assert(kCurveFields[1].start + kCurveMidBits == kCurveFields[2].start, "ACT_CRV back to back");
/// The points' fields on the fine grid (kFlagFinePoints).
constexpr Field kCurveFineFields[2] = {{kCurveFields[1].start, kCurveMidBits, kCurveFinePointLsbRad},
                                       {kCurveFields[2].start, kCurveEndBits, kCurveFinePointLsbRad}};
bool fits(double value, const Field& d) noexcept {
  std::int32_t raw = 0;
  bool sat = false;
  return to_field(value, d, raw, sat) && !sat;
}
}  // namespace

bool curve_points_fine(double delta_mid_rad, double delta_end_rad) noexcept {
  return fits(delta_mid_rad, kCurveFineFields[0]) && fits(delta_end_rad, kCurveFineFields[1]);
}

CurveCoefficients coefficients(const ActuatorCurve& m, double span_s) noexcept {
  if (!(span_s > 0.0)) return {};
  return {(4.0 * m.delta_mid_rad - m.delta_end_rad) / span_s,
          2.0 * (m.delta_end_rad - 2.0 * m.delta_mid_rad) / (span_s * span_s)};
}

Status encode(const ActuatorCurve& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[3] = {m.deflection_rad, m.delta_mid_rad, m.delta_end_rad};
  if (m.index >= kActuatorCount || m.age_periods > kCurveMaxAge) return Status::invalid_argument;
  const bool fine = curve_points_fine(m.delta_mid_rad, m.delta_end_rad);
  const Field fields[3] = {kCurveFields[0], fine ? kCurveFineFields[0] : kCurveFields[1],
                           fine ? kCurveFineFields[1] : kCurveFields[2]};
  std::int32_t raw[3];
  for (std::size_t i = 0; i < 3; ++i) {
    bool sat = false;
    if (!to_field(v[i], fields[i], raw[i], sat)) return Status::invalid_argument;
    if (sat) return Status::out_of_range;  // a curve is never saturated: refused
  }
  begin(out, kCurveBaseId + m.index, kCurveLen);
  put_field(out, kCurveAgeStart, kCurveAgeBits, m.age_periods);
  for (std::size_t i = 0; i < 3; ++i) {
    put_field(out, fields[i].start, fields[i].width,
              static_cast<std::uint32_t>(raw[i]) & ((1U << fields[i].width) - 1U));
  }
  seal(out, counter, static_cast<std::uint8_t>((m.keepalive ? kFlagKeepalive : 0U) | (fine ? kFlagFinePoints : 0U)));
  return Status::ok;
}

Status decode(const CanFrame& f, ActuatorCurve& m, std::uint8_t& counter) noexcept {
  const Status s = verify(f, is_curve_id(f.id) ? f.id : kCurveBaseId, kCurveLen, kFlagKeepalive | kFlagFinePoints);
  if (s != Status::ok) return s;
  const bool fine = (flags_of(f) & kFlagFinePoints) != 0;
  const Field fields[3] = {kCurveFields[0], fine ? kCurveFineFields[0] : kCurveFields[1],
                           fine ? kCurveFineFields[1] : kCurveFields[2]};
  double v[3];
  for (std::size_t i = 0; i < 3; ++i) {
    const std::int32_t raw = get_signed(f, fields[i]);
    if (raw == -raw_max(fields[i].width) - 1) return Status::value_not_available;
    v[i] = static_cast<double>(raw) * fields[i].lsb;
  }
  m.index = static_cast<std::uint8_t>(f.id - kCurveBaseId);
  m.deflection_rad = v[0];
  m.delta_mid_rad = v[1];
  m.delta_end_rad = v[2];
  m.age_periods = static_cast<std::uint8_t>(get_field(f, kCurveAgeStart, kCurveAgeBits));
  m.keepalive = (flags_of(f) & kFlagKeepalive) != 0;
  counter = counter_of(f);
  return Status::ok;
}

Status encode(const ActuatorFeedback& m, std::uint8_t counter, CanFrame& out) noexcept {
  if (m.index >= kActuatorCount) return Status::invalid_argument;
  std::int32_t raw = 0;
  bool sat = false;
  if (!to_field(m.deflection_rad, kDeflectionField, raw, sat)) return Status::invalid_argument;
  begin(out, kFeedbackBaseId + m.index, kActuatorLen);
  put_field(out, kDeflectionField.start, kDeflectionField.width,
            static_cast<std::uint32_t>(raw) & ((1U << kDeflectionBits) - 1U));
  seal(out, counter,
       static_cast<std::uint8_t>((m.at_travel || sat ? kFlagAtTravel : 0U) | (m.timed_out ? kFlagTimedOut : 0U)));
  return Status::ok;
}

Status decode(const CanFrame& f, ActuatorFeedback& m, std::uint8_t& counter) noexcept {
  const Status s = verify(f, is_feedback_id(f.id) ? f.id : kFeedbackBaseId, kActuatorLen,
                          static_cast<std::uint8_t>(kFlagAtTravel | kFlagTimedOut));
  if (s != Status::ok) return s;
  const std::int32_t raw = get_signed(f, kDeflectionField);
  if (raw == -raw_max(kDeflectionBits) - 1) return Status::value_not_available;
  m.index = static_cast<std::uint8_t>(f.id - kFeedbackBaseId);
  m.deflection_rad = static_cast<double>(raw) * kDeflectionLsbRad;
  m.at_travel = (flags_of(f) & kFlagAtTravel) != 0;
  m.timed_out = (flags_of(f) & kFlagTimedOut) != 0;
  counter = counter_of(f);
  return Status::ok;
}

Status encode(const SensorAttitude& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[2] = {m.phi_rad, m.theta_rad};
  return encode_fields(kSensorAttitudeId, v, kAttitudeFields, counter, out, kSampleSeqStart, kSampleSeqBits,
                       m.sample_seq);
}
Status encode(const SensorRates& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[3] = {m.p_rad_s, m.q_rad_s, m.r_rad_s};
  return encode_fields(kSensorRatesId, v, kRateFields, counter, out);
}
Status encode(const SensorPsiVelocity& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[3] = {m.psi_rad, m.v_m_s, m.w_m_s};
  return encode_fields(kSensorPsiVelocityId, v, kPsiVelocityFields, counter, out);
}

Status decode(const CanFrame& f, SensorAttitude& m, std::uint8_t& counter) noexcept {
  double v[2];
  bool sat = false;
  const Status s = decode_fields(f, kSensorAttitudeId, kAttitudeFields, v, sat, counter);
  if (s == Status::ok) m = {v[0], v[1], static_cast<std::uint8_t>(get_field(f, kSampleSeqStart, kSampleSeqBits)), sat};
  return s;
}
Status decode(const CanFrame& f, SensorRates& m, std::uint8_t& counter) noexcept {
  double v[3];
  bool sat = false;
  const Status s = decode_fields(f, kSensorRatesId, kRateFields, v, sat, counter);
  if (s == Status::ok) m = {v[0], v[1], v[2], sat};
  return s;
}
Status decode(const CanFrame& f, SensorPsiVelocity& m, std::uint8_t& counter) noexcept {
  double v[3];
  bool sat = false;
  const Status s = decode_fields(f, kSensorPsiVelocityId, kPsiVelocityFields, v, sat, counter);
  if (s == Status::ok) m = {v[0], v[1], v[2], sat};
  return s;
}

Status encode(const SensorSampleFd& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[8] = {m.attitude.phi_rad, m.attitude.theta_rad, m.velocity.psi_rad, m.rates.p_rad_s,
                       m.rates.q_rad_s,    m.rates.r_rad_s,      m.velocity.v_m_s,   m.velocity.w_m_s};
  return encode_fields(kSensorSampleFdId, v, kSampleFdFields, counter, out, kSampleFdSeqStart, kSampleSeqBits,
                       m.attitude.sample_seq, kSensorSampleFdLen, true);
}

Status decode(const CanFrame& f, SensorSampleFd& m, std::uint8_t& counter) noexcept {
  double v[8];
  bool sat = false;
  const Status s = decode_fields(f, kSensorSampleFdId, kSampleFdFields, v, sat, counter, kSensorSampleFdLen, true);
  if (s == Status::ok) {
    m.attitude = {v[0], v[1], static_cast<std::uint8_t>(get_field(f, kSampleFdSeqStart, kSampleSeqBits)), sat};
    m.rates = {v[3], v[4], v[5], sat};
    m.velocity = {v[2], v[6], v[7], sat};
  }
  return s;
}

bool is_known_status(std::uint8_t raw) noexcept {
  for (Status s : kAllStatuses) {
    if (static_cast<std::uint8_t>(s) == raw) return true;
  }
  return false;
}

Status encode(const FirmwareStatus& m, std::uint8_t counter, CanFrame& out) noexcept {
  begin(out, kFirmwareStatusId, kStatusLen);
  out.data[2] = static_cast<std::uint8_t>(m.last_status);
  out.data[3] = m.mode;
  put_u16(out, 4, m.events);
  put_u16(out, 6, m.rx_rejected);
  seal(out, counter, static_cast<std::uint8_t>(m.failed_actuator & 0x07U));
  return Status::ok;
}

Status decode(const CanFrame& f, FirmwareStatus& m, std::uint8_t& counter) noexcept {
  const Status s = verify(f, kFirmwareStatusId, kStatusLen, 0x07U);
  if (s != Status::ok) return s;
  if (!is_known_status(f.data[2])) return Status::out_of_range;
  if (flags_of(f) == 6U) return Status::out_of_range;  // ActuatorFailed: 6 is no code
  m.failed_actuator = flags_of(f);
  m.last_status = static_cast<Status>(f.data[2]);
  m.mode = f.data[3];
  m.events = get_u16(f, 4);
  m.rx_rejected = get_u16(f, 6);
  counter = counter_of(f);
  return Status::ok;
}

Status SequenceCheck::check(std::uint8_t counter) noexcept {
  counter &= 0x0FU;
  pending_resync_ = false;
  if (!primed_) return Status::ok;
  const auto delta = static_cast<std::uint8_t>((counter - last_) & 0x0FU);
  if (delta == 1) {
    candidate_valid_ = false;
    return Status::ok;
  }
  if (delta != 0) {
    // A jump: follow it as a candidate sequence; accept only once it has continued long enough.
    if (candidate_valid_ && counter == ((candidate_ + 1U) & 0x0FU)) {
      ++candidate_run_;
    } else {
      candidate_valid_ = true;
      candidate_run_ = 1;
    }
    candidate_ = counter;
    if (candidate_run_ >= kResyncFrames) {
      pending_resync_ = true;
      return Status::ok;
    }
  }
  return Status::bad_counter;
}

void SequenceCheck::commit(std::uint8_t counter) noexcept {
  if (pending_resync_) ++resyncs_;
  pending_resync_ = false;
  primed_ = true;
  last_ = static_cast<std::uint8_t>(counter & 0x0FU);
  candidate_valid_ = false;
}

}  // namespace svfc::hal::can
