// SPDX-License-Identifier: BSD-3-Clause
// Failed actuators (docs/model.md 4.2 "Failed actuators" and 5.8): the prioritized allocation around a failed
// column against allocations worked by hand on the crafted matrix of allocation_test.cpp; the controller
// holding a failed actuator where it stopped; ControlNode's detection step by step (indices worked out in the
// comments from NodeConfig) and FC_STATUS's ActuatorFailed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "node_rig.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/core/control_allocation.hpp"
#include "svfc/core/controller.hpp"

namespace svfc::app {
namespace {

namespace can = hal::can;
using core::Axis;
using E45 = Eigen::Matrix<double, 4, 5>;
using V4 = core::Vec4<double>;
using V5 = core::Vec5<double>;
using Rig = test::NodeRig;
using test::step_with_sample;

/// allocation_test.cpp's crafted matrix (orthogonal rows; columns cavitator, fins 1-4):
///   roll  ( 0,  1, 1, 1,  1)
///   pitch ( 1,  0, 1, 0, -1)
///   yaw   ( 0, -1, 0, 1,  0)
///   heave ( 2,  0,-1, 0,  1)
E45 crafted() {
  E45 e;
  e << 0, 1, 1, 1, 1, 1, 0, 1, 0, -1, 0, -1, 0, 1, 0, 2, 0, -1, 0, 1;
  return e;
}
constexpr std::array<double, 5> kTravel{0.52359877559829887, 1.0, 1.0, 1.0, 1.0};
constexpr std::array<Axis, 4> kPitchFirst{Axis::pitch, Axis::heave, Axis::roll, Axis::yaw};

// The cavitator fails at effective input 0.2. Without its column the heave row (0, 0, -1, 0, 1) is minus the
// pitch row (0, 0, 1, 0, -1): pitch (first) is admitted, heave (second) is not, roll and yaw are (their rows
// stay orthogonal to pitch and each other): served = roll | pitch | yaw = 0b0111. Column j of the inverse is
// row j / |row j|^2: roll (0, 1/4, 1/4, 1/4, 1/4), pitch (0, 0, 1/2, 0, -1/2), yaw (0, -1/2, 0, 1/2, 0).
// The cavitator's own effect E (0.2, 0, 0, 0, 0) = (0, 0.2, 0, 0.4) comes off the demand (roll 0.4, pitch 0.6,
// yaw 0.2, heave 0.5): (0.4, 0.4, 0.2, -):
//   pitch 0.4 x (0, 0, 1/2, 0, -1/2) -> u = (0.2, 0, 0.2, 0, -0.2);
//   roll  0.4 x 1/4 = 0.1 per fin    -> u = (0.2, 0.1, 0.3, 0.1, -0.1);
//   yaw   0.2 x (0, -1/2, 0, 1/2, 0) -> u = (0.2, 0, 0.3, 0.2, -0.1).
// Check: E u = (0.4, 0.6, 0.2, 0.0): roll, pitch and yaw in full, heave 0 of 0.5 (achieved 0).
TEST(PrioritizedAllocationFailed, ACavitatorOutDropsTheAxisThatWasOnlyItsToMove) {
  core::PrioritizedAllocation<double> a(crafted(), true, kTravel, kPitchFirst, false);
  EXPECT_EQ(a.fail(0b00001, V5(0.2, 0.0, 0.0, 0.0, 0.0)), 0b0111);
  EXPECT_EQ(a.failed(), 0b00001);
  const core::Allocation<double> r = a.allocate(V4(0.4, 0.6, 0.2, 0.5));
  EXPECT_LT((r.u - V5(0.2, 0.0, 0.3, 0.2, -0.1)).cwiseAbs().maxCoeff(), 1e-15) << r.u.transpose();
  EXPECT_EQ(r.u(0), 0.2) << "a failed actuator stays exactly where it is";
  EXPECT_EQ(r.achieved, V4(1.0, 1.0, 1.0, 0.0));
  EXPECT_LT((crafted() * r.u - V4(0.4, 0.6, 0.2, 0.0)).cwiseAbs().maxCoeff(), 1e-15);
}

// Heave before pitch in the priority: now heave is admitted and pitch (its negative) is not.
TEST(PrioritizedAllocationFailed, ThePriorityDecidesWhichOfTwoDependentAxesStays) {
  core::PrioritizedAllocation<double> a(crafted(), true, kTravel, {Axis::heave, Axis::pitch, Axis::roll, Axis::yaw},
                                        false);
  EXPECT_EQ(a.fail(0b00001, V5::Zero()), 0b1101);
}

// Fin 2 fails at 0.3: the other four columns (cavitator, fins 1, 3, 4) still span all four rows (heave - 2 pitch
// = (0, 0, 0, 0, 3) on the free columns, independent of roll and yaw), so every axis is served, and E u equals
// the demand with u_2 = 0.3 (fin 2's effect (0.3, 0.3, 0, -0.3) is part of E u).
TEST(PrioritizedAllocationFailed, AFinOutLeavesEveryAxisWhenTheOthersSpanThem) {
  core::PrioritizedAllocation<double> a(crafted(), true, kTravel, kPitchFirst, false);
  EXPECT_EQ(a.fail(0b00100, V5(0.0, 0.0, 0.3, 0.0, 0.0)), 0b1111);
  const V4 demand(0.2, -0.1, 0.05, 0.1);
  const core::Allocation<double> r = a.allocate(demand);
  EXPECT_EQ(r.u(2), 0.3);
  EXPECT_EQ(r.achieved, V4::Ones());
  EXPECT_LT((crafted() * r.u - demand).cwiseAbs().maxCoeff(), 1e-15) << (crafted() * r.u).transpose();
}

// fail(0) restores the nominal allocation: the same bits as an allocator that never failed.
TEST(PrioritizedAllocationFailed, NoFailureIsTheNominalAllocation) {
  core::PrioritizedAllocation<double> a(crafted(), true, kTravel, kPitchFirst, true);
  const core::PrioritizedAllocation<double> nominal(crafted(), true, kTravel, kPitchFirst, true);
  (void)a.fail(0b00001, V5(0.2, 0.0, 0.0, 0.0, 0.0));
  EXPECT_EQ(a.fail(0, V5::Zero()), 0b1111);
  for (const V4& d : {V4(0.4, 0.6, 0.2, 0.5), V4(3.0, 1.2, 1.0, 0.6)}) {
    const core::Allocation<double> x = a.allocate(d), y = nominal.allocate(d);
    EXPECT_EQ(x.u, y.u);
    EXPECT_EQ(x.achieved, y.achieved);
    EXPECT_EQ(x.saturated, y.saturated);
  }
}

// A failed actuator's column stays out of the redistribution too. Three rows, fin 1 failed at 0: roll 6 is more
// than fins 2-4 can give (their travel of 1 rad each gives at most 3 through the roll row), so some of them
// reach travel and the unmet part is redistributed over the columns left; fin 1 is not at travel (it is at 0),
// so without its failure it would be one of them. It stays at 0, and nothing leaves travel.
TEST(PrioritizedAllocationFailed, RedistributionLeavesAFailedActuatorAlone) {
  core::PrioritizedAllocation<double> a(crafted(), false, kTravel, {Axis::roll, Axis::pitch, Axis::yaw, Axis::heave},
                                        true);
  EXPECT_EQ(a.fail(0b00010, V5::Zero()), 0b0111);
  const core::Allocation<double> r = a.allocate(V4(6.0, 0.0, 0.0, 0.0));
  EXPECT_EQ(r.u(1), 0.0);
  EXPECT_LT(r.achieved(0), 1.0);
  EXPECT_NE(r.saturated, 0);
  for (int i = 0; i < 5; ++i) EXPECT_LE(std::abs(r.u(i)), a.limits()(i) * (1.0 + 1e-15)) << i;
  // The same demand without the failure does use fin 1.
  const core::PrioritizedAllocation<double> nominal(crafted(), false, kTravel,
                                                    {Axis::roll, Axis::pitch, Axis::yaw, Axis::heave}, true);
  EXPECT_NE(nominal.allocate(V4(6.0, 0.0, 0.0, 0.0)).u(1), 0.0);
}

core::ControllerConfig constrained_config() {
  core::ControllerConfig cfg{};
  cfg.allocation = core::AllocationMode::constrained;
  cfg.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
  return cfg;
}

TEST(ControllerFailedActuators, TheExactAllocationHasNothingToFlyAround) {
  core::Controller<double> c(core::ControllerConfig{});
  EXPECT_FALSE(c.reconfigurable());
  EXPECT_EQ(c.fail_actuators(0b00001, V5::Zero()), 0);
  EXPECT_EQ(c.failed_actuators(), 0);
}

// The cavitator stopped at 0.05 rad: its command is that position (asin(sin(0.05)) to rounding), every step,
// whatever the law asks, and the servo model the observer sees stays there too.
TEST(ControllerFailedActuators, AFailedActuatorIsCommandedWhereItStopped) {
  core::Controller<double> c(constrained_config());
  ASSERT_TRUE(c.reconfigurable());
  EXPECT_EQ(c.fail_actuators(0b00001, V5(0.05, 0.0, 0.0, 0.0, 0.0)), 0b0111) << "without heave: roll, pitch, yaw";
  EXPECT_EQ(c.failed_actuators(), 0b00001);
  core::Measurement<double> m;
  core::Reference<double> ref;
  for (int k = 0; k < 20; ++k) {
    m.euler_rad = core::Vec3<double>(0.01, -0.02, 0.005);  // an error for the law to act on
    const core::StepResult<double>& r = c.step(m, ref);
    ASSERT_EQ(r.status, Status::ok);
    EXPECT_NEAR(r.u_demand_rad(0), 0.05, 1e-15) << k;
    EXPECT_NEAR(c.expected_deflection_rad()(0), 0.05, 1e-15) << k;
  }
}

/// A node on the constrained allocation, reports from every actuator at every step, detection after 5 steps.
struct FailureBench {
  Rig rig;
  NodeConfig nc = [] {
    NodeConfig n;
    n.fault.steps = 5;
    n.fault.away_rad = 0.01;
    n.status_steps = 4;
    return n;
  }();
  ControlNode<double> node{constrained_config(), nc, *rig.fw};

