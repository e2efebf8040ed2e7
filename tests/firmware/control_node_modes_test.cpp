// SPDX-License-Identifier: BSD-3-Clause
// ControlNode's paths that the bus and the clock decide: transmit failures and bus-off, transmit deadlines,
// the failsafe mode machine step by step, the stale-sample boundary, the keepalive and status schedules, the
// status frame byte by byte (CRC-8 SAE J1850 recomputed here bit by bit, not with hal/crc8.hpp) and the
// reference table. Expected step indices and counts are worked out in the comments from NodeConfig.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "svfc/app/control_node.hpp"
#include "crc8_reference.hpp"
#include "node_rig.hpp"

namespace svfc::app {
namespace {

namespace can = hal::can;

using test::crc8_bitwise;

/// The frame's CRC per the protocol (E2E profile 1 style): data ID low byte, high byte, then bytes 1..len-1.
std::uint8_t frame_crc_bitwise(std::uint32_t id, const std::vector<std::uint8_t>& bytes_from_1) {
  std::vector<std::uint8_t> msg{static_cast<std::uint8_t>(id & 0xFF), static_cast<std::uint8_t>((id >> 8) & 0xFF)};
  msg.insert(msg.end(), bytes_from_1.begin(), bytes_from_1.end());
  return crc8_bitwise(msg);
}

TEST(Crc8Bitwise, TheTestsOwnCrcHasThePublishedCheckValue) {
  // CRC-8/SAE-J1850 catalogue: check("123456789") = 0x4B; AUTOSAR SWS_Crc: {00 00 00 00} -> 0x59,
  // {F2 01 83} -> 0x37, {FF FF FF FF} -> 0x74.
  EXPECT_EQ(crc8_bitwise({'1', '2', '3', '4', '5', '6', '7', '8', '9'}), 0x4B);
  EXPECT_EQ(crc8_bitwise({0x00, 0x00, 0x00, 0x00}), 0x59);
  EXPECT_EQ(crc8_bitwise({0xF2, 0x01, 0x83}), 0x37);
  EXPECT_EQ(crc8_bitwise({0xFF, 0xFF, 0xFF, 0xFF}), 0x74);
}

using Rig = test::NodeRig;

/// No event after the first (the held command must be kept alive by keepalives alone).
core::ControllerConfig quiet_trigger() {
  core::ControllerConfig cfg{};
  cfg.g_et = 1e9;
  cfg.chi1 = 0.0111;  // chi1 is derived from g_et by default; keep the paper's value
  return cfg;
}

using test::step_with_sample;

// Keepalive every keepalive_steps of silence after the last command (k - last >= 10): with one event at k = 0
// and keepalive_steps = 10, keepalives go out at exactly k = 10, 20, ..., 90; status frames (status_steps = 25)
// at k = 0, 25, 50, 75.
TEST(ControlNodeSchedule, KeepaliveAndStatusAtTheExactSteps) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.status_steps = 25;
  ControlNode<double> node(quiet_trigger(), nc, *rig.fw);
  std::vector<std::uint64_t> keepalive_at, status_at, command_at;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const StepOutcome out = step_with_sample(node, rig, k);
    if (out.keepalive) keepalive_at.push_back(k);
    if (out.status_frame) status_at.push_back(k);
    if (out.event) command_at.push_back(k);
    EXPECT_EQ(out.frames_sent, out.actuator_frames + (out.status_frame ? 1 : 0)) << k;
    EXPECT_EQ(node.sent_count(), static_cast<std::size_t>(out.frames_sent)) << k;
    (void)rig.drain();
  }
  EXPECT_EQ(command_at, (std::vector<std::uint64_t>{0}));
  EXPECT_EQ(keepalive_at, (std::vector<std::uint64_t>{10, 20, 30, 40, 50, 60, 70, 80, 90}));
  EXPECT_EQ(status_at, (std::vector<std::uint64_t>{0, 25, 50, 75}));
}

// A sample stamped at k0 is fresh while k - k0 <= sensor_timeout_steps (3): steps 13 uses the sample of 10,
// 14 does not.
TEST(ControlNodeSchedule, StaleSampleBoundary) {
  Rig rig;
  NodeConfig nc;
  nc.sensor_timeout_steps = 3;
  nc.failsafe_steps = 1000;
  ControlNode<double> node(core::ControllerConfig{}, nc, *rig.fw);
  rig.send_sample(0.01);
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(10);
  EXPECT_EQ(node.step(10).status, Status::ok);
  EXPECT_EQ(node.step(13).status, Status::ok);
  const StepOutcome stale = node.step(14);
  EXPECT_EQ(stale.status, Status::sample_stale);
  EXPECT_EQ(stale.mode, Mode::degraded);
  EXPECT_EQ(stale.actuator_frames, 0);
  EXPECT_EQ(node.counters().stale_steps, 1u);
  EXPECT_EQ(node.counters().held_steps, 0u) << "a stale step never reaches the controller";
  EXPECT_EQ(node.counters().degraded_steps, 1u);
}

