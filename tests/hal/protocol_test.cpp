// SPDX-License-Identifier: BSD-3-Clause
// The CAN protocol: CRC against published check values, codec round trips and rejections, the alive
// counter and the DBC against the codec.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/crc8.hpp"
#include "svfc/hal/inprocess_bus.hpp"

namespace svfc::hal::can {
namespace {

std::uint8_t crc_of(std::initializer_list<std::uint8_t> bytes) {
  const std::vector<std::uint8_t> v(bytes);
  return crc8_j1850(v.data(), v.size());
}

TEST(Crc8, PublishedCheckValues) {
  // CRC-8/SAE-J1850 catalogue check value, and the AUTOSAR CRC library (SWS_Crc) CRC8 table.
  const char* check = "123456789";
  EXPECT_EQ(crc8_j1850(reinterpret_cast<const std::uint8_t*>(check), 9), 0x4B);
  EXPECT_EQ(crc_of({0x00, 0x00, 0x00, 0x00}), 0x59);
  EXPECT_EQ(crc_of({0xF2, 0x01, 0x83}), 0x37);
  EXPECT_EQ(crc_of({0x0F, 0xAA, 0x00, 0x55}), 0x79);
  EXPECT_EQ(crc_of({0x00, 0xFF, 0x55, 0x11}), 0xB8);
  EXPECT_EQ(crc_of({0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}), 0xCB);
  EXPECT_EQ(crc_of({0x92, 0x6B, 0x55}), 0x8C);
  EXPECT_EQ(crc_of({0xFF, 0xFF, 0xFF, 0xFF}), 0x74);
}

TEST(Codec, ActuatorRoundTripAndLayout) {
  CanFrame f;
  ASSERT_EQ(encode(ActuatorCommand{2, -0.1234, false}, 5, f), Status::ok);
  EXPECT_EQ(f.id, 0x0A2u);
  EXPECT_EQ(f.len, 5);
  EXPECT_EQ(f.data[1], 0x05);
  // -0.1234 rad / 1e-5 = -12340 -> 2^24 - 12340 = 0xFFCFCC, 24 bits little-endian.
  EXPECT_EQ(f.data[2], 0xCC);
  EXPECT_EQ(f.data[3], 0xCF);
  EXPECT_EQ(f.data[4], 0xFF);
  ActuatorCommand back;
  std::uint8_t ctr = 99;
  ASSERT_EQ(decode(f, back, ctr), Status::ok);
  EXPECT_EQ(back.index, 2);
  EXPECT_NEAR(back.deflection_rad, -0.1234, 1e-12);
  EXPECT_EQ(ctr, 5);
  ASSERT_EQ(encode(ActuatorCommand{0, 0.5, true}, 15, f), Status::ok);
  EXPECT_EQ(f.data[1], 0x1F);
  ASSERT_EQ(decode(f, back, ctr), Status::ok);
  EXPECT_TRUE(back.keepalive);
}

TEST(Codec, RejectionsLeaveTheOutputUntouched) {
  CanFrame f;
  EXPECT_EQ(encode(ActuatorCommand{5, 0.0, false}, 0, f), Status::invalid_argument);
  EXPECT_EQ(encode(ActuatorCommand{0, 84.0, false}, 0, f), Status::out_of_range) << "beyond +-83.88607 rad";
  std::int32_t lsb = 0;
  EXPECT_EQ(deflection_lsb(83.88607, lsb), Status::ok);
  EXPECT_EQ(lsb, 8388607);
  EXPECT_EQ(deflection_lsb(-83.88608, lsb), Status::out_of_range) << "-2^23 is 'not available', never sent";
  EXPECT_EQ(encode(ActuatorCommand{0, std::nan(""), false}, 0, f), Status::invalid_argument);
  ASSERT_EQ(encode(ActuatorCommand{1, 0.2, false}, 3, f), Status::ok);
  ActuatorCommand m{4, 9.0, true};
  std::uint8_t ctr = 7;
  CanFrame bad = f;
  bad.data[2] ^= 1;
  EXPECT_EQ(decode(bad, m, ctr), Status::bad_crc);
  bad = f;
  bad.len = 4;
  EXPECT_EQ(decode(bad, m, ctr), Status::bad_length);
  bad = f;
  bad.data[2] = 0x00;
  bad.data[3] = 0x00;
  bad.data[4] = 0x80;
  bad.data[0] = frame_crc(bad);
  EXPECT_EQ(decode(bad, m, ctr), Status::value_not_available) << "raw -2^23 is 'not available'";
  bad = f;
  bad.id = 0x0A5;
  EXPECT_EQ(decode(bad, m, ctr), Status::unknown_id);
  bad = f;
  bad.data[1] |= 0x20;  // a flag bit the actuator frame does not define
  bad.data[0] = frame_crc(bad);
  EXPECT_EQ(decode(bad, m, ctr), Status::reserved_bits);
  bad = f;
  bad.extended = true;
  EXPECT_EQ(decode(bad, m, ctr), Status::bad_format) << "an extended frame with the same number is not ours";
  bad = f;
  bad.rtr = true;
  EXPECT_EQ(decode(bad, m, ctr), Status::bad_format);
  bad = f;
  bad.fd = true;
  EXPECT_EQ(decode(bad, m, ctr), Status::bad_format);
  // The CRC covers the ID: the same payload on another actuator's ID fails.
  bad = f;
  bad.id = 0x0A3;
  EXPECT_EQ(decode(bad, m, ctr), Status::bad_crc);
  EXPECT_EQ(m.index, 4);
  EXPECT_EQ(m.deflection_rad, 9.0);
  EXPECT_EQ(ctr, 7);
}

TEST(Codec, ClassicFramesWithFdOnlyFlagsAreBadFormat) {
  // Found by tests/fuzz (codec): a classic frame with BRS or ESI set (flags only CAN FD has; is_well_formed()
  // refuses such a frame) was decoded as valid. It is a classic/FD mismatch: bad_format, output untouched.
  CanFrame cmd, att, st;
  ASSERT_EQ(encode(ActuatorCommand{2, 0.1, false}, 1, cmd), Status::ok);
  ASSERT_EQ(encode(SensorAttitude{0.1, 0.2, 3, false}, 1, att), Status::ok);
  ASSERT_EQ(encode(FirmwareStatus{}, 1, st), Status::ok);
  for (int flag = 0; flag < 2; ++flag) {
    CanFrame a = cmd, b = att, c = st;
    for (CanFrame* f : {&a, &b, &c}) (flag == 0 ? f->brs : f->esi) = true;
    ActuatorCommand m{4, 9.0, true};
    SensorAttitude s{1.0, 1.0, 1, true};
    FirmwareStatus fs{Status::io_error, 3, 4, 5};
    std::uint8_t ctr = 7;
    EXPECT_FALSE(svfc::hal::is_well_formed(a));
    EXPECT_EQ(decode(a, m, ctr), Status::bad_format) << flag;
    EXPECT_EQ(decode(b, s, ctr), Status::bad_format) << flag;
    EXPECT_EQ(decode(c, fs, ctr), Status::bad_format) << flag;
    EXPECT_EQ(m.deflection_rad, 9.0);
    EXPECT_EQ(s.phi_rad, 1.0);
    EXPECT_EQ(fs.mode, 3);
    EXPECT_EQ(ctr, 7);
  }
}

TEST(Codec, SensorsSaturateAndFlag) {
  CanFrame f;
  ASSERT_EQ(encode(SensorRates{1.0, -40.0, 0.0005, false}, 1, f), Status::ok);
  SensorRates r;
  std::uint8_t c = 0;
  ASSERT_EQ(decode(f, r, c), Status::ok);
  EXPECT_TRUE(r.saturated);
  EXPECT_NEAR(r.q_rad_s, -32.767, 1e-12);
  EXPECT_NEAR(r.r_rad_s, 0.0, 1e-12);  // 0.5 LSB rounds to even
  SensorPsiVelocity v{-3.1, 1.23, -4.56, false};
  ASSERT_EQ(encode(v, 2, f), Status::ok);
  SensorPsiVelocity vb;
  ASSERT_EQ(decode(f, vb, c), Status::ok);
  EXPECT_NEAR(vb.psi_rad, -3.1, 0.5e-5);
  EXPECT_NEAR(vb.w_m_s, -4.56, 1e-12);
  EXPECT_FALSE(vb.saturated);
  // The angles' 20-bit range is +-5.24287 rad (524287 LSB of 1e-5 rad): 6 rad saturates and flags.
  ASSERT_EQ(encode(SensorAttitude{6.0, -1.0, 0, false}, 3, f), Status::ok);
  SensorAttitude ab;
  ASSERT_EQ(decode(f, ab, c), Status::ok);
  EXPECT_TRUE(ab.saturated);
  EXPECT_NEAR(ab.phi_rad, 5.24287, 1e-12);
  EXPECT_NEAR(ab.theta_rad, -1.0, 1e-12);
  EXPECT_EQ(encode(SensorAttitude{0.0, INFINITY, 0, false}, 0, f), Status::invalid_argument);
}

TEST(SequenceCheckTest, OnlyPlusOneIsAcceptedAndResyncNeedsTwoConsecutiveFrames) {
  SequenceCheck s;
  ASSERT_EQ(s.check(3), Status::ok) << "the first frame starts the sequence";
  s.commit(3);
  EXPECT_EQ(s.check(3), Status::bad_counter) << "repeated";
  EXPECT_EQ(s.check(5), Status::bad_counter) << "a jump of two (one frame lost, or a stray frame)";
  EXPECT_EQ(s.check(4), Status::ok) << "the rejected frame did not move the sequence";
  s.commit(4);
  // A genuine loss: the sender continues at 9, 10, ...: 9 is refused, 10 continues it and resyncs.
  EXPECT_EQ(s.check(9), Status::bad_counter);
  EXPECT_EQ(s.check(10), Status::ok);
  s.commit(10);
  EXPECT_EQ(s.resyncs(), 1u);
  // Single stray frames never resync, even many of them, as long as they do not continue each other.
  for (int c : {0, 2, 4, 6, 8, 13}) EXPECT_EQ(s.check(static_cast<std::uint8_t>(c)), Status::bad_counter) << c;
  EXPECT_EQ(s.check(11), Status::ok);
  s.commit(11);
  for (std::uint8_t c = 12; c < 16; ++c) {
    ASSERT_EQ(s.check(c), Status::ok) << int(c);
    s.commit(c);
  }
  EXPECT_EQ(s.check(0), Status::ok) << "wraps at 16";
  s.commit(0);
  // After the receiver's timeout, reset(): any counter starts a new sequence.
  s.reset();
  EXPECT_EQ(s.check(7), Status::ok);
  s.commit(7);
  EXPECT_EQ(s.check(8), Status::ok);
  EXPECT_EQ(s.resyncs(), 1u) << "a reset is not a resync";
}

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

TEST(InProcessBus, EndpointsSeeEachOtherNotThemselves) {
  InProcessMedium m;
  InProcessBus* a = m.attach();
  InProcessBus* b = m.attach();
  ASSERT_NE(a, nullptr);
  CanFrame f = frame(0x123, {1, 2});
  ASSERT_EQ(a->send(f), Status::ok);
  CanFrame out;
  EXPECT_EQ(a->receive(out), Status::would_block);
  ASSERT_EQ(b->receive(out), Status::ok);
  EXPECT_EQ(out.id, 0x123u);
  f.len = 9;
  EXPECT_EQ(a->send(f), Status::invalid_argument) << "9 bytes is no classic frame";
  a->set_bus_off(true);
  EXPECT_EQ(a->send(frame(1, {})), Status::bus_off);
}

// The DBC describes exactly the codec: every frame's ID and length, every signal's position, width,
// sign and scale.
TEST(Dbc, AgreesWithTheCodec) {
  std::ifstream in(SVFC_DBC_PATH);
  ASSERT_TRUE(in) << SVFC_DBC_PATH;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  struct Sig {
    int start, len;
    bool is_signed;
    double scale;
    std::string mux;  ///< "M" for the multiplexer, "m<N>" for a signal present when it is N, else empty.
  };
  std::map<std::uint32_t, std::pair<int, std::map<std::string, Sig>>> frames;
  const std::regex bo(R"(BO_ (\d+) (\w+): (\d+) (\w+))");
  const std::regex sg(R"(SG_ (\w+) (?:(M|m\d+) )?: (\d+)\|(\d+)@1([+-]) \(([0-9.eE+-]+),([0-9.eE+-]+)\))");
  std::uint32_t current = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, bo)) {
      current = static_cast<std::uint32_t>(std::stoul(m[1]));
      frames[current].first = std::stoi(m[3]);
    } else if (std::regex_search(line, m, sg)) {
      frames[current].second[m[1]] = {std::stoi(m[3]), std::stoi(m[4]), m[5] == "-", std::stod(m[6]), m[2]};
    }
  }
  ASSERT_EQ(frames.size(), 21u) << "five commands, five command curves, five feedback reports, three sensor frames, "
                                   "the FD sensor frame, the sample's authenticator, the status";
  // SENS_AUTH (secured.hpp): 16 bits of freshness then 48 bits of MAC, both big-endian (Motorola @0, start
  // bit = the most significant bit: byte 0 bit 7, byte 2 bit 7).
  EXPECT_EQ(frames.at(kSensorAuthId).first, kSensorAuthLen);
  EXPECT_NE(text.find("SG_ Freshness : 7|16@0+"), std::string::npos);
  EXPECT_NE(text.find("SG_ Mac : 23|48@0+"), std::string::npos);
  EXPECT_EQ(8 * kSensorAuthLen, 16 + 48);
  for (std::uint32_t i = 0; i < kActuatorCount; ++i) {
    const auto& fr = frames.at(kActuatorBaseId + i);
    EXPECT_EQ(fr.first, kActuatorLen);
    const Sig& d = fr.second.at("Deflection");
    EXPECT_EQ(d.start, 16);
    EXPECT_EQ(d.len, static_cast<int>(kDeflectionBits));
    EXPECT_EQ(d.start + d.len, 8 * kActuatorLen) << "the frame is full";
    EXPECT_TRUE(d.is_signed);
    EXPECT_DOUBLE_EQ(d.scale, kDeflectionLsbRad);
    EXPECT_EQ(fr.second.at("Keepalive").start, 12);
    // The position report: same deflection field, flags at travel (bit 4 of byte 1) and timed out (bit 5).
    const auto& fb = frames.at(kFeedbackBaseId + i);
    EXPECT_EQ(fb.first, kActuatorLen);
    const Sig& m = fb.second.at("Deflection");
    EXPECT_EQ(m.start, 16);
    EXPECT_EQ(m.len, static_cast<int>(kDeflectionBits));
    EXPECT_TRUE(m.is_signed);
    EXPECT_DOUBLE_EQ(m.scale, kDeflectionLsbRad);
    EXPECT_EQ(fb.second.at("AtTravel").start, 12);
    EXPECT_EQ(fb.second.at("TimedOut").start, 13);
    EXPECT_EQ(1U << (fb.second.at("AtTravel").start - 12), static_cast<unsigned>(kFlagAtTravel));
    EXPECT_EQ(1U << (fb.second.at("TimedOut").start - 12), static_cast<unsigned>(kFlagTimedOut));
  }
  struct Want {
    const char* name;
    int start;
    unsigned width;
    double lsb;
  };
  // Each sensor frame's fields back to back from bit 16 to bit 63 (protocol.hpp's table).
  const auto check = [&](std::uint32_t id, std::initializer_list<Want> fields, int len = kSensorLen) {
    const auto& fr = frames.at(id);
    EXPECT_EQ(fr.first, len);
    int start = 16;
    for (const Want& w : fields) {
      const Sig& s = fr.second.at(w.name);
      EXPECT_EQ(s.start, w.start) << w.name;
      EXPECT_EQ(s.start, start) << w.name << " follows the previous field";
      EXPECT_EQ(s.len, static_cast<int>(w.width)) << w.name;
      EXPECT_EQ(s.is_signed, w.lsb != 1.0) << w.name;
      EXPECT_DOUBLE_EQ(s.scale, w.lsb) << w.name;
      start += s.len;
    }
    EXPECT_EQ(start, 8 * len) << "frame " << id << " is full";
  };
  for (std::uint32_t i = 0; i < kActuatorCount; ++i) {
    check(kCurveBaseId + i,
          {{"Age", 16, kCurveAgeBits, 1.0},
           {"Deflection", 22, kCurveDeflectionBits, kDeflectionLsbRad},
           {"DeltaMid", 39, kCurveMidBits, kCurvePointLsbRad},
           {"DeltaEnd", 51, kCurveEndBits, kCurvePointLsbRad}},
          kCurveLen);
    const auto& crv = frames.at(kCurveBaseId + i).second;
    EXPECT_EQ(crv.at("Keepalive").start, 12);
    // The points' grid: FinePoints (flag bit 5 of byte 1) multiplexes the coarse and the fine fields.
    const Sig& fine = crv.at("FinePoints");
    EXPECT_EQ(fine.mux, "M");
    EXPECT_EQ(fine.len, 1);
    EXPECT_EQ(1U << (fine.start - 12), static_cast<unsigned>(kFlagFinePoints));
    EXPECT_EQ(crv.at("DeltaMid").mux, "m0");
    EXPECT_EQ(crv.at("DeltaEnd").mux, "m0");
    for (const auto& [name, coarse] : {std::pair{"DeltaMidFine", "DeltaMid"}, std::pair{"DeltaEndFine", "DeltaEnd"}}) {
      const Sig& f = crv.at(name);
      EXPECT_EQ(f.mux, "m1") << name;
      EXPECT_EQ(f.start, crv.at(coarse).start) << name;
      EXPECT_EQ(f.len, crv.at(coarse).len) << name;
      EXPECT_TRUE(f.is_signed) << name;
      EXPECT_DOUBLE_EQ(f.scale, kCurveFinePointLsbRad) << name;
    }
  }
  check(kSensorAttitudeId, {{"Phi", 16, kAttitudeBits, kAttitudeLsbRad},
                            {"Theta", 36, kAttitudeBits, kAttitudeLsbRad},
                            {"SampleSeq", 56, kSampleSeqBits, 1.0}});
  check(kSensorRatesId,
        {{"P", 16, kRateBits, kRateLsbRadS}, {"Q", 32, kRateBits, kRateLsbRadS}, {"R", 48, kRateBits, kRateLsbRadS}});
  check(kSensorPsiVelocityId, {{"Psi", 16, kAttitudeBits, kAttitudeLsbRad},
                               {"V", 36, kVelocityBits, kVelocityLsbMS},
                               {"W", 50, kVelocityBits, kVelocityLsbMS}});
  // SENS_SAMPLE_FD: the same fields at the same widths and LSBs, back to back from bit 16 to bit 160.
  check(kSensorSampleFdId,
        {{"Phi", 16, kAttitudeBits, kAttitudeLsbRad},
         {"Theta", 36, kAttitudeBits, kAttitudeLsbRad},
         {"Psi", 56, kAttitudeBits, kAttitudeLsbRad},
         {"P", 76, kRateBits, kRateLsbRadS},
         {"Q", 92, kRateBits, kRateLsbRadS},
         {"R", 108, kRateBits, kRateLsbRadS},
         {"V", 124, kVelocityBits, kVelocityLsbMS},
         {"W", 138, kVelocityBits, kVelocityLsbMS},
         {"SampleSeq", 152, kSampleSeqBits, 1.0}},
        kSensorSampleFdLen);
  // The frame format (Vector's VFrameFormat attribute, 14 = StandardCAN_FD; CANFD_BRS 1): that frame and no
  // other is CAN FD with the bit-rate switch, as the codec sends it.
  const std::regex format(R"(BA_ "VFrameFormat" BO_ (\d+) (\d+);)");
  const std::regex brs(R"(BA_ "CANFD_BRS" BO_ (\d+) (\d+);)");
  std::map<std::uint32_t, int> fd_format, fd_brs;
  for (std::sregex_iterator it(text.begin(), text.end(), format), end; it != end; ++it)
    fd_format[static_cast<std::uint32_t>(std::stoul((*it)[1]))] = std::stoi((*it)[2]);
  for (std::sregex_iterator it(text.begin(), text.end(), brs), end; it != end; ++it)
    fd_brs[static_cast<std::uint32_t>(std::stoul((*it)[1]))] = std::stoi((*it)[2]);
  EXPECT_EQ(fd_format, (std::map<std::uint32_t, int>{{kSensorSampleFdId, 14}}));
  EXPECT_EQ(fd_brs, (std::map<std::uint32_t, int>{{kSensorSampleFdId, 1}}));
  EXPECT_NE(text.find(R"(BA_DEF_DEF_ "VFrameFormat" "StandardCAN";)"), std::string::npos) << "classic by default";
  CanFrame sample;
  ASSERT_EQ(encode(SensorSampleFd{}, 0, sample), Status::ok);
  EXPECT_TRUE(sample.fd && sample.brs);
  // Every signed sensor field's stated range is its width's largest raw value times the LSB.
  const std::regex range(R"(SG_ (\w+) (?:m\d+ )?: \d+\|(\d+)@1- \(([0-9.eE+-]+),0\) \[([0-9.eE+-]+)\|([0-9.eE+-]+)\])");
  int ranged = 0;
  for (std::sregex_iterator it(text.begin(), text.end(), range), end; it != end; ++it) {
    const double max = static_cast<double>(raw_max(static_cast<unsigned>(std::stoi((*it)[2])))) * std::stod((*it)[3]);
    EXPECT_NEAR(std::stod((*it)[5]), max, 1e-9) << (*it)[1];
    EXPECT_NEAR(std::stod((*it)[4]), -max, 1e-9) << (*it)[1];
    ++ranged;
  }
  EXPECT_EQ(ranged, 5 + 5 * 5 + 5 + 8 + 8)
      << "five commanded deflections, five curves of five values (u0 and two points on each of two grids), five "
         "measured deflections, eight sensor values in classic frames and eight in FD";
  // Every signed field's "not available" raw value (-2^(width-1), which every decoder rejects as
  // value_not_available) is its value description "SNA", and no other value is.
  const std::regex sna(R"(VAL_ (\d+) (\w+) (-?\d+) "SNA" ;)");
  std::map<std::pair<std::uint32_t, std::string>, long> sna_of;
  for (std::sregex_iterator it(text.begin(), text.end(), sna), end; it != end; ++it)
    sna_of[{static_cast<std::uint32_t>(std::stoul((*it)[1])), (*it)[2]}] = std::stol((*it)[3]);
  std::size_t signed_fields = 0;
  for (const auto& [id, fr] : frames) {
    for (const auto& [name, sig] : fr.second) {
      if (!sig.is_signed) continue;
      ++signed_fields;
      const auto at = sna_of.find({id, name});
      ASSERT_NE(at, sna_of.end()) << id << " " << name << " has no SNA value";
      EXPECT_EQ(at->second, -(1L << (sig.len - 1))) << id << " " << name;
    }
  }
  EXPECT_EQ(sna_of.size(), signed_fields) << "an SNA value for a signal that is not signed";
  EXPECT_EQ(frames.at(kFirmwareStatusId).first, kStatusLen);
  for (const auto& [id, fr] : frames) {
    if (id == kSensorAuthId) continue;  // freshness and MAC, no E2E header
    EXPECT_EQ(fr.second.at("CRC").start, 0) << id;
    EXPECT_EQ(fr.second.at("AliveCounter").start, 8) << id;
    EXPECT_EQ(fr.second.at("AliveCounter").len, 4) << id;
  }
  // And a concrete frame decodes through the DBC's numbers to the codec's value.
  CanFrame f;
  ASSERT_EQ(encode(SensorAttitude{0.1, -0.2, 3, false}, 9, f), Status::ok);
  const Sig& theta = frames.at(kSensorAttitudeId).second.at("Theta");
  // Little-endian bits from the DBC's start bit, sign-extended from its length: the DBC's own reading.
  std::int64_t raw = 0;
  for (int b = 0; b < theta.len; ++b) {
    const int bit = theta.start + b;
    raw |= static_cast<std::int64_t>((f.data[static_cast<std::size_t>(bit / 8)] >> (bit % 8)) & 1) << b;
  }
  if ((raw >> (theta.len - 1)) != 0) raw -= std::int64_t{1} << theta.len;
  EXPECT_NEAR(static_cast<double>(raw) * theta.scale, -0.2, 1e-12);
}

}  // namespace
}  // namespace svfc::hal::can
