// SPDX-License-Identifier: BSD-3-Clause
// The firmware application layer over an in-process bus: triggered commands only, bounded silence
// (keepalive), status frames, sample assembly and rejection of malformed frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "svfc/app/control_node.hpp"
#include "node_rig.hpp"

namespace svfc::app {
namespace {

namespace can = hal::can;

struct Seen {
  int commands = 0, keepalives = 0, status = 0;
};
/// The firmware's frames since the last call, counted by kind.
Seen drain_counted(test::NodeRig& rig) {
  Seen s;
  for (const hal::CanFrame& f : rig.drain()) {
    can::ActuatorCommand c;
    std::uint8_t k = 0;
    if (can::decode(f, c, k) == Status::ok) (c.keepalive ? s.keepalives : s.commands)++;
    can::FirmwareStatus st;
    if (can::decode(f, st, k) == Status::ok) ++s.status;
  }
  return s;
}
using Rig = test::NodeRig;

TEST(ControlNode, SendsOnEventsKeepaliveOnSilenceAndStatus) {
  Rig rig;
  core::ControllerConfig cfg{};
  cfg.g_et = 1e9;     // no event after the first: the bus must still hear the held command
  cfg.chi1 = 0.0111;  // (chi1 is derived from g_et by default)
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.status_steps = 25;
  ControlNode<double> node(cfg, nc, *rig.fw);
  int commands = 0, keepalives = 0, status = 0;
  for (std::uint64_t k = 0; k < 100; ++k) {
    rig.send_sample(0.001);  // small error: the commands stay inside the frame's +-83.9 rad
    ASSERT_TRUE(node.poll_bus()) << k;
    node.stamp_sample(k);
    const StepOutcome out = node.step(k);
    EXPECT_EQ(out.status, Status::ok);
    const Seen s = drain_counted(rig);
    commands += s.commands;
    keepalives += s.keepalives;
    status += s.status;
  }
  EXPECT_EQ(commands, 5) << "one event (t = 0): five actuator frames";
  EXPECT_EQ(keepalives, 5 * 9) << "the held command repeated every 10 steps after it";
  EXPECT_EQ(status, 4);
  EXPECT_EQ(node.counters().events, 1u);
  EXPECT_EQ(node.counters().keepalive_frames, 45u);
}

TEST(ControlNode, CommandsNeverLeaveTravel) {
  // High gains ask the fins for thousands of rad (the paper's law has no limits): every command the node
  // sends is clamped to the configured travel, here the fins' 0.436 rad and the cavitator's 0.349 rad.
  Rig rig;
  core::ControllerConfig cfg{};
  cfg.chi2 = {1e6, 1e6, 1e6};
  cfg.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
  ControlNode<double> node(cfg, NodeConfig{}, *rig.fw);
  rig.send_sample(1.0);
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(1);
  const StepOutcome out = node.step(1);
  EXPECT_TRUE(out.event);
  EXPECT_EQ(out.actuator_frames, 5);
  EXPECT_EQ(out.tx_failures, 0);
  int seen = 0;
  for (hal::CanFrame f; rig.sim->receive(f) == Status::ok;) {
    can::ActuatorCommand c;
    std::uint8_t k = 0;
    if (can::decode(f, c, k) != Status::ok) continue;
    ++seen;
    const double travel = c.index == 0 ? 0.349 : 0.436;
    EXPECT_LE(std::abs(c.deflection_rad), travel + 0.5e-3) << "actuator " << int{c.index};
  }
  EXPECT_EQ(seen, 5);
  // A roll error of 1 rad with chi2 = 1e6 drives every fin to a travel limit.
  EXPECT_NEAR(std::abs(node.last_result().u_rad(1)), 0.436, 1e-12);
}

TEST(ControlNode, TheSafeCommandStaysWithinTravel) {
  // Found by tests/fuzz (control_node): node.safe_command_rad beyond limits.travel_rad (both in their keys'
  // ranges, and check() relates them not) went out on entering failsafe as configured, beyond the travel.
  Rig rig;
  core::ControllerConfig cfg{};
  cfg.limits.travel_rad = {0.1, 0.2, 0.2, 0.2, 0.05};
  NodeConfig nc;
  nc.failsafe_steps = 5;
  nc.safe_command_rad = {0.5, -0.3, 0.1, 0.0, -32.0};
  ControlNode<float> node(cfg, nc, *rig.fw);
  bool failsafe = false;
  for (std::uint64_t k = 0; k < 10 && !failsafe; ++k) failsafe = node.step(k).status == Status::failsafe;
  ASSERT_TRUE(failsafe) << "no samples: failsafe after failsafe_steps";
  const double expected[5] = {0.1, -0.2, 0.1, 0.0, -0.05};
  int seen = 0;
  for (hal::CanFrame f; rig.sim->receive(f) == Status::ok;) {
    can::ActuatorCommand c;
    std::uint8_t k = 0;
    if (can::decode(f, c, k) != Status::ok) continue;
    ++seen;
    EXPECT_NEAR(c.deflection_rad, expected[c.index], 0.5e-3) << "actuator " << int{c.index};
  }
  EXPECT_EQ(seen, 5);
}

TEST(ControlNode, StaleSamplesHoldAndMalformedFramesAreCounted) {
  Rig rig;
  NodeConfig nc;
  nc.sensor_timeout_steps = 3;
  ControlNode<float> node(core::ControllerConfig{}, nc, *rig.fw);
  rig.send_sample(0.1);
  ASSERT_TRUE(node.poll_bus());
  node.stamp_sample(0);
  EXPECT_EQ(node.step(0).status, Status::ok);
  EXPECT_EQ(node.step(2).status, Status::ok);
  EXPECT_EQ(node.step(4).status, Status::sample_stale) << "a sample older than the timeout is not used";
  // Malformed: bad CRC, wrong length, repeated counter, unknown ID. None completes a sample.
  hal::CanFrame f;
  ASSERT_EQ(can::encode(can::SensorAttitude{0.2, 0.0, 0, false}, rig.ctr, f), Status::ok);
  hal::CanFrame bad = f;
  bad.data[4] ^= 0x10;
  ASSERT_EQ(rig.sim->send(bad), Status::ok);
  bad = f;
  bad.len = 6;
  ASSERT_EQ(rig.sim->send(bad), Status::ok);
  ASSERT_EQ(can::encode(can::SensorAttitude{0.2, 0.0, 0, false}, static_cast<std::uint8_t>(rig.ctr - 1), bad),
            Status::ok);
  ASSERT_EQ(rig.sim->send(bad), Status::ok);
  bad.id = 0x321;
  ASSERT_EQ(rig.sim->send(bad), Status::ok);
  EXPECT_FALSE(node.poll_bus());
  const RejectCounts& r = node.counters().rejects;
  EXPECT_EQ(r.of(Status::bad_crc), 1u);
  EXPECT_EQ(r.of(Status::bad_length), 1u);
  EXPECT_EQ(r.of(Status::bad_counter), 1u);
  EXPECT_EQ(r.of(Status::unknown_id), 1u);
  EXPECT_EQ(r.total(), 4u);
  // A good sample still goes through afterwards.
  rig.send_sample(0.05);
  EXPECT_TRUE(node.poll_bus());
}

/// Every frame of a drain, decoded: per actuator, the command (non-keepalive) and keepalive steps.
struct PerActuator {
  std::array<std::vector<std::uint64_t>, 5> command_at, keepalive_at;
  std::array<double, 5> last_rad{};
};
void collect(Rig& rig, std::uint64_t k, PerActuator& pa) {
  for (hal::CanFrame f; rig.sim->receive(f) == Status::ok;) {
    can::ActuatorCommand c;
    std::uint8_t ctr = 0;
    if (can::decode(f, c, ctr) != Status::ok) continue;
    (c.keepalive ? pa.keepalive_at : pa.command_at)[c.index].push_back(k);
    pa.last_rad[c.index] = c.deflection_rad;
  }
}

/// One step at k on a fresh sample (phi, theta), stamped at k.
template <typename T>
StepOutcome sampled_step(Rig& rig, ControlNode<T>& node, std::uint64_t k, double phi, double theta = 0.0) {
  rig.send_sample(phi, theta);
  EXPECT_TRUE(node.poll_bus()) << k;
  node.stamp_sample(k);
  return node.step(k);
}

/// a_et = g_et = 0: an event whenever tau moves at all, which with the observer running is every step.
core::ControllerConfig every_step_events() {
  core::ControllerConfig cfg{};
  cfg.a_et = 0.0;
  cfg.g_et = 0.0;
  cfg.chi1 = 0.0111;  // chi1 is derived from g_et by default (0 here); keep the paper's value
  return cfg;
}

// deadband_lsb = 8388607 (83.9 rad, the whole 24-bit field: more than any command moves): the first event (k = 0) goes
// to all five, every later event is skipped for every actuator, and each actuator is kept alive on its own schedule:
// with keepalive_steps = 10, at k = 10, 20, ..., 90. Over k = 0..99: 5 command frames, 5 x 9 keepalives, and 5 x
// (events - 1) deadband skips.
TEST(ControlNodeDeadband, AHugeDeadbandLeavesOnlyTheFirstCommandAndKeepalives) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.deadband_lsb = 8388607;
  ControlNode<double> node(every_step_events(), nc, *rig.fw);
  PerActuator pa;
  for (std::uint64_t k = 0; k < 100; ++k) {
    (void)sampled_step(rig, node, k, 0.001);
    collect(rig, k, pa);
  }
  const std::vector<std::uint64_t> keep{10, 20, 30, 40, 50, 60, 70, 80, 90};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(pa.command_at[i], (std::vector<std::uint64_t>{0})) << i;
    EXPECT_EQ(pa.keepalive_at[i], keep) << i;
    EXPECT_EQ(node.counters().command_frames_by_actuator[i], 1u) << i;
    EXPECT_EQ(node.counters().keepalive_frames_by_actuator[i], 9u) << i;
  }
  ASSERT_GT(node.counters().events, 50u) << "the configuration must give events on most steps";
  EXPECT_EQ(node.counters().actuator_frames, 5u);
  EXPECT_EQ(node.counters().deadband_skips, 5 * (node.counters().events - 1));
}