// The whole mode machine with sensor_timeout_steps = 3, failsafe_steps = 10, keepalive_steps = 5,
// status_steps = 10 and samples at k = 0..4 only, then again at k = 41:
//   k 0..7    normal (k 5..7 still use the sample of k = 4: 7 - 4 = 3 <= 3); event at 0, keepalive at 5
//   k 8..16   degraded (stale; bad_for = k - 7 < 10); keepalives at 10 and 15 (5 steps after the last)
//   k 17      failsafe (bad_for = 10): the safe command, once, not flagged keepalive
//   k 18..40  failsafe: no command, no keepalive; status frames continue (k = 20, 30, 40)
//   k 41      fresh sample: the controller restarts (event), normal again
TEST(ControlNodeModes, NormalDegradedFailsafeAndRecovery) {
  Rig rig;
  NodeConfig nc;
  nc.sensor_timeout_steps = 3;
  nc.failsafe_steps = 10;
  nc.keepalive_steps = 5;
  nc.status_steps = 10;
  nc.safe_command_rad = {0.1, -0.2, 0.3, -0.05, 0.0};
  const core::ControllerConfig cfg = quiet_trigger();
  ControlNode<double> node(cfg, nc, *rig.fw);
  std::array<can::SequenceCheck, 5> actuator_seq{};
  can::SequenceCheck status_seq;
  std::vector<std::uint64_t> keepalive_at, command_at, status_at;
  std::vector<Mode> modes;
  for (std::uint64_t k = 0; k <= 41; ++k) {
    StepOutcome out;
    if (k <= 4 || k == 41) {
      out = step_with_sample(node, rig, k);
    } else {
      out = node.step(k);
    }
    modes.push_back(out.mode);
    if (k == 17) {
      EXPECT_EQ(out.status, Status::failsafe);
      EXPECT_FALSE(out.event);
      EXPECT_FALSE(out.keepalive);
      EXPECT_EQ(out.actuator_frames, 5);
    }
    if (k == 41) {
      EXPECT_EQ(out.status, Status::ok);
      EXPECT_TRUE(out.event) << "recovery restarts the controller: its first step is an event";
    }
    for (const hal::CanFrame& f : rig.drain()) {
      std::uint8_t c = 0;
      can::ActuatorCommand cmd;
      can::FirmwareStatus st;
      if (can::decode(f, cmd, c) == Status::ok) {
        EXPECT_EQ(actuator_seq[cmd.index].check(c), Status::ok) << "strict +1 per ID across modes, k=" << k;
        actuator_seq[cmd.index].commit(c);
        if (cmd.index == 0) (cmd.keepalive ? keepalive_at : command_at).push_back(k);
        if (k == 17) {
          EXPECT_NEAR(cmd.deflection_rad, nc.safe_command_rad[cmd.index], 0.5e-3) << int{cmd.index};
        }
      } else if (can::decode(f, st, c) == Status::ok) {
        EXPECT_EQ(status_seq.check(c), Status::ok);
        status_seq.commit(c);
        status_at.push_back(k);
      } else {
        ADD_FAILURE() << "undecodable frame " << f.id;
      }
    }
  }
  for (std::uint64_t k = 0; k <= 41; ++k) {
    const Mode want = k <= 7 ? Mode::normal : k <= 16 ? Mode::degraded : k <= 40 ? Mode::failsafe : Mode::normal;
    EXPECT_EQ(modes[k], want) << "k=" << k;
  }
  EXPECT_EQ(command_at, (std::vector<std::uint64_t>{0, 17, 41}));
  EXPECT_EQ(keepalive_at, (std::vector<std::uint64_t>{5, 10, 15}));
  // On the period grid (status_steps = 10) and at each mode change: degraded at 8, failsafe at 17, normal at 41.
  EXPECT_EQ(status_at, (std::vector<std::uint64_t>{0, 8, 10, 17, 20, 30, 40, 41}));
  const NodeCounters& n = node.counters();
  EXPECT_EQ(n.steps, 42u);
  EXPECT_EQ(n.samples, 6u);          // k 0..4 and 41
  EXPECT_EQ(n.stale_steps, 33u);     // k 8..40
  EXPECT_EQ(n.degraded_steps, 9u);   // k 8..16
  EXPECT_EQ(n.failsafe_steps, 24u);  // k 17..40
  EXPECT_EQ(n.failsafe_entries, 1u);
  EXPECT_EQ(n.recoveries, 1u);
  EXPECT_EQ(n.events, 2u);             // k 0 and 41
  EXPECT_EQ(n.actuator_frames, 15u);   // 5 at k 0, 5 safe at 17, 5 at 41
  EXPECT_EQ(n.keepalive_frames, 15u);  // 5 at each of 5, 10, 15
  EXPECT_EQ(n.status_frames, 8u);      // 5 periodic, 3 mode changes
  EXPECT_EQ(n.held_steps, 0u);
  EXPECT_EQ(n.tx_failures, 0u);

  // The recovered step is exactly a fresh controller's first step on that sample (observer, trigger and held
  // command restarted): the sample as the codec delivers it (phi = 0.001 rad = 100 LSB of 1e-5 rad) at t = 41 ms.
  core::Controller<double> fresh(cfg);
  core::Measurement<double> m;
  m.euler_rad = core::Vec3<double>(100 * can::kAttitudeLsbRad, 0.0, 0.0);
  const core::StepResult<double> want =
      fresh.step(m, core::ReferenceGenerator<double>(core::ReferenceConfig{}).at(0.041));
  EXPECT_EQ(node.last_result().u_rad, want.u_rad);
  EXPECT_EQ(node.last_result().tau, want.tau);
  EXPECT_EQ(node.last_result().z2, core::Vec3<double>::Zero());
}

