// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/nodes/nodes.hpp"

#include <algorithm>
#include <cmath>

#include "svfc/hal/can/secured.hpp"  // kSensorAuthId (SENS_AUTH), one of the sensor node's IDs

namespace svsim {

namespace can = svfc::hal::can;

SensorSample sample_of(const State& x, std::uint16_t seq) {
  SensorSample s;
  s.attitude = {std::remainder(x(kPhi), 2 * M_PI), std::remainder(x(kTheta), 2 * M_PI),
                static_cast<std::uint8_t>(seq & 0xFFU), false};
  s.rates = {x(kP), x(kQ), x(kR), false};
  s.velocity = {std::remainder(x(kPsi), 2 * M_PI), x(kV), x(kW), false};
  return s;
}

SensorModel preset_model(SensorPreset p) {
  SensorModel m;
  switch (p) {
    case SensorPreset::ideal:
      break;
    case SensorPreset::tactical:
      // A FOG-class tactical IMU in a DVL-aided INS (docs/sensing.md 1: the datasheet classes).
      m.gyro_noise_density_rad_s_rthz = {1.5e-5, 1.5e-5, 1.5e-5};
      m.gyro_bias_random_walk_rad_s2_rthz = {1e-8, 1e-8, 1e-8};
      m.gyro_turn_on_bias_rad_s = {5e-6, 5e-6, 5e-6};
      m.ins_attitude_gm_sigma_rad = {5e-5, 5e-5, 1e-4};
      m.ins_attitude_gm_tau_s = 60.0;
      m.ins_attitude_white_rad = {2e-5, 2e-5, 2e-5};
      m.dvl_noise_m_s = {3e-3, 3e-3};
      m.dvl_turn_on_bias_m_s = {1e-3, 1e-3};
      m.lsb_attitude_rad = 1e-6;
      m.lsb_rate_rad_s = 1e-6;
      m.lsb_velocity_m_s = 1e-4;
      m.latency_s = 5e-4;
      m.jitter_s = 5e-5;
      break;
    case SensorPreset::mems:
      // An industrial MEMS IMU in an aided AHRS/INS (docs/sensing.md 1).
      m.gyro_noise_density_rad_s_rthz = {7e-5, 7e-5, 7e-5};
      m.gyro_bias_random_walk_rad_s2_rthz = {2e-5, 2e-5, 2e-5};
      m.gyro_turn_on_bias_rad_s = {5e-4, 5e-4, 5e-4};
      m.ins_attitude_gm_sigma_rad = {1e-4, 1e-4, 2e-4};
      m.ins_attitude_gm_tau_s = 20.0;
      m.ins_attitude_white_rad = {1.7e-4, 1.7e-4, 1.7e-4};
      m.dvl_noise_m_s = {1e-2, 1e-2};
      m.dvl_turn_on_bias_m_s = {2e-3, 2e-3};
      m.lsb_attitude_rad = 1e-5;
      m.lsb_rate_rad_s = 1e-4;
      m.lsb_velocity_m_s = 1e-3;
      m.latency_s = 1e-3;
      m.jitter_s = 2e-4;
      break;
  }
  return m;
}

SensorModel SensorConfig::unset_model() {
  const double n = std::nan("");
  SensorModel m;
  for (auto* a : {&m.gyro_noise_density_rad_s_rthz, &m.gyro_bias_random_walk_rad_s2_rthz, &m.gyro_turn_on_bias_rad_s,
                  &m.ins_attitude_gm_sigma_rad, &m.ins_attitude_white_rad})
    a->fill(n);
  m.dvl_noise_m_s.fill(n);
  m.dvl_turn_on_bias_m_s.fill(n);
  for (double* x : {&m.ins_attitude_gm_tau_s, &m.lsb_attitude_rad, &m.lsb_rate_rad_s, &m.lsb_velocity_m_s,
                    &m.latency_s, &m.jitter_s})
    *x = n;
  return m;
}

SensorModel SensorConfig::model() const {
  SensorModel m = preset_model(preset);
  const auto take = [](double& out, double over) {
    if (!std::isnan(over)) out = over;
  };
  for (std::size_t i = 0; i < 3; ++i) {
    take(m.gyro_noise_density_rad_s_rthz[i], overrides.gyro_noise_density_rad_s_rthz[i]);
    take(m.gyro_bias_random_walk_rad_s2_rthz[i], overrides.gyro_bias_random_walk_rad_s2_rthz[i]);
    take(m.gyro_turn_on_bias_rad_s[i], overrides.gyro_turn_on_bias_rad_s[i]);
    take(m.ins_attitude_gm_sigma_rad[i], overrides.ins_attitude_gm_sigma_rad[i]);
    take(m.ins_attitude_white_rad[i], overrides.ins_attitude_white_rad[i]);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    take(m.dvl_noise_m_s[i], overrides.dvl_noise_m_s[i]);
    take(m.dvl_turn_on_bias_m_s[i], overrides.dvl_turn_on_bias_m_s[i]);
  }
  take(m.ins_attitude_gm_tau_s, overrides.ins_attitude_gm_tau_s);
  take(m.lsb_attitude_rad, overrides.lsb_attitude_rad);
  take(m.lsb_rate_rad_s, overrides.lsb_rate_rad_s);
  take(m.lsb_velocity_m_s, overrides.lsb_velocity_m_s);
  take(m.latency_s, overrides.latency_s);
  take(m.jitter_s, overrides.jitter_s);
  return m;
}

bool SensorConfig::noisy() const {
  const SensorModel m = model();
  const auto any = [](const auto& a) {
    for (double v : a) {
      if (v != 0.0) return true;
    }
    return false;
  };
  for (const auto* a : {&noise_attitude_rad, &bias_attitude_rad, &noise_rate_rad_s, &bias_rate_rad_s,
                        &m.gyro_noise_density_rad_s_rthz, &m.gyro_bias_random_walk_rad_s2_rthz,
                        &m.gyro_turn_on_bias_rad_s, &m.ins_attitude_gm_sigma_rad, &m.ins_attitude_white_rad}) {
    if (any(*a)) return true;
  }
  for (const auto* a : {&noise_velocity_m_s, &bias_velocity_m_s, &m.dvl_noise_m_s, &m.dvl_turn_on_bias_m_s}) {
    if (any(*a)) return true;
  }
  return m.lsb_attitude_rad > 0.0 || m.lsb_rate_rad_s > 0.0 || m.lsb_velocity_m_s > 0.0 || m.latency_s > 0.0 ||
         m.jitter_s > 0.0;
}

DeclaredNoise declared_noise(const SensorConfig& c) {
  const SensorModel m = c.model();
  const double dt = c.sample_period_s;
  const auto q = [](double lsb) { return lsb / std::sqrt(12.0); };
  DeclaredNoise d;
  for (std::size_t i = 0; i < 3; ++i) {
    d.rate_rad_s[i] = std::hypot(m.gyro_noise_density_rad_s_rthz[i] / std::sqrt(dt), q(m.lsb_rate_rad_s));
    d.attitude_rad[i] = std::hypot(m.ins_attitude_white_rad[i], q(m.lsb_attitude_rad));
  }
  d.velocity_m_s = std::hypot(std::max(m.dvl_noise_m_s[0], m.dvl_noise_m_s[1]), q(m.lsb_velocity_m_s));
  return d;
}

SensorNoise::SensorNoise(const SensorConfig& c) : c_(c), m_(c.model()), noisy_(c.noisy()), state_(c.seed) {}

double SensorNoise::uniform() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return static_cast<double>((z ^ (z >> 31U)) >> 11U) * 0x1.0p-53;
}