// deadband_lsb = 0 restores "all five on every event": command frames = 5 x events, and no keepalive while
// the events come at least every keepalive_steps.
TEST(ControlNodeDeadband, ZeroDeadbandSendsEveryActuatorOnEveryEvent) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.deadband_lsb = 0;
  ControlNode<double> node(every_step_events(), nc, *rig.fw);
  std::uint64_t events = 0;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const StepOutcome out = sampled_step(rig, node, k, 0.001);
    if (out.event) {
      ++events;
      EXPECT_EQ(out.actuator_mask, 0x1F) << k;
    }
    (void)rig.drain();
  }
  EXPECT_EQ(node.counters().actuator_frames, 5 * events);
  EXPECT_EQ(node.counters().deadband_skips, 0u);
}

// The periodic baseline (trigger disabled): every actuator every step whatever the deadband, so 5 x 50 command
// frames in 50 steps and never a keepalive.
TEST(ControlNodeDeadband, ThePeriodicBaselineSendsEveryActuatorEveryStep) {
  Rig rig;
  core::ControllerConfig cfg{};
  cfg.trigger_enabled = false;
  NodeConfig nc;
  nc.deadband_lsb = 8388607;
  nc.keepalive_steps = 3;
  ControlNode<double> node(cfg, nc, *rig.fw);
  PerActuator pa;
  for (std::uint64_t k = 0; k < 50; ++k) {
    EXPECT_EQ(sampled_step(rig, node, k, 0.001).actuator_mask, 0x1F) << k;
    collect(rig, k, pa);
  }
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(pa.command_at[i].size(), 50u) << i;
    EXPECT_TRUE(pa.keepalive_at[i].empty()) << i;
  }
  EXPECT_EQ(node.counters().actuator_frames, 250u);
}