// Never a valid sample: bad_for = k + 1, so failsafe engages at k = failsafe_steps - 1 = 9 with the safe
// command; before it there is nothing to keep alive (no command was ever sent).
TEST(ControlNodeModes, NoSampleSinceStartUpReachesFailsafe) {
  Rig rig;
  NodeConfig nc;
  nc.failsafe_steps = 10;
  nc.keepalive_steps = 2;
  nc.status_steps = 0;  // no status frames
  nc.safe_command_rad = {0.0, 0.01, 0.02, 0.03, 0.04};
  ControlNode<double> node(core::ControllerConfig{}, nc, *rig.fw);
  for (std::uint64_t k = 0; k < 20; ++k) {
    const StepOutcome out = node.step(k);
    EXPECT_EQ(out.mode, k < 9 ? Mode::degraded : Mode::failsafe) << k;
    EXPECT_EQ(out.actuator_frames, k == 9 ? 5 : 0) << k;
    EXPECT_EQ(out.status, k == 9 ? Status::failsafe : Status::sample_stale) << k;
  }
  const std::vector<hal::CanFrame> frames = rig.drain();
  ASSERT_EQ(frames.size(), 5u);
  for (const hal::CanFrame& f : frames) {
    can::ActuatorCommand cmd;
    std::uint8_t c = 9;
    ASSERT_EQ(can::decode(f, cmd, c), Status::ok);
    EXPECT_EQ(c, 0) << "the first frame of each ID";
    EXPECT_FALSE(cmd.keepalive);
    EXPECT_NEAR(cmd.deflection_rad, nc.safe_command_rad[cmd.index], 0.5e-3);
  }
  EXPECT_EQ(node.counters().failsafe_entries, 1u);
  EXPECT_EQ(node.counters().degraded_steps, 9u);
  EXPECT_EQ(node.counters().failsafe_steps, 11u);
}

// Bus-off: every send fails, is counted once per frame, and advances no alive counter, so the first frames
// that do leave afterwards carry counter 0 and a receiver accepts them. The held command is the one the
// controller produced (not re-sent in-step); each later step retries it (a keepalive: the actuators never got
// it), and the first step after the bus comes back (k = 5) delivers it; the next keepalive is then due
// keepalive_steps = 10 after that, at k = 15.
TEST(ControlNodeBus, BusOffCountsFailuresAndKeepsTheSequence) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.status_steps = 1;
  ControlNode<double> node(quiet_trigger(), nc, *rig.fw);
  rig.fw->set_bus_off(true);
  const StepOutcome first = step_with_sample(node, rig, 0, 0.01);
  EXPECT_TRUE(first.event);
  EXPECT_EQ(first.actuator_frames, 0);
  EXPECT_EQ(first.frames_sent, 0);
  EXPECT_FALSE(first.status_frame);
  EXPECT_EQ(first.tx_failures, 6) << "five commands and the status frame";
  EXPECT_EQ(node.sent_count(), 0u);
  EXPECT_EQ(node.counters().tx_failures, 6u);
  EXPECT_EQ(node.counters().actuator_frames, 0u);
  EXPECT_EQ(node.counters().status_frames, 0u);
  EXPECT_EQ(node.counters().events, 1u) << "the controller's event happened; the bus lost it";
  EXPECT_TRUE(rig.drain().empty());
  const core::Vec5<double> u = node.last_result().u_rad;
  for (std::uint64_t k = 1; k < 5; ++k) {
    const StepOutcome out = step_with_sample(node, rig, k, 0.01);
    EXPECT_EQ(out.tx_failures, 6) << "the status frame and five retries, k=" << k;
  }
  rig.fw->set_bus_off(false);
  std::array<can::SequenceCheck, 5> seq{};
  for (std::uint64_t k = 5; k <= 15; ++k) {
    const StepOutcome out = step_with_sample(node, rig, k, 0.01);
    EXPECT_EQ(out.tx_failures, 0) << k;
    EXPECT_EQ(out.keepalive, k == 5 || k == 15) << k;
    for (const hal::CanFrame& f : rig.drain()) {
      can::ActuatorCommand cmd;
      std::uint8_t c = 0;
      if (can::decode(f, cmd, c) != Status::ok) continue;
      EXPECT_TRUE(k == 5 || k == 15) << k;
      EXPECT_EQ(c, k == 5 ? 0 : 1) << "no counter advanced while bus-off";
      EXPECT_EQ(seq[cmd.index].check(c), Status::ok);
      seq[cmd.index].commit(c);
      EXPECT_NEAR(cmd.deflection_rad, u(cmd.index), 0.5e-3) << int{cmd.index};
    }
  }
  EXPECT_EQ(node.counters().tx_failures, 30u);       // 6 at k = 0, the status frame and five retries at k = 1..4
  EXPECT_EQ(node.counters().keepalive_frames, 10u);  // the retries at k = 5 and the keepalives at k = 15
}