double SensorNoise::gauss() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform(), u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  have_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

namespace {

double quantised(double x, double lsb) { return lsb > 0.0 ? lsb * std::round(x / lsb) : x; }

/// a + f (b - a) for angles: the short way round, wrapped to (-pi, pi].
double lerp_angle(double a, double b, double f) { return std::remainder(a + f * std::remainder(b - a, 2 * M_PI), 2 * M_PI); }

}  // namespace

void SensorNoise::apply(SensorSample& s) {
  if (!noisy_) return;
  const double dt = c_.sample_period_s;
  const bool delayed = m_.latency_s > 0.0 || m_.jitter_s > 0.0;
  if (!started_) {
    // Turn-on: the biases drawn once, the INS error in its stationary distribution (only the channels that
    // have them draw, so a model of white noise alone keeps the plain keys' stream).
    for (std::size_t i = 0; i < 3; ++i) {
      if (m_.gyro_turn_on_bias_rad_s[i] > 0.0) gyro_bias_[i] = m_.gyro_turn_on_bias_rad_s[i] * gauss();
      if (m_.ins_attitude_gm_sigma_rad[i] > 0.0) gm_[i] = m_.ins_attitude_gm_sigma_rad[i] * gauss();
    }
    for (std::size_t i = 0; i < 2; ++i) {
      if (m_.dvl_turn_on_bias_m_s[i] > 0.0) dvl_bias_[i] = m_.dvl_turn_on_bias_m_s[i] * gauss();
    }
    started_ = true;
  }
  if (delayed) {
    // The truth at t - latency - jitter_k, interpolated between the two samples around it.
    head_ = (head_ + 1) % kHistory;
    history_[head_] = s;
    filled_ = std::min(filled_ + 1, kHistory);
    double lag = m_.latency_s / dt;
    if (m_.jitter_s > 0.0) lag += (2.0 * uniform() - 1.0) * m_.jitter_s / dt;
    // Not beyond the oldest sample held (the first samples after start-up have less history).
    lag = std::clamp(lag, 0.0, std::max(0.0, static_cast<double>(filled_ - 1) - 1e-9));
    const auto whole = static_cast<std::size_t>(std::floor(lag));
    const double f = lag - static_cast<double>(whole);
    const SensorSample& a = history_[(head_ + kHistory - whole) % kHistory];
    const SensorSample& b = history_[(head_ + kHistory - std::min(whole + 1, filled_ - 1)) % kHistory];
    const auto mix = [f](double x, double y) { return x + f * (y - x); };
    s.attitude.phi_rad = lerp_angle(a.attitude.phi_rad, b.attitude.phi_rad, f);
    s.attitude.theta_rad = lerp_angle(a.attitude.theta_rad, b.attitude.theta_rad, f);
    s.velocity.psi_rad = lerp_angle(a.velocity.psi_rad, b.velocity.psi_rad, f);
    s.rates.p_rad_s = mix(a.rates.p_rad_s, b.rates.p_rad_s);
    s.rates.q_rad_s = mix(a.rates.q_rad_s, b.rates.q_rad_s);
    s.rates.r_rad_s = mix(a.rates.r_rad_s, b.rates.r_rad_s);
    s.velocity.v_m_s = mix(a.velocity.v_m_s, b.velocity.v_m_s);
    s.velocity.w_m_s = mix(a.velocity.w_m_s, b.velocity.w_m_s);
  }
  double* att[3] = {&s.attitude.phi_rad, &s.attitude.theta_rad, &s.velocity.psi_rad};
  double* rate[3] = {&s.rates.p_rad_s, &s.rates.q_rad_s, &s.rates.r_rad_s};
  double* vel[2] = {&s.velocity.v_m_s, &s.velocity.w_m_s};
  // The plain keys first, in their original order (a run with only them draws exactly as it always did).
  for (std::size_t i = 0; i < 3; ++i)
    *att[i] = std::remainder(*att[i] + c_.bias_attitude_rad[i] + c_.noise_attitude_rad[i] * gauss(), 2 * M_PI);
  for (std::size_t i = 0; i < 3; ++i) *rate[i] += c_.bias_rate_rad_s[i] + c_.noise_rate_rad_s[i] * gauss();
  for (std::size_t i = 0; i < 2; ++i) *vel[i] += c_.bias_velocity_m_s[i] + c_.noise_velocity_m_s[i] * gauss();
  // The field model.
  const double phi = m_.ins_attitude_gm_tau_s > 0.0 ? std::exp(-dt / m_.ins_attitude_gm_tau_s) : 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double n = m_.gyro_noise_density_rad_s_rthz[i], k = m_.gyro_bias_random_walk_rad_s2_rthz[i];
    double e = gyro_bias_[i];
    if (n > 0.0) e += n / std::sqrt(dt) * gauss();
    *rate[i] = quantised(*rate[i] + e, m_.lsb_rate_rad_s);
    if (k > 0.0) gyro_bias_[i] += k * std::sqrt(dt) * gauss();
    const double sg = m_.ins_attitude_gm_sigma_rad[i], w = m_.ins_attitude_white_rad[i];
    double a = gm_[i];
    if (w > 0.0) a += w * gauss();
    *att[i] = std::remainder(quantised(*att[i] + a, m_.lsb_attitude_rad), 2 * M_PI);
    if (sg > 0.0) gm_[i] = phi * gm_[i] + sg * std::sqrt(1.0 - phi * phi) * gauss();
  }
  for (std::size_t i = 0; i < 2; ++i) {
    double e = dvl_bias_[i];
    if (m_.dvl_noise_m_s[i] > 0.0) e += m_.dvl_noise_m_s[i] * gauss();
    *vel[i] = quantised(*vel[i] + e, m_.lsb_velocity_m_s);
  }
}

