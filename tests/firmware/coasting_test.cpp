// SPDX-License-Identifier: BSD-3-Clause
// Coasting (docs/model.md 5.3, docs/reliability.md 6): a step without a new sample flown on the controller's
// own prediction. Controller::coast() against the kinematics worked by hand; ControlNode's mode machine with
// coasting step by step (indices worked out in the comments from NodeConfig); FC_STATUS's bits while coasting;
// and that coasting changes nothing while every step has its sample.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "node_rig.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/core/controller.hpp"

namespace svfc::app {
namespace {

namespace can = hal::can;
using Rig = test::NodeRig;

TEST(ControllerCoast, BeforeAnyAcceptedStepItOnlyHolds) {
  core::Controller<double> c(core::ControllerConfig{});
  const core::StepResult<double>& r = c.coast(core::Reference<double>{});
  EXPECT_EQ(r.status, Status::sample_stale);
  EXPECT_FALSE(r.send);
  EXPECT_FALSE(r.event);
  EXPECT_EQ(r.u_rad, core::Vec5<double>::Zero());
}

// A vehicle rolling at p0 with phi = theta = psi = 0, v = w = q = r = 0 and a reference that it follows
// exactly (x1d = its attitude, x1d' = (p0, 0, 0), x1d'' = 0): e1 = e2 = 0 and F = 0 (H = I at theta = 0, the
// rows of dH/dt multiply q and r, which are 0; no planing and no gyroscopic term at this state), so tau = 0,
// u = 0 and the observer's z2 stays 0 (its error is 0). Over one period without a sample the model then gives
// phi' = p0 with p' = 0 (no moment at u = 0), theta' = psi' = 0 (q = r = 0): the prediction is
// phi = p0 dt, theta = psi = 0. Against the reference (p0 dt, 0, 0) the coast step's e1 is 0 to rounding
// (v grows by g sin(phi) dt^2 / 2 ~ 1e-10 m/s, below any planing). The reaching law's switching term is the
// boundary layer: the paper's chi3 sgn(S) would act on the rounding of S = 0 (about 1e-18) with its whole gain.
TEST(ControllerCoast, ARollingVehicleCoastsByItsRollRateTimesThePeriod) {
  core::ControllerConfig cfg{};
  cfg.switching = core::SwitchingTerm::boundary_layer;
  core::Controller<double> c(cfg);
  const double p0 = 0.2, dt = cfg.dt_s;
  core::Measurement<double> m;
  m.omega_body_rad_s = core::Vec3<double>(p0, 0.0, 0.0);
  core::Reference<double> ref;
  ref.x1d_dot_rad_s = core::Vec3<double>(p0, 0.0, 0.0);
  const core::StepResult<double> first = c.step(m, ref);
  ASSERT_EQ(first.status, Status::ok);
  EXPECT_LT(first.tau.cwiseAbs().maxCoeff(), 1e-12);
  ref.x1d_rad = core::Vec3<double>(p0 * dt, 0.0, 0.0);
  const core::StepResult<double>& r = c.coast(ref);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_NEAR(r.e1_rad.x(), 0.0, 1e-12);
  EXPECT_NEAR(r.e1_rad.y(), 0.0, 1e-12);
  EXPECT_NEAR(r.e1_rad.z(), 0.0, 1e-12);
  // A second period integrates from the first prediction: phi = 2 p0 dt; three periods at once, phi = 5 p0 dt.
  ref.x1d_rad = core::Vec3<double>(2.0 * p0 * dt, 0.0, 0.0);
  EXPECT_NEAR(c.coast(ref).e1_rad.x(), 0.0, 1e-12);
  ref.x1d_rad = core::Vec3<double>(5.0 * p0 * dt, 0.0, 0.0);
  EXPECT_NEAR(c.coast(ref, 3).e1_rad.x(), 0.0, 1e-12);
}

using test::step_with_sample;

// coast_steps = 10, failsafe_steps = 5, sensor_timeout_steps = 3, keepalive_steps = 4, status_steps = 8,
// samples at k = 0..3 only:
//   k 0..6    normal (k 4..6 re-use the sample of k = 3: 6 - 3 = 3 <= 3)
//   k 7..13   coasting: the sample (k = 3) older than 3 steps and at most 10 (13 - 3 = 10); the controller
//             steps on its prediction (status ok inside, sample_stale outside); failsafe waits (bad_for = k - 6
//             reaches 5 at k = 11, but a coasting step is not a bad one)
//   k 14      14 - 3 = 11 > 10: no coasting; bad_for = 14 - 6 = 8 >= 5: failsafe at once, the safe command to
//             all five
TEST(ControlNodeCoasting, CoastsForCoastStepsThenFailsafe) {
  Rig rig;
  NodeConfig nc;
  nc.sensor_timeout_steps = 3;
  nc.failsafe_steps = 5;
  nc.coast_steps = 10;
  nc.keepalive_steps = 4;
  nc.status_steps = 8;
  ControlNode<double> node(core::ControllerConfig{}, nc, *rig.fw);
  std::vector<Mode> modes;
  std::vector<std::uint64_t> status_at;
  for (std::uint64_t k = 0; k <= 16; ++k) {
    const StepOutcome out = k <= 3 ? step_with_sample(node, rig, k) : node.step(k);
    modes.push_back(out.mode);
    if (k >= 7 && k <= 13) {
      EXPECT_EQ(out.status, Status::sample_stale) << k;
      EXPECT_EQ(node.last_result().status, Status::ok) << "the controller accepted its prediction, k=" << k;
    }
    if (k == 14) {
      EXPECT_EQ(out.status, Status::failsafe);
      EXPECT_EQ(out.actuator_frames, 5);
    }
    for (const hal::CanFrame& f : rig.drain()) {
      can::FirmwareStatus st;
      std::uint8_t c = 0;
      if (can::decode(f, st, c) != Status::ok) continue;
      status_at.push_back(k);
      if (k == 8) {
        // Coasting: NodeMode 3, SampleStale set (the last status was sample_stale), CommandHeld clear.
        EXPECT_EQ((st.mode & can::kModeNodeMask) >> can::kModeNodeShift, 3U);
        EXPECT_NE(st.mode & can::kModeSampleStale, 0U);
        EXPECT_EQ(st.mode & can::kModeHolding, 0U);
      }
    }
  }
  for (std::uint64_t k = 0; k <= 16; ++k) {
    const Mode want = k <= 6 ? Mode::normal : k <= 13 ? Mode::coasting : Mode::failsafe;
    EXPECT_EQ(modes[k], want) << "k=" << k;
  }
  // On the period grid (status_steps = 8) and at each mode change: coasting at 7, failsafe at 14.
  EXPECT_EQ(status_at, (std::vector<std::uint64_t>{0, 7, 8, 14, 16}));
  const NodeCounters& n = node.counters();
  EXPECT_EQ(n.coast_steps, 7u);  // k 7..13
  EXPECT_EQ(n.coast_entries, 1u);
  EXPECT_EQ(n.degraded_steps, 0u);
  EXPECT_EQ(n.failsafe_entries, 1u);
  EXPECT_EQ(n.failsafe_steps, 3u);  // k 14..16
  EXPECT_EQ(n.stale_steps, 3u);     // k 14..16: not coasting
}

// A sample after coasting returns the node to normal without a restart (no recovery: it never left flight).
TEST(ControlNodeCoasting, ASampleEndsCoastingWithoutARestart) {
  Rig rig;
  NodeConfig nc;
  nc.coast_steps = 50;
  nc.sensor_timeout_steps = 2;
  ControlNode<double> node(core::ControllerConfig{}, nc, *rig.fw);
  for (std::uint64_t k = 0; k < 5; ++k) (void)step_with_sample(node, rig, k);
  // k 5, 6 re-use the sample of k = 4 (age 1, 2); k 7..24 coast (age 3..20).
  for (std::uint64_t k = 5; k < 25; ++k) EXPECT_EQ(node.step(k).mode, k < 7 ? Mode::normal : Mode::coasting) << k;
  const StepOutcome back = step_with_sample(node, rig, 25);
  EXPECT_EQ(back.status, Status::ok);
  EXPECT_EQ(back.mode, Mode::normal);
  EXPECT_EQ(node.counters().recoveries, 0u);
  EXPECT_EQ(node.counters().coast_steps, 18u);
  EXPECT_EQ(node.counters().coast_entries, 1u);
}

// Before the first accepted step there is nothing to predict from: degraded, then failsafe as without coasting
// (bad_for = k + 1 reaches failsafe_steps = 6 at k = 5).
TEST(ControlNodeCoasting, NoSampleSinceStartUpIsNotCoasted) {
  Rig rig;
  NodeConfig nc;
  nc.coast_steps = 100;
  nc.failsafe_steps = 6;
  nc.sensor_timeout_steps = 2;
  ControlNode<double> node(core::ControllerConfig{}, nc, *rig.fw);
  for (std::uint64_t k = 0; k < 8; ++k) EXPECT_EQ(node.step(k).mode, k < 5 ? Mode::degraded : Mode::failsafe) << k;
  EXPECT_EQ(node.counters().coast_steps, 0u);
}

// With a sample at every step, coasting on flies exactly as coasting off: the same commands, bit for bit.
TEST(ControlNodeCoasting, WithASampleEveryStepItChangesNothing) {
  Rig ra, rb;
  NodeConfig on;
  on.coast_steps = 100;
  ControlNode<double> a(core::ControllerConfig{}, NodeConfig{}, *ra.fw), b(core::ControllerConfig{}, on, *rb.fw);
  for (std::uint64_t k = 0; k < 200; ++k) {
    const double phi = 0.01 * static_cast<double>(k % 17) - 0.05;
    const StepOutcome oa = step_with_sample(a, ra, k, phi), ob = step_with_sample(b, rb, k, phi);
    ASSERT_EQ(oa.mode, Mode::normal) << k;
    ASSERT_EQ(ob.mode, Mode::normal) << k;
    ASSERT_EQ(oa.event, ob.event) << k;
    ASSERT_EQ(a.last_result().u_rad, b.last_result().u_rad) << k;
    (void)ra.drain();
    (void)rb.drain();
  }
  EXPECT_EQ(b.counters().coast_steps, 0u);
}

}  // namespace
}  // namespace svfc::app