// A command frame past its transmit deadline never reached its actuator, which holds the command before it:
// the next step repeats the held command to exactly those actuators (a keepalive frame), and no more after that than
// the keepalive period asks (an actuator that gets a command of its own in that step is not repeated:
// FramesPastTheirDeadlineAreDroppedNotSentLate sends exactly the event's six frames after a missed deadline). Trigger
// quiet after k = 0 (g_et = 1e9); keepalive_steps = 50.
TEST(ControlNodeBus, ACommandThatMissedItsDeadlineIsRepeatedAtTheNextStep) {
  Rig rig;
  NodeConfig nc;
  nc.status_steps = 0;
  ControlNode<double> node(quiet_trigger(), nc, *rig.fw);
  rig.medium.set_time_us(5000);
  rig.send_sample(0.02);
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(0);
  const StepOutcome late = node.step(0, 4999);
  ASSERT_TRUE(late.event);
  EXPECT_EQ(late.tx_failures, 5);
  const core::Vec5<double> u = node.last_result().u_rad;
  rig.send_sample(0.02);
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(1);
  const StepOutcome retry = node.step(1, 5000);
  EXPECT_FALSE(retry.event);
  EXPECT_TRUE(retry.keepalive);
  EXPECT_EQ(retry.frames_sent, 5);
  EXPECT_EQ(retry.tx_failures, 0);
  std::uint8_t seen = 0;
  for (const hal::CanFrame& f : rig.drain()) {
    can::ActuatorCommand cmd;
    std::uint8_t c = 0;
    ASSERT_EQ(can::decode(f, cmd, c), Status::ok);
    EXPECT_TRUE(cmd.keepalive);
    EXPECT_EQ(c, 0) << "the first frame that left for this actuator";
    EXPECT_NEAR(cmd.deflection_rad, u(cmd.index), 0.5e-3) << int{cmd.index};
    seen = static_cast<std::uint8_t>(seen | (1U << cmd.index));
  }
  EXPECT_EQ(seen, 0x1F);
  EXPECT_EQ(node.counters().keepalive_frames, 5u);
  for (std::uint64_t k = 2; k < 51; ++k) {
    const StepOutcome out = step_with_sample(node, rig, k, 0.02);
    EXPECT_EQ(out.frames_sent, 0) << "delivered once: nothing until the keepalive at k = 51, k=" << k;
  }
  EXPECT_EQ(step_with_sample(node, rig, 51, 0.02).frames_sent, 5);
  EXPECT_EQ(node.counters().keepalive_frames, 10u);
}

// A transmit deadline already past (medium clock 5000 us, deadline 4999) drops every frame of the step:
// counted by the node (tx_failures) and by the bus (tx_deadline_missed). A deadline equal to the clock is
// still in time (the bus drops only when now > deadline).
TEST(ControlNodeBus, FramesPastTheirDeadlineAreDroppedNotSentLate) {
  Rig rig;
  NodeConfig nc;
  nc.status_steps = 1;
  ControlNode<double> node(core::ControllerConfig{}, nc, *rig.fw);
  rig.medium.set_time_us(5000);
  rig.send_sample(0.02);
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(0);
  const StepOutcome late = node.step(0, 4999);
  EXPECT_TRUE(late.event);
  EXPECT_EQ(late.frames_sent, 0);
  EXPECT_EQ(late.tx_failures, 6);
  EXPECT_EQ(rig.fw->counters().tx_deadline_missed, 6u);
  EXPECT_TRUE(rig.drain().empty());
  rig.send_sample(0.1);  // a large change: an event again
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(1);
  const StepOutcome in_time = node.step(1, 5000);
  EXPECT_TRUE(in_time.event);
  EXPECT_EQ(in_time.frames_sent, 6);
  EXPECT_EQ(in_time.tx_failures, 0);
  EXPECT_EQ(rig.drain().size(), 6u);
  EXPECT_EQ(rig.fw->counters().tx_deadline_missed, 6u);
}

