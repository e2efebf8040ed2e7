// SPDX-License-Identifier: BSD-3-Clause
// Measurement conditioning (docs/model.md 4.12 "Measurement conditioning"): the measurements the law sees,
// estimated from the noisy samples with the firmware's own model, so that sensor noise does not reach the
// command (and the event trigger) at the sample rate.
//
// Per axis, three scalar steady-state Kalman filters, each on a random walk driven by a known input:
//   body rate     w^-  = w + dt alpha          (alpha: the model's body angular acceleration for the period:
//                                               known dynamics, the deflection in force, the observer's
//                                               disturbance estimate; ControlNode-independent, set by predict())
//                 w    = w^- + K_w (y_w - w^-)
//   attitude      x^-  = x + dt (H w + c)      (a complementary filter: the conditioned rates carry the
//                 x    = x^- + K_x i,  c += K_c i / dt,  i = wrap(y_x - x^-)   high frequencies, the attitude
//                                               samples the low ones; c absorbs a constant rate bias,
//                                               K_c = K_x^2 / 4: critically damped)
//   velocity      v    = v + K_v (y_v - v)     (v and w of the body, no model input)
// The gain of each is the steady-state Kalman gain of that random walk (random_walk_gain): the process noise
// is the model error the filter allows per period (sensing.model_accel_error_rad_s2 x dt for the rates, the
// rate estimate's own error x dt for the attitude, sensing.model_velocity_error_m_s2 x dt for v and w), the
// measurement noise the sensor's declared noise per sample. A declared noise of zero makes that gain exactly
// 1: the channel is the measurement itself, bit for bit, so a firmware that declares ideal sensors flies
// exactly as without this stage. The conditioned rates are w + H^-1 c (bias-corrected).
// Allocation-free, noexcept; update() is O(1): one 3x3 solve (H^-1 c) and a few products.
#pragma once

#include <array>
#include <cmath>
#include <type_traits>

#include "svfc/core/controller_config.hpp"
#include "svfc/core/math.hpp"
#include "svfc/core/measurement.hpp"
#include "svfc/model/kinematics.hpp"

