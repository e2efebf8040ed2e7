// SPDX-License-Identifier: BSD-3-Clause
// The firmware application layer over an in-process bus: triggered commands only, bounded silence
// (keepalive), status frames, sample assembly and rejection of malformed frames.
#include <gtest/gtest.h>

#include <cmath>

#include "svfc/app/control_node.hpp"
#include "svfc/hal/inprocess_bus.hpp"

namespace svfc::app {
namespace {

namespace can = hal::can;

struct Rig {
  hal::InProcessMedium medium;
  hal::InProcessBus* fw = medium.attach();
  hal::InProcessBus* sim = medium.attach();
  std::uint8_t ctr = 0;

  void send_sample(double phi, double theta = 0.0) {
    hal::CanFrame f;
    ASSERT_EQ(can::encode(can::SensorAttitude{phi, theta, 0.0, false}, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ASSERT_EQ(can::encode(can::SensorRates{0.0, 0.0, 0.0, false}, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ASSERT_EQ(can::encode(can::SensorVelocity{0.0, 0.0, ctr, false}, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ctr = static_cast<std::uint8_t>((ctr + 1) & 0x0F);
  }
  struct Seen {
    int commands = 0, keepalives = 0, status = 0;
  };
  Seen drain() {
    Seen s;
    for (hal::CanFrame f; sim->receive(f) == Status::ok;) {
      can::ActuatorCommand c;
      std::uint8_t k = 0;
      if (can::decode(f, c, k) == Status::ok) (c.keepalive ? s.keepalives : s.commands)++;
      can::FirmwareStatus st;
      if (can::decode(f, st, k) == Status::ok) ++s.status;
    }
    return s;
  }
};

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
    rig.send_sample(0.001);  // small error: the commands stay inside the frame's +-32.767 rad
    ASSERT_TRUE(node.poll_bus()) << k;
    node.stamp_sample(k);
    const StepOutcome out = node.step(k);
    EXPECT_EQ(out.status, Status::ok);
    const Rig::Seen s = rig.drain();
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
  ASSERT_EQ(can::encode(can::SensorAttitude{0.2, 0.0, 0.0, false}, rig.ctr, f), Status::ok);
  hal::CanFrame bad = f;
  bad.data[4] ^= 0x10;
  ASSERT_EQ(rig.sim->send(bad), Status::ok);
  bad = f;
  bad.len = 6;
  ASSERT_EQ(rig.sim->send(bad), Status::ok);
  ASSERT_EQ(can::encode(can::SensorAttitude{0.2, 0.0, 0.0, false}, static_cast<std::uint8_t>(rig.ctr - 1), bad),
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

}  // namespace
}  // namespace svfc::app