// FC_STATUS byte by byte against frames encoded by hand (layout of protocol.hpp: byte 0 CRC, byte 1 alive
// counter | flags << 4, byte 2 status, byte 3 mode, bytes 4-5 events LE, bytes 6-7 rejected frames LE).
// Trigger disabled (every step an event) and status_steps = 100, samples every step, two malformed frames
// before the first step: the status frames at k = 0, 100, 200, 300 carry counters 0..3, events 1, 101, 201,
// 301 (0x012D), 2 rejected frames, status ok, mode 0x00 (normal << 3, trigger disabled, not stale, not held).
TEST(ControlNodeStatus, StatusFrameMatchesAHandEncodedFrame) {
  Rig rig;
  core::ControllerConfig cfg{};
  cfg.trigger_enabled = false;
  NodeConfig nc;
  nc.status_steps = 100;
  ControlNode<double> node(cfg, nc, *rig.fw);
  hal::CanFrame junk;
  junk.id = 0x321;  // unknown_id
  junk.len = 2;
  ASSERT_EQ(rig.sim->send(junk), Status::ok);
  junk.id = can::kSensorRatesId;  // wrong length
  ASSERT_EQ(rig.sim->send(junk), Status::ok);
  std::vector<hal::CanFrame> status_frames;
  for (std::uint64_t k = 0; k <= 300; ++k) {
    (void)step_with_sample(node, rig, k);
    for (const hal::CanFrame& f : rig.drain()) {
      if (f.id == can::kFirmwareStatusId) status_frames.push_back(f);
    }
  }
  ASSERT_EQ(status_frames.size(), 4u);
  const std::uint16_t events[4] = {1, 101, 201, 301};
  for (std::size_t i = 0; i < 4; ++i) {
    const std::vector<std::uint8_t> body{static_cast<std::uint8_t>(i),  // counter i, no flags
                                         0x00,                          // Status::ok
                                         0x00,                          // mode
                                         static_cast<std::uint8_t>(events[i] & 0xFF),
                                         static_cast<std::uint8_t>(events[i] >> 8),
                                         0x02,
                                         0x00};
    const hal::CanFrame& f = status_frames[i];
    EXPECT_EQ(f.id, 0x1F0u);
    EXPECT_EQ(f.len, 8);
    EXPECT_FALSE(f.extended);
    EXPECT_EQ(f.data[0], frame_crc_bitwise(0x1F0, body)) << "frame " << i;
    for (std::size_t b = 0; b < 7; ++b) EXPECT_EQ(f.data[b + 1], body[b]) << "frame " << i << " byte " << b + 1;
  }
  // The last one in full, as constants: 301 = 0x012D; CRC-8 over F0 01 03 00 00 2D 01 02 00 = 0x7C (the same
  // bit-serial register, evaluated by hand in a separate script).
  const std::uint8_t last[8] = {0x7C, 0x03, 0x00, 0x00, 0x2D, 0x01, 0x02, 0x00};
  for (std::size_t b = 0; b < 8; ++b) EXPECT_EQ(status_frames[3].data[b], last[b]) << "byte " << b;
}

// The mode byte through the mode machine (trigger enabled, bit 0 set): normal 0x01; degraded and stale
// (1 << 3) | 0x01 | 0x02 (stale) | 0x04 (held) = 0x0F; failsafe engaged (2 << 3) | 0x01 | 0x04 = 0x15 with
// status byte 7 (failsafe); failsafe and stale afterwards 0x17 with status byte 6 (sample_stale).
TEST(ControlNodeStatus, ModeByteThroughTheModeMachine) {
  Rig rig;
  NodeConfig nc;
  nc.sensor_timeout_steps = 0;  // a sample is fresh only in the step it was stamped for
  nc.failsafe_steps = 3;
  nc.status_steps = 1;
  ControlNode<double> node(quiet_trigger(), nc, *rig.fw);
  struct Want {
    std::uint8_t status, mode;
  };
  // k 0: fresh sample, normal. k 1, 2: stale, degraded (bad_for 1, 2). k 3: bad_for = 3 -> failsafe.
  // k 4: failsafe, stale.
  const Want want[5] = {{0, 0x01}, {6, 0x0F}, {6, 0x0F}, {7, 0x15}, {6, 0x17}};
  for (std::uint64_t k = 0; k < 5; ++k) {
    if (k == 0) {
      (void)step_with_sample(node, rig, 0);
    } else {
      (void)node.step(k);
    }
    int seen = 0;
    for (const hal::CanFrame& f : rig.drain()) {
      if (f.id != can::kFirmwareStatusId) continue;
      ++seen;
      const std::vector<std::uint8_t> body{static_cast<std::uint8_t>(k), want[k].status, want[k].mode, 1, 0, 0, 0};
      EXPECT_EQ(f.data[0], frame_crc_bitwise(0x1F0, body)) << k;
      for (std::size_t b = 0; b < 7; ++b) EXPECT_EQ(f.data[b + 1], body[b]) << "k=" << k << " byte " << b + 1;
    }
    EXPECT_EQ(seen, 1) << k;
  }
}

// Reference table: rows linear in t (phi = 0.1 t, theta = 0.05, psi = -0.02 - 0.2 t at t = 0, 10, 20, 30 ms).
// Catmull-Rom slopes of linear data are the line's slope, so the Hermite interpolation is the line itself at
// every t in between, and the last row holds after t = 30 ms. The node evaluates the table at t = k dt.
TEST(ControlNodeReference, FollowsAReferenceTable) {
  Rig rig;
  ControlNode<double> node(core::ControllerConfig{}, NodeConfig{}, *rig.fw);
  const core::ReferenceRow rows[4] = {{0.00, {0.000, 0.05, -0.020}},
                                      {0.01, {0.001, 0.05, -0.022}},
                                      {0.02, {0.002, 0.05, -0.024}},
                                      {0.03, {0.003, 0.05, -0.026}}};
  node.set_reference_table(rows, 4);
  for (std::uint64_t k = 0; k <= 40; ++k) {
    (void)step_with_sample(node, rig, k, 0.0);
    (void)rig.drain();
    const double t = std::min(static_cast<double>(k) * 1e-3, 0.03);
    const core::StepResult<double>& r = node.last_result();
    ASSERT_EQ(r.status, Status::ok) << k;
    EXPECT_NEAR(r.x1r_rad(0), 0.1 * t, 1e-15) << k;
    EXPECT_NEAR(r.x1r_rad(1), 0.05, 1e-15) << k;
    EXPECT_NEAR(r.x1r_rad(2), -0.02 - 0.2 * t, 1e-15) << k;
    EXPECT_NEAR(r.e1_rad(0), -0.1 * t, 1e-15) << "e1 = X1 - X1r with phi = 0, k=" << k;
  }
}

