// SPDX-License-Identifier: BSD-3-Clause
// The controller core's units on synthetic plants whose answers are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <random>

#include "svfc/core/controller.hpp"
#include "svfc/core/flight_path.hpp"
#include "svfc/core/reference_generator.hpp"

namespace svfc::core {
namespace {

using V3 = Vec3<double>;

TEST(Math, SgnIsZeroAtZeroAndSigKeepsSign) {
  EXPECT_EQ(sgn(0.0), 0.0);
  EXPECT_EQ(sgn(-0.0), 0.0);
  EXPECT_EQ(sgn(-3.0), -1.0);
  EXPECT_DOUBLE_EQ(sig(-4.0, 0.5), -2.0);
  EXPECT_DOUBLE_EQ(sig(9.0, 0.5), 3.0);
  EXPECT_EQ(sig(0.0, 0.7), 0.0);
}

// Synthetic plant per axis: e2' = eta + F + d(t). The observer sees eta and F; z2 must converge to d.
TEST(Observer, ConvergesInFiniteTimeToAKnownDisturbance) {
  ControllerConfig c{};
  Observer<double> obs(c);
  const double dt = 1e-3;
  V3 e2(0.2, -0.1, 0.05);
  obs.reset(e2);
  const auto d = [](double t) { return V3(2.0 * std::sin(t), 3.0 * std::cos(1.5 * t), -1.5); };
  double max_err_late = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * dt;
    const V3 eta(std::sin(3 * t), 0.5, -0.2 * t);
    const V3 f(0.1, -0.3 * std::cos(t), 0.0);
    obs.step(e2, eta, f, dt);
    // The true e2 integrated with the same hold (fine sub-steps for the disturbance).
    for (int j = 0; j < 10; ++j) e2 += (dt / 10) * (eta + f + d(t + j * dt / 10));
    if (t > 2.0) max_err_late = std::max(max_err_late, (obs.z2() - d(t + dt)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_err_late, 0.05);  // measured 0.0489 (x86-64): the Euler lag behind d's 4.5 rad/s^3 slope
  EXPECT_LT((obs.z1() - e2).norm(), 1e-3);
}

TEST(SlidingMode, ErrorConvergesAndSReachesANeighbourhood) {
  // Double integrator per axis e1'' = tau + F with F known and no disturbance.
  ControllerConfig c{};
  c.event_gain = false;
  const SlidingModeLaw<double> law(c);
  V3 e1(0.1, -0.2, 0.3), e2(0.0, 0.5, -0.4);
  const double dt = 1e-4;
  V3 s_late = V3::Zero();
  for (int k = 0; k < 20000; ++k) {
    const V3 f(0.3, -0.2, 0.1);
    const SlidingModeOutput<double> out = law.compute(e1, e2, f, V3::Zero());
    const V3 acc = out.tau + f;
    e1 += dt * e2 + 0.5 * dt * dt * acc;
    e2 += dt * acc;
    s_late = out.s;
  }
  // Measured (x86-64, double) after 2 s: |e1| = 2.2e-21 (the sliding loop has converged to rounding noise;
  // 1e-4 used to stand here, 1e17 times the measurement) and |S| = 5.1e-5 (the sgn(S) chattering of the
  // sampled loop: each sign flip moves tau by 2 chi3). Bounds: |e1| < 1e-12, far above any platform's rounding
  // and eight orders below the initial error; |S| < 1.5e-4, 3x the measured chattering.
  EXPECT_LT(e1.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(s_late.cwiseAbs().maxCoeff(), 1.5e-4);
}

TEST(SlidingMode, NTermSwitchAndEventGain) {
  ControllerConfig c{};
  const V3 e1(0.2, 0.0, -0.2), e2(1.0, 1.0, 1.0), f(0.0, 0.0, 0.0), z(0, 0, 0);
  c.event_gain = false;
  const SlidingModeOutput<double> exact = SlidingModeLaw<double>(c).compute(e1, e2, f, z);
  c.n_term = NTerm::as_printed;
  const SlidingModeOutput<double> printed = SlidingModeLaw<double>(c).compute(e1, e2, f, z);
  // Difference = (g - 1) Q |e1|^(g-1) |tanh e1| e2 = 0.4 * 6 * 0.2^0.4 * tanh(0.2) * 1.
  EXPECT_NEAR(printed.tau(0) - exact.tau(0), 0.4 * 6 * std::pow(0.2, 0.4) * std::tanh(0.2), 1e-12);
  EXPECT_NEAR(printed.tau(1), exact.tau(1), 1e-12);  // e1 = 0: no terminal term
  c.n_term = NTerm::exact;
  c.event_gain = true;
  const SlidingModeOutput<double> gained = SlidingModeLaw<double>(c).compute(e1, e2, f, z);
  EXPECT_NEAR(gained.tau(2), 1.1 * exact.tau(2), 1e-12);
}

TEST(Trigger, FirstCallIsAnEventAndTheThresholdIsStrict) {
  ControllerConfig c{};  // a_et = 0.1, g_et = 0.01
  EventTrigger<double> tr(c);
  EXPECT_TRUE(tr.update(V3(1.0, 2.0, -3.0)).event);
  EXPECT_EQ(tr.eta(), V3(1.0, 2.0, -3.0));
  // Threshold of channel 0: 0.1 * 1 + 0.01 = 0.11. Use values exactly representable around it.
  EXPECT_FALSE(tr.update(V3(1.0 + 0.109, 2.0, -3.0)).event);
  EXPECT_EQ(tr.eta(), V3(1.0, 2.0, -3.0)) << "eta is held between events";
  EXPECT_FALSE(tr.update(V3(1.0, 2.0 + 0.2, -3.0)).event);                 // 0.2 < 0.21
  const TriggerDecision<double> d = tr.update(V3(1.0, 2.0, -3.0 - 0.32));  // 0.32 > 0.31
  EXPECT_TRUE(d.event);
  EXPECT_TRUE(d.channel.all()) << "comp refreshes every channel";
  EXPECT_EQ(tr.eta(), V3(1.0, 2.0, -3.32));
}

TEST(Trigger, ExactlyAtTheThresholdIsNotAnEvent) {
  ControllerConfig c{};
  c.a_et = 0.5;
  c.g_et = 0.25;
  EventTrigger<double> tr(c);
  (void)tr.update(V3(1.0, 1.0, 1.0));
  EXPECT_FALSE(tr.update(V3(1.75, 1.0, 1.0)).event);  // |0.75| = 0.5 * 1 + 0.25 exactly
  EXPECT_TRUE(tr.update(V3(1.75 + 1e-12, 1.0, 1.0)).event);
}

TEST(Trigger, NormAndIndependentTests) {
  ControllerConfig c{};
  c.trigger = TriggerTest::norm;
  EventTrigger<double> n(c);
  (void)n.update(V3(3.0, 4.0, 0.0));                // |eta| = 5, threshold 0.51
  EXPECT_FALSE(n.update(V3(3.3, 4.3, 0.2)).event);  // |d| = sqrt(0.09+0.09+0.04) = 0.469
  EXPECT_TRUE(n.update(V3(3.3, 4.3, 0.3)).event);   // |d| = 0.5196
  c.trigger = TriggerTest::indep;
  EventTrigger<double> in(c);
  (void)in.update(V3(1.0, 1.0, 1.0));
  const TriggerDecision<double> d = in.update(V3(1.2, 1.05, 0.7));
  EXPECT_TRUE(d.event);
  EXPECT_TRUE(d.channel(0));
  EXPECT_FALSE(d.channel(1));
  EXPECT_TRUE(d.channel(2));
  EXPECT_EQ(in.eta(), V3(1.2, 1.0, 0.7)) << "indep refreshes only the violated channels";
}

TEST(Trigger, DisabledMeansEveryStep) {
  ControllerConfig c{};
  c.trigger_enabled = false;
  EventTrigger<double> tr(c);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(tr.update(V3(1.0, 1.0, 1.0)).event);
}

TEST(Allocation, HBuReproducesEtaForRandomAttitudes) {
  const model::VehicleParams p{};
  const Allocator<double> alloc(p);
  ASSERT_TRUE(alloc.full_rank());
  const model::VehicleModel<double> m(p);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ang(-1.4, 1.4), big(-100.0, 100.0), yaw(-3.1, 3.1);
  for (int i = 0; i < 1000; ++i) {
    const double phi = yaw(rng), theta = ang(rng);
    const V3 eta(big(rng), big(rng), big(rng));
    const Vec5<double> u = alloc.allocate(eta, phi, theta);
    const V3 back = model::euler_rate_matrix(phi, theta) * m.control_matrix() * u;
    EXPECT_LT((back - eta).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + eta.norm())) << phi << " " << theta;
  }
}

TEST(Allocation, MinimumNormSolutionDecouplesChannels) {
  // B's rows are orthogonal: a pure roll demand at zero attitude moves only the fins, equally (I_i equal).
  const Allocator<double> alloc(model::VehicleParams{});
  const Vec5<double> u = alloc.allocate(V3(10.0, 0.0, 0.0), 0.0, 0.0);
  EXPECT_NEAR(u(0), 0.0, 1e-12 * u.norm()) << "(not exact: fused multiply-adds on aarch64 leave 1e-21)";
  for (int i = 2; i <= 4; ++i) EXPECT_NEAR(u(i), u(1), 1e-12);
}

Measurement<double> level(double theta = 0.0) {
  Measurement<double> m;
  m.euler_rad = V3(0.1, theta, 0.0);
  return m;
}

TEST(Controller, SingularAttitudeIsReportedAndTheCommandHeld) {
  const ControllerConfig c{};
  Controller<double> ctl(c);
  const Reference<double> ref{};
  const StepResult<double> first = ctl.step(level(), ref);
  ASSERT_EQ(first.status, Status::ok);
  ASSERT_TRUE(first.send);
  const StepResult<double> sing = ctl.step(level(M_PI / 2 - 1e-4), ref);
  EXPECT_EQ(sing.status, Status::singular_attitude);
  EXPECT_FALSE(sing.send);
  EXPECT_EQ(sing.u_rad, first.u_rad);
  EXPECT_TRUE(sing.u_rad.allFinite());
}

TEST(Controller, NonFiniteMeasurementIsRejectedWithoutTouchingState) {
  const ControllerConfig c{};
  Controller<double> a(c), b(c);
  const Reference<double> ref{};
  Measurement<double> m = level();
  (void)a.step(m, ref);
  (void)b.step(m, ref);
  Measurement<double> bad = m;
  bad.omega_body_rad_s.y() = std::nan("");
  const StepResult<double> r = a.step(bad, ref);
  EXPECT_EQ(r.status, Status::non_finite_measurement);
  EXPECT_FALSE(r.send);
  bad = m;
  bad.w_body_m_s = INFINITY;
  EXPECT_EQ(a.step(bad, ref).status, Status::non_finite_measurement);
  m.euler_rad.x() = 0.09;
  const StepResult<double> ra = a.step(m, ref), rb = b.step(m, ref);
  EXPECT_EQ(ra.tau, rb.tau) << "the rejected steps must leave observer and trigger unchanged";
  EXPECT_EQ(ra.z2, rb.z2);
}

TEST(Controller, BadConfigurationOnlyHolds) {
  ControllerConfig c{};
  c.a_et = 1.5;
  Controller<double> ctl(c);
  EXPECT_EQ(ctl.config_status(), Status::invalid_config);
  const StepResult<double> r = ctl.step(level(), Reference<double>{});
  EXPECT_EQ(r.status, Status::invalid_config);
  EXPECT_FALSE(r.send);
  EXPECT_EQ(r.u_rad, Vec5<double>::Zero());
}

TEST(Controller, HoldTauReallocatesEveryStep) {
  ControllerConfig c{};
  c.hold = AllocationHold::hold_tau;
  c.g_et = 1e6;  // no event after the first
  Controller<double> ctl(c);
  const Reference<double> ref{};
  Measurement<double> m = level();
  m.euler_rad = V3(0.1, 0.05, -0.05);  // errors in every axis: eta has three components
  const StepResult<double> r0 = ctl.step(m, ref);
  m.euler_rad.x() = 0.5;
  const StepResult<double> r1 = ctl.step(m, ref);
  EXPECT_FALSE(r1.event);
  EXPECT_EQ(r1.eta, r0.eta);
  EXPECT_TRUE(r1.send);
  EXPECT_NE(r1.u_rad, r0.u_rad);
}

TEST(Reference, PaperReferenceAndDerivatives) {
  const SinusoidReference<double> r(kPaperReference);
  const Reference<double> x = r.at(0.3);
  EXPECT_NEAR(x.x1d_rad(1), 0.1 * std::cos(0.3), 1e-15);
  EXPECT_NEAR(x.x1d_rad(2), 0.1 * std::sin(0.3), 1e-15);
  EXPECT_NEAR(x.x1d_dot_rad_s(2), 0.1 * std::cos(0.3), 1e-15);
  EXPECT_NEAR(x.x1d_ddot_rad_s2(1), -0.1 * std::cos(0.3), 1e-15);
  EXPECT_EQ(x.x1d_rad(0), 0.0);
}

// A 0.05 rad yaw step at t = 1 s with the scenarios' rate limit of 1 rad/s is a cosine ramp of
// T = pi A / (2 rate) = 0.0785 s whose acceleration at its start is (A/2)(pi/T)^2 = 2 rate^2 / A = 40 rad/s^2.
// Bounded to 4 rad/s^2 the ramp is stretched to T = pi sqrt(A / (2 x 4)) = 0.2484 s: peak acceleration 4,
// peak rate (A/2)(pi/T) = 0.3162 rad/s, the step reached at 1 + T and held.
TEST(Reference, StepRampIsRateAndAccelerationLimited) {
  ReferenceConfig c{};
  c.sinusoid = {};
  c.step_rad = {0.0, 0.0, 0.05};
  c.step_time_s = {1.0, 1.0, 1.0};
  c.step_rate_rad_s = {1.0, 1.0, 1.0};
  const double pi = std::numbers::pi;
  {
    const ReferenceGenerator<double> g(c);
    const double t_ramp = pi * 0.05 / 2.0;
    EXPECT_NEAR(g.at(1.0 + 1e-9).x1d_ddot_rad_s2(2), 40.0, 1e-6);
    EXPECT_NEAR(g.at(1.0 + t_ramp / 2).x1d_dot_rad_s(2), 1.0, 1e-12) << "peak rate mid-ramp";
    EXPECT_EQ(g.at(1.0 + t_ramp + 1e-9).x1d_rad(2), 0.05);
  }
  c.step_accel_rad_s2 = {0.0, 0.0, 4.0};
  const ReferenceGenerator<double> g(c);
  const double t_ramp = pi * std::sqrt(0.05 / 8.0);
  EXPECT_NEAR(t_ramp, 0.2484, 1e-4);
  EXPECT_NEAR(g.at(1.0 + 1e-9).x1d_ddot_rad_s2(2), 4.0, 1e-6);
  EXPECT_NEAR(g.at(1.0 + t_ramp / 2).x1d_dot_rad_s(2), 0.025 * pi / t_ramp, 1e-12);
  EXPECT_NEAR(g.at(1.0 + t_ramp / 2).x1d_rad(2), 0.025, 1e-12);
  EXPECT_NEAR(g.at(1.0 + t_ramp - 1e-6).x1d_rad(2), 0.05, 1e-9);
  EXPECT_EQ(g.at(1.0 + t_ramp + 1e-9).x1d_rad(2), 0.05);
  double worst_acc = 0.0;
  for (int i = 0; i <= 1000; ++i)
    worst_acc = std::max(worst_acc, std::abs(g.at(1.0 + 0.3 * i / 1000).x1d_ddot_rad_s2(2)));
  EXPECT_LE(worst_acc, 4.0 + 1e-9);
  // A step the rate limit already keeps gentle is not stretched: 0.2 rad at 1 rad/s peaks at 10 rad/s^2 > 4,
  // stretched; 0.2 rad at 0.2 rad/s peaks at 0.4 rad/s^2, left alone (T = pi 0.2 / 0.4).
  c.step_rad = {0.0, 0.0, 0.2};
  c.step_rate_rad_s = {1.0, 1.0, 0.2};
  const ReferenceGenerator<double> slow(c);
  EXPECT_NEAR(slow.at(1.0 + pi * 0.2 / 0.4 / 2).x1d_dot_rad_s(2), 0.2, 1e-12);
  // Roll and pitch carry no bound (0) and no step here: zero.
  EXPECT_EQ(g.at(1.1).x1d_rad(0), 0.0);
}

// The float kernels of svfc/model/scalar_math.hpp (the board's libm replacement) against double libm, at
// the error bounds the header states; in double the dispatchers are libm itself (the host's bits).
namespace float_kernel_tests {
using svfc::model::float_kernels::pow_pos;
using svfc::model::float_kernels::sin_cos;
using svfc::model::float_kernels::tanh;

TEST(FloatKernels, SinCosWithinBound) {
  double worst = 0.0;
  for (int i = -400000; i <= 400000; ++i) {
    const float x = static_cast<float>(i) * 0.025f;  // [-1e4, 1e4]
    const svfc::model::SinCos<float> sc = sin_cos(x);
    worst = std::max(
        {worst, std::abs(double(sc.sin) - std::sin(double(x))), std::abs(double(sc.cos) - std::cos(double(x)))});
  }
  EXPECT_LE(worst, 1.5e-7);
  EXPECT_TRUE(std::isnan(sin_cos(std::numeric_limits<float>::quiet_NaN()).sin));
  EXPECT_EQ(sin_cos(3e5f).sin, std::sin(3e5f));  // beyond the fast path: libm
}

TEST(FloatKernels, TanhWithinBound) {
  double worst = 0.0;
  for (int i = -200000; i <= 200000; ++i) {
    const float x = static_cast<float>(i) * 1e-4f;  // [-20, 20]
    const double t = std::tanh(double(x));
    if (t != 0.0) worst = std::max(worst, std::abs(double(tanh(x)) - t) / std::abs(t));
  }
  EXPECT_LE(worst, 3e-7);
  EXPECT_EQ(tanh(0.0f), 0.0f);
  EXPECT_EQ(tanh(50.0f), 1.0f);
  EXPECT_EQ(tanh(-50.0f), -1.0f);
  EXPECT_TRUE(std::isnan(tanh(std::numeric_limits<float>::quiet_NaN())));
}

TEST(FloatKernels, PowWithinBound) {
  double worst = 0.0;
  for (float y : {-0.1f, -0.2f, 0.4f, 0.7f, 0.9f, 1.4f, 3.0f}) {
    for (int e = -60; e <= 20; ++e) {
      for (int k = 0; k < 1000; ++k) {
        const float x = std::ldexp(1.0f + static_cast<float>(k) / 1000.0f, e);
        const double r = std::pow(double(x), double(y));
        if (r < 1.2e-38 || r > 3.4e38) continue;  // not a normal float: libm's underflow or overflow
        worst = std::max(worst, std::abs(double(pow_pos(x, y)) - r) / r);
      }
    }
  }
  EXPECT_LE(worst, 4e-7);
  EXPECT_EQ(pow_pos(0.0f, 1.4f), 0.0f);                      // libm's pow(0, y)
  EXPECT_EQ(pow_pos(1e-40f, 0.5f), std::pow(1e-40f, 0.5f));  // subnormal: libm
  EXPECT_TRUE(std::isnan(pow_pos(std::numeric_limits<float>::quiet_NaN(), 0.5f)));
}

TEST(FloatKernels, DoubleDispatchIsLibm) {
  for (double x : {-3.0, -0.2, 0.0, 1e-9, 0.3, 2.5, 1e4}) {
    EXPECT_EQ(svfc::model::sin_cos(x).sin, std::sin(x));
    EXPECT_EQ(svfc::model::sin_cos(x).cos, std::cos(x));
    EXPECT_EQ(svfc::model::tanh_of(x), std::tanh(x));
    EXPECT_EQ(svfc::model::pow_pos(std::abs(x), 1.4), std::pow(std::abs(x), 1.4));
  }
}

TEST(FloatKernels, FloatReferenceFollowsTheDoubleOne) {
  // Range reduction in double keeps the float reference accurate however long the run.
  const svfc::core::SinusoidReference<float> f(svfc::core::kPaperReference);
  const svfc::core::SinusoidReference<double> d(svfc::core::kPaperReference);
  double worst = 0.0;
  for (double t : {0.0, 0.3, 1.0, 9.999, 100.0, 3600.0, 86400.5}) {
    const svfc::core::Reference<float> a = f.at(t);
    const svfc::core::Reference<double> b = d.at(t);
    worst = std::max({worst, (a.x1d_rad.cast<double>() - b.x1d_rad).cwiseAbs().maxCoeff(),
                      (a.x1d_dot_rad_s.cast<double>() - b.x1d_dot_rad_s).cwiseAbs().maxCoeff(),
                      (a.x1d_ddot_rad_s2.cast<double>() - b.x1d_ddot_rad_s2).cwiseAbs().maxCoeff()});
  }
  EXPECT_LE(worst, 5e-8);  // the references are 0.1 rad: a few float ulps
}

TEST(FloatKernels, WrapKeepsRemainderSemantics) {
  // The controller skips remainder() for |e| <= pi: e1 must still be the remainder beyond it.
  Controller<double> ctl(ControllerConfig{});
  Measurement<double> m;
  m.euler_rad = Vec3<double>(0.1, 0.2, 4.0);  // psi error 4 rad wraps to 4 - 2 pi
  const StepResult<double> r = ctl.step(m, Reference<double>{});
  EXPECT_EQ(r.e1_rad(2), std::remainder(4.0, 6.28318530717958647692));
  EXPECT_EQ(r.e1_rad(0), 0.1);
}
}  // namespace float_kernel_tests

TEST(BankToTurn, TheBankFilterStepsAsDocumentedAndTurnsTheShortWay) {
  // docs/model.md 4.5, worked by hand for a level vehicle at V = 75 m/s (v = w = 0: path heading chi = 0),
  // k_chi 0.5 1/s, chi_rate_max 0.15 rad/s, phi_max 0.6 rad, wn 4 rad/s, dt 1 ms, governors off:
  //   psi_d = 0.2: chi_dot_cmd = min(0.5 x 0.2, 0.15) = 0.1; atan(75 x 0.1 / 9.81) = 0.652 > 0.6: target 0.6.
  //   step 1: acc = 16 x 0.6 = 9.6, bank 0, bank_rate 0.0096;
  //   step 2: acc = 9.6 - 2 x 4 x 0.0096 = 9.5232, bank 9.6e-6, bank_rate 0.0096 + 9.5232e-3 = 0.0191232.
  const GovernorConfig gov{};  // pitch and yaw governors off
  BankToTurnConfig btt;
  btt.enabled = true;
  FlightPathGovernor<double> g(gov, btt, 0.1, 75.0, 9.81, 0.001);
  ASSERT_TRUE(g.active());
  Reference<double> in;
  in.x1d_rad = Vec3<double>(0.0, 0.0, 0.2);
  const Vec3<double> level = Vec3<double>::Zero();
  FlightPathGovernor<double>::Output o = g.apply(in, level, 0.0, 0.0);
  EXPECT_NEAR(o.reference.x1d_rad.x(), 0.0, 1e-15);
  EXPECT_NEAR(o.reference.x1d_dot_rad_s.x(), 0.0096, 1e-15);
  EXPECT_NEAR(o.reference.x1d_ddot_rad_s2.x(), 9.6, 1e-12);
  o = g.apply(in, level, 0.0, 0.0);
  EXPECT_NEAR(o.reference.x1d_rad.x(), 9.6e-6, 1e-15);
  EXPECT_NEAR(o.reference.x1d_dot_rad_s.x(), 0.0191232, 1e-15);
  EXPECT_NEAR(o.reference.x1d_ddot_rad_s2.x(), 9.5232, 1e-12);
  EXPECT_EQ(o.reference.x1d_rad.z(), 0.2) << "yaw itself is not governed here";
  // psi_d = 4.0 rad is 4 - 2 pi = -2.28 rad away the short way: a right turn, the rate and the bank saturate
  // negative (-0.15 rad/s; atan(75 x -0.15 / 9.81) = -0.854, clamped to -0.6): step 1's bank rate -0.0096.
  FlightPathGovernor<double> h(gov, btt, 0.1, 75.0, 9.81, 0.001);
  in.x1d_rad.z() = 4.0;
  o = h.apply(in, level, 0.0, 0.0);
  EXPECT_NEAR(o.reference.x1d_dot_rad_s.x(), -0.0096, 1e-15);
  // reset() forgets the filter: the first step again.
  g.reset();
  in.x1d_rad.z() = 0.2;
  o = g.apply(in, level, 0.0, 0.0);
  EXPECT_NEAR(o.reference.x1d_dot_rad_s.x(), 0.0096, 1e-15);
}

}  // namespace
}  // namespace svfc::core
