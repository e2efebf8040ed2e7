// SPDX-License-Identifier: BSD-3-Clause
// Measurement conditioning and the command trigger's regularisations (conditioning.hpp, command_trigger.hpp).
// Expected values from the formulas written next to them, not from the implementation's output.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "svfc/core/command_trigger.hpp"
#include "svfc/core/conditioning.hpp"
#include "svfc/core/controller.hpp"

namespace svfc::core {
namespace {

TEST(RandomWalkGain, IsTheSteadyStateKalmanGain) {
  // q = r = 1: P^- solves P^2 - P - 1 = 0, the golden ratio 1.6180339887; K = P^- / (P^- + 1) = 0.6180339887,
  // and the posterior variance K r = 0.6180339887.
  const RandomWalkGain g = random_walk_gain(1.0, 1.0);
  EXPECT_NEAR(g.k, 0.6180339887498949, 1e-15);
  EXPECT_NEAR(g.p_posterior, 0.6180339887498949, 1e-15);
  // q = 2, r = 4: P^- = (2 + sqrt(4 + 32)) / 2 = 4, K = 4 / 8 = 0.5, P = 2.
  const RandomWalkGain h = random_walk_gain(2.0, 4.0);
  EXPECT_DOUBLE_EQ(h.k, 0.5);
  EXPECT_DOUBLE_EQ(h.p_posterior, 2.0);
  // An exact measurement is taken as it is; a model with no error never corrects.
  EXPECT_EQ(random_walk_gain(1.0, 0.0).k, 1.0);
  EXPECT_EQ(random_walk_gain(0.0, 1.0).k, 0.0);
}

TEST(Conditioning, IdealSensorsLeaveTheMeasurementUntouched) {
  const ConditioningGains g = conditioning_gains(SensingConfig{}, 1e-3);
  EXPECT_FALSE(g.active());
  const MeasurementConditioner<double> c(SensingConfig{}, 1e-3);
  EXPECT_FALSE(c.active());
}

TEST(Conditioning, WhiteRateNoiseOnAConstantRateLeavesTheFilteredVariance) {
  // Truth constant, the model's prediction exact (alpha = 0): the estimate's error is e_k = (1 - K) e_{k-1} +
  // K n_k, an AR(1) process of variance K^2 r / (1 - (1 - K)^2) = K r / (2 - K).
  SensingConfig s;
  s.rate_noise_rad_s = {2e-3, 2e-3, 2e-3};
  const double dt = 1e-3;
  const ConditioningGains g = conditioning_gains(s, dt);
  const double k = g.k_rate[1], r = 4e-6;
  ASSERT_LT(k, 1.0);
  MeasurementConditioner<double> c(s, dt);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 2e-3);
  double sum2 = 0.0;
  const int steps = 200000;
  for (int i = 0; i < steps; ++i) {
    Measurement<double> m;
    m.omega_body_rad_s = Vec3<double>(0.0, 0.1 + n(rng), 0.0);
    const Measurement<double> out = c.update(m);
    if (i >= 1000) sum2 += (out.omega_body_rad_s.y() - 0.1) * (out.omega_body_rad_s.y() - 0.1);
  }
  const double expected = std::sqrt(k * r / (2.0 - k));
  EXPECT_NEAR(std::sqrt(sum2 / (steps - 1000)), expected, 0.05 * expected);
}

template <typename T> void expect_bias_removed(double tol_rate, double tol_att) {
  // Attitude constant at 0, the gyro reads a bias of 5e-3 rad/s: the complementary filter's correction c
  // must settle at -b, so the conditioned rate is 0 and the attitude 0 (its integral of the rate).
  SensingConfig s;
  s.rate_noise_rad_s = {1e-3, 1e-3, 1e-3};
  s.attitude_noise_rad = {1e-4, 1e-4, 1e-4};
  MeasurementConditioner<T> c(s, 1e-3);
  Measurement<T> out;
  for (int i = 0; i < 20000; ++i) {
    Measurement<T> m;
    m.omega_body_rad_s = Vec3<T>(T(5e-3), T(-5e-3), T(5e-3));
    out = c.update(m);
  }
  EXPECT_NEAR(double(out.omega_body_rad_s.x()), 0.0, tol_rate);
  EXPECT_NEAR(double(out.omega_body_rad_s.y()), 0.0, tol_rate);
  EXPECT_NEAR(double(out.euler_rad.y()), 0.0, tol_att);
}

TEST(Conditioning, AConstantGyroBiasIsRemovedFromTheRates) { expect_bias_removed<double>(1e-6, 1e-7); }
// The board's arithmetic: the same filter in float holds the same bounds (its rounding over the 20 000 steps
// leaves under 1e-7 rad/s of the 5e-3 rad/s bias).
TEST(Conditioning, AConstantGyroBiasIsRemovedFromTheRatesInFloat) { expect_bias_removed<float>(1e-6, 1e-7); }

ControllerConfig effect_trigger_config() {
  ControllerConfig c;
  c.allocation = AllocationMode::constrained;
  c.trigger_space = TriggerSpace::effect;
  c.a_et = 0.0;
  c.g_effect = {0.0, 0.0, 0.0, 0.0};
  return c;
}

TEST(CommandTrigger, TheMinimumInterEventTimeHoldsByConstruction) {
  // A command that alternates every period would be an event every step; with min_interval_s = 4.5 ms at
  // 1 ms the trigger may fire only every ceil(4.5) = 5 periods: at k = 0, 5, 10, ...
  ControllerConfig c = effect_trigger_config();
  const Eigen::Matrix<double, 4, 5> e = effectiveness_matrix(c.vehicle);
  const Mat3<double> h = Mat3<double>::Identity();
  for (double min_s : {0.0, 4.5e-3}) {
    c.min_interval_s = min_s;
    CommandTrigger<double> t(c, e);
    std::vector<int> events;
    for (int k = 0; k < 100; ++k) {
      const Vec5<double> u = Vec5<double>::Constant(k % 2 == 0 ? 0.1 : -0.1);
      if (t.update(u, h)) events.push_back(k);
    }
    if (min_s == 0.0) {
      EXPECT_EQ(events.size(), 100U);
    } else {
      ASSERT_EQ(events.size(), 20U);
      for (std::size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i], static_cast<int>(5 * i));
    }
  }
}