namespace feedback {

/// A controller that models its servos (20 ms lag: the estimate is not the command) within the flyable
/// profile's travel, and whose trigger fires once (at k = 0).
core::ControllerConfig modelled_servos() {
  core::ControllerConfig cfg = quiet_trigger();
  cfg.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
  cfg.limits.lag_s = {0.02, 0.02, 0.02, 0.02, 0.02};
  return cfg;
}

// Every report is validated like a sensor frame: its own +1 alive counter per actuator, and a deflection beyond
// 1.1 x travel is a broken position sensor (fin 1: 1.1 x 0.436 = 0.4796 rad). Accepted reports are counted per
// actuator, whether or not the node uses them.
TEST(ControlNodeFeedback, ReportsAreValidatedAndCounted) {
  Rig rig;
  NodeConfig nc;  // use_feedback off: validated and counted all the same
  ControlNode<double> node(modelled_servos(), nc, *rig.fw);
  rig.send_feedback(1, 0.47);            // counter 0: accepted (0.47 <= 0.4796)
  rig.send_feedback(1, 0.10, false, 0);  // counter 0 again: a repeat
  rig.send_feedback(1, 0.48);            // counter 1, but 0.48 > 0.4796
  rig.send_feedback(2, -0.4796);         // fin 2's own counter 0, exactly at the limit
  rig.send_feedback(0, 0.3838);          // cavitator, 1.1 x 0.349 = 0.3839: inside
  EXPECT_FALSE(node.poll_bus()) << "a report completes no sample";
  const NodeCounters& c = node.counters();
  EXPECT_EQ(c.feedback_frames_by_actuator, (std::array<std::uint64_t, 5>{1, 1, 1, 0, 0}));
  EXPECT_EQ(c.rejects.of(Status::bad_counter), 1u);
  EXPECT_EQ(c.rejects.of(Status::out_of_range), 1u);
  EXPECT_EQ(c.rejects.total(), 2u);
  EXPECT_EQ(c.feedback_used, 0u);
}

// With use_feedback, a report that arrived since the last step is the deflection the controller sees at t_k
// (u_applied replaces the servo model's estimate, which is 0 at start-up: no command yet); it is used once.
// Without, the estimate stands.
TEST(ControlNodeFeedback, AFreshReportIsTheAppliedDeflection) {
  for (const bool use : {true, false}) {
    Rig rig;
    NodeConfig nc;
    nc.use_feedback = use;
    ControlNode<double> node(modelled_servos(), nc, *rig.fw);
    rig.send_feedback(2, 0.123);  // 12300 LSB of 1e-5 rad
    const StepOutcome out = step_with_sample(node, rig, 0);
    ASSERT_EQ(out.status, Status::ok);
    const core::Vec5<double>& applied = node.last_result().u_applied_rad;
    EXPECT_EQ(applied(2), use ? 12300 * 1e-5 : 0.0) << "use_feedback " << use;
    for (Eigen::Index i : {0, 1, 3, 4}) EXPECT_EQ(applied(i), 0.0) << i << ": no report, the estimate";
    EXPECT_EQ(node.counters().feedback_used, use ? 1u : 0u);
    (void)step_with_sample(node, rig, 1);  // no new report: not used again
    EXPECT_EQ(node.counters().feedback_used, use ? 1u : 0u);
    EXPECT_EQ(node.counters().feedback_frames_by_actuator[2], 1u);
  }
}

// An actuator that reports it went to neutral on its own timeout while the node holds a command for it gets
// that command again at once (a keepalive frame), unless a frame went to it in the last step (it may be in
// flight): with the only event at k = 0 and keepalive_steps = 50, a TimedOut report of fin 3 before k = 5
// gives a keepalive to 0x0A3 at k = 5, a second one before k = 6 gives none (last frame at 5), before k = 7
// one again. In failsafe the node is silent on purpose: no resend.
TEST(ControlNodeFeedback, ATimedOutReportRepeatsTheHeldCommand) {
  Rig rig;
  NodeConfig nc;
  nc.failsafe_steps = 20;
  ControlNode<double> node(modelled_servos(), nc, *rig.fw);
  const StepOutcome first = step_with_sample(node, rig, 0);
  ASSERT_EQ(first.actuator_frames, 5);
  std::vector<hal::CanFrame> f0 = rig.drain();
  can::ActuatorCommand held{};
  for (const hal::CanFrame& f : f0) {
    std::uint8_t c = 0;
    if (f.id == can::kActuatorBaseId + 3) {
      ASSERT_EQ(can::decode(f, held, c), Status::ok);
    }
  }
  for (std::uint64_t k = 1; k < 5; ++k) {
    EXPECT_EQ(step_with_sample(node, rig, k).actuator_frames, 0) << k;
    (void)rig.drain();
  }
  std::vector<std::uint64_t> resent_at;
  for (std::uint64_t k = 5; k < 8; ++k) {
    rig.send_feedback(3, 0.0, true);
    const StepOutcome out = step_with_sample(node, rig, k);
    for (const hal::CanFrame& f : rig.drain()) {
      if (!can::is_actuator_id(f.id)) continue;
      can::ActuatorCommand cmd;
      std::uint8_t c = 0;
      ASSERT_EQ(can::decode(f, cmd, c), Status::ok);
      EXPECT_EQ(cmd.index, 3);
      EXPECT_TRUE(cmd.keepalive);
      EXPECT_EQ(cmd.deflection_rad, held.deflection_rad);
      resent_at.push_back(k);
    }
    EXPECT_EQ(out.keepalive, !resent_at.empty() && resent_at.back() == k);
  }
  EXPECT_EQ(resent_at, (std::vector<std::uint64_t>{5, 7}));
  EXPECT_EQ(node.counters().feedback_resends, 2u);
  // No samples: degraded from k = 8, failsafe at 8 + ... once 20 steps have passed since the last good one (7).
  std::uint64_t k = 8;
  for (; node.mode() != Mode::failsafe; ++k) (void)node.step(k);
  (void)rig.drain();
  for (std::uint64_t j = k; j < k + 5; ++j) {
    rig.send_feedback(3, 0.0, true);
    ASSERT_FALSE(node.poll_bus());
    const StepOutcome out = node.step(j);
    EXPECT_EQ(out.actuator_frames, 0) << j;
  }
  EXPECT_EQ(node.counters().feedback_resends, 2u);
}

}  // namespace feedback