// A hand-worked sequence on the node's own commands: each step the test quantises the controller's command
// u (round(u / 1e-5 rad), std::lround, not the codec) and applies the rule by hand: on an event, actuator i gets
// a frame when |q_i - q_sent_i| >= D (D = 200 LSB = 2 mrad); otherwise a keepalive when it has been silent for
// keepalive_steps (7). A moving attitude sample (phi ramping 0.2 mrad per step, theta a slower ramp) makes the
// actuators change at different steps. The decoded frames must be exactly those, with the value the rule says
// each actuator holds.
TEST(ControlNodeDeadband, PerActuatorFramesFollowTheRuleStepByStep) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 7;
  nc.deadband_lsb = 200;
  ControlNode<double> node(every_step_events(), nc, *rig.fw);
  std::array<long, 5> q_sent{};
  std::array<std::uint64_t, 5> last_tx{};
  std::array<std::uint64_t, 5> want_cmd{}, want_keep{};
  std::uint64_t skipped = 0;
  bool first = true;
  PerActuator pa;
  for (std::uint64_t k = 0; k < 300; ++k) {
    const StepOutcome out =
        sampled_step(rig, node, k, 2e-4 * static_cast<double>(k % 100), 5e-5 * static_cast<double>(k));
    ASSERT_EQ(out.status, Status::ok);
    std::uint8_t mask = 0;
    for (std::size_t i = 0; i < 5; ++i) {
      const long q = std::lround(node.last_result().u_rad(static_cast<Eigen::Index>(i)) / 1e-5);
      const bool send = out.event && (first || std::labs(q - q_sent[i]) >= 200);
      if (out.event && !send) ++skipped;
      if (send) {
        q_sent[i] = q;
        ++want_cmd[i];
      } else if (k - last_tx[i] >= 7) {
        ++want_keep[i];
      } else {
        continue;
      }
      last_tx[i] = k;
      mask = static_cast<std::uint8_t>(mask | (1U << i));
    }
    if (out.event) first = false;
    EXPECT_EQ(out.actuator_mask, mask) << "k=" << k;
    collect(rig, k, pa);
    for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(pa.last_rad[i], 1e-5 * static_cast<double>(q_sent[i]), 1e-12);
  }
  std::uint64_t total = 0, keep_total = 0;
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(pa.command_at[i].size(), want_cmd[i]) << i;
    EXPECT_EQ(pa.keepalive_at[i].size(), want_keep[i]) << i;
    EXPECT_EQ(node.counters().command_frames_by_actuator[i], want_cmd[i]) << i;
    EXPECT_EQ(node.counters().keepalive_frames_by_actuator[i], want_keep[i]) << i;
    total += want_cmd[i];
    keep_total += want_keep[i];
  }
  EXPECT_EQ(node.counters().deadband_skips, skipped);
  // The sequence must exercise every branch: skips, sends that are not all five, and keepalives.
  EXPECT_GT(skipped, 0u);
  EXPECT_LT(total, 5 * node.counters().events);
  EXPECT_GT(total, 5u);
  EXPECT_GT(keep_total, 0u);
}

