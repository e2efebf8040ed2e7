// SPDX-License-Identifier: BSD-3-Clause
// The codec and the in-process bus against frames and rules written out by hand: golden encoded frames (every
// byte, the CRC-8 SAE J1850 recomputed here as a bit-serial register), the FC_STATUS decoder's refusal of
// every byte that is no svfc::Status, the strict +1 alive counter for every pair of counters, the in-process
// receive queue's overflow accounting, and the acceptance filters.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "crc8_reference.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/inprocess_bus.hpp"

namespace svfc::hal::can {
namespace {

using test::crc8_bitwise;

/// Check a frame against its hand-written bytes 1..n; byte 0 must be the CRC over the data ID and those bytes,
/// and equal `crc_by_hand` (the same register evaluated in a separate script, written next to each case).
void expect_frame(const CanFrame& f, std::uint32_t id, const std::vector<std::uint8_t>& body,
                  std::uint8_t crc_by_hand) {
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(static_cast<std::size_t>(f.len), body.size() + 1);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.rtr);
  EXPECT_FALSE(f.fd);
  std::vector<std::uint8_t> msg{static_cast<std::uint8_t>(id & 0xFF), static_cast<std::uint8_t>(id >> 8)};
  msg.insert(msg.end(), body.begin(), body.end());
  EXPECT_EQ(crc8_bitwise(msg), crc_by_hand) << "the hand constant itself";
  EXPECT_EQ(f.data[0], crc_by_hand) << "CRC byte";
  for (std::size_t i = 0; i < body.size(); ++i) EXPECT_EQ(f.data[i + 1], body[i]) << "byte " << i + 1;
  for (std::size_t i = f.len; i < f.data.size(); ++i) EXPECT_EQ(f.data[i], 0) << "beyond the payload " << i;
}

TEST(CodecGolden, ActuatorCommands) {
  CanFrame f;
  // Fin 3 (ID 0x0A0 + 3), 0.25 rad = 25000 LSB of 1e-5 rad = 0x0061A8 (24 bits, LE A8 61 00), counter 7,
  // no flags: CRC over A3 00 | 07 A8 61 00 = 0x6F.
  ASSERT_EQ(encode(ActuatorCommand{3, 0.25, false}, 7, f), Status::ok);
  expect_frame(f, 0x0A3, {0x07, 0xA8, 0x61, 0x00}, 0x6F);
  // Cavitator keepalive, -1.5 rad = -150000 = 2^24 - 150000 = 0xFDB610 (24-bit two's complement), counter 15 |
  // keepalive flag (bit 4): byte 1 = 0x1F; CRC over A0 00 | 1F 10 B6 FD = 0x68.
  ASSERT_EQ(encode(ActuatorCommand{0, -1.5, true}, 15, f), Status::ok);
  expect_frame(f, 0x0A0, {0x1F, 0x10, 0xB6, 0xFD}, 0x68);
  // The counter is taken modulo 16 (low nibble): 23 -> 7, same frame as the first.
  ASSERT_EQ(encode(ActuatorCommand{3, 0.25, false}, 23, f), Status::ok);
  expect_frame(f, 0x0A3, {0x07, 0xA8, 0x61, 0x00}, 0x6F);
}

TEST(CodecGolden, ActuatorCurves) {
  CanFrame f;
  // Fin 2's curve (ID 0x0A8 + 2): age 3 (bits 16-21), u0 0.25 rad = 25000 LSB (17 bits from bit 22: raw bits
  // 3, 5, 7, 8, 13, 14 at frame bits 25, 27, 29, 30, 35, 36); both points fit the fine grid (|mid| <= 2047 x
  // 2.5e-5 = 0.051175 rad, |end| <= 4095 x 2.5e-5 = 0.102375 rad): delta_mid -0.015 rad = -600 LSB of 2.5e-5 rad
  // = 4096 - 600 = 0xDA8 (12 bits from bit 39: raw bits 3, 5, 7, 8, 10, 11 at 42, 44, 46, 47, 49, 50),
  // delta_end 0.04 rad = 1600 LSB = 0x640 (13 bits from bit 51: raw bits 6, 9, 10 at 57, 60, 61), counter 5 |
  // fine points (flag bit 5): byte 1 = 0x25.
  // Bytes 1-7: 25 | 03 (age) | 6A | 18 (bits 35, 36) | D4 (42, 44, 46, 47) | 06 (49, 50) | 32 (57, 60, 61);
  // CRC over AA 00 | 25 03 6A 18 D4 06 32 = 0xDB.
  const ActuatorCurve fin2{2, 0.25, -0.015, 0.04, 3, false};
  ASSERT_EQ(encode(fin2, 5, f), Status::ok);
  expect_frame(f, 0x0AA, {0x25, 0x03, 0x6A, 0x18, 0xD4, 0x06, 0x32}, 0xDB);
  ActuatorCurve back{};
  std::uint8_t ctr = 0;
  ASSERT_EQ(decode(f, back, ctr), Status::ok);
  EXPECT_EQ(back.index, 2);
  EXPECT_EQ(ctr, 5);
  EXPECT_DOUBLE_EQ(back.deflection_rad, 25000 * 1e-5);
  EXPECT_DOUBLE_EQ(back.delta_mid_rad, -600 * 2.5e-5);
  EXPECT_DOUBLE_EQ(back.delta_end_rad, 1600 * 2.5e-5);
  EXPECT_EQ(back.age_periods, 3);
  EXPECT_FALSE(back.keepalive);
  // Fin 1's curve with delta_mid -0.06 rad, beyond the fine field: the coarse grid, no flags. Age 0, u0 0.1 rad
  // = 10000 = 0x2710 (raw bits 4, 8, 9, 10, 13 at 26, 30, 31, 32, 35), delta_mid -600 LSB of 1e-4 rad = 0xDA8 (as
  // above), delta_end 0.2 rad = 2000 LSB = 0x7D0 (raw bits 4, 6-10 at 55, 57-61), counter 0.
  // Bytes 1-7: 00 | 00 | C4 (26, 30, 31) | 09 (32, 35) | D4 | 86 (49, 50, 55) | 3E (57-61); CRC over A9 00 |
  // 00 00 C4 09 D4 86 3E = 0xFC.
  ASSERT_EQ(encode(ActuatorCurve{1, 0.1, -0.06, 0.2, 0, false}, 0, f), Status::ok);
  expect_frame(f, 0x0A9, {0x00, 0x00, 0xC4, 0x09, 0xD4, 0x86, 0x3E}, 0xFC);
  ASSERT_EQ(decode(f, back, ctr), Status::ok);
  EXPECT_DOUBLE_EQ(back.delta_mid_rad, -600 * 1e-4);
  EXPECT_DOUBLE_EQ(back.delta_end_rad, 2000 * 1e-4);
  // The fine fields' ends: 2047 and 4095 LSB of 2.5e-5 stay fine, one more LSB goes coarse.
  EXPECT_TRUE(curve_points_fine(2047 * 2.5e-5, -4095 * 2.5e-5));
  EXPECT_FALSE(curve_points_fine(2048 * 2.5e-5, 0.0));
  EXPECT_FALSE(curve_points_fine(0.0, -4096 * 2.5e-5));
  // The cavitator's keepalive of a flat curve at its end: age 63 (0x3F), u0 -0.1 rad = -10000 = 2^17 - 10000 =
  // 0x1D8F0 (raw bits 0-1 in byte 2's top bits: 0; bits 2-9 = 0x3C; bits 10-16 = 0x76 in byte 4, bit 7 clear),
  // no change (on the fine grid, zero fits it), counter 15 | keepalive | fine points: byte 1 = 0x3F; CRC over
  // A8 00 | 3F 3F 3C 76 00 00 00 = 0xB3.
  ASSERT_EQ(encode(ActuatorCurve{0, -0.1, 0.0, 0.0, 63, true}, 15, f), Status::ok);
  expect_frame(f, 0x0A8, {0x3F, 0x3F, 0x3C, 0x76, 0x00, 0x00, 0x00}, 0xB3);
  // Flag bits 6 and 7 are reserved on ACT_CRV.
  f.data[1] = static_cast<std::uint8_t>(f.data[1] | 0x40U);
  f.data[0] = frame_crc(f);
  EXPECT_EQ(decode(f, back, ctr), Status::reserved_bits);
  // A curve is never saturated: each field's end, one LSB beyond it, the age beyond 6 bits, a NaN.
  EXPECT_EQ(encode(ActuatorCurve{1, 0.65535, 0.2047, -0.4095, 63, false}, 0, f), Status::ok);
  EXPECT_EQ(encode(ActuatorCurve{1, 0.65536, 0.0, 0.0, 0, false}, 0, f), Status::out_of_range);
  EXPECT_EQ(encode(ActuatorCurve{1, 0.0, -0.2048, 0.0, 0, false}, 0, f), Status::out_of_range);
  EXPECT_EQ(encode(ActuatorCurve{1, 0.0, 0.0, 0.4096, 0, false}, 0, f), Status::out_of_range);
  EXPECT_EQ(encode(ActuatorCurve{1, 0.0, 0.0, 0.0, 64, false}, 0, f), Status::invalid_argument);
  EXPECT_EQ(encode(ActuatorCurve{5, 0.0, 0.0, 0.0, 0, false}, 0, f), Status::invalid_argument);
  EXPECT_EQ(encode(ActuatorCurve{1, 0.0, std::nan(""), 0.0, 0, false}, 0, f), Status::invalid_argument);
  // delta_end's "not available" raw value (-2^12: only bit 63 set) is refused as such.
  ASSERT_EQ(encode(fin2, 5, f), Status::ok);
  f.data[6] = static_cast<std::uint8_t>(f.data[6] & 0x07U);  // delta_end raw bits 0-4 (frame bits 51-55) clear
  f.data[7] = 0x80;                                          // raw bit 12 (frame bit 63) alone
  f.data[0] = frame_crc(f);
  EXPECT_EQ(decode(f, back, ctr), Status::value_not_available);
  // A plain command's length on a curve ID is refused.
  f.len = kActuatorLen;
  f.data[0] = frame_crc(f);
  EXPECT_EQ(decode(f, back, ctr), Status::bad_length);
}

TEST(CodecGolden, ActuatorFeedback) {
  CanFrame f;
  // Fin 2's position report (ID 0x0B0 + 2), -0.4363 rad = -43630 LSB = 2^24 - 43630 = 0xFF5592 (LE 92 55 FF),
  // counter 5 | at-travel flag (bit 4): byte 1 = 0x15; CRC over B2 00 | 15 92 55 FF = 0x30.
  ASSERT_EQ(encode(ActuatorFeedback{2, -0.4363, true, false}, 5, f), Status::ok);
  expect_frame(f, 0x0B2, {0x15, 0x92, 0x55, 0xFF}, 0x30);
  // The cavitator after its timeout: 0.1 rad = 10000 = 0x002710, counter 0 | timed-out flag (bit 5) = 0x20;
  // CRC over B0 00 | 20 10 27 00 = 0xB4.
  ASSERT_EQ(encode(ActuatorFeedback{0, 0.1, false, true}, 0, f), Status::ok);
  expect_frame(f, 0x0B0, {0x20, 0x10, 0x27, 0x00}, 0xB4);
  ActuatorFeedback m;
  std::uint8_t c = 99;
  ASSERT_EQ(decode(f, m, c), Status::ok);
  EXPECT_EQ(m.index, 0);
  EXPECT_DOUBLE_EQ(m.deflection_rad, 0.1);
  EXPECT_TRUE(m.timed_out);
  EXPECT_FALSE(m.at_travel);
  EXPECT_EQ(c, 0);
  // Beyond the 24-bit range a measurement saturates at +-(2^23 - 1) LSB and says so (at travel).
  ASSERT_EQ(encode(ActuatorFeedback{4, 100.0, false, false}, 1, f), Status::ok);
  expect_frame(f, 0x0B4, {0x11, 0xFF, 0xFF, 0x7F}, crc8_bitwise({0xB4, 0x00, 0x11, 0xFF, 0xFF, 0x7F}));
  // A command frame is no feedback, an unknown flag bit (6) is reserved, the raw -2^23 is "not available".
  ASSERT_EQ(encode(ActuatorCommand{1, 0.0, false}, 0, f), Status::ok);
  EXPECT_EQ(decode(f, m, c), Status::unknown_id);
  ASSERT_EQ(encode(ActuatorFeedback{1, 0.0, false, false}, 0, f), Status::ok);
  f.data[1] = static_cast<std::uint8_t>(f.data[1] | 0x40U);
  f.data[0] = frame_crc(f);
  EXPECT_EQ(decode(f, m, c), Status::reserved_bits);
  f.data[1] = 0;
  f.data[2] = 0x00;
  f.data[3] = 0x00;
  f.data[4] = 0x80;
  f.data[0] = frame_crc(f);
  EXPECT_EQ(decode(f, m, c), Status::value_not_available);
  EXPECT_EQ(encode(ActuatorFeedback{5, 0.0, false, false}, 0, f), Status::invalid_argument);
}

TEST(CodecGolden, SensorFrames) {
  CanFrame f;
  // SENS_ATTITUDE: phi 3.14159, theta -0.20001 rad at 1e-5 rad in 20-bit fields from bits 16 and 36, sample
  // sequence 0xA5 at bits 56-63, counter 9. phi = 314159 = 0x4CB2F: bytes 2, 3 = 2F CB, bits 32-35 = 0x4.
  // theta = -20001 = 2^20 - 20001 = 1028575 = 0xFB1DF (20-bit two's complement): bits 36-39 = 0xF, so byte 4 =
  // F4; bits 40-47 = 0x1D, bits 48-55 = 0xFB. CRC over 10 01 | 09 2F CB F4 1D FB A5 = 0x93.
  ASSERT_EQ(encode(SensorAttitude{3.14159, -0.20001, 0xA5, false}, 9, f), Status::ok);
  expect_frame(f, 0x110, {0x09, 0x2F, 0xCB, 0xF4, 0x1D, 0xFB, 0xA5}, 0x93);
  SensorAttitude a;
  std::uint8_t c = 0;
  ASSERT_EQ(decode(f, a, c), Status::ok);
  EXPECT_EQ(a.phi_rad, 314159 * 1e-5);
  EXPECT_EQ(a.theta_rad, -20001 * 1e-5);
  EXPECT_EQ(a.sample_seq, 0xA5);
  EXPECT_EQ(c, 9);
  // Rates 40 (saturates at 32767 = 0x7FFF, flag bit 4), -32.767 (-32767 = 0x8001), 0.5 (500 = 0x01F4) rad/s,
  // counter 4: byte 1 = 0x14; CRC over 11 01 | 14 FF 7F 01 80 F4 01 = 0xC2.
  ASSERT_EQ(encode(SensorRates{40.0, -32.767, 0.5, false}, 4, f), Status::ok);
  expect_frame(f, 0x111, {0x14, 0xFF, 0x7F, 0x01, 0x80, 0xF4, 0x01}, 0xC2);
  // SENS_PSI_VELOCITY: psi -3.0 rad (20 bits from bit 16, 1e-5 rad), v 1.23 m/s and w -90 m/s (14 bits from
  // bits 36 and 50, 1 cm/s), counter 2. psi = -300000 = 2^20 - 300000 = 0xB6C20: bytes 2, 3 = 20 6C, bits
  // 32-35 = 0xB. v = 123 = 0x007B: bits 36-39 = 0xB (byte 4 = BB), bits 40-47 = 0x07, bits 48-49 = 0.
  // w = -9000 is beyond -8191 (the 14-bit limit, -81.91 m/s): saturated to -8191 = 2^14 - 8191 = 0x2001,
  // flag bit 4 set (byte 1 = 0x12); bits 50-55 = 0x01 (byte 6 = 0x04), bits 56-63 = 0x80.
  // CRC over 12 01 | 12 20 6C BB 07 04 80 = 0xBD.
  ASSERT_EQ(encode(SensorPsiVelocity{-3.0, 1.23, -90.0, false}, 2, f), Status::ok);
  expect_frame(f, 0x112, {0x12, 0x20, 0x6C, 0xBB, 0x07, 0x04, 0x80}, 0xBD);
  SensorPsiVelocity pv;
  ASSERT_EQ(decode(f, pv, c), Status::ok);
  EXPECT_EQ(pv.psi_rad, -300000 * 1e-5);
  EXPECT_EQ(pv.v_m_s, 123 * 1e-2);
  EXPECT_EQ(pv.w_m_s, -8191 * 1e-2);
  EXPECT_TRUE(pv.saturated);
  // The 20-bit "not available" value (-2^19: only bit 35 of the field set, byte 4 = 0x08) with a valid CRC:
  // CRC over 10 01 | 00 00 00 08 00 00 00 = 0xA1; refused, the output untouched.
  CanFrame na;
  na.id = 0x110;
  na.len = 8;
  na.data[4] = 0x08;
  na.data[0] = 0xA1;
  a = SensorAttitude{7.0, 7.0, 7, true};
  EXPECT_EQ(decode(na, a, c), Status::value_not_available);
  EXPECT_EQ(a.phi_rad, 7.0);
}

TEST(CodecGolden, SensorSampleInOneFdFrame) {
  // SENS_SAMPLE_FD (0x113, CAN FD with BRS, 20 bytes): the values of the SensorFrames case above, packed one
  // after the other as protocol.hpp's table says, counter 9. As one little-endian integer of 160 bits:
  //   phi 314159 = 0x4CB2F << 16, theta -20001 = 0xFB1DF << 36, psi -300000 = 0xB6C20 << 56,
  //   p 40 rad/s saturated to 0x7FFF << 76, q -32767 = 0x8001 << 92, r 500 = 0x01F4 << 108,
  //   v 123 = 0x007B << 124, w -90 m/s saturated to -8191 = 0x2001 << 138, sequence 0xA5 << 152.
  // Bytes 2-6 are those of SENS_ATTITUDE (2F CB F4 1D FB). psi from bit 56: byte 7 = 20, byte 8 = 6C, low
  // nibble of byte 9 = B; p from bit 76: high nibble of byte 9 = F (FB), byte 10 = FF, low nibble of byte 11
  // = 7; q from bit 92: byte 11 = 17, byte 12 = 00, low nibble of byte 13 = 8; r from bit 108: byte 13 = 48,
  // byte 14 = 1F, low nibble of byte 15 = 0; v from bit 124: byte 15 = B0, byte 16 = 07 (bits 128-135 =
  // 0x7B >> 4, bits 136-137 = 0); w from bit 138: byte 17 = 0x01 << 2 = 04, byte 18 = 0x2001 >> 6 = 80;
  // byte 19 = A5. Byte 1 = counter 9 | saturated flag << 4 = 0x19.
  // CRC over 13 01 | 19 2F CB F4 1D FB 20 6C FB FF 17 00 48 1F B0 07 04 80 A5 = 0x2C (a separate script of
  // the same register: poly 0x1D, init 0xFF, xor-out 0xFF, check "123456789" = 0x4B).
  const SensorSampleFd in{{3.14159, -0.20001, 0xA5, false}, {40.0, -32.767, 0.5, false}, {-3.0, 1.23, -90.0, false}};
  CanFrame f;
  ASSERT_EQ(encode(in, 9, f), Status::ok);
  EXPECT_TRUE(f.fd);
  EXPECT_TRUE(f.brs);
  EXPECT_FALSE(f.esi);
  EXPECT_TRUE(svfc::hal::is_well_formed(f));
  CanFrame classic_view = f;  // expect_frame checks a classic frame's flags; the bytes are what matter here
  classic_view.fd = classic_view.brs = false;
  expect_frame(classic_view, 0x113,
               {0x19, 0x2F, 0xCB, 0xF4, 0x1D, 0xFB, 0x20, 0x6C, 0xFB, 0xFF, 0x17, 0x00, 0x48, 0x1F, 0xB0, 0x07, 0x04,
                0x80, 0xA5},
               0x2C);
  SensorSampleFd m;
  std::uint8_t c = 0;
  ASSERT_EQ(decode(f, m, c), Status::ok);
  EXPECT_EQ(c, 9);
  EXPECT_EQ(m.attitude.phi_rad, 314159 * 1e-5);
  EXPECT_EQ(m.attitude.theta_rad, -20001 * 1e-5);
  EXPECT_EQ(m.attitude.sample_seq, 0xA5);
  EXPECT_EQ(m.velocity.psi_rad, -300000 * 1e-5);
  EXPECT_EQ(m.rates.p_rad_s, 32767 * 1e-3);
  EXPECT_EQ(m.rates.q_rad_s, -32767 * 1e-3);
  EXPECT_EQ(m.rates.r_rad_s, 500 * 1e-3);
  EXPECT_EQ(m.velocity.v_m_s, 123 * 1e-2);
  EXPECT_EQ(m.velocity.w_m_s, -8191 * 1e-2);
  EXPECT_TRUE(m.attitude.saturated && m.rates.saturated && m.velocity.saturated);
  // ESI is the transmitter's error state, not the frame's content: still valid. Without BRS too.
  CanFrame esi = f;
  esi.esi = true;
  esi.brs = false;
  EXPECT_EQ(decode(esi, m, c), Status::ok);

  // Rejections, each under its own reason, the output untouched.
  const SensorSampleFd sentinel{{7.0, 7.0, 7, false}, {7.0, 7.0, 7.0, false}, {7.0, 7.0, 7.0, false}};
  const auto refused = [&](const CanFrame& g) {
    SensorSampleFd out = sentinel;
    std::uint8_t ctr = 3;
    const Status st = decode(g, out, ctr);
    EXPECT_EQ(out.attitude.phi_rad, 7.0);
    EXPECT_EQ(out.velocity.w_m_s, 7.0);
    EXPECT_EQ(ctr, 3);
    return st;
  };
  CanFrame g = f;
  g.fd = g.brs = false;
  g.len = 8;
  EXPECT_EQ(refused(g), Status::bad_format) << "the FD sample as a classic frame";
  g = f;
  g.len = 24;
  EXPECT_EQ(refused(g), Status::bad_length);
  g = f;
  g.data[12] = static_cast<std::uint8_t>(g.data[12] ^ 0x01);
  EXPECT_EQ(refused(g), Status::bad_crc);
  g = f;
  g.data[1] = static_cast<std::uint8_t>(g.data[1] | 0x20);
  g.data[0] = frame_crc(g);
  EXPECT_EQ(refused(g), Status::reserved_bits);
  // q = "not available" (-2^15 = 0x8000 at bits 92-107: byte 11 high nibble 0, byte 12 = 00, byte 13 low
  // nibble 8) with a valid CRC.
  g = f;
  g.data[11] = static_cast<std::uint8_t>(g.data[11] & 0x0F);
  g.data[12] = 0x00;
  g.data[13] = static_cast<std::uint8_t>((g.data[13] & 0xF0) | 0x08);
  g.data[0] = frame_crc(g);
  EXPECT_EQ(refused(g), Status::value_not_available);
  // The classic sensor frames in FD format are a format mismatch too.
  CanFrame att;
  ASSERT_EQ(encode(SensorAttitude{0.1, 0.2, 3, false}, 1, att), Status::ok);
  att.fd = true;
  SensorAttitude a{1.0, 1.0, 1, false};
  EXPECT_EQ(decode(att, a, c), Status::bad_format);
  EXPECT_EQ(a.phi_rad, 1.0);
}

TEST(CodecGolden, FirmwareStatus) {
  CanFrame f;
  // Status failsafe (7), mode 0x15, events 0x1234, rejected 0xABCD (both LE), counter 5.
  // CRC over F0 01 | 05 07 15 34 12 CD AB = 0x0F.
  ASSERT_EQ(encode(FirmwareStatus{Status::failsafe, 0x15, 0x1234, 0xABCD}, 5, f), Status::ok);
  expect_frame(f, 0x1F0, {0x05, 0x07, 0x15, 0x34, 0x12, 0xCD, 0xAB}, 0x0F);
  FirmwareStatus back;
  std::uint8_t c = 0;
  ASSERT_EQ(decode(f, back, c), Status::ok);
  EXPECT_EQ(back.last_status, Status::failsafe);
  EXPECT_EQ(back.mode, 0x15);
  EXPECT_EQ(back.events, 0x1234);
  EXPECT_EQ(back.rx_rejected, 0xABCD);
  EXPECT_EQ(c, 5);
}

// FC_STATUS.ActuatorFailed, the flags nibble's bits 0-2 (bits 12-14 of the frame, docs/model.md 5.8): fin 2
// alone is code 1 + 2 = 3, so byte 1 = 0x35 with counter 5; the CRC over F0 01 | 35 00 00 00 00 00 00 comes
// from the bitwise reference. 6 is no code (out_of_range) and bit 15 is reserved (reserved_bits); the output
// stays untouched on both.
TEST(CodecGolden, FirmwareStatusCarriesTheFailedActuator) {
  CanFrame f;
  FirmwareStatus st{};
  st.failed_actuator = failed_actuator_code(0b00100);
  ASSERT_EQ(st.failed_actuator, 3);
  ASSERT_EQ(encode(st, 5, f), Status::ok);
  expect_frame(f, 0x1F0, {0x35, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},
               crc8_bitwise({0xF0, 0x01, 0x35, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  FirmwareStatus back;
  std::uint8_t c = 0;
  ASSERT_EQ(decode(f, back, c), Status::ok);
  EXPECT_EQ(back.failed_actuator, 3);
  for (const std::uint8_t byte1 : {std::uint8_t{0x65}, std::uint8_t{0x85}}) {
    CanFrame g = f;
    g.data[1] = byte1;
    g.data[0] = crc8_bitwise({0xF0, 0x01, g.data[1], 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});
    FirmwareStatus m{Status::bad_mac, 0x77, 7, 7, 1};
    EXPECT_EQ(decode(g, m, c), byte1 == 0x65 ? Status::out_of_range : Status::reserved_bits) << int{byte1};
    EXPECT_EQ(m.failed_actuator, 1) << "untouched";
    EXPECT_EQ(m.mode, 0x77);
  }
}

// Every byte value in FC_STATUS.Status: accepted exactly for the numbers svfc::Status defines (status.hpp's
// table, written out here: 0-7, 16-20, 22-29, 32-40; 21 is retired), refused as out_of_range otherwise, with
// the output untouched.
TEST(CodecGolden, StatusDecoderRefusesUnknownStatusBytes) {
  const auto known = [](int v) {
    return v <= 7 || (v >= 16 && v <= 20) || (v >= 22 && v <= 29) || (v >= 32 && v <= 41);
  };
  int accepted = 0;
  for (int v = 0; v < 256; ++v) {
    CanFrame f;
    ASSERT_EQ(encode(FirmwareStatus{Status::ok, 0, 0, 0}, 1, f), Status::ok);
    f.data[2] = static_cast<std::uint8_t>(v);
    f.data[0] = crc8_bitwise({0xF0, 0x01, f.data[1], f.data[2], f.data[3], f.data[4], f.data[5], f.data[6], f.data[7]});
    FirmwareStatus m{Status::bad_mac, 0x77, 7, 7};
    std::uint8_t c = 99;
    const Status s = decode(f, m, c);
    if (known(v)) {
      ++accepted;
      EXPECT_EQ(s, Status::ok) << v;
      EXPECT_EQ(static_cast<int>(m.last_status), v);
    } else {
      EXPECT_EQ(s, Status::out_of_range) << v;
      EXPECT_EQ(m.last_status, Status::bad_mac) << "untouched";
      EXPECT_EQ(m.mode, 0x77);
      EXPECT_EQ(c, 99);
    }
  }
  EXPECT_EQ(accepted, 31);  // 8 + 5 + 8 + 10
}

// Strict +1: after a committed counter `last`, a first look at `c` is accepted exactly when
// c = last + 1 (mod 16), for all 256 pairs.
TEST(SequenceCheckStrict, OnlyTheNextCounterIsAcceptedForEveryPair) {
  for (int last = 0; last < 16; ++last) {
    for (int c = 0; c < 16; ++c) {
      SequenceCheck s;
      ASSERT_EQ(s.check(static_cast<std::uint8_t>(last)), Status::ok);
      s.commit(static_cast<std::uint8_t>(last));
      EXPECT_EQ(s.check(static_cast<std::uint8_t>(c)), c == (last + 1) % 16 ? Status::ok : Status::bad_counter)
          << "last " << last << " counter " << c;
    }
  }
}

// Resynchronisation needs kResyncFrames (2) consecutive frames of the new sequence: after last = 5, a jump to
// j is refused, then j + 1 is accepted (resync) but j + 2 (a second jump) is not.
TEST(SequenceCheckStrict, ResyncOnlyOnTwoConsecutiveFrames) {
  for (int j = 7; j < 20; ++j) {  // jj = 7..15, 0..3: neither the old counter 5 nor its successor 6, nor j + 1 = 5
    const auto jj = static_cast<std::uint8_t>(j % 16);
    SequenceCheck a, b;
    for (SequenceCheck* s : {&a, &b}) {
      ASSERT_EQ(s->check(5), Status::ok);
      s->commit(5);
      EXPECT_EQ(s->check(jj), Status::bad_counter) << j;
    }
    EXPECT_EQ(a.check(static_cast<std::uint8_t>((j + 1) % 16)), Status::ok) << j;
    a.commit(static_cast<std::uint8_t>((j + 1) % 16));
    EXPECT_EQ(a.resyncs(), 1u);
    EXPECT_EQ(b.check(static_cast<std::uint8_t>((j + 2) % 16)), Status::bad_counter) << j;
  }
}

CanFrame numbered(std::uint32_t id, std::uint16_t n) {
  CanFrame f;
  f.id = id;
  f.len = 2;
  f.data[0] = static_cast<std::uint8_t>(n & 0xFF);
  f.data[1] = static_cast<std::uint8_t>(n >> 8);
  return f;
}

// The receive queue holds kInProcessQueueDepth (512) frames: 515 sent without reading lose the last three,
// counted in rx_overflow; the 512 kept come out oldest first, then the queue accepts again.
TEST(InProcessBusQueue, OverflowDropsTheNewestAndCountsThem) {
  InProcessMedium m;
  InProcessBus* tx = m.attach();
  InProcessBus* rx = m.attach();
  for (std::uint16_t n = 0; n < 515; ++n) ASSERT_EQ(tx->send(numbered(0x100, n)), Status::ok) << n;
  EXPECT_EQ(rx->pending(), 512u);
  EXPECT_EQ(rx->counters().rx_overflow, 3u);
  EXPECT_EQ(tx->counters().tx_frames, 515u) << "the sender does not see the receiver's overflow";
  for (std::uint16_t n = 0; n < 512; ++n) {
    CanFrame f;
    ASSERT_EQ(rx->receive(f), Status::ok);
    ASSERT_EQ(f.data[0] | (f.data[1] << 8), n) << "FIFO";
  }
  CanFrame f;
  EXPECT_EQ(rx->receive(f), Status::would_block);
  EXPECT_EQ(rx->counters().rx_frames, 512u);
  ASSERT_EQ(tx->send(numbered(0x100, 999)), Status::ok);
  ASSERT_EQ(rx->receive(f), Status::ok);
  EXPECT_EQ(f.data[0] | (f.data[1] << 8), 999);
  EXPECT_EQ(rx->counters().rx_overflow, 3u);
}

// passes_filters: (id & mask) == (filter.id & mask) and the same format; any filter of the list; none = all.
TEST(Filters, PassesFiltersByMaskAndFormat) {
  CanFrame base;
  base.id = 0x112;
  CanFrame ext = base;
  ext.extended = true;
  // 0x110 with mask 0x7FC matches 0x110..0x113 (the low two bits are free).
  const CanFilter sensors{0x110, 0x7FC, false};
  EXPECT_TRUE(passes_filters(base, &sensors, 1));
  EXPECT_FALSE(passes_filters(ext, &sensors, 1)) << "an extended frame never passes a base-format filter";
  base.id = 0x114;
  EXPECT_FALSE(passes_filters(base, &sensors, 1));
  base.id = 0x10F;
  EXPECT_FALSE(passes_filters(base, &sensors, 1));
  EXPECT_TRUE(passes_filters(base, nullptr, 0)) << "no filter: everything passes";
  const CanFilter two[2] = {{0x0A0, 0x7FF, false}, {0x1F0, 0x7FF, false}};
  base.id = 0x1F0;
  EXPECT_TRUE(passes_filters(base, two, 2)) << "the second filter";
  base.id = 0x0A1;
  EXPECT_FALSE(passes_filters(base, two, 2)) << "exact mask: 0x0A1 is not 0x0A0";
  // Mask 0: any ID of the right format.
  const CanFilter any_ext{0, 0, true};
  ext.id = 0x1ABCDEF;
  EXPECT_TRUE(passes_filters(ext, &any_ext, 1));
  base.id = 0x0A1;
  EXPECT_FALSE(passes_filters(base, &any_ext, 1));
}

TEST(Filters, InProcessBusAppliesCountsAndResetsFilters) {
  InProcessMedium m;
  InProcessBus* tx = m.attach();
  InProcessBus* rx = m.attach();
  const CanFilter f[1] = {{0x110, 0x7FC, false}};
  ASSERT_EQ(rx->set_filters(f, 1), Status::ok);
  for (std::uint32_t id : {0x0A0u, 0x110u, 0x111u, 0x1F0u, 0x113u}) ASSERT_EQ(tx->send(numbered(id, 1)), Status::ok);
  EXPECT_EQ(rx->pending(), 3u);  // 0x110, 0x111, 0x113
  EXPECT_EQ(rx->counters().rx_filtered, 2u);
  CanFrame out;
  ASSERT_EQ(rx->receive(out), Status::ok);
  EXPECT_EQ(out.id, 0x110u);
  // Refusals leave the filters as they were.
  const CanFilter many[kMaxFilters + 1] = {};
  EXPECT_EQ(rx->set_filters(many, kMaxFilters + 1), Status::invalid_argument);
  EXPECT_EQ(rx->set_filters(nullptr, 1), Status::invalid_argument);
  ASSERT_EQ(tx->send(numbered(0x0A0, 2)), Status::ok);
  EXPECT_EQ(rx->counters().rx_filtered, 3u);
  EXPECT_EQ(rx->set_filters(many, kMaxFilters), Status::ok) << "kMaxFilters is allowed";
  // n = 0: everything again.
  ASSERT_EQ(rx->set_filters(nullptr, 0), Status::ok);
  ASSERT_EQ(tx->send(numbered(0x0A0, 3)), Status::ok);
  EXPECT_EQ(rx->pending(), 3u);
  EXPECT_EQ(rx->counters().rx_filtered, 3u);
  EXPECT_EQ(tx->counters().rx_filtered, 0u) << "filters are per endpoint";
}

TEST(InProcessBusQueue, DeadlinesAreJudgedByTheMediumClock) {
  InProcessMedium m;
  InProcessBus* tx = m.attach();
  InProcessBus* rx = m.attach();
  m.set_time_us(1000);
  EXPECT_EQ(tx->send(numbered(0x100, 1), 999), Status::tx_deadline_missed);
  EXPECT_EQ(tx->send(numbered(0x100, 2), 1000), Status::ok) << "a deadline equal to now is in time";
  EXPECT_EQ(tx->send(numbered(0x100, 3), kNoDeadline), Status::ok);
  EXPECT_EQ(tx->counters().tx_deadline_missed, 1u);
  EXPECT_EQ(tx->counters().tx_frames, 2u);
  EXPECT_EQ(rx->pending(), 2u);
  CanFrame f;
  ASSERT_EQ(rx->receive(f), Status::ok);
  EXPECT_EQ(f.timestamp_us, 1000u) << "stamped with the medium clock";
}

}  // namespace
}  // namespace svfc::hal::can