TEST(ControlNodeModes, TheRecoveryCommandIsTheFirstCommandOfAFreshNode) {
  // The reset contract (docs/model.md 5.3, 5.5): recovery restarts the controller, so its first step commands
  // exactly what a node that never ran commands from the same sample at the same step. With a slew limit of
  // 2 rad/s (2 mrad per 1 ms period) and a sample 0.1 rad off, that first command is one period's slew from
  // neutral on at least one actuator: not 0 (a budget of zero periods would clamp it there).
  core::ControllerConfig cfg{};
  cfg.limits.slew_rad_s = {2.0, 2.0, 2.0, 2.0, 2.0};
  cfg.limits.travel_rad = {0.3, 0.3, 0.3, 0.3, 0.3};
  NodeConfig nc;
  nc.sensor_timeout_steps = 3;
  nc.failsafe_steps = 10;
  Rig ra, rb;
  ControlNode<double> a(cfg, nc, *ra.fw), b(cfg, nc, *rb.fw);
  for (std::uint64_t k = 0; k < 5; ++k) (void)step_with_sample(a, ra, k, 0.02);
  for (std::uint64_t k = 5; k < 30; ++k) (void)a.step(k);  // the samples stop: degraded, then failsafe
  ASSERT_EQ(a.mode(), Mode::failsafe);
  (void)ra.drain();
  const StepOutcome ra_out = step_with_sample(a, ra, 30, 0.1);
  const StepOutcome rb_out = step_with_sample(b, rb, 30, 0.1);
  EXPECT_TRUE(rb_out.event) << "a fresh node's first step is an event";
  ASSERT_EQ(ra_out.mode, Mode::normal);
  EXPECT_TRUE(ra_out.event);
  double largest = 0.0;
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(a.last_result().u_rad(i), b.last_result().u_rad(i)) << "actuator " << i;
    largest = std::max(largest, std::abs(a.last_result().u_rad(i)));
  }
  EXPECT_NEAR(largest, 2.0 * 1e-3, 1e-12) << "one period's slew from neutral";
}

TEST(ControlNodeModes, AnIdealActuatorInAMixedSetOfLagsIsNotPinned) {
  // docs/model.md 4.6: the slew guard bounds |u_c - u_hat| by slew x lag, which is 0 for a lag of 0; an ideal
  // fin among lagged ones has no guard, so it moves like the others. (Formerly its bound was 0 and it stayed
  // at its estimate, 0, for ever.) Fins 1-3 and the cavitator lag 20 ms, fin 4 is ideal; a pitch error of 0.05
  // rad asks every fin to move, so fin 4's command must leave 0 within a few steps and stay inside travel.
  core::ControllerConfig cfg{};
  cfg.allocation = core::AllocationMode::constrained;
  cfg.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
  cfg.limits.slew_rad_s = {5.0, 5.0, 5.0, 5.0, 5.0};
  cfg.limits.lag_s = {0.02, 0.02, 0.02, 0.02, 0.0};
  cfg.lag_target_s = 0.01;
  ASSERT_TRUE(cfg.slew_guard);
  Rig rig;
  ControlNode<double> node(cfg, NodeConfig{}, *rig.fw);
  ASSERT_EQ(node.config_status(), Status::ok);
  double largest_fin4 = 0.0, largest_fin1 = 0.0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    rig.send_sample(0.0, 0.05);
    ASSERT_TRUE(node.poll_bus());
    node.stamp_sample(k);
    (void)node.step(k);
    (void)rig.drain();
    largest_fin4 = std::max(largest_fin4, std::abs(node.last_result().u_rad(4)));
    largest_fin1 = std::max(largest_fin1, std::abs(node.last_result().u_rad(1)));
    ASSERT_LE(std::abs(node.last_result().u_rad(4)), 0.436) << k;
  }
  EXPECT_GT(largest_fin1, 1e-3) << "the lagged fins move";
  EXPECT_GT(largest_fin4, 1e-3) << "and so does the ideal one";
}

