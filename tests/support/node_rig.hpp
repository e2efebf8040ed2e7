// SPDX-License-Identifier: BSD-3-Clause
// The bench the ControlNode tests share: an in-process medium with the firmware's bus and the simulator's,
// the emulated sensor node's complete samples (three frames with one alive counter, or one CAN FD frame), the actuator
// nodes' position reports (each actuator's own counter), the frames the firmware sent, and one node step on a
// fresh sample. Header-only.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "svfc/app/control_node.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/inprocess_bus.hpp"

namespace svfc::test {

struct NodeRig {
  hal::InProcessMedium medium;
  hal::InProcessBus* fw = medium.attach();
  hal::InProcessBus* sim = medium.attach();
  std::uint8_t ctr = 0;
  std::uint8_t fb_ctr[5]{};

  /// One complete sample: attitude (phi, theta), zero rates, zero psi and body velocity.
  void send_sample(double phi, double theta = 0.0) {
    namespace can = hal::can;
    hal::CanFrame f;
    ASSERT_EQ(can::encode(can::SensorAttitude{phi, theta, ctr, false}, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ASSERT_EQ(can::encode(can::SensorRates{0.0, 0.0, 0.0, false}, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ASSERT_EQ(can::encode(can::SensorPsiVelocity{0.0, 0.0, 0.0, false}, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ctr = static_cast<std::uint8_t>((ctr + 1) & 0x0F);
  }
  /// The same sample as send_sample() as one SENS_SAMPLE_FD frame (CAN FD), with the same counter sequence.
  void send_sample_fd(double phi, double theta = 0.0) {
    namespace can = hal::can;
    hal::CanFrame f;
    const can::SensorSampleFd m{{phi, theta, ctr, false}, {0.0, 0.0, 0.0, false}, {0.0, 0.0, 0.0, false}};
    ASSERT_EQ(can::encode(m, ctr, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    ctr = static_cast<std::uint8_t>((ctr + 1) & 0x0F);
  }
  /// A position report of actuator i (its own alive counter, +1 per report unless `counter` is given).
  void send_feedback(std::uint8_t i, double deflection_rad, bool timed_out = false, int counter = -1) {
    namespace can = hal::can;
    hal::CanFrame f;
    const std::uint8_t c = counter < 0 ? fb_ctr[i] : static_cast<std::uint8_t>(counter);
    ASSERT_EQ(can::encode(can::ActuatorFeedback{i, deflection_rad, false, timed_out}, c, f), Status::ok);
    ASSERT_EQ(sim->send(f), Status::ok);
    if (counter < 0) fb_ctr[i] = static_cast<std::uint8_t>((fb_ctr[i] + 1) & 0x0F);
  }
  /// Every frame the firmware has put on the bus since the last call, in order.
  std::vector<hal::CanFrame> drain() {
    std::vector<hal::CanFrame> out;
    for (hal::CanFrame f; sim->receive(f) == Status::ok;) out.push_back(f);
    return out;
  }
};

/// One step of `node` with a fresh sample (phi) sent on `rig` and stamped at k.
inline app::StepOutcome step_with_sample(app::ControlNode<double>& node, NodeRig& rig, std::uint64_t k,
                                         double phi = 0.001) {
  rig.send_sample(phi);
  EXPECT_TRUE(node.poll_bus()) << k;
  node.stamp_sample(k);
  return node.step(k);
}

}  // namespace svfc::test