std::array<svfc::hal::CanFrame, 3> SensorNode::frames(const State& x) {
  SensorSample s = sample_of(x, seq_);
  if (noisy_) noise_.apply(s);
  std::array<svfc::hal::CanFrame, 3> f{};
  // Sensor values saturate (flagged) rather than fail; non-finite states never reach here (the plant
  // stops first), so encode cannot fail.
  (void)can::encode(s.attitude, counter_, f[0]);
  (void)can::encode(s.rates, counter_, f[1]);
  (void)can::encode(s.velocity, counter_, f[2]);
  std::uint8_t c = 0;
  (void)can::decode(f[0], decoded_.attitude, c);
  (void)can::decode(f[1], decoded_.rates, c);
  (void)can::decode(f[2], decoded_.velocity, c);
  counter_ = static_cast<std::uint8_t>((counter_ + 1U) & 0x0FU);
  ++seq_;
  return f;
}

svfc::hal::CanFrame SensorNode::fd_frame(const State& x) {
  SensorSample s = sample_of(x, seq_);
  if (noisy_) noise_.apply(s);
  svfc::hal::CanFrame f{};
  const can::SensorSampleFd m{s.attitude, s.rates, s.velocity};
  (void)can::encode(m, counter_, f);  // cannot fail, as in frames()
  can::SensorSampleFd d{};
  std::uint8_t c = 0;
  (void)can::decode(f, d, c);
  decoded_ = {d.attitude, d.rates, d.velocity};
  counter_ = static_cast<std::uint8_t>((counter_ + 1U) & 0x0FU);
  ++seq_;
  return f;
}

