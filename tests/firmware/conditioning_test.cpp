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

/// The flyable law at zero error: P = chi2 = 40, chi3 = 0.05 over a boundary layer of 0.01, chi1 = 0, no event
/// gain, lag 20 ms compensated to 10 ms (lead 2): d tau / d e2 = 85, d tau / d e1 = 40 x 45 = 1800.
ControllerConfig flyable_law_config() {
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
  return c;
}

TEST(CommandTrigger, ThresholdsRiseToTheNoiseFloorByTheStatedRule) {
  // flyable_law_config(): with only rate noise left (sigma_rate) the pitch floor is lead (P + chi2 + chi3 /
  // boundary) sigma_rate = 2 x 85 sigma_rate.
  ControllerConfig c = flyable_law_config();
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

/// flyable_law_config() with both governors on (20 ms rate filter), V = 75 m/s, dt = 1 ms.
ControllerConfig governed_config() {
  ControllerConfig c = flyable_law_config();
  c.governor.pitch = c.governor.yaw = true;
  c.governor.filter_s = 0.02;
  c.vehicle.speed_m_s = 75.0;
  c.dt_s = 1e-3;
  return c;
}

TEST(GovernedNoise, UnfilteredVelocityNoiseByHand) {
  // K = 1 (the velocity taken as it comes): the path angle's noise is sigma_y / V; its rate, alpha / dt x the
  // first-order filter of the difference, has the impulse response alpha / dt x {1, -alpha (1 - alpha)^(n-1)},
  // whose squares sum to (alpha / dt)^2 (1 + alpha^2 / (1 - (1 - alpha)^2)) = (alpha / dt)^2 2 / (2 - alpha).
  // alpha = 1 / 21 at dt = 1 ms, filter 20 ms.
  ControllerConfig c = governed_config();
  c.sensing.velocity_noise_m_s = 0.01;
  ConditioningGains g;
  g.k_velocity = 1.0;
  const double alpha = 1.0 / 21.0, sigma_angle = 0.01 / 75.0;
  const double sigma_rate = sigma_angle * alpha / 1e-3 * std::sqrt(2.0 / (2.0 - alpha));
  const double want = 2.0 * std::hypot(1800.0 * sigma_angle, 85.0 * sigma_rate);
  const std::array<double, 4> got = governed_noise(c, g);
  EXPECT_NEAR(got[1], want, 1e-9 * want);
  EXPECT_NEAR(got[2], want, 1e-9 * want);
  EXPECT_EQ(got[0], 0.0) << "roll has no governor";
  EXPECT_EQ(got[3], 0.0);
  // An axis without its governor, or no velocity noise: nothing.
  c.governor.pitch = false;
  EXPECT_EQ(governed_noise(c, g)[1], 0.0);
  EXPECT_NEAR(governed_noise(c, g)[2], want, 1e-9 * want);
  c.sensing.velocity_noise_m_s = 0.0;
  EXPECT_EQ(governed_noise(c, g)[2], 0.0);
}

TEST(GovernedNoise, IsWhatTheFilteredChainDoesToWhiteNoise) {
  // Monte Carlo of the chain itself: white velocity noise through the conditioning's filter of gain K, over V,
  // its difference over dt through the governor's filter; the sample standard deviations of angle and rate
  // through the law's slopes (x lead 2) against the rule. 400 000 samples: the standard error of a standard
  // deviation is about 1 / sqrt(2 N_eff), under 0.5 % for the correlated rate; tolerance 3 %.
  ControllerConfig c = governed_config();
  c.sensing.velocity_noise_m_s = 0.01;
  c.sensing.model_velocity_error_m_s2 = 2.0;
  const ConditioningGains g = conditioning_gains(c.sensing, c.dt_s);
  ASSERT_GT(g.k_velocity, 0.05);
  ASSERT_LT(g.k_velocity, 0.5);
  const double k = g.k_velocity, alpha = 1.0 / 21.0;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.01);
  double v = 0.0, angle_prev = 0.0, rate = 0.0, sa = 0.0, sr = 0.0;
  const int warm = 5000, count = 400000;
  for (int i = 0; i < warm + count; ++i) {
    v += k * (n(rng) - v);
    const double angle = v / 75.0;
    rate += alpha * ((angle - angle_prev) / 1e-3 - rate);
    angle_prev = angle;
    if (i >= warm) {
      sa += angle * angle;
      sr += rate * rate;
    }
  }
  const double sigma_angle = std::sqrt(sa / count), sigma_rate = std::sqrt(sr / count);
  const double want = 2.0 * std::hypot(1800.0 * sigma_angle, 85.0 * sigma_rate);
  EXPECT_NEAR(governed_noise(c, g)[2], want, 0.03 * want);
}

TEST(GovernedNoise, TheThresholdFollowsTheGovernorsSlope) {
  // kappa = 5 on a declared mems-like sensor: the pitch and yaw thresholds are max(g, 5 sqrt(floor^2 + ((1 - s)
  // governed)^2)) with the governor's slope s: the exact zone's at s = 1, the saturated one at s = 0, between
  // them at s = 0.5; roll and heave never move.
  ControllerConfig c = governed_config();
  c.sensing.velocity_noise_m_s = 0.01;
  c.sensing.rate_noise_rad_s = {2e-3, 2e-3, 2e-3};
  c.sensing.trigger_sigmas = 5.0;
  c.g_effect = {0.5, 0.05, 0.05, 0.05};
  const ConditioningGains g = conditioning_gains(c.sensing, c.dt_s);
  const std::array<double, 4> floor = noise_floor(c, g), gov = governed_noise(c, g);
  ASSERT_GT(gov[2], 0.0);
  CommandTrigger<double> t(c, effectiveness_matrix(c.vehicle));
  const auto at = [&](std::size_t i, double s) {
    return std::max(c.g_effect[i], 5.0 * std::hypot(floor[i], (1.0 - s) * gov[i]));
  };
  t.governed(1.0, 1.0);
  EXPECT_NEAR(t.thresholds_now()(1), at(1, 1.0), 1e-12);
  EXPECT_NEAR(t.thresholds_now()(2), t.effect_thresholds()[2], 1e-12);
  t.governed(0.5, 0.0);
  EXPECT_NEAR(t.thresholds_now()(1), at(1, 0.5), 1e-12);
  EXPECT_NEAR(t.thresholds_now()(2), at(2, 0.0), 1e-12);
  EXPECT_NEAR(t.thresholds_now()(2), t.governed_effect_thresholds()[2], 1e-12);
  EXPECT_NEAR(t.thresholds_now()(0), at(0, 1.0), 1e-12);
  EXPECT_NEAR(t.thresholds_now()(3), std::max(0.05, 5.0 * floor[3]), 1e-12);
  EXPECT_GT(t.thresholds_now()(2), 1.5 * t.effect_thresholds()[2]) << "the governor's path is the larger share";
  // Ideal sensors: governed() changes nothing.
  ControllerConfig ideal = governed_config();
  ideal.g_effect = {0.5, 0.05, 0.05, 0.05};
  CommandTrigger<double> u(ideal, effectiveness_matrix(ideal.vehicle));
  u.governed(0.0, 0.0);
  EXPECT_EQ(u.thresholds_now()(2), 0.05);
}

}  // namespace
}  // namespace svfc::core