TEST(CommandTrigger, TheMinimumInterEventTimeHoldsUnderNoise) {
  // Random commands of random size: no two events closer than the configured 7 periods.
  ControllerConfig c = effect_trigger_config();
  c.g_effect = {0.5, 0.5, 0.5, 0.5};
  c.min_interval_s = 7e-3;
  CommandTrigger<double> t(c, effectiveness_matrix(c.vehicle));
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 0.05);
  int last = -1000, min_gap = 1000, events = 0;
  for (int k = 0; k < 20000; ++k) {
    Vec5<double> u;
    for (int i = 0; i < 5; ++i) u(i) = n(rng);
    if (t.update(u, Mat3<double>::Identity())) {
      if (events > 0) min_gap = std::min(min_gap, k - last);
      last = k;
      ++events;
    }
  }
  EXPECT_GT(events, 100);
  EXPECT_EQ(min_gap, 7);
}

TEST(CommandTrigger, ThresholdsRiseToTheNoiseFloorByTheStatedRule) {
  // The flyable law's slopes at zero error: P = chi2 = 40, chi3 = 0.05 over a boundary layer of 0.01, chi1 = 0,
  // no event gain, lag 20 ms compensated to 10 ms (lead 2). With only rate noise left (sigma_rate) the pitch
  // floor is lead (P + chi2 + chi3 / boundary) sigma_rate = 2 x 85 sigma_rate.
  ControllerConfig c = effect_trigger_config();
  c.p = {40.0, 40.0, 40.0};
  c.chi2 = {40.0, 40.0, 40.0};
  c.chi3 = {0.05, 0.05, 0.05};
  c.chi1 = 0.0;
  c.switching = SwitchingTerm::boundary_layer;
  c.boundary_layer = 0.01;
  c.event_gain = false;
  c.limits.lag_s = {0.02, 0.02, 0.02, 0.02, 0.02};
  c.lag_target_s = 0.01;
  c.g_effect = {0.5, 0.05, 0.05, 0.05};
  ConditioningGains g;
  g.rate_sigma = {1e-3, 1e-3, 1e-3};
  const std::array<double, 4> floor = noise_floor(c, g);
  EXPECT_NEAR(floor[1], 2.0 * 85.0 * 1e-3, 1e-12);
  // And with attitude noise alone: lead P (chi2 + chi3 / boundary) sigma_att = 2 x 40 x 45 sigma_att.
  ConditioningGains a;
  a.attitude_sigma = {1e-5, 1e-5, 1e-5};
  EXPECT_NEAR(noise_floor(c, a)[2], 2.0 * 40.0 * 45.0 * 1e-5, 1e-12);
  // kappa = 3 on a declared sensor: the thresholds in force are max(g, 3 x floor), from the conditioned noise.
  c.sensing.rate_noise_rad_s = {2e-3, 2e-3, 2e-3};
  c.sensing.trigger_sigmas = 3.0;
  const CommandTrigger<double> t(c, effectiveness_matrix(c.vehicle));
  const std::array<double, 4> f = noise_floor(c, conditioning_gains(c.sensing, c.dt_s));
  EXPECT_EQ(t.effect_thresholds()[0], std::max(0.5, 3.0 * f[0]));
  EXPECT_EQ(t.effect_thresholds()[1], 3.0 * f[1]);
  EXPECT_GT(t.effect_thresholds()[1], 0.05);
}

}  // namespace
}  // namespace svfc::core