std::size_t SensorNode::sample_frames(const State& x, bool can_fd, std::array<svfc::hal::CanFrame, 3>& out) {
  if (can_fd) {
    out[0] = fd_frame(x);
    return 1;
  }
  out = frames(x);
  return out.size();
}

Vec5 quantized_command(const Vec5& u) {
  Vec5 out = u;
  for (std::uint8_t i = 0; i < 5; ++i) {
    svfc::hal::CanFrame f;
    can::ActuatorCommand cmd{i, u(i), false};
    std::uint8_t c = 0;
    if (can::encode(cmd, 0, f) == svfc::Status::ok && can::decode(f, cmd, c) == svfc::Status::ok)
      out(i) = cmd.deflection_rad;
  }
  return out;
}

Vec5 quantized_feedback(const Vec5& u) {
  Vec5 out = u;
  for (std::uint8_t i = 0; i < 5; ++i) {
    svfc::hal::CanFrame f;
    can::ActuatorFeedback fb{i, u(i), false, false};
    std::uint8_t c = 0;
    if (can::encode(fb, 0, f) == svfc::Status::ok && can::decode(f, fb, c) == svfc::Status::ok)
      out(i) = fb.deflection_rad;
  }
  return out;
}

ActuatorNodeConfig for_firmware(ActuatorNodeConfig c, double keepalive_ms, const std::array<double, 5>& travel_rad) {
  // In ms, then / 1000: 3 x 50 ms is exactly 0.15 s.
  if (c.timeout_keepalives > 0.0) c.timeout_s = c.timeout_keepalives * keepalive_ms / 1000.0;
  return with_travel_limits(c, travel_rad);
}

bool SensorNode::judge(const svfc::hal::CanFrame& f) {
  const bool own = !f.error && !f.extended && f.id >= can::kSensorAttitudeId && f.id <= can::kSensorAuthId;
  if (own) (void)rejects_.add(svfc::Status::spoofed);
  return own;
}

ActuatorNodeConfig with_travel_limits(ActuatorNodeConfig c, const std::array<double, 5>& travel_rad) {
  for (std::size_t i = 0; i < 5; ++i) {
    c.accept_limit_rad[i] = std::min(c.accept_limit_rad[i], travel_rad[i] + 0.5 * can::kDeflectionLsbRad);
  }
  return c;
}

ActuatorNodes::ActuatorNodes(const ActuatorNodeConfig& cfg, const Vec5& neutral_rad)
    : cfg_(cfg), neutral_(neutral_rad), command_(neutral_rad) {}