// Failsafe stays "the safe command once to all five, then silence", and the first command after recovery goes
// to all five even when the deadband would skip it (the actuators have timed out to neutral meanwhile).
// deadband 8388607, failsafe_steps 5, sensor_timeout 0: samples at k = 0 and k = 20 only.
//   k 0      first event: all five
//   k 1..4   degraded (bad_for 1..4): keepalive_steps 3, so keepalives at k = 3 (all five)
//   k 5      failsafe (bad_for 5): the safe command, all five
//   k 6..19  nothing on the actuator IDs
//   k 20     recovery: all five, not keepalive
TEST(ControlNodeDeadband, FailsafeAndRecoveryAddressAllFive) {
  Rig rig;
  NodeConfig nc;
  nc.keepalive_steps = 3;
  nc.sensor_timeout_steps = 0;
  nc.failsafe_steps = 5;
  nc.deadband_lsb = 8388607;
  nc.safe_command_rad = {0.01, 0.02, 0.03, 0.04, 0.05};
  ControlNode<double> node(every_step_events(), nc, *rig.fw);
  PerActuator pa;
  for (std::uint64_t k = 0; k <= 20; ++k) {
    const StepOutcome out = k == 0 || k == 20 ? sampled_step(rig, node, k, 0.001) : node.step(k);
    if (k == 5) {
      EXPECT_EQ(out.status, Status::failsafe);
      collect(rig, k, pa);
      for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(pa.last_rad[i], nc.safe_command_rad[i], 0.5e-3) << i;
      continue;
    }
    collect(rig, k, pa);
  }
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(pa.command_at[i], (std::vector<std::uint64_t>{0, 5, 20})) << i;
    EXPECT_EQ(pa.keepalive_at[i], (std::vector<std::uint64_t>{3})) << i;
  }
  EXPECT_EQ(node.mode(), Mode::normal);
}

