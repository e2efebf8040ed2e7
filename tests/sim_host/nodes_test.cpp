// SPDX-License-Identifier: BSD-3-Clause
// The simulator's emulated nodes: actuator nodes validate, apply and time out to neutral; the sensor node
// groups its three frames by alive counter; the traffic meter and the candump log.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "svfc/hal/can/protocol.hpp"
#include "svsim/nodes/nodes.hpp"
#include "svsim/output/traffic.hpp"

namespace svsim {
namespace {

namespace can = svfc::hal::can;

svfc::hal::CanFrame cmd(std::uint8_t i, double v, std::uint8_t ctr, bool keepalive = false) {
  svfc::hal::CanFrame f;
  EXPECT_EQ(can::encode(can::ActuatorCommand{i, v, keepalive}, ctr, f), svfc::Status::ok);
  return f;
}

TEST(ActuatorNodes, ApplyValidCommandsRejectTheRestAndTimeOutToNeutral) {
  ActuatorNodeConfig cfg;
  cfg.timeout_s = 0.1;
  cfg.accept_limit_rad.fill(1.0);
  const Vec5 neutral = (Vec5() << 0.01, 0, 0, 0, 0).finished();
  ActuatorNodes nodes(cfg, neutral);
  EXPECT_EQ(nodes.command_rad(), neutral);
  EXPECT_EQ(nodes.handle(cmd(0, 0.2, 0), 0.0), ActuatorNodes::Outcome::accepted);
  EXPECT_NEAR(nodes.command_rad()(0), 0.2, 1e-12);
  EXPECT_EQ(nodes.handle(cmd(0, 0.3, 0), 0.001), ActuatorNodes::Outcome::rejected) << "repeated counter";
  EXPECT_EQ(nodes.handle(cmd(0, 1.5, 1), 0.001), ActuatorNodes::Outcome::rejected) << "beyond the accept limit";
  svfc::hal::CanFrame bad = cmd(0, 0.3, 1);
  bad.data[3] ^= 0x01;
  EXPECT_EQ(nodes.handle(bad, 0.001), ActuatorNodes::Outcome::rejected) << "CRC";
  EXPECT_NEAR(nodes.command_rad()(0), 0.2, 1e-12) << "rejected frames change nothing";
  EXPECT_EQ(nodes.handle(cmd(0, 0.2, 1, true), 0.05), ActuatorNodes::Outcome::keepalive);
  EXPECT_EQ(nodes.counters().rejects.of(svfc::Status::bad_counter), 1u);
  EXPECT_EQ(nodes.counters().rejects.of(svfc::Status::out_of_range), 1u);
  EXPECT_EQ(nodes.counters().rejects.of(svfc::Status::bad_crc), 1u);
  nodes.tick(0.149);
  EXPECT_NEAR(nodes.command_rad()(0), 0.2, 1e-12) << "the keepalive at 0.05 s keeps it alive";
  nodes.tick(0.151);
  EXPECT_EQ(nodes.command_rad()(0), 0.01) << "silence beyond the timeout: neutral";
  EXPECT_EQ(nodes.counters().timeouts, 1u);
  svfc::hal::CanFrame sensor;
  ASSERT_EQ(can::encode(can::SensorRates{}, 0, sensor), svfc::Status::ok);
  EXPECT_EQ(nodes.handle(sensor, 0.2), ActuatorNodes::Outcome::not_for_us);
}

// A frame on one of a node's own transmit IDs was sent by someone else (no socket receives its own): a
// CRC-valid ACT_FB_FIN3 reaching the actuator nodes, and every sensor frame reaching the sensor node
// (SENS_ATTITUDE..SENS_AUTH, 0x110-0x114), are counted as spoofed and change nothing; frames on neighbouring
// IDs are not the nodes' own.
TEST(SpoofedFrames, OnTheNodesOwnIdsAreCountedAndChangeNothing) {
  ActuatorNodes nodes(ActuatorNodeConfig{}, Vec5::Zero());
  ASSERT_EQ(nodes.handle(cmd(3, 0.1, 0), 0.0), ActuatorNodes::Outcome::accepted);
  svfc::hal::CanFrame fb;
  ASSERT_EQ(can::encode(can::ActuatorFeedback{3, 0.25, false, false}, 0, fb), svfc::Status::ok);
  EXPECT_EQ(nodes.handle(fb, 0.001), ActuatorNodes::Outcome::rejected);
  EXPECT_EQ(nodes.counters().rejects.of(svfc::Status::spoofed), 1u);
  EXPECT_EQ(nodes.counters().rejects.total(), 1u);
  EXPECT_NEAR(nodes.command_rad()(3), 0.1, 1e-12);
  fb.extended = true;
  EXPECT_EQ(nodes.handle(fb, 0.002), ActuatorNodes::Outcome::not_for_us) << "an extended ID is another frame";

  SensorNode sensor;
  int own = 0;
  for (std::uint32_t id = 0x10F; id <= 0x115; ++id) {
    svfc::hal::CanFrame f;
    f.id = id;
    f.len = 8;
    const bool mine = id >= 0x110 && id <= 0x114;
    EXPECT_EQ(sensor.judge(f), mine) << "ID " << id;
    own += mine ? 1 : 0;
  }
  svfc::hal::CanFrame error_frame;
  error_frame.id = 0x110;
  error_frame.error = true;
  EXPECT_FALSE(sensor.judge(error_frame));
  EXPECT_EQ(sensor.rejects().of(svfc::Status::spoofed), static_cast<std::uint32_t>(own));
  EXPECT_EQ(own, 5);
}

// actuator.feedback_ms in control periods: rounded to the nearest whole period, at least one, 0 = none.
TEST(ActuatorNodes, FollowTheCurveOfAnActCrvFrameFromItsAge) {
  // Span 40 ms at 1 ms. u0 0.1 rad, +0.01 rad at T/2, +0.03 rad at T: b = (4 x 0.01 - 0.03) / 0.04 = 0.25 rad/s,
  // c = 2 (0.03 - 2 x 0.01) / 0.04^2 = 12.5 rad/s^2; u(0.02) = 0.1 + 0.005 + 0.005 = 0.11 (u0 + mid), u(0.04) =
  // 0.13 (u0 + end), held after the span.
  ActuatorNodes nodes(with_curves(ActuatorNodeConfig{}, 1e-3, 0.04), Vec5::Zero());
  svfc::hal::CanFrame f;
  ASSERT_EQ(can::encode(can::ActuatorCurve{2, 0.1, 0.01, 0.03, 0, false}, 0, f), svfc::Status::ok);
  EXPECT_EQ(nodes.handle(f, 0.0), ActuatorNodes::Outcome::accepted);
  EXPECT_DOUBLE_EQ(nodes.command_rad()(2), 0.1);
  for (const auto& [t, u] : std::vector<std::pair<double, double>>{
           {0.01, 0.1 + 0.0025 + 0.00125}, {0.02, 0.11}, {0.04, 0.13}, {0.1, 0.13}}) {
    nodes.tick(t);
    EXPECT_NEAR(nodes.command_rad()(2), u, 1e-12) << t;
  }
  // A keepalive at 0.12 s with age 63 (a curve beyond its span): still its end, 0.13.
  ASSERT_EQ(can::encode(can::ActuatorCurve{2, 0.1, 0.01, 0.03, 63, true}, 1, f), svfc::Status::ok);
  EXPECT_EQ(nodes.handle(f, 0.12), ActuatorNodes::Outcome::keepalive);
  EXPECT_NEAR(nodes.command_rad()(2), 0.13, 1e-12);
  // A frame retried 10 periods late (age 10) lands where the first would have been: at 0.15 s its s is 0.01 s.
  ASSERT_EQ(can::encode(can::ActuatorCurve{2, 0.1, 0.01, 0.03, 10, false}, 2, f), svfc::Status::ok);
  EXPECT_EQ(nodes.handle(f, 0.15), ActuatorNodes::Outcome::accepted);
  EXPECT_NEAR(nodes.command_rad()(2), 0.1 + 0.0025 + 0.00125, 1e-12);
  // A plain ACT_CMD ends the curve: held from then on (the actuator's one alive-counter sequence goes on: 3).
  ASSERT_EQ(can::encode(can::ActuatorCommand{2, -0.05, false}, 3, f), svfc::Status::ok);
  EXPECT_EQ(nodes.handle(f, 0.16), ActuatorNodes::Outcome::accepted);
  nodes.tick(0.17);
  EXPECT_DOUBLE_EQ(nodes.command_rad()(2), -0.05);
  // The curve stays within the accept limit (the travel): u0 0.4 rising by 0.1 on a 0.43 rad limit.
  ActuatorNodes limited(
      with_curves(with_travel_limits(ActuatorNodeConfig{}, {0.43, 0.43, 0.43, 0.43, 0.43}), 1e-3, 0.04), Vec5::Zero());
  ASSERT_EQ(can::encode(can::ActuatorCurve{1, 0.4, 0.05, 0.1, 0, false}, 0, f), svfc::Status::ok);
  EXPECT_EQ(limited.handle(f, 0.0), ActuatorNodes::Outcome::accepted);
  limited.tick(0.04);
  EXPECT_NEAR(limited.command_rad()(1), 0.43 + 0.5e-5, 1e-12);
}

TEST(ActuatorNodes, FeedbackPeriodInSteps) {
  EXPECT_EQ(feedback_period_steps(0.0, 1e-3), 0);
  EXPECT_EQ(feedback_period_steps(1.0, 1e-3), 1);
  EXPECT_EQ(feedback_period_steps(0.2, 1e-3), 1) << "faster than the control rate: every step";
  EXPECT_EQ(feedback_period_steps(10.4, 1e-3), 10);
  EXPECT_EQ(feedback_period_steps(10.6, 1e-3), 11);
  EXPECT_EQ(feedback_period_steps(5.0, 5e-4), 10);
}

// Position reports every 3rd step (k = 0, 3, 6), one per live node, each with its own +1 alive counter, the
// deflection at the codec's resolution, at travel as the bank says, and TimedOut for a node without a command
// (all of them at start-up; fin 1 after its command). A dead node (silent mask) reports nothing.
TEST(ActuatorNodes, PositionReportsOnTheirPeriod) {
  ActuatorNodes nodes(ActuatorNodeConfig{}, Vec5::Zero());
  const Vec5 pos = (Vec5() << 0.1, -0.2, 0.3, -0.436, 0.0).finished();
  std::array<svfc::hal::CanFrame, 5> out{};
  EXPECT_EQ(nodes.feedback(1, 3, pos, 0, out), 0u) << "not a report step";
  EXPECT_EQ(nodes.feedback(0, 0, pos, 0, out), 0u) << "period 0: no reports";
  ASSERT_EQ(nodes.feedback(0, 3, pos, 0x08, out), 5u);
  for (std::uint8_t i = 0; i < 5; ++i) {
    can::ActuatorFeedback fb;
    std::uint8_t c = 99;
    ASSERT_EQ(can::decode(out[i], fb, c), svfc::Status::ok);
    EXPECT_EQ(fb.index, i);
    EXPECT_EQ(c, 0);
    EXPECT_NEAR(fb.deflection_rad, pos(i), 0.5e-5);
    EXPECT_EQ(fb.at_travel, i == 3);
    EXPECT_TRUE(fb.timed_out) << "no command yet";
  }
  ASSERT_EQ(nodes.handle(cmd(1, 0.2, 0), 0.0), ActuatorNodes::Outcome::accepted);
  ASSERT_EQ(nodes.feedback(3, 3, pos, 0, out, 0x04), 4u) << "fin 2 dead";
  std::vector<int> ids;
  for (std::size_t j = 0; j < 4; ++j) {
    can::ActuatorFeedback fb;
    std::uint8_t c = 99;
    ASSERT_EQ(can::decode(out[j], fb, c), svfc::Status::ok);
    EXPECT_EQ(c, 1) << "second report of each node";
    EXPECT_EQ(fb.timed_out, fb.index != 1) << int{fb.index};
    ids.push_back(fb.index);
  }
  EXPECT_EQ(ids, (std::vector<int>{0, 1, 3, 4}));
}

TEST(ActuatorNodes, AcceptLimitIsEachActuatorsTravel) {
  // The flyable travel (cavitator 0.349 rad, fins 0.436 rad): a command frame beyond an actuator's travel is
  // out_of_range whoever sent it (a random frame at 31.7 rad is well inside the 24-bit field); at the travel, and
  // the half LSB (5e-6 rad) a clamped command may round past it, it is applied. An explicit lower limit stays.
  ActuatorNodeConfig base;
  base.accept_limit_rad[4] = 0.1;
  const ActuatorNodeConfig cfg = with_travel_limits(base, {0.349, 0.436, 0.436, 0.436, 0.436});
  EXPECT_DOUBLE_EQ(cfg.accept_limit_rad[0], 0.349005);
  EXPECT_DOUBLE_EQ(cfg.accept_limit_rad[1], 0.436005);
  EXPECT_DOUBLE_EQ(cfg.accept_limit_rad[4], 0.1);
  ActuatorNodes nodes(cfg, Vec5::Zero());
  EXPECT_EQ(nodes.handle(cmd(1, 0.436, 0), 0.0), ActuatorNodes::Outcome::accepted);
  EXPECT_EQ(nodes.handle(cmd(1, 0.43601, 1), 0.0), ActuatorNodes::Outcome::rejected) << "one LSB past the travel";
  EXPECT_EQ(nodes.handle(cmd(1, -0.43600, 1), 0.0), ActuatorNodes::Outcome::accepted);
  EXPECT_EQ(nodes.handle(cmd(0, 0.35, 0), 0.0), ActuatorNodes::Outcome::rejected) << "the cavitator's travel";
  EXPECT_EQ(nodes.handle(cmd(0, 0.349, 0), 0.0), ActuatorNodes::Outcome::accepted);
  EXPECT_EQ(nodes.handle(cmd(4, 0.2, 0), 0.0), ActuatorNodes::Outcome::rejected);
  EXPECT_EQ(nodes.handle(cmd(2, 31.7, 0), 0.0), ActuatorNodes::Outcome::rejected)
      << "a forged frame far beyond the travel";
  EXPECT_EQ(nodes.counters().rejects.of(svfc::Status::out_of_range), 4u);
  EXPECT_NEAR(nodes.command_rad()(1), -0.436, 1e-12);
  EXPECT_NEAR(nodes.command_rad()(0), 0.349, 1e-12);
  EXPECT_EQ(nodes.command_rad()(2), 0.0);
}

TEST(SensorNode, ThreeFramesShareTheCounterAndDecodeToTheQuantisedState) {
  PlantConfig pc{};
  State x = initial_state(pc, Vec3(0.123456, -0.5, 3.5));  // psi beyond pi is wrapped
  x(kQ) = 1.23456;
  x(kW) = 2.345;
  SensorNode node;
  const std::array<svfc::hal::CanFrame, 3> f = node.frames(x);
  EXPECT_EQ(f[0].id, can::kSensorAttitudeId);
  EXPECT_EQ(f[0].data[1] & 0x0F, f[1].data[1] & 0x0F);
  EXPECT_EQ(f[1].data[1] & 0x0F, f[2].data[1] & 0x0F);
  const SensorSample& s = node.last_decoded();
  EXPECT_NEAR(s.attitude.phi_rad, 0.12346, 1e-12);  // 12345.6 LSB of 1e-5 rad rounds to 12346
  EXPECT_NEAR(s.velocity.psi_rad, 3.5 - 2 * M_PI, 0.5e-5);
  EXPECT_EQ(s.attitude.sample_seq, 0);
  EXPECT_NEAR(s.rates.q_rad_s, 1.235, 1e-12);
  EXPECT_NEAR(s.velocity.w_m_s, 2.35, 1e-12);  // 234.5 LSB rounds to even
  const std::array<svfc::hal::CanFrame, 3> g = node.frames(x);
  EXPECT_EQ((g[0].data[1] & 0x0F), ((f[0].data[1] & 0x0F) + 1) & 0x0F);
}

TEST(Traffic, CountsBitsBaselineAndReduction) {
  TrafficMeter m;
  for (int i = 0; i < 10; ++i) m.record_baseline(cmd(0, 0.0, static_cast<std::uint8_t>(i & 15)));
  m.record(cmd(0, 0.0, 0), FrameKind::actuator);
  m.record(cmd(0, 0.0, 1, true), FrameKind::keepalive);
  EXPECT_EQ(m.frames(FrameKind::actuator), 1u);
  EXPECT_EQ(m.baseline_frames(), 10u);
  // A 5-byte frame is 47 + 40 + stuff bits long: between 87 and 87 + 19 (at most one stuff bit per 4 bits
  // after the first five of SOF..CRC, 34 + 40 bits).
  EXPECT_GE(m.bits(FrameKind::actuator), 87u);
  EXPECT_LE(m.bits(FrameKind::actuator), 106u);
  const nlohmann::json js = m.json(1.0, 1e6);
  EXPECT_EQ(js["frames_by_id"]["0x0A0"]["frames"], 2);
  EXPECT_EQ(js["frames_by_id"]["0x0A0"]["payload_bytes"], 10);
  // (1 triggered + 1 keepalive) against 10 baseline frames: 80 % fewer.
  EXPECT_DOUBLE_EQ(js["reduction_percent"]["actuator_frames"].get<double>(), 80.0);
}

TEST(SensorNode, TheFdFrameCarriesWhatTheThreeClassicFramesCarry) {
  PlantConfig pc{};
  State x = initial_state(pc, Vec3(0.123456, -0.5, 3.5));
  x(kP) = -2.5e-4;  // a quarter LSB: rounds to 0
  x(kR) = 13.0004;  // case 2's peak rate, to the mrad/s
  x(kV) = -0.0149;  // -1.49 LSB: rounds to -1
  SensorNode classic, fd;
  for (int n = 0; n < 18; ++n) {  // past the 4-bit counter's wrap
    (void)classic.frames(x);
    const svfc::hal::CanFrame f = fd.fd_frame(x);
    EXPECT_EQ(f.id, can::kSensorSampleFdId);
    EXPECT_TRUE(f.fd && f.brs);
    EXPECT_EQ(f.len, can::kSensorSampleFdLen);
    EXPECT_EQ(f.data[1] & 0x0F, n & 0x0F) << "the counter advances by one per sample";
    const SensorSample& a = classic.last_decoded();
    const SensorSample& b = fd.last_decoded();
    EXPECT_EQ(b.attitude.phi_rad, a.attitude.phi_rad);
    EXPECT_EQ(b.attitude.theta_rad, a.attitude.theta_rad);
    EXPECT_EQ(b.attitude.sample_seq, a.attitude.sample_seq);
    EXPECT_EQ(b.attitude.sample_seq, n & 0xFF);
    EXPECT_EQ(b.velocity.psi_rad, a.velocity.psi_rad);
    EXPECT_EQ(b.rates.p_rad_s, 0.0);
    EXPECT_EQ(b.rates.r_rad_s, 13000 * 1e-3);
    EXPECT_EQ(b.rates.q_rad_s, a.rates.q_rad_s);
    EXPECT_EQ(b.velocity.v_m_s, -1 * 1e-2);
    EXPECT_EQ(b.velocity.w_m_s, a.velocity.w_m_s);
  }
}

TEST(Traffic, FdFramesLoadTheBusByTheirTimeOnTheWire) {
  // The hand-worked FD frame of WireBits.HandWorkedFdFrameWithBitRateSwitch (ID 0, no data, BRS): 31 bits at
  // the nominal rate and 33 in the data phase. 1000 of them in 1 s at 1 / 5 Mbit/s: 1000 x (31 us + 6.6 us)
  // = 37.6 ms, a bus load of 3.76 %. Plus 1000 classic frames of ID 0x25F without data (50 bits each, the
  // hand-worked classic case): 50 ms, 5 %.
  svfc::hal::CanFrame fd;
  fd.fd = fd.brs = true;
  svfc::hal::CanFrame classic;
  classic.id = 0x25F;
  TrafficMeter m;
  for (int i = 0; i < 1000; ++i) {
    m.record(fd, FrameKind::sensor);
    m.record(classic, FrameKind::status);
  }
  EXPECT_EQ(m.fd_frames(), 1000u);
  EXPECT_EQ(m.bits(FrameKind::sensor), 64000u);
  EXPECT_NEAR(m.wire_time_s(FrameKind::sensor, 1e6, 5e6), 37.6e-3, 1e-12);
  const nlohmann::json js = m.json(1.0, 1e6, 5e6);
  EXPECT_EQ(js["fd_frames"], 1000);
  EXPECT_EQ(js["data_bitrate_bit_s"], 5e6);
  EXPECT_EQ(js["bits"]["data_phase"], 33000);
  EXPECT_NEAR(js["sensor_bus_load_percent"].get<double>(), 3.76, 1e-9);
  EXPECT_NEAR(js["bus_load_percent"].get<double>(), 8.76, 1e-9);
  // At a 2 Mbit/s data phase: 31 + 16.5 us per FD frame.
  EXPECT_NEAR(m.json(1.0, 1e6, 2e6)["sensor_bus_load_percent"].get<double>(), 4.75, 1e-9);
  // Without FD frames the summary has no FD keys and the classic load: 1000 x 50 bits of 1e6 = 5 %.
  TrafficMeter c;
  for (int i = 0; i < 1000; ++i) c.record(classic, FrameKind::status);
  const nlohmann::json jc = c.json(1.0, 1e6, 5e6);
  EXPECT_FALSE(jc.contains("fd_frames"));
  EXPECT_FALSE(jc.contains("sensor_bus_load_percent"));
  EXPECT_FALSE(jc["bits"].contains("data_phase"));
  EXPECT_DOUBLE_EQ(jc["bus_load_percent"].get<double>(), 5.0);
}

TEST(Traffic, CandumpLogFormat) {
  const std::string path = ::testing::TempDir() + "svfc_candump_test.log";
  {
    CandumpLog log(path, "vcan0", 1700000000.0);
    ASSERT_TRUE(log.ok());
    log.write(0.0015, cmd(3, -0.5, 2));
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  // -0.5 rad = -50000 LSB of 1e-5 rad = 2^24 - 50000 = 0xFF3CB0, little-endian B0 3C FF; byte 1 = counter 2.
  ASSERT_EQ(line.size(), std::string("(1700000000.001500) vcan0 0A3#XX02B03CFF").size());
  EXPECT_EQ(line.substr(0, 30), "(1700000000.001500) vcan0 0A3#");
  EXPECT_EQ(line.substr(32), "02B03CFF");
}

TEST(SensorNoise, BiasShiftsAndNoiseSpreadsEachChannelAsConfigured) {
  SensorConfig c;
  c.bias_attitude_rad = {0.01, -0.02, 0.0};
  c.noise_attitude_rad = {0.0, 0.0, 0.003};
  c.bias_rate_rad_s = {0.0, 0.0, 0.5};
  c.noise_rate_rad_s = {0.1, 0.0, 0.0};
  c.noise_velocity_m_s = {0.0, 0.2};
  c.seed = 42;
  ASSERT_TRUE(c.noisy());
  SensorNoise noise(c);
  const int n = 20000;
  double psi_sum = 0, psi_sq = 0, p_sum = 0, p_sq = 0, w_sq = 0;
  for (int k = 0; k < n; ++k) {
    SensorSample s{};  // a vehicle at rest, level: every channel's true value is 0
    noise.apply(s);
    // Channels with only a bias carry exactly the bias; channels without either stay exactly 0.
    ASSERT_EQ(s.attitude.phi_rad, 0.01);
    ASSERT_EQ(s.attitude.theta_rad, -0.02);
    ASSERT_EQ(s.rates.q_rad_s, 0.0);
    ASSERT_EQ(s.rates.r_rad_s, 0.5);
    ASSERT_EQ(s.velocity.v_m_s, 0.0);
    psi_sum += s.velocity.psi_rad;
    psi_sq += s.velocity.psi_rad * s.velocity.psi_rad;
    p_sum += s.rates.p_rad_s;
    p_sq += s.rates.p_rad_s * s.rates.p_rad_s;
    w_sq += s.velocity.w_m_s * s.velocity.w_m_s;
  }
  // Zero-mean white noise of the configured SD: mean within 5 SE (sd/sqrt(n)), SD within 5 SE of an SD
  // estimate (sd/sqrt(2n)).
  EXPECT_NEAR(psi_sum / n, 0.0, 5 * 0.003 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(psi_sq / n), 0.003, 5 * 0.003 / std::sqrt(2.0 * n));
  EXPECT_NEAR(p_sum / n, 0.0, 5 * 0.1 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(p_sq / n), 0.1, 5 * 0.1 / std::sqrt(2.0 * n));
  EXPECT_NEAR(std::sqrt(w_sq / n), 0.2, 5 * 0.2 / std::sqrt(2.0 * n));
}

TEST(SensorNoise, TheSeedFixesTheSequence) {
  SensorConfig c;
  c.noise_rate_rad_s = {0.1, 0.1, 0.1};
  c.seed = 7;
  SensorNoise a(c), b(c);
  c.seed = 8;
  SensorNoise other(c);
  bool differs = false;
  for (int k = 0; k < 10; ++k) {
    SensorSample sa{}, sb{}, so{};
    a.apply(sa);
    b.apply(sb);
    other.apply(so);
    EXPECT_EQ(sa.rates.p_rad_s, sb.rates.p_rad_s);
    EXPECT_EQ(sa.rates.r_rad_s, sb.rates.r_rad_s);
    differs = differs || sa.rates.p_rad_s != so.rates.p_rad_s;
  }
  EXPECT_TRUE(differs);
  EXPECT_FALSE(SensorConfig{}.noisy());
}

}  // namespace
}  // namespace svsim