TEST(ControlNodeModes, ModeNamesAreTheOnesTheReportsPrint) {
  // FC_STATUS.NodeMode's value table in hal/can/svfc.dbc (0 normal, 1 degraded, 2 failsafe, 3 coasting) and
  // svfc's messages.
  EXPECT_STREQ(to_string(Mode::normal), "normal");
  EXPECT_STREQ(to_string(Mode::degraded), "degraded");
  EXPECT_STREQ(to_string(Mode::failsafe), "failsafe");
  EXPECT_STREQ(to_string(Mode::coasting), "coasting");
  EXPECT_EQ(static_cast<int>(Mode::coasting), 3);
  EXPECT_STREQ(to_string(static_cast<Mode>(7)), "unknown");
}

namespace curves {

// The predicted hold over the bus (docs/model.md 5.2 "Curves"): an event sends all five actuators an ACT_CRV
// (0x0A8 + i) with age 0; with no event after it (thresholds of 1e9) each keepalive, every keepalive_steps = 10,
// repeats that actuator's curve (the same u0 and points) with its age, 10 and then 20 periods, and the next
// alive counter; no ACT_CMD goes out.
TEST(ControlNodeCurves, AnEventSendsCurvesAndKeepalivesRepeatThemWithTheirAge) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.status_steps = 0;
  core::ControllerConfig cfg{};
  cfg.allocation = core::AllocationMode::constrained;
  cfg.trigger_space = core::TriggerSpace::effect;
  cfg.g_effect = {1e9, 1e9, 1e9, 1e9};
  cfg.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
  cfg.limits.slew_rad_s = {10.5, 10.5, 10.5, 10.5, 10.5};
  cfg.command_hold = core::CommandHold::predicted;
  cfg.hold_span_s = 0.02;
  ControlNode<double> node(cfg, nc, *rig.fw);
  ASSERT_EQ(node.config_status(), Status::ok);
  std::array<can::ActuatorCurve, 5> first{};
  for (std::uint64_t k = 0; k <= 20; ++k) {
    const StepOutcome out = step_with_sample(node, rig, k);
    ASSERT_EQ(out.status, Status::ok) << k;
    const std::vector<hal::CanFrame> sent = rig.drain();
    if (k != 0 && k != 10 && k != 20) {
      EXPECT_TRUE(sent.empty()) << k;
      continue;
    }
    ASSERT_EQ(sent.size(), 5U) << k;
    for (const hal::CanFrame& f : sent) {
      ASSERT_TRUE(can::is_curve_id(f.id)) << std::hex << f.id;
      can::ActuatorCurve cv;
      std::uint8_t ctr = 0;
      ASSERT_EQ(can::decode(f, cv, ctr), Status::ok);
      EXPECT_EQ(ctr, k / 10) << "one alive-counter sequence per actuator";
      EXPECT_EQ(cv.age_periods, k) << "the curve began at k = 0";
      EXPECT_EQ(cv.keepalive, k != 0);
      if (k == 0) {
        first[cv.index] = cv;
        // What the controller holds in force is what the actuator follows: the curve through the decoded
        // points (the protocol's coefficients), on the fine grid when the points fit it.
        const core::CommandCurve<double>& held = node.controller().curve();
        const can::CurveCoefficients want = can::coefficients(cv, cfg.hold_span_s);
        EXPECT_NEAR(held.u0_rad(cv.index), cv.deflection_rad, 0.5 * can::kDeflectionLsbRad + 1e-15);
        EXPECT_NEAR(held.slope_rad_s(cv.index), want.slope_rad_s, 1e-12);
        EXPECT_NEAR(held.curvature_rad_s2(cv.index), want.curvature_rad_s2, 1e-9);
        EXPECT_EQ((f.data[1] >> 4U & can::kFlagFinePoints) != 0,
                  std::abs(cv.delta_mid_rad) <= 0.051175 && std::abs(cv.delta_end_rad) <= 0.102375);
      } else {
        EXPECT_EQ(cv.deflection_rad, first[cv.index].deflection_rad) << k;
        EXPECT_EQ(cv.delta_mid_rad, first[cv.index].delta_mid_rad) << k;
        EXPECT_EQ(cv.delta_end_rad, first[cv.index].delta_end_rad) << k;
      }
    }
  }
  double moved = 0.0;
  for (const can::ActuatorCurve& cv : first) moved = std::max(moved, std::abs(cv.delta_end_rad));
  EXPECT_GT(moved, 0.0) << "the case's curve moves: the points are compared, not zeros";
}

}  // namespace curves

}  // namespace
}  // namespace svfc::app
