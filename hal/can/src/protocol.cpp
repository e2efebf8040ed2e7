// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/hal/can/protocol.hpp"

#include <cmath>

#include "svfc/hal/crc8.hpp"

namespace svfc::hal::can {
namespace {

void put_i16(CanFrame& f, std::size_t at, std::int16_t v) noexcept {
  const auto u = static_cast<std::uint16_t>(v);
  f.data[at] = static_cast<std::uint8_t>(u & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(u >> 8U);
}
void put_u16(CanFrame& f, std::size_t at, std::uint16_t u) noexcept {
  f.data[at] = static_cast<std::uint8_t>(u & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(u >> 8U);
}
std::uint16_t get_u16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8U));
}
std::int16_t get_i16(const CanFrame& f, std::size_t at) noexcept { return static_cast<std::int16_t>(get_u16(f, at)); }

/// Round to the nearest raw value; out of range saturates (flagged) unless strict.
bool to_raw(double value, double lsb, bool strict, std::int16_t& raw, bool& saturated) noexcept {
  if (!std::isfinite(value)) return false;
  const double r = std::nearbyint(value / lsb);
  if (r > kRawMax || r < -kRawMax) {
    if (strict) return false;
    saturated = true;
    raw = static_cast<std::int16_t>(r > 0 ? kRawMax : -kRawMax);
    return true;
  }
  raw = static_cast<std::int16_t>(r);
  return true;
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

/// The checks every frame of this protocol passes, in order: a classic base data frame (BRS and ESI exist in
/// CAN FD only: on a classic frame they are a classic/FD mismatch), the expected ID and length, the CRC, and
/// no reserved flag bit set (`allowed_flags` are the flag bits this frame may carry).
Status verify(const CanFrame& f, std::uint32_t id, std::uint8_t len, std::uint8_t allowed_flags) noexcept {
  if (f.error || f.extended || f.rtr || f.fd || f.brs || f.esi) return Status::bad_format;
  if (f.id != id) return Status::unknown_id;
  if (f.len != len) return Status::bad_length;
  if (f.data[0] != frame_crc(f)) return Status::bad_crc;
  if ((static_cast<unsigned>(f.data[1] >> 4U) & ~static_cast<unsigned>(allowed_flags)) != 0U)
    return Status::reserved_bits;
  return Status::ok;
}

std::uint8_t counter_of(const CanFrame& f) noexcept { return static_cast<std::uint8_t>(f.data[1] & 0x0FU); }
std::uint8_t flags_of(const CanFrame& f) noexcept { return static_cast<std::uint8_t>(f.data[1] >> 4U); }

template <std::size_t N> Status encode_triple(std::uint32_t id, const double (&v)[N], double lsb, std::uint8_t counter,
                                              CanFrame& out, std::size_t extra_at = 0,
                                              std::uint16_t extra = 0) noexcept {
  std::int16_t raw[N];
  bool sat = false;
  for (std::size_t i = 0; i < N; ++i) {
    if (!to_raw(v[i], lsb, false, raw[i], sat)) return Status::invalid_argument;
  }
  begin(out, id, kSensorLen);
  for (std::size_t i = 0; i < N; ++i) put_i16(out, 2 + 2 * i, raw[i]);
  if (extra_at != 0) put_u16(out, extra_at, extra);
  seal(out, counter, sat ? kFlagSaturated : 0);
  return Status::ok;
}

template <std::size_t N> Status decode_triple(const CanFrame& f, std::uint32_t id, double lsb, double (&v)[N],
                                              bool& sat, std::uint8_t& counter) noexcept {
  const Status s = verify(f, id, kSensorLen, kFlagSaturated);
  if (s != Status::ok) return s;
  for (std::size_t i = 0; i < N; ++i) {
    const std::int16_t raw = get_i16(f, 2 + 2 * i);
    if (raw == kRawNotAvailable) return Status::value_not_available;
    v[i] = static_cast<double>(raw) * lsb;
  }
  sat = (flags_of(f) & kFlagSaturated) != 0;
  counter = counter_of(f);
  return Status::ok;
}

}  // namespace

std::uint8_t frame_crc(const CanFrame& f) noexcept {
  const std::uint8_t data_id[2] = {static_cast<std::uint8_t>(f.id & 0xFFU),
                                   static_cast<std::uint8_t>((f.id >> 8U) & 0xFFU)};
  std::uint8_t crc = crc8_j1850_update(0xFF, data_id, 2);
  const std::size_t len = f.len > kFdMaxData ? kFdMaxData : f.len;  // never past the payload buffer
  if (len > 1) crc = crc8_j1850_update(crc, f.data.data() + 1, len - 1);
  return static_cast<std::uint8_t>(crc ^ 0xFFU);
}

Status deflection_lsb(double deflection_rad, std::int32_t& lsb) noexcept {
  std::int16_t raw = 0;
  bool sat = false;
  if (!std::isfinite(deflection_rad)) return Status::invalid_argument;
  if (!to_raw(deflection_rad, kDeflectionLsbRad, true, raw, sat)) return Status::out_of_range;
  lsb = raw;
  return Status::ok;
}

Status encode(const ActuatorCommand& m, std::uint8_t counter, CanFrame& out) noexcept {
  std::int16_t raw = 0;
  bool sat = false;
  if (m.index >= kActuatorCount || !std::isfinite(m.deflection_rad)) return Status::invalid_argument;
  if (!to_raw(m.deflection_rad, kDeflectionLsbRad, true, raw, sat)) return Status::out_of_range;
  begin(out, kActuatorBaseId + m.index, kActuatorLen);
  put_i16(out, 2, raw);
  seal(out, counter, m.keepalive ? kFlagKeepalive : 0);
  return Status::ok;
}

Status decode(const CanFrame& f, ActuatorCommand& m, std::uint8_t& counter) noexcept {
  const Status s = verify(f, is_actuator_id(f.id) ? f.id : kActuatorBaseId, kActuatorLen, kFlagKeepalive);
  if (s != Status::ok) return s;
  const std::int16_t raw = get_i16(f, 2);
  if (raw == kRawNotAvailable) return Status::value_not_available;
  m.index = static_cast<std::uint8_t>(f.id - kActuatorBaseId);
  m.deflection_rad = static_cast<double>(raw) * kDeflectionLsbRad;
  m.keepalive = (flags_of(f) & kFlagKeepalive) != 0;
  counter = counter_of(f);
  return Status::ok;
}

Status encode(const SensorAttitude& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[3] = {m.phi_rad, m.theta_rad, m.psi_rad};
  return encode_triple(kSensorAttitudeId, v, kAttitudeLsbRad, counter, out);
}
Status encode(const SensorRates& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[3] = {m.p_rad_s, m.q_rad_s, m.r_rad_s};
  return encode_triple(kSensorRatesId, v, kRateLsbRadS, counter, out);
}
Status encode(const SensorVelocity& m, std::uint8_t counter, CanFrame& out) noexcept {
  const double v[2] = {m.v_m_s, m.w_m_s};
  return encode_triple(kSensorVelocityId, v, kVelocityLsbMS, counter, out, 6, m.sample_seq);
}

Status decode(const CanFrame& f, SensorAttitude& m, std::uint8_t& counter) noexcept {
  double v[3];
  bool sat = false;
  const Status s = decode_triple(f, kSensorAttitudeId, kAttitudeLsbRad, v, sat, counter);
  if (s == Status::ok) m = {v[0], v[1], v[2], sat};
  return s;
}
Status decode(const CanFrame& f, SensorRates& m, std::uint8_t& counter) noexcept {
  double v[3];
  bool sat = false;
  const Status s = decode_triple(f, kSensorRatesId, kRateLsbRadS, v, sat, counter);
  if (s == Status::ok) m = {v[0], v[1], v[2], sat};
  return s;
}
Status decode(const CanFrame& f, SensorVelocity& m, std::uint8_t& counter) noexcept {
  double v[2];
  bool sat = false;
  const Status s = decode_triple(f, kSensorVelocityId, kVelocityLsbMS, v, sat, counter);
  if (s == Status::ok) m = {v[0], v[1], get_u16(f, 6), sat};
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
  seal(out, counter, 0);
  return Status::ok;
}

Status decode(const CanFrame& f, FirmwareStatus& m, std::uint8_t& counter) noexcept {
  const Status s = verify(f, kFirmwareStatusId, kStatusLen, 0);
  if (s != Status::ok) return s;
  if (!is_known_status(f.data[2])) return Status::out_of_range;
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
