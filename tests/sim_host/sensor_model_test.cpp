// SPDX-License-Identifier: BSD-3-Clause
// The emulated sensor suite (nodes.hpp SensorModel): its statistics against the IMU noise model's formulas,
// not against the generator's own output.
//  - Allan deviation of a gyro signal (IEEE Std 952-1997, Annex C): white rate noise of density N gives
//    sigma(tau) = N / sqrt(tau); a rate random walk of density K gives sigma(tau) = K sqrt(tau / 3).
//  - A first-order Gauss-Markov process: variance sigma^2, lag-1 autocorrelation exp(-dt / tau).
//  - Latency: a ramp delayed by L is the ramp minus L (linear interpolation is exact on a ramp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "svsim/config/sim_config.hpp"
#include "svsim/nodes/nodes.hpp"

namespace svsim {
namespace {

constexpr double kDt = 1e-3;

SensorConfig gyro_only(double n, double k, std::uint64_t seed = 7) {
  SensorConfig c;
  c.sample_period_s = kDt;
  c.seed = seed;
  c.overrides.gyro_noise_density_rad_s_rthz = {n, n, n};
  c.overrides.gyro_bias_random_walk_rad_s2_rthz = {k, k, k};
  return c;
}

/// The q rate (rad/s) of `samples` samples of a vehicle at rest.
std::vector<double> gyro_q(const SensorConfig& c, std::size_t samples) {
  SensorNoise noise(c);
  std::vector<double> out(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    SensorSample s{};
    noise.apply(s);
    out[i] = s.rates.q_rad_s;
  }
  return out;
}

/// Non-overlapping Allan deviation at cluster length m samples (tau = m dt).
double allan_deviation(const std::vector<double>& rate, std::size_t m) {
  const std::size_t clusters = rate.size() / m;
  std::vector<double> mean(clusters, 0.0);
  for (std::size_t c = 0; c < clusters; ++c) {
    for (std::size_t i = 0; i < m; ++i) mean[c] += rate[c * m + i];
    mean[c] /= static_cast<double>(m);
  }
  double sum = 0.0;
  for (std::size_t c = 0; c + 1 < clusters; ++c) sum += (mean[c + 1] - mean[c]) * (mean[c + 1] - mean[c]);
  return std::sqrt(sum / (2.0 * static_cast<double>(clusters - 1)));
}

TEST(SensorModel, GyroWhiteNoiseHasTheAllanDeviationOfItsDensity) {
  // 400 s at 1 kHz; at tau = 0.01, 0.1 and 1 s there are 40 000, 4 000 and 400 clusters: the relative standard
  // error of the estimate is about 1 / sqrt(2 (clusters - 1)), 3.5 % at 400, so 12 % is over 3 sigma.
  const double n = 7e-5;
  const std::vector<double> q = gyro_q(gyro_only(n, 0.0), 400000);
  for (std::size_t m : {10U, 100U, 1000U}) {
    const double tau = static_cast<double>(m) * kDt;
    EXPECT_NEAR(allan_deviation(q, m), n / std::sqrt(tau), 0.12 * n / std::sqrt(tau)) << "tau " << tau;
  }
}

TEST(SensorModel, GyroBiasRandomWalkHasTheAllanDeviationOfItsDensity) {
  // K alone: sigma(tau) = K sqrt(tau / 3). A random walk's Allan variance estimate is noisier than white
  // noise's (neighbouring differences correlate): 400 s, tau = 1 and 4 s (400 and 100 clusters), 25 %.
  const double k = 2e-5;
  const std::vector<double> q = gyro_q(gyro_only(0.0, k, 11), 400000);
  for (std::size_t m : {1000U, 4000U}) {
    const double tau = static_cast<double>(m) * kDt;
    EXPECT_NEAR(allan_deviation(q, m), k * std::sqrt(tau / 3.0), 0.25 * k * std::sqrt(tau / 3.0)) << "tau " << tau;
  }
}

TEST(SensorModel, GyroNoiseAndWalkTogetherAddAsVariances) {
  // sigma^2(tau) = N^2 / tau + K^2 tau / 3; at tau = 1 s with N = 1e-4 and K = 1e-4 the two are 1e-8 and 3.3e-9.
  const double n = 1e-4, k = 1e-4;
  const std::vector<double> q = gyro_q(gyro_only(n, k, 5), 400000);
  const double expected = std::sqrt(n * n / 1.0 + k * k * 1.0 / 3.0);
  EXPECT_NEAR(allan_deviation(q, 1000), expected, 0.15 * expected);
}

TEST(SensorModel, InsAttitudeErrorIsFirstOrderGaussMarkov) {
  // tau = 0.05 s (50 samples) over 200 s: 4 000 correlation times. Stationary variance sigma^2 and lag-1
  // autocorrelation phi = exp(-dt / tau) = 0.98020; the variance of a correlated series' sample variance is
  // about 2 sigma^4 tau / T (10 % at 3 sigma here), phi's about (1 - phi^2) / n.
  SensorConfig c;
  c.sample_period_s = kDt;
  c.overrides.ins_attitude_gm_sigma_rad = {1e-3, 1e-3, 1e-3};
  c.overrides.ins_attitude_gm_tau_s = 0.05;
  SensorNoise noise(c);
  const std::size_t n = 200000;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    SensorSample s{};
    noise.apply(s);
    x[i] = s.attitude.theta_rad;
  }
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(n);
  double var = 0.0, cov = 0.0;
  for (std::size_t i = 0; i < n; ++i) var += (x[i] - mean) * (x[i] - mean);
  for (std::size_t i = 0; i + 1 < n; ++i) cov += (x[i] - mean) * (x[i + 1] - mean);
  EXPECT_NEAR(std::sqrt(var / static_cast<double>(n)), 1e-3, 0.1e-3);
  EXPECT_NEAR(cov / var, std::exp(-kDt / 0.05), 0.003);
}

TEST(SensorModel, LatencyDelaysTheTruthByWholeAndFractionalSamples) {
  // Truth q(t) = t rad/s (a ramp, k dt at sample k); 2.5 ms of latency reports q = k dt - 2.5e-3 once the
  // history is full (exact: the interpolation is linear). Jitter moves it within +-0.2 ms.
  for (double jitter : {0.0, 2e-4}) {
    SensorConfig c;
    c.sample_period_s = kDt;
    c.overrides.latency_s = 2.5e-3;
    c.overrides.jitter_s = jitter;
    SensorNoise noise(c);
    for (int k = 0; k < 100; ++k) {
      SensorSample s{};
      s.rates.q_rad_s = k * kDt;
      noise.apply(s);
      if (k < 4) continue;
      if (jitter == 0.0) {
        EXPECT_NEAR(s.rates.q_rad_s, k * kDt - 2.5e-3, 1e-15) << k;
      } else {
        EXPECT_LE(std::abs(s.rates.q_rad_s - (k * kDt - 2.5e-3)), 2e-4 + 1e-15) << k;
      }
    }
  }
}

TEST(SensorModel, QuantisationRoundsToTheLsb) {
  SensorConfig c;
  c.sample_period_s = kDt;
  c.overrides.lsb_rate_rad_s = 1e-3;
  c.overrides.lsb_attitude_rad = 1e-4;
  SensorNoise noise(c);
  SensorSample s{};
  s.rates.p_rad_s = 0.0123456;   // nearest multiple of 1e-3: 0.012
  s.attitude.phi_rad = 0.01236;  // of 1e-4: 0.0124
  noise.apply(s);
  EXPECT_NEAR(s.rates.p_rad_s, 0.012, 1e-15);
  EXPECT_NEAR(s.attitude.phi_rad, 0.0124, 1e-15);
}

TEST(SensorModel, EveryNoisyRunIsReproducibleFromItsSeed) {
  SensorConfig a;
  a.preset = SensorPreset::mems;
  SensorConfig b = a;
  b.seed = 2;
  SensorNoise n1(a), n2(a), n3(b);
  bool differs = false;
  for (int k = 0; k < 1000; ++k) {
    SensorSample s1{}, s2{}, s3{};
    n1.apply(s1);
    n2.apply(s2);
    n3.apply(s3);
    ASSERT_EQ(s1.rates.q_rad_s, s2.rates.q_rad_s);
    ASSERT_EQ(s1.attitude.theta_rad, s2.attitude.theta_rad);
    differs = differs || s1.rates.q_rad_s != s3.rates.q_rad_s;
  }
  EXPECT_TRUE(differs);
}

TEST(SensorModel, PresetsAreOverriddenByKeyInAnyOrderAndDeclaredToTheFirmware) {
  SimConfig cfg;
  apply_setting(cfg, "sensor.gyro.noise_density_rad_s_rthz", "1e-4");
  apply_setting(cfg, "sensor.preset", "mems");
  finalize(cfg);
  EXPECT_EQ(cfg.sensor.model().gyro_noise_density_rad_s_rthz[1], 1e-4);      // the key, set before the preset
  EXPECT_EQ(cfg.sensor.model().ins_attitude_white_rad[0], preset_model(SensorPreset::mems).ins_attitude_white_rad[0]);
  // Declared: N / sqrt(dt) with the rate LSB's LSB / sqrt(12) in quadrature.
  const double lsb = preset_model(SensorPreset::mems).lsb_rate_rad_s;
  EXPECT_NEAR(cfg.firmware.controller.sensing.rate_noise_rad_s[0], std::hypot(1e-4 / std::sqrt(1e-3), lsb / std::sqrt(12.0)),
              1e-15);
  EXPECT_EQ(get_setting(cfg, "sensor.gyro.noise_density_rad_s_rthz"), "1e-04,1e-04,1e-04");
  // The plain white-noise keys are not declared, and the ideal preset declares nothing.
  SimConfig plain;
  apply_setting(plain, "sensor.noise_rate_rad_s", "2e-3,2e-3,2e-3");
  finalize(plain);
  EXPECT_EQ(plain.firmware.controller.sensing.rate_noise_rad_s[0], 0.0);
  // sensor.declare=off keeps the firmware uninformed.
  SimConfig off;
  apply_setting(off, "sensor.preset", "mems");
  apply_setting(off, "sensor.declare", "off");
  finalize(off);
  EXPECT_EQ(off.firmware.controller.sensing.rate_noise_rad_s[0], 0.0);
  // A campaign changes the model of a finalized configuration: the declaration follows it; a declaration set
  // by key is the firmware's own and stays.
  apply_setting(cfg, "sensor.gyro.noise_density_rad_s_rthz", "2e-4");
  finalize(cfg);
  EXPECT_NEAR(cfg.firmware.controller.sensing.rate_noise_rad_s[2],
              std::hypot(2e-4 / std::sqrt(1e-3), lsb / std::sqrt(12.0)), 1e-15);
  apply_setting(cfg, "sensing.rate_noise_rad_s", "1e-3");
  finalize(cfg);
  EXPECT_EQ(cfg.firmware.controller.sensing.rate_noise_rad_s[0], 1e-3);
  EXPECT_THROW(apply_setting(cfg, "sensor.preset", "consumer"), ConfigError);
  EXPECT_THROW(apply_setting(cfg, "sensor.latency_s", "0.1"), ConfigError);
}

}  // namespace
}  // namespace svsim