  /// A step with a sample and a report of each actuator in `reporting` (bit i) at `position` (or where the
  /// controller expects it: a healthy actuator).
  StepOutcome step(std::uint64_t k, std::uint8_t reporting, int stuck = -1, double position = 0.0) {
    for (std::uint8_t i = 0; i < 5; ++i) {
      if (((static_cast<unsigned>(reporting) >> i) & 1U) == 0U) continue;
      const double at = static_cast<int>(i) == stuck ? position : node.controller().expected_deflection_rad()(i);
      rig.send_feedback(i, at);
    }
    return step_with_sample(node, rig, k);
  }
  /// The ActuatorFailed code of the last FC_STATUS frame sent since the last call (-1: none sent).
  int last_failed_code() {
    int code = -1;
    for (const hal::CanFrame& f : rig.drain()) {
      can::FirmwareStatus st;
      std::uint8_t c = 0;
      if (f.id == can::kFirmwareStatusId && can::decode(f, st, c) == Status::ok) code = st.failed_actuator;
    }
    return code;
  }
};

// Fin 1's reports stop after k = 3 (last report step 3); the others report on. It is silent for k - 3 steps:
// at k = 8, 8 - 3 = 5 >= 5, it is declared failed, not at k = 7. FC_STATUS (every 4 steps: k = 0, 4, 8) at k = 8
// carries ActuatorFailed = 1 + 1 = 2 (fin1).
TEST(ControlNodeFailedActuators, ASilentActuatorFailsAfterTheFaultTime) {
  FailureBench b;
  ASSERT_EQ(b.node.config_status(), Status::ok);
  for (std::uint64_t k = 0; k <= 10; ++k) {
    (void)b.step(k, k <= 3 ? 0b11111 : 0b11101);
    EXPECT_EQ(b.node.actuator_failures().failed, k < 8 ? 0 : 0b00010) << k;
    const int code = b.last_failed_code();
    if (k == 4) {
      EXPECT_EQ(code, 0);
    }
    if (k == 8) {
      EXPECT_EQ(code, 2);
    }
  }
  EXPECT_EQ(b.node.actuator_failures().silent, 1u);
  EXPECT_EQ(b.node.actuator_failures().stuck, 0u);
  EXPECT_EQ(b.node.controller().failed_actuators(), 0b00010);
}

// A failure between two status frames raises one at once: fin 1 silent after k = 2 fails at k = 7 (7 - 2 = 5),
// between the periodic frames of k = 4 and 8, and k = 7 sends one carrying it; k = 8 sends the periodic one.
TEST(ControlNodeFailedActuators, AFailureRaisesAStatusFrameAtOnce) {
  FailureBench b;
  std::vector<std::uint64_t> status_at;
  for (std::uint64_t k = 0; k <= 9; ++k) {
    (void)b.step(k, k <= 2 ? 0b11111 : 0b11101);
    const int code = b.last_failed_code();
    if (code >= 0) status_at.push_back(k);
    if (k == 7) {
      EXPECT_EQ(code, 2);
    }
  }
  EXPECT_EQ(status_at, (std::vector<std::uint64_t>{0, 4, 7, 8}));
}

// Every actuator silent at once (the bus, or this node's receiver) fails none of them.
TEST(ControlNodeFailedActuators, EveryActuatorSilentAtOnceIsTheBusNotTheActuators) {
  FailureBench b;
  for (std::uint64_t k = 0; k <= 20; ++k) (void)b.step(k, k <= 3 ? 0b11111 : 0);
  EXPECT_EQ(b.node.actuator_failures().failed, 0);
  EXPECT_EQ(b.node.controller().failed_actuators(), 0);
}

// An actuator that has never reported is not watched for silence (a node without reports).
TEST(ControlNodeFailedActuators, AnActuatorThatNeverReportedIsNotSilent) {
  FailureBench b;
  for (std::uint64_t k = 0; k <= 20; ++k) (void)b.step(k, 0b11110);
  EXPECT_EQ(b.node.actuator_failures().failed, 0);
}

// The cavitator reports 0.2 rad from k = 2 while the controller expects it near 0 (more than 0.01 away): away
// since k = 2, failed at k = 7 (7 - 2 = 5), at its reported position, which the controller then commands. A
// report back within 0.01 before the fault time (k = 12 to 14 away, 15 back) restarts the count: fin 3 is never
// failed.
TEST(ControlNodeFailedActuators, AnActuatorAwayFromWhereItShouldBeFailsWhereItIs) {
  FailureBench b;
  for (std::uint64_t k = 0; k <= 9; ++k) {
    (void)b.step(k, 0b11111, k >= 2 ? 0 : -1, 0.2);
    EXPECT_EQ(b.node.actuator_failures().failed, k < 7 ? 0 : 0b00001) << k;
  }
  EXPECT_EQ(b.node.actuator_failures().stuck, 1u);
  EXPECT_NEAR(b.node.controller().expected_deflection_rad()(0), 0.2, 1e-15);
  EXPECT_NEAR(b.node.last_result().u_demand_rad(0), 0.2, 1e-15);
  for (std::uint64_t k = 10; k <= 25; ++k) {
    const double off = b.node.controller().expected_deflection_rad()(3) + 0.05;
    (void)b.step(k, 0b11111, k >= 12 && k <= 14 ? 3 : -1, off);
  }
  EXPECT_EQ(b.node.actuator_failures().failed, 0b00001);
}

// A surface that moves is not stuck, however far from the servo model: fin 4 reports 0.1 rad away and moving
// by 0.003 rad a step (more than a quarter of 0.01 rad), so each report starts the count again; once it stops
// (k = 20 on, still 0.1 rad away), it fails after 5 steps: at k = 25.
TEST(ControlNodeFailedActuators, ASlowServoThatMovesIsNotStuck) {
  FailureBench b;
  for (std::uint64_t k = 0; k <= 26; ++k) {
    const double at = 0.1 + 0.003 * static_cast<double>(k < 20 ? k : 20);
    (void)b.step(k, 0b11111, 4, at);
    EXPECT_EQ(b.node.actuator_failures().failed, k < 25 ? 0 : 0b10000) << k;
  }
}

// A configuration the detection cannot serve is refused: the exact allocation, a non-positive threshold.
TEST(ControlNodeFailedActuators, AConfigurationWithoutAWayAroundIsRefused) {
  Rig rig;
  NodeConfig nc;
  nc.fault.steps = 5;
  const ControlNode<double> exact(core::ControllerConfig{}, nc, *rig.fw);
  EXPECT_EQ(exact.config_status(), Status::invalid_config);
  nc.fault.away_rad = 0.0;
  const ControlNode<double> zero(constrained_config(), nc, *rig.fw);
  EXPECT_EQ(zero.config_status(), Status::invalid_config);
  nc.fault.steps = 0;
  const ControlNode<double> off(core::ControllerConfig{}, nc, *rig.fw);
  EXPECT_EQ(off.config_status(), Status::ok) << "off: nothing to serve";
}

TEST(FailedActuatorCode, OneActuatorIsItsIndexPlusOneSeveralAreSeven) {
  EXPECT_EQ(can::failed_actuator_code(0), can::kNoFailedActuator);
  for (std::uint8_t i = 0; i < 5; ++i) EXPECT_EQ(can::failed_actuator_code(static_cast<std::uint8_t>(1U << i)), 1 + i);
  EXPECT_EQ(can::failed_actuator_code(0b00011), can::kSeveralFailedActuators);
  EXPECT_EQ(can::failed_actuator_code(0b10000 | 0b100000), 5) << "bits above the five actuators are ignored";
}

}  // namespace
}  // namespace svfc::app