namespace svfc::core {

/// The steady-state Kalman filter of x_{k+1} = x_k + u_k + w_k (Var w = q) measured as y = x + v (Var v = r).
struct RandomWalkGain {
  double k;            ///< Gain: x = x^- + k (y - x^-).
  double p_posterior;  ///< Variance of the estimate's error after the correction (k r).
};

/// P^- = (q + sqrt(q^2 + 4 q r)) / 2 (the positive root of P^-^2 - q P^- - q r = 0), k = P^- / (P^- + r).
/// r = 0 (an exact measurement) gives k = 1 and p_posterior = 0; q = 0 with r > 0 gives k = 0 (a filter that
/// trusts its model only): check() refuses a zero model error with a declared noise. O(1).
[[nodiscard]] inline RandomWalkGain random_walk_gain(double q, double r) noexcept {
  if (!(r > 0.0)) return {1.0, 0.0};
  if (!(q > 0.0)) return {0.0, 0.0};
  const double pm = 0.5 * (q + std::sqrt(q * q + 4.0 * q * r));
  const double k = pm / (pm + r);
  return {k, k * r};
}

/// The gains of the three filters and the noise left on each conditioned channel (1 sigma per sample).
struct ConditioningGains {
  std::array<double, kAxes> k_rate{1.0, 1.0, 1.0}, k_attitude{1.0, 1.0, 1.0}, k_bias{0.0, 0.0, 0.0};
  double k_velocity = 1.0;
  std::array<double, kAxes> rate_sigma{}, attitude_sigma{};  ///< rad/s, rad: what the law still sees.
  double velocity_sigma = 0.0;                               ///< m/s.
  [[nodiscard]] bool active() const noexcept {
    return k_rate[0] < 1.0 || k_rate[1] < 1.0 || k_rate[2] < 1.0 || k_attitude[0] < 1.0 || k_attitude[1] < 1.0 ||
           k_attitude[2] < 1.0 || k_velocity < 1.0;
  }
};

/// The gains for a declared sensor and model error at the control period dt_s (the rule of the header).
[[nodiscard]] inline ConditioningGains conditioning_gains(const SensingConfig& s, double dt_s) noexcept {
  ConditioningGains g;
  for (std::size_t i = 0; i < kAxes; ++i) {
    const double qa = s.model_accel_error_rad_s2[i] * dt_s;
    const RandomWalkGain w = random_walk_gain(qa * qa, s.rate_noise_rad_s[i] * s.rate_noise_rad_s[i]);
    g.k_rate[i] = w.k;
    g.rate_sigma[i] = std::sqrt(w.p_posterior);
    // The attitude's prediction error per period: the rate estimate's error over dt (the rate's own error
    // when the rate is exact but the attitude is noisy: the model error over dt^2 / 2).
    const double qx = w.p_posterior > 0.0 ? w.p_posterior * dt_s * dt_s : 0.25 * qa * qa * dt_s * dt_s;
    const RandomWalkGain x = random_walk_gain(qx, s.attitude_noise_rad[i] * s.attitude_noise_rad[i]);
    g.k_attitude[i] = x.k;
    g.k_bias[i] = x.k < 1.0 ? 0.25 * x.k * x.k : 0.0;
    g.attitude_sigma[i] = std::sqrt(x.p_posterior);
  }
  const double qv = s.model_velocity_error_m_s2 * dt_s;
  const RandomWalkGain v = random_walk_gain(qv * qv, s.velocity_noise_m_s * s.velocity_noise_m_s);
  g.k_velocity = v.k;
  g.velocity_sigma = std::sqrt(v.p_posterior);
  return g;
}

template <typename T> class MeasurementConditioner {
 public:
  MeasurementConditioner(const SensingConfig& s, double dt_s) noexcept
      : gains_(conditioning_gains(s, dt_s)), active_(gains_.active()), dt_(T(dt_s)), inv_dt_(T(1.0 / dt_s)) {
    for (std::size_t i = 0; i < kAxes; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      k_rate_(k) = T(gains_.k_rate[i]);
      k_att_(k) = T(gains_.k_attitude[i]);
      k_bias_(k) = T(gains_.k_bias[i]);
    }
    k_vel_ = T(gains_.k_velocity);
  }

  /// False when every gain is 1 (ideal sensors declared): update() is then never needed.
  [[nodiscard]] bool active() const noexcept { return active_; }
  [[nodiscard]] const ConditioningGains& gains() const noexcept { return gains_; }

  /// Euler angles, body rates and v, w conditioned with the sample y; the first call after construction or
  /// reset() starts the filters at y. The deflections pass through unchanged.
  [[nodiscard]] Measurement<T> update(const Measurement<T>& y) noexcept {
    if (!started_) {
      rate_ = y.omega_body_rad_s;
      att_ = y.euler_rad;
      v_ = y.v_body_m_s;
      w_ = y.w_body_m_s;
      correction_.setZero();
      started_ = true;
      return conditioned(y);
    }
    const model::EulerTrig<T> trig = model::EulerTrig<T>::of(att_.x(), att_.y());
    const Vec3<T> x1_dot = model::euler_rate_matrix(trig) * rate_ + correction_;
    const Vec3<T> rate_pred = rate_ + dt_ * alpha_;
    rate_ = rate_pred + k_rate_.cwiseProduct(y.omega_body_rad_s - rate_pred);
    const Vec3<T> att_pred = att_ + dt_ * x1_dot;
    for (Eigen::Index i = 0; i < 3; ++i) {
      const T innovation = wrap(y.euler_rad(i) - att_pred(i));
      att_(i) = wrap(att_pred(i) + k_att_(i) * innovation);
      correction_(i) += k_bias_(i) * innovation * inv_dt_;
    }
    v_ += k_vel_ * (y.v_body_m_s - v_);
    w_ += k_vel_ * (y.w_body_m_s - w_);
    return conditioned(y);
  }

  /// The model's body angular acceleration over the coming period (rad/s^2), used by the next update().
  void predict(const Vec3<T>& alpha_body_rad_s2) noexcept { alpha_ = alpha_body_rad_s2; }

  /// A period without a sample (Controller::coast): the filters take the controller's prediction m as their
  /// state (m's rates are bias-corrected, as conditioned() returns them), so that the next update() starts
  /// from it. Before the first update() it does nothing. O(1).
  void coast(const Measurement<T>& m) noexcept {
    if (!started_) return;
    att_ = m.euler_rad;
    const model::EulerTrig<T> trig = model::EulerTrig<T>::of(att_.x(), att_.y());
    rate_ = m.omega_body_rad_s - model::euler_rate_matrix_inverse(trig) * correction_;
    v_ = m.v_body_m_s;
    w_ = m.w_body_m_s;
  }


  void reset() noexcept {
    started_ = false;
    alpha_.setZero();
    correction_.setZero();
  }

 private:
  static T wrap(T x) noexcept {
    using std::abs;
    using std::remainder;
    const T pi = T(3.14159265358979323846), two_pi = T(6.28318530717958647692);
    return abs(x) <= pi ? x : remainder(x, two_pi);
  }

  Measurement<T> conditioned(const Measurement<T>& y) const noexcept {
    Measurement<T> m = y;
    m.euler_rad = att_;
    const model::EulerTrig<T> trig = model::EulerTrig<T>::of(att_.x(), att_.y());
    m.omega_body_rad_s = rate_ + model::euler_rate_matrix_inverse(trig) * correction_;
    m.v_body_m_s = v_;
    m.w_body_m_s = w_;
    return m;
  }

  ConditioningGains gains_;
  bool active_;
  T dt_, inv_dt_;
  Vec3<T> k_rate_, k_att_, k_bias_;
  T k_vel_;
  bool started_ = false;
  Vec3<T> rate_ = Vec3<T>::Zero(), att_ = Vec3<T>::Zero(), correction_ = Vec3<T>::Zero();
  Vec3<T> alpha_ = Vec3<T>::Zero();
  T v_ = T(0), w_ = T(0);
};

/// What a constrained-flash build has in its place (controller_config.hpp kConstrainedFlash): never active.
template <typename T> class NoConditioner {
 public:
  NoConditioner(const SensingConfig& /*s*/, double /*dt_s*/) noexcept {}
  [[nodiscard]] static constexpr bool active() noexcept { return false; }
  [[nodiscard]] Measurement<T> update(const Measurement<T>& y) noexcept { return y; }
  void predict(const Vec3<T>& /*alpha_body_rad_s2*/) noexcept {}
  void coast(const Measurement<T>& /*m*/) noexcept {}
  void reset() noexcept {}
};

/// The conditioner of this build.
template <typename T>
using Conditioner = std::conditional_t<kConstrainedFlash, NoConditioner<T>, MeasurementConditioner<T>>;

}  // namespace svfc::core