TEST(ControlNodeFd, OneFdFrameIsACompleteSampleWithTheClassicFramesValues) {
  // Two nodes, one fed the three classic frames of each sample, the other the same samples as one
  // SENS_SAMPLE_FD frame: the FD frame carries the same fields at the same resolution, so the two controllers
  // see the same measurements and must put the same frames on the bus, step for step.
  Rig classic, fd;
  const core::ControllerConfig cfg = every_step_events();
  ControlNode<double> a(cfg, NodeConfig{}, *classic.fw);
  ControlNode<double> b(cfg, NodeConfig{}, *fd.fw);
  std::size_t frames = 0;
  for (std::uint64_t k = 0; k < 60; ++k) {
    const double phi = 0.05 * std::sin(0.1 * static_cast<double>(k)) + 1.234567e-3;
    classic.send_sample(phi, -0.5 * phi);
    fd.send_sample_fd(phi, -0.5 * phi);
    ASSERT_TRUE(a.poll_bus()) << k;
    ASSERT_TRUE(b.poll_bus()) << "one FD frame completes the sample, k = " << k;
    a.stamp_sample(k);
    b.stamp_sample(k);
    EXPECT_EQ(a.step(k).status, Status::ok);
    EXPECT_EQ(b.step(k).status, Status::ok);
    const std::vector<hal::CanFrame> fa = classic.drain(), fb = fd.drain();
    ASSERT_EQ(fa.size(), fb.size()) << k;
    for (std::size_t i = 0; i < fa.size(); ++i) {
      EXPECT_EQ(fa[i].id, fb[i].id) << k;
      EXPECT_EQ(fa[i].data, fb[i].data) << k;
      EXPECT_FALSE(fb[i].fd) << "the commands and status stay classic frames";
    }
    frames += fa.size();
  }
  EXPECT_GE(frames, 5u * 60u) << "an event every step: every actuator's command moved";
  EXPECT_EQ(b.counters().samples, 60u);
  EXPECT_EQ(b.counters().rejects.total(), 0u);

  // Rejections on the FD path, each counted under its reason, none a sample: a repeat of the last frame
  // (its counter did not advance), a corrupted CRC, and a classic sensor frame sent in FD format.
  hal::CanFrame f;
  const can::SensorSampleFd m{{0.1, 0.0, 0, false}, {}, {}};
  ASSERT_EQ(can::encode(m, static_cast<std::uint8_t>(fd.ctr - 1), f), Status::ok);
  ASSERT_EQ(fd.sim->send(f), Status::ok);
  ASSERT_EQ(can::encode(m, fd.ctr, f), Status::ok);
  f.data[5] ^= 0x01;
  ASSERT_EQ(fd.sim->send(f), Status::ok);
  ASSERT_EQ(can::encode(can::SensorAttitude{0.1, 0.0, 0, false}, fd.ctr, f), Status::ok);
  f.fd = true;
  ASSERT_EQ(fd.sim->send(f), Status::ok);
  // An FD sample with an angle beyond pi (a broken AHRS): out_of_range.
  const can::SensorSampleFd wild{{0.1, 0.0, 0, false}, {}, {3.5, 0.0, 0.0, false}};
  ASSERT_EQ(can::encode(wild, fd.ctr, f), Status::ok);
  ASSERT_EQ(fd.sim->send(f), Status::ok);
  EXPECT_FALSE(b.poll_bus());
  const RejectCounts& r = b.counters().rejects;
  EXPECT_EQ(r.of(Status::bad_counter), 1u);
  EXPECT_EQ(r.of(Status::bad_crc), 1u);
  EXPECT_EQ(r.of(Status::bad_format), 1u);
  EXPECT_EQ(r.of(Status::out_of_range), 1u);
  EXPECT_EQ(r.total(), 4u);
  EXPECT_EQ(b.counters().samples, 60u);
  fd.send_sample_fd(0.01);
  EXPECT_TRUE(b.poll_bus()) << "the next genuine sample still goes through";
}

