// SPDX-License-Identifier: BSD-3-Clause
// The svfc CAN protocol: frame IDs, layouts, fixed-point scaling, CRC-8 and alive counter.
// hal/can/svfc.dbc describes exactly these frames; Dbc.AgreesWithTheCodec (tests/hal/protocol_test.cpp) keeps the
// two in agreement.
//
// Every frame: byte 0 = CRC-8 SAE J1850 over the data ID (CAN ID low byte, then high byte) and bytes
// 1..len-1 (as AUTOSAR E2E profile 1); byte 1 bits 0-3 = alive counter (0..15, +1 per frame per ID),
// bits 4-7 = flags; signals little-endian (Intel) two's complement from byte 2.
//
// | ID          | frame              | len | signals (bit start|width, two's complement unless noted)      |
// | 0x0A0       | ACT_CMD_CAV        | 5   | deflection_rad 16|24, LSB 1e-5 rad, +-83.88607 rad              |
// | 0x0A1-0x0A4 | ACT_CMD_FIN1..4    | 5   | deflection_rad (fins 1 top, 2 stbd, 3 bottom, 4 port)           |
// | 0x0A8       | ACT_CRV_CAV        | 8   | the predicted hold's command curve (trigger.hold = predicted):   |
// | 0x0A9-0x0AC | ACT_CRV_FIN1..4    |     | age 16|6 unsigned (periods since the curve began, 0..63),         |
// |             |                    |     | deflection_rad 22|17 (u0, LSB 1e-5 rad, +-0.65535 rad),           |
// |             |                    |     | delta_mid 39|12 (u(T/2) - u0), delta_end 51|13 (u(T) - u0):      |
// |             |                    |     | LSB 2.5e-5 rad (+-0.051175, +-0.102375 rad) with flag bit 5 set,  |
// |             |                    |     | else 1e-4 rad (+-0.2047, +-0.4095 rad)                            |
// | 0x0B0       | ACT_FB_CAV         | 5   | deflection_rad 16|24, LSB 1e-5 rad, +-83.88607 rad (measured)   |
// | 0x0B1-0x0B4 | ACT_FB_FIN1..4     | 5   | deflection_rad (the fin's measured deflection)                  |
// | 0x110       | SENS_ATTITUDE      | 8   | phi 16|20, theta 36|20, LSB 1e-5 rad, +-5.24287 rad;            |
// |             |                    |     | sample_seq 56|8 unsigned (mod 256)                              |
// | 0x111       | SENS_RATES         | 8   | p 16|16, q 32|16, r 48|16, LSB 1e-3 rad/s, +-32.767 rad/s        |
// | 0x112       | SENS_PSI_VELOCITY  | 8   | psi 16|20, LSB 1e-5 rad, +-5.24287 rad; v 36|14, w 50|14,        |
// |             |                    |     | LSB 1e-2 m/s, +-81.91 m/s                                       |
// | 0x113       | SENS_SAMPLE_FD     | 20  | CAN FD (BRS) only, the whole sample in one frame (--can-fd):     |
// |             |                    |     | phi 16|20, theta 36|20, psi 56|20 (1e-5 rad); p 76|16, q 92|16,  |
// |             |                    |     | r 108|16 (1e-3 rad/s); v 124|14, w 138|14 (1e-2 m/s);            |
// |             |                    |     | sample_seq 152|8 unsigned                                       |
// | 0x1F0       | FC_STATUS          | 8   | status u8, mode u8, events u16, rx_rejected u16                 |
// The most negative raw value of a signed field (0x8000 for 16 bits, -2^23 for 24, -2^19 for 20, -2^13 for 14) is "not
// available" (the DBC's value description SNA) and always rejected. Actuator flag bit 4: keepalive (a repeat of the
// held command, not a new event); ACT_CRV flag bit 5: the points are on the fine grid. Sensor flag bit 4: a value was
// saturated at the range limit. Actuator feedback (ACT_FB, sent by each actuator node at its own rate, optional) flag
// bit 4: the actuator is at its travel stop; bit 5: the node has gone to neutral after its command timeout (it holds no
// command from the firmware). ACT_CRV carries what the actuator follows until its next frame under the predicted hold
// (docs/model.md 4.12): the quadratic through u0, u0 + delta_mid at T/2 and u0 + delta_end at T, i.e. u = u0 + b s + c
// s^2 with b = (4 delta_mid - delta_end) / T and c = 2 (delta_end - 2 delta_mid) / T^2, within travel, s = min((age +
// periods since the frame arrived) dt, T); dt and the span T (trigger.hold_span_s, at most 63 periods) are configured
// on both sides. Points rather than coefficients: on the grid the curve's error stays within the LSB over the span,
// which a slope and a curvature in the same 25 bits do not reach. Two grids, flag bit 5 (fine points) telling
// which: 2.5e-5 rad whenever both points fit its range, the usual case (a change of 0.1 rad over a 40 ms span is 2.6
// rad/s), else 1e-4 rad, whose range covers the slew rate over the longest span; the trigger compares with the curve as
// sent, so the grid's rounding seeds events (at 1e-4 rad alone the bus fired 0.3-0.7 points of the steps more than the
// unrounded curve, docs/sensing.md). A keepalive or a frame retried after a missed deadline repeats the same curve with
// its age, so it lands where the first would have been. Under that hold every frame to an actuator is an ACT_CRV (an
// actuator has one alive-counter sequence, whichever of its two IDs a frame uses); its deflection field is 17 bits
// because the curve needs the room (a travel beyond 0.655 rad is refused with that hold). The feedback IDs sit between
// the commands and the sensors: a command always wins arbitration, and a deflection sampled with a sensor sample leaves
// before it, so a receiver has it when the sample completes. Why this packing (docs/traffic.md): the attitude LSB feeds
// the trigger through S = e2 + P e1 (chi2 P = 30000 1/s^2 on roll), so the angles need 1e-5 rad (at 1e-4 rad the bus
// raised paper-4.1's trigger ratio from 39.12 % to 58.04 %); the rates' 1 mrad/s does not (chi2 + P = 370 1/s). Three
// classic frames hold 144 bits: 3 x 20 (angles) + 3 x 16 (rates) + 2 x 14 (v, w) + 8 (sequence) = 144. psi therefore
// travels with the velocities. The commands' LSB feeds the trigger too (through the plant: 1 mrad of fin is a sizeable
// moment), so deflections have 1e-5 rad in 24 bits. The three sensor frames of one sample carry the same alive counter;
// that is how a receiver groups them.
// On a CAN FD bus (--can-fd) the sensor node sends the sample as one SENS_SAMPLE_FD frame instead of the three
// (same fields, same resolution: a sample decodes to exactly the same values, so an FD run's trace is the
// classic run's); the commands, reports and status stay classic frames (a CAN FD bus carries both formats,
// and at 4-8 bytes the arbitration phase dominates their time on the wire).
#pragma once

