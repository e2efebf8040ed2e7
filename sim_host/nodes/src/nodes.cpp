// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/nodes/nodes.hpp"

#include <cmath>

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

bool SensorConfig::noisy() const {
  for (const auto* a : {&noise_attitude_rad, &bias_attitude_rad, &noise_rate_rad_s, &bias_rate_rad_s}) {
    for (double v : *a) {
      if (v != 0.0) return true;
    }
  }
  for (const auto* a : {&noise_velocity_m_s, &bias_velocity_m_s}) {
    for (double v : *a) {
      if (v != 0.0) return true;
    }
  }
  return false;
}

double SensorNoise::gauss() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const auto next = [this] {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return static_cast<double>((z ^ (z >> 31U)) >> 11U) * 0x1.0p-53;
  };
  const double u1 = 1.0 - next(), u2 = next();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  have_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

void SensorNoise::apply(SensorSample& s) {
  if (!c_.noisy()) return;
  double* att[3] = {&s.attitude.phi_rad, &s.attitude.theta_rad, &s.velocity.psi_rad};
  double* rate[3] = {&s.rates.p_rad_s, &s.rates.q_rad_s, &s.rates.r_rad_s};
  double* vel[2] = {&s.velocity.v_m_s, &s.velocity.w_m_s};
  for (std::size_t i = 0; i < 3; ++i)
    *att[i] = std::remainder(*att[i] + c_.bias_attitude_rad[i] + c_.noise_attitude_rad[i] * gauss(), 2 * M_PI);
  for (std::size_t i = 0; i < 3; ++i) *rate[i] += c_.bias_rate_rad_s[i] + c_.noise_rate_rad_s[i] * gauss();
  for (std::size_t i = 0; i < 2; ++i) *vel[i] += c_.bias_velocity_m_s[i] + c_.noise_velocity_m_s[i] * gauss();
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

ActuatorNodeConfig with_travel_limits(ActuatorNodeConfig c, const std::array<double, 5>& travel_rad) {
  for (std::size_t i = 0; i < 5; ++i) {
    c.accept_limit_rad[i] = std::min(c.accept_limit_rad[i], travel_rad[i] + 0.5 * can::kDeflectionLsbRad);
  }
  return c;
}

ActuatorNodes::ActuatorNodes(const ActuatorNodeConfig& cfg, const Vec5& neutral_rad)
    : cfg_(cfg), neutral_(neutral_rad), command_(neutral_rad) {}

ActuatorNodes::Outcome ActuatorNodes::handle(const svfc::hal::CanFrame& f, double t_s) {
  if (!can::is_actuator_id(f.id) || f.error) return Outcome::not_for_us;
  can::ActuatorCommand cmd;
  std::uint8_t ctr = 0;
  svfc::Status s = can::decode(f, cmd, ctr);
  if (s == svfc::Status::ok && !(std::abs(cmd.deflection_rad) <= cfg_.accept_limit_rad[cmd.index]))
    s = svfc::Status::out_of_range;
  svfc::hal::can::SequenceCheck& seq = seq_[cmd.index];
  if (s == svfc::Status::ok) s = seq.check(ctr);
  if (s != svfc::Status::ok) {
    (void)counters_.rejects.add(s);
    return Outcome::rejected;
  }
  seq.commit(ctr);
  command_(cmd.index) = cmd.deflection_rad;
  last_valid_t_[cmd.index] = t_s;
  live_[cmd.index] = true;
  if (cmd.keepalive) {
    ++counters_.keepalives;
    return Outcome::keepalive;
  }
  ++counters_.accepted;
  return Outcome::accepted;
}

void ActuatorNodes::tick(double t_s) {
  for (std::size_t i = 0; i < 5; ++i) {
    if (live_[i] && t_s - last_valid_t_[i] > cfg_.timeout_s + 1e-9) {
      live_[i] = false;
      command_(static_cast<Eigen::Index>(i)) = neutral_(static_cast<Eigen::Index>(i));
      ++counters_.timeouts;
    }
  }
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