TEST(ControlNode, TheReferenceOriginShiftsTheReferenceTimeByWholeSteps) {
  // docs/model.md 5.6: step k follows the reference at (k - origin) dt. The paper's reference 0.1 [0, cos t,
  // sin t] changes by about 1e-4 rad per ms, so a node at steps 500 + n with origin 500 must compute exactly what
  // a node at steps n with origin 0 computes from the same samples, and a node at steps 500 + n with origin 0
  // (the reference half a second on) something else.
  Rig ra, rb, rc;
  core::ControllerConfig cfg{};
  ControlNode<double> a(cfg, NodeConfig{}, *ra.fw), b(cfg, NodeConfig{}, *rb.fw), c(cfg, NodeConfig{}, *rc.fw);
  b.set_reference_origin(500);
  double max_diff_c = 0.0;
  for (std::uint64_t n = 0; n < 50; ++n) {
    const double phi = 0.01 * std::sin(0.1 * static_cast<double>(n));
    for (Rig* r : {&ra, &rb, &rc}) r->send_sample(phi, 0.05);
    ASSERT_TRUE(a.poll_bus() && b.poll_bus() && c.poll_bus());
    a.stamp_sample(n);
    b.stamp_sample(500 + n);
    c.stamp_sample(500 + n);
    (void)a.step(n);
    (void)b.step(500 + n);
    (void)c.step(500 + n);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(a.last_result().tau(i), b.last_result().tau(i)) << "step " << n << " axis " << i;
      max_diff_c = std::max(max_diff_c, std::abs(a.last_result().tau(i) - c.last_result().tau(i)));
    }
  }
  EXPECT_GT(max_diff_c, 1e-3) << "the origin must matter: 0.5 s later the reference is elsewhere";
}

// ---------------------------------------------------------------------------------------------------------------
// Spoofing. A SocketCAN socket (like InProcessBus) never receives its own frames, so whatever arrives on the
// firmware's own IDs was sent by someone else. The bench: no event after the first (g_et huge), keepalive 10
// steps, status every 25 steps. A forger sends one CRC-valid ACT_CMD_FIN2 (+0.30 rad, counter 7) at step 33
// and one FC_STATUS at step 60: each is counted as spoofed and nothing else, FC_STATUS's intrusion bit is set
// in the next status frame (raised at once, step 33 and step 60, being the first after a clean status frame)
// and clear again in the periodic frame after a clean period.
struct SpoofRun {
  std::vector<std::pair<std::uint64_t, can::FirmwareStatus>> status;  ///< step, decoded status frame
  std::vector<std::uint64_t> fin2_at;  ///< steps at which the firmware sent fin 2 a frame
  std::vector<double> fin2_rad;        ///< and the deflection each carried
  NodeCounters counters;
};
SpoofRun spoof_run(SpoofResponse response) {
  Rig rig;
  core::ControllerConfig cfg{};
  cfg.g_et = 1e9;
  cfg.chi1 = 0.0111;
  NodeConfig nc;
  nc.keepalive_steps = 10;
  nc.status_steps = 25;
  nc.spoof_response = response;
  ControlNode<double> node(cfg, nc, *rig.fw);
  SpoofRun run;
  for (std::uint64_t k = 0; k < 100; ++k) {
    rig.send_sample(0.001);
    hal::CanFrame forged;
    if (k == 33) {
      EXPECT_EQ(can::encode(can::ActuatorCommand{2, 0.30, false}, 7, forged), Status::ok);
      EXPECT_EQ(rig.sim->send(forged), Status::ok);
    }
    if (k == 60) {
      EXPECT_EQ(can::encode(can::FirmwareStatus{}, 3, forged), Status::ok);
      EXPECT_EQ(rig.sim->send(forged), Status::ok);
    }
    EXPECT_TRUE(node.poll_bus()) << k;
    node.stamp_sample(k);
    EXPECT_EQ(node.step(k).status, Status::ok) << k;
    for (const hal::CanFrame& f : rig.drain()) {
      std::uint8_t c = 0;
      can::FirmwareStatus st;
      if (f.id == can::kFirmwareStatusId && can::decode(f, st, c) == Status::ok) run.status.emplace_back(k, st);
      can::ActuatorCommand cmd;
      if (f.id == can::kActuatorBaseId + 2 && can::decode(f, cmd, c) == Status::ok) {
        run.fin2_at.push_back(k);
        run.fin2_rad.push_back(cmd.deflection_rad);
      }
    }
  }
  run.counters = node.counters();
  return run;
}