#include <cstdint>

#include "svfc/hal/can_frame.hpp"
#include "svfc/status.hpp"

namespace svfc::hal::can {

inline constexpr std::uint32_t kActuatorBaseId = 0x0A0;
inline constexpr std::uint32_t kActuatorCount = 5;
inline constexpr std::uint32_t kCurveBaseId = 0x0A8;
inline constexpr std::uint32_t kFeedbackBaseId = 0x0B0;
inline constexpr std::uint32_t kSensorAttitudeId = 0x110;
inline constexpr std::uint32_t kSensorRatesId = 0x111;
inline constexpr std::uint32_t kSensorPsiVelocityId = 0x112;
inline constexpr std::uint32_t kSensorSampleFdId = 0x113;
inline constexpr std::uint32_t kFirmwareStatusId = 0x1F0;

inline constexpr std::uint8_t kActuatorLen = 5;
inline constexpr std::uint8_t kCurveLen = 8;
inline constexpr std::uint8_t kSensorLen = 8;
inline constexpr std::uint8_t kSensorSampleFdLen = 20;
inline constexpr std::uint8_t kStatusLen = 8;

inline constexpr double kDeflectionLsbRad = 1e-5;
inline constexpr double kAttitudeLsbRad = 1e-5;
inline constexpr double kRateLsbRadS = 1e-3;
inline constexpr double kVelocityLsbMS = 1e-2;
/// Field widths in bits (each field little-endian from its start bit, as the DBC's @1).
inline constexpr unsigned kDeflectionBits = 24;
inline constexpr unsigned kAttitudeBits = 20;
inline constexpr unsigned kRateBits = 16;
inline constexpr unsigned kVelocityBits = 14;
inline constexpr unsigned kSampleSeqBits = 8;
/// ACT_CRV's fields (from bit 16, back to back: 6 + 17 + 12 + 13 = 48).
inline constexpr unsigned kCurveAgeBits = 6, kCurveDeflectionBits = 17, kCurveMidBits = 12, kCurveEndBits = 13;
inline constexpr double kCurvePointLsbRad = 1e-4;        ///< delta_mid and delta_end, the coarse grid
inline constexpr double kCurveFinePointLsbRad = 2.5e-5;  ///< the fine grid (flag kFlagFinePoints)
inline constexpr std::uint8_t kCurveMaxAge = (1U << kCurveAgeBits) - 1U;
/// The raw value "not available" of a 16-bit field (every signed field: -2^(width-1)).
inline constexpr std::int16_t kRawNotAvailable = -32768;
/// The largest raw value of a signed field of `width` bits (the smallest is its negative).
[[nodiscard]] constexpr std::int32_t raw_max(unsigned width) noexcept {
  return static_cast<std::int32_t>((1UL << (width - 1U)) - 1UL);
}
inline constexpr std::int32_t kRawMax = raw_max(16);

inline constexpr std::uint8_t kFlagKeepalive = 0x1;  ///< Actuator frames (flags nibble bit 0).
inline constexpr std::uint8_t kFlagFinePoints = 0x2;  ///< ACT_CRV: delta_mid and delta_end at kCurveFinePointLsbRad.
inline constexpr std::uint8_t kFlagSaturated = 0x1;  ///< Sensor frames.
inline constexpr std::uint8_t kFlagAtTravel = 0x1;   ///< Actuator feedback: at the travel stop.
inline constexpr std::uint8_t kFlagTimedOut = 0x2;   ///< Actuator feedback: gone to neutral on its timeout.

static_assert(kActuatorBaseId + kActuatorCount - 1 < kCurveBaseId &&
                  kCurveBaseId + kActuatorCount - 1 < kFeedbackBaseId,
              "commands and curves must win arbitration");
static_assert(16 + kCurveAgeBits + kCurveDeflectionBits + kCurveMidBits + kCurveEndBits == 8U * kCurveLen,
              "ACT_CRV full");
static_assert(kFeedbackBaseId + kActuatorCount - 1 < kSensorAttitudeId, "feedback leaves before a sample");
static_assert(kSensorSampleFdId > kSensorPsiVelocityId && kSensorSampleFdId < kFirmwareStatusId, "sample IDs together");
static_assert(kFirmwareStatusId <= kMaxStandardId, "11-bit IDs");

[[nodiscard]] constexpr bool is_actuator_id(std::uint32_t id) noexcept {
  return id >= kActuatorBaseId && id < kActuatorBaseId + kActuatorCount;
}

[[nodiscard]] constexpr bool is_curve_id(std::uint32_t id) noexcept {
  return id >= kCurveBaseId && id < kCurveBaseId + kActuatorCount;
}

/// A command frame of either hold: ACT_CMD (zero-order) or ACT_CRV (the predicted hold's curve).
[[nodiscard]] constexpr bool is_command_id(std::uint32_t id) noexcept { return is_actuator_id(id) || is_curve_id(id); }

/// The actuator (0 cavitator, 1-4 fins) a command frame's ID addresses; only for is_command_id(id).
[[nodiscard]] constexpr std::uint32_t command_index(std::uint32_t id) noexcept {
  return is_curve_id(id) ? id - kCurveBaseId : id - kActuatorBaseId;
}

[[nodiscard]] constexpr bool is_feedback_id(std::uint32_t id) noexcept {
  return id >= kFeedbackBaseId && id < kFeedbackBaseId + kActuatorCount;
}

struct ActuatorCommand {
  std::uint8_t index = 0;  ///< 0 cavitator, 1..4 fins.
  double deflection_rad = 0.0;
  bool keepalive = false;
};

/// ACT_CRV_*: the predicted hold's curve through three points (see the header), as the frame carries them.
struct ActuatorCurve {
  std::uint8_t index = 0;        ///< 0 cavitator, 1..4 fins.
  double deflection_rad = 0.0;   ///< u0
  double delta_mid_rad = 0.0;    ///< u(T/2) - u0
  double delta_end_rad = 0.0;    ///< u(T) - u0
  std::uint8_t age_periods = 0;  ///< Periods since the curve began (a keepalive's or a retry's), <= 63.
  bool keepalive = false;
};

/// ACT_FB_*: what an actuator node measures of its own deflection (a CAN servo's position report).
struct ActuatorFeedback {
  std::uint8_t index = 0;  ///< 0 cavitator, 1..4 fins.
  double deflection_rad = 0.0;
  bool at_travel = false;  ///< At its travel stop.
  bool timed_out = false;  ///< Gone to neutral after its command timeout.
};

/// SENS_ATTITUDE: roll and pitch, and the sample's sequence number (mod 256).
struct SensorAttitude {
  double phi_rad = 0.0, theta_rad = 0.0;
  std::uint8_t sample_seq = 0;
  bool saturated = false;
};
struct SensorRates {
  double p_rad_s = 0.0, q_rad_s = 0.0, r_rad_s = 0.0;
  bool saturated = false;
};
/// SENS_PSI_VELOCITY: yaw and the body velocities v, w.
struct SensorPsiVelocity {
  double psi_rad = 0.0, v_m_s = 0.0, w_m_s = 0.0;
  bool saturated = false;
};
/// SENS_SAMPLE_FD: the three parts of a sample in one CAN FD frame. One saturated flag for the frame: decode
/// sets it on all three parts; encode ignores the parts' flags (it flags what it saturates).
struct SensorSampleFd {
  SensorAttitude attitude;
  SensorRates rates;
  SensorPsiVelocity velocity;
};
/// FC_STATUS.Mode bits: 0 trigger enabled, 1 sample stale, 2 command held (last status not ok), 3-4 the
/// node's mode (0 normal, 1 degraded, 2 failsafe, 3 coasting), 5 intrusion (a frame on one of the firmware's own IDs
/// arrived since the last status frame: another transmitter uses them).
inline constexpr unsigned kModeTriggerEnabled = 0x01U;
inline constexpr unsigned kModeSampleStale = 0x02U;
inline constexpr unsigned kModeHolding = 0x04U;
inline constexpr unsigned kModeNodeShift = 3U;
inline constexpr unsigned kModeNodeMask = 0x18U;
inline constexpr unsigned kModeIntrusion = 0x20U;

struct FirmwareStatus {
  Status last_status = Status::ok;
  std::uint8_t mode = 0;          ///< The kMode* bits above.
  std::uint16_t events = 0;       ///< Trigger events, modulo 65536.
  std::uint16_t rx_rejected = 0;  ///< Rejected frames, saturating.
  /// FC_STATUS.ActuatorFailed (the flags nibble's bits 0-2): kNoFailedActuator, 1 + i for actuator i alone
  /// (0 cavitator, 1-4 fins), kSeveralFailedActuators. encode() sends the low 3 bits.
  std::uint8_t failed_actuator = 0;
};
inline constexpr std::uint8_t kNoFailedActuator = 0, kSeveralFailedActuators = 7;
/// The FC_STATUS.ActuatorFailed code of a failed-actuator mask (bit i: actuator i). O(1).
[[nodiscard]] constexpr std::uint8_t failed_actuator_code(std::uint8_t mask) noexcept {
  mask = static_cast<std::uint8_t>(mask & 0x1FU);
  if (mask == 0) return kNoFailedActuator;
  if ((mask & (mask - 1U)) != 0U) return kSeveralFailedActuators;
  std::uint8_t i = 0;
  while ((mask >> i) != 1U) ++i;
  return static_cast<std::uint8_t>(1U + i);
}

/// True when ACT_CRV carries these points on its fine grid: both round into its fields. O(1).
[[nodiscard]] bool curve_points_fine(double delta_mid_rad, double delta_end_rad) noexcept;

/// The quadratic u(s) = u0 + b s + c s^2 of an ACT_CRV over its span T (> 0; the header's formula): b = (4 mid -
/// end) / T, c = 2 (end - 2 mid) / T^2. A span that is not positive gives the flat curve. O(1).
struct CurveCoefficients {
  double slope_rad_s = 0.0, curvature_rad_s2 = 0.0;
};
[[nodiscard]] CurveCoefficients coefficients(const ActuatorCurve& m, double span_s) noexcept;

/// The raw value (in LSB of kDeflectionLsbRad, rounded to nearest) that an ACT_CMD frame carries for the
/// deflection: what a receiver applies, so that a sender can tell whether a new command changes anything.
/// invalid_argument when not finite, out_of_range outside +-83.88607 rad (the same checks as encode()). O(1).
[[nodiscard]] Status deflection_lsb(double deflection_rad, std::int32_t& lsb) noexcept;

// Encoders: fill `out` completely (ID, len, CRC, counter). Cost O(len). On failure nothing is written.
/// invalid_argument when index > 4 or the value is not finite; out_of_range outside +-83.88607 rad (24 bits).
[[nodiscard]] Status encode(const ActuatorCommand& m, std::uint8_t counter, CanFrame& out) noexcept;
/// invalid_argument when index > 4, a value is not finite or the age is above 63; out_of_range when u0 or a
/// delta is outside the coarse grid's field (+-0.65535, +-0.2047, +-0.4095 rad): a curve never saturates, the
/// caller bounds it first. The points go on the fine grid (kFlagFinePoints) when both round into its field, else
/// on the coarse one (curve_points_fine()); values round to the nearest LSB.
[[nodiscard]] Status encode(const ActuatorCurve& m, std::uint8_t counter, CanFrame& out) noexcept;
/// invalid_argument when index > 4 or not finite; a deflection outside +-83.88607 rad saturates (at_travel set).
[[nodiscard]] Status encode(const ActuatorFeedback& m, std::uint8_t counter, CanFrame& out) noexcept;
/// Sensor values outside their range are saturated and flagged; non-finite values are invalid_argument.
[[nodiscard]] Status encode(const SensorAttitude& m, std::uint8_t counter, CanFrame& out) noexcept;
[[nodiscard]] Status encode(const SensorRates& m, std::uint8_t counter, CanFrame& out) noexcept;
[[nodiscard]] Status encode(const SensorPsiVelocity& m, std::uint8_t counter, CanFrame& out) noexcept;
/// A CAN FD frame with BRS set; values as the three classic encoders (saturated and flagged, non-finite refused).
[[nodiscard]] Status encode(const SensorSampleFd& m, std::uint8_t counter, CanFrame& out) noexcept;
[[nodiscard]] Status encode(const FirmwareStatus& m, std::uint8_t counter, CanFrame& out) noexcept;

// Decoders: on success fill `m` and `counter`; on failure `m` is untouched and the Status says exactly why,
// checked in this order: bad_format (error frame, extended ID, remote request, a frame in the other format --
// CAN FD for every frame but SENS_SAMPLE_FD, classic for it -- or the FD-only BRS or ESI flag on a classic
// frame; BRS and ESI are the sender's business on an FD frame), unknown_id,
// bad_length, bad_crc, reserved_bits (a flag bit the frame does not define is set), then the values:
// value_not_available (raw 0x8000), out_of_range (FC_STATUS: a status byte that is no svfc::Status).
// The alive counter is the receiver's to check (SequenceCheck). O(len).
[[nodiscard]] Status decode(const CanFrame& f, ActuatorCommand& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, ActuatorCurve& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, ActuatorFeedback& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, SensorAttitude& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, SensorRates& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, SensorPsiVelocity& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, SensorSampleFd& m, std::uint8_t& counter) noexcept;
[[nodiscard]] Status decode(const CanFrame& f, FirmwareStatus& m, std::uint8_t& counter) noexcept;

/// The CRC byte a frame must carry (over data ID and bytes 1..len-1; len is capped at 64).
[[nodiscard]] std::uint8_t frame_crc(const CanFrame& f) noexcept;

/// Alive-counter check for one ID (E2E profile 1 style, with MaxDeltaCounter = 1). After the first frame,
/// a frame is accepted only when its counter is the last accepted one plus one (mod 16); a repeat or a jump
/// is bad_counter and leaves the committed state unchanged. Resynchronisation, documented: (a) after a
/// genuine loss the receiver follows the new sequence once kResyncFrames consecutive frames continue it (a
/// single forged or stray frame never resyncs), and (b) the receiver calls reset() after its own timeout
/// (no valid frame for its timeout period), after which the next frame starts a new sequence. O(1).
class SequenceCheck {
 public:
  static constexpr std::uint8_t kResyncFrames = 2;

  /// ok when `counter` may be accepted now; the caller then commit()s it if the frame is valid otherwise.
  [[nodiscard]] Status check(std::uint8_t counter) noexcept;
  void commit(std::uint8_t counter) noexcept;
  /// Forget the sequence: the next frame is accepted as a new start (after the receiver's timeout).
  void reset() noexcept {
    primed_ = false;
    candidate_valid_ = false;
  }
  /// Times the sequence was re-synchronised after a jump (each one means frames were lost or injected).
  [[nodiscard]] std::uint32_t resyncs() const noexcept { return resyncs_; }

 private:
  bool primed_ = false;
  std::uint8_t last_ = 0;
  bool pending_resync_ = false;
  bool candidate_valid_ = false;
  std::uint8_t candidate_ = 0;
  std::uint8_t candidate_run_ = 0;
  std::uint32_t resyncs_ = 0;
};

}  // namespace svfc::hal::can