ActuatorNodes::Outcome ActuatorNodes::handle(const svfc::hal::CanFrame& f, double t_s) {
  if (!f.error && !f.extended && can::is_feedback_id(f.id)) {
    // The nodes' own position-report IDs: another transmitter sent this (no socket receives its own).
    (void)counters_.rejects.add(svfc::Status::spoofed);
    return Outcome::rejected;
  }
  if (!can::is_command_id(f.id) || f.error) return Outcome::not_for_us;
  std::uint8_t ctr = 0;
  if (can::is_curve_id(f.id)) {
    can::ActuatorCurve cv;
    const svfc::Status decoded = can::decode(f, cv, ctr);  // before admit() reads cv
    const Outcome o = admit(decoded, cv.index, cv.deflection_rad, ctr, cv.keepalive, t_s);
    if (o != Outcome::rejected) {
      const can::CurveCoefficients k = can::coefficients(cv, cfg_.curve_span_s);
      curve_[cv.index] = {true, cv.deflection_rad, k.slope_rad_s, k.curvature_rad_s2,
                          t_s - static_cast<double>(cv.age_periods) * cfg_.curve_period_s};
      command_(cv.index) = curve_at(cv.index, t_s);
    }
    return o;
  }
  can::ActuatorCommand cmd;
  const svfc::Status decoded = can::decode(f, cmd, ctr);
  const Outcome o = admit(decoded, cmd.index, cmd.deflection_rad, ctr, cmd.keepalive, t_s);
  if (o != Outcome::rejected) {
    command_(cmd.index) = cmd.deflection_rad;
    curve_[cmd.index].on = false;
  }
  return o;
}

ActuatorNodes::Outcome ActuatorNodes::admit(svfc::Status s, std::uint8_t index, double deflection_rad, std::uint8_t ctr,
                                            bool keepalive, double t_s) {
  if (s == svfc::Status::ok && !(std::abs(deflection_rad) <= cfg_.accept_limit_rad[index]))
    s = svfc::Status::out_of_range;
  svfc::hal::can::SequenceCheck& seq = seq_[index];
  if (s == svfc::Status::ok) s = seq.check(ctr);
  if (s != svfc::Status::ok) {
    (void)counters_.rejects.add(s);
    return Outcome::rejected;
  }
  seq.commit(ctr);
  last_valid_t_[index] = t_s;
  live_[index] = true;
  if (keepalive) {
    ++counters_.keepalives;
    return Outcome::keepalive;
  }
  ++counters_.accepted;
  return Outcome::accepted;
}

double ActuatorNodes::curve_at(std::size_t i, double t_s) const {
  const Curve& c = curve_[i];
  const double s = std::clamp(t_s - c.t0_s, 0.0, cfg_.curve_span_s);
  return std::clamp(c.u0 + c.b * s + c.c * s * s, -cfg_.accept_limit_rad[i], cfg_.accept_limit_rad[i]);
}

void ActuatorNodes::tick(double t_s) {
  for (std::size_t i = 0; i < 5; ++i) {
    if (live_[i] && t_s - last_valid_t_[i] > cfg_.timeout_s + 1e-9) {
      live_[i] = false;
      curve_[i].on = false;
      command_(static_cast<Eigen::Index>(i)) = neutral_(static_cast<Eigen::Index>(i));
      ++counters_.timeouts;
    } else if (live_[i] && curve_[i].on) {
      command_(static_cast<Eigen::Index>(i)) = curve_at(i, t_s);
    }
  }
}

ActuatorNodeConfig with_curves(ActuatorNodeConfig c, double dt_s, double hold_span_s) {
  c.curve_period_s = dt_s;
  const double periods = dt_s > 0.0 ? std::round(hold_span_s / dt_s) : 1.0;
  c.curve_span_s = std::max(1.0, periods) * dt_s;
  return c;
}

long feedback_period_steps(double feedback_ms, double dt_s) {
  if (!(feedback_ms > 0.0)) return 0;
  const long n = std::lround(feedback_ms * 1e-3 / dt_s);
  return n < 1 ? 1 : n;
}

std::size_t ActuatorNodes::feedback(long k, long period_steps, const Vec5& position_rad, std::uint8_t at_travel,
                                    std::array<svfc::hal::CanFrame, 5>& out, std::uint8_t silent) {
  if (period_steps <= 0 || k % period_steps != 0) return 0;
  std::size_t n = 0;
  for (std::uint8_t i = 0; i < 5; ++i) {
    if (((static_cast<unsigned>(silent) >> i) & 1U) != 0U) continue;
    const can::ActuatorFeedback fb{i, position_rad(i), ((static_cast<unsigned>(at_travel) >> i) & 1U) != 0U, !live_[i]};
    if (can::encode(fb, fb_ctr_[i], out[n]) != svfc::Status::ok) continue;  // not finite: the plant stops first
    fb_ctr_[i] = static_cast<std::uint8_t>((fb_ctr_[i] + 1U) & 0x0FU);
    ++n;
  }
  return n;
}

bool ActuatorNodes::any_neutral() const {
  for (bool l : live_) {
    if (!l) return true;
  }
  return false;
}

}  // namespace svsim