TEST(ControlNodeSpoofing, AFrameOnAnOwnIdIsCountedAndRaisesTheIntrusionFlag) {
  const SpoofRun run = spoof_run(SpoofResponse::alarm);
  EXPECT_EQ(run.counters.rejects.of(Status::spoofed), 2u);
  EXPECT_EQ(run.counters.rejects.total(), 2u) << "counted under spoofed only";
  EXPECT_EQ(run.counters.spoofed_by_actuator, (std::array<std::uint64_t, 5>{0, 0, 1, 0, 0}));
  EXPECT_EQ(run.counters.samples, 100u) << "the samples are untouched";
  // Periodic frames at 0, 25, 50, 75; raised ones at 33 and 60.
  std::vector<std::uint64_t> at;
  for (const auto& [k, st] : run.status) at.push_back(k);
  EXPECT_EQ(at, (std::vector<std::uint64_t>{0, 25, 33, 50, 60, 75}));
  for (const auto& [k, st] : run.status) {
    const bool flagged = (st.mode & can::kModeIntrusion) != 0;
    EXPECT_EQ(flagged, k == 33 || k == 60) << "status frame at step " << k;
    EXPECT_EQ(st.rx_rejected, k < 33 ? 0u : (k < 60 ? 1u : 2u)) << "status frame at step " << k;
  }
  // alarm: fin 2 hears only its schedule (the first command, keepalives every 10 steps).
  EXPECT_EQ(run.fin2_at, (std::vector<std::uint64_t>{0, 10, 20, 30, 40, 50, 60, 70, 80, 90}));
  EXPECT_EQ(run.counters.spoof_reasserts, 0u);
}

TEST(ControlNodeSpoofing, ReassertRepeatsTheSpoofedActuatorsCommandAtTheNextStep) {
  const SpoofRun run = spoof_run(SpoofResponse::reassert);
  // The forged frame arrives before step 33's poll: step 33 repeats fin 2's command in force, off its
  // keepalive schedule, which then restarts from 33 (43, 53, ...). The FC_STATUS forgery touches no actuator.
  EXPECT_EQ(run.fin2_at, (std::vector<std::uint64_t>{0, 10, 20, 30, 33, 43, 53, 63, 73, 83, 93}));
  EXPECT_EQ(run.counters.spoof_reasserts, 1u);
  EXPECT_EQ(run.counters.rejects.of(Status::spoofed), 2u);
  // Every frame to fin 2 is the firmware's command in force (one event, at t = 0), never the forged 0.30 rad.
  for (const double u : run.fin2_rad) EXPECT_EQ(u, run.fin2_rad.front());
  EXPECT_NE(run.fin2_rad.front(), 0.30);
}

// A flood: 100 frames of an unknown ID queued ahead of a complete sample. One poll_bus() takes kPollBudget (64)
// of them, counts the budget hit and leaves the rest queued; the next takes the other 36 and the sample's 3
// frames (39 < 64: no hit) and reports the sample.
TEST(ControlNodeFlood, PollBusTakesAtMostItsBudgetPerCall) {
  Rig rig;
  ControlNode<double> node(core::ControllerConfig{}, NodeConfig{}, *rig.fw);
  hal::CanFrame junk;
  junk.id = 0x321;
  junk.len = 8;
  for (int i = 0; i < 100; ++i) ASSERT_EQ(rig.sim->send(junk), Status::ok);
  rig.send_sample(0.01);
  EXPECT_FALSE(node.poll_bus());
  EXPECT_EQ(rig.fw->pending(), 100u + 3u - kPollBudget);
  EXPECT_EQ(node.counters().poll_budget_hits, 1u);
  EXPECT_EQ(node.counters().rejects.of(Status::unknown_id), kPollBudget);
  EXPECT_TRUE(node.poll_bus());
  EXPECT_EQ(rig.fw->pending(), 0u);
  EXPECT_EQ(node.counters().poll_budget_hits, 1u);
  EXPECT_EQ(node.counters().rejects.of(Status::unknown_id), 100u);
  EXPECT_EQ(node.counters().samples, 1u);
}

}  // namespace
}  // namespace svfc::app
