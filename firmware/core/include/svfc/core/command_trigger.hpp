// SPDX-License-Identifier: BSD-3-Clause
// Event trigger on the command itself (controller_config.hpp TriggerSpace effect and actuator), for the
// flyable profile: the test compares what would be sent with what was last sent, so the trigger and the bus
// speak the same quantity, after lag compensation and clipping.
//   effect    Delta = E (u - u_sent) with E u = [H B u; b_heave . u]: an event when any axis has
//             |Delta_i| > a_et |(E u_sent)_i| + g_effect_i (rad/s^2 for roll, pitch, yaw; m/s^2 for heave),
//             so a small cavitator change, which moves pitch a lot, is weighed by what it does;
//   actuator  an event when any actuator has |u_i - u_sent_i| > a_et |u_sent_i| + g_actuator_i (rad).
// The first update is always an event; disabled, every update is.
// Two regularisations against measurement noise (docs/model.md 4.12):
//   time    no event within min_interval_s of the last one (trigger.min_interval_s, whole periods, rounded up):
//           the minimum inter-event time holds by construction, whatever the noise;
//   space   with sensing.trigger_sigmas = kappa > 0, each effect threshold is at least kappa x the standard
//           deviation of the command effect that the conditioned sensor noise produces: through the law
//           (noise_floor()) and, on an axis whose flight-path governor saturates, through the path angle it then
//           follows (governed_noise(), weighted by 1 - the governor's slope each step: governed()).
// What an event refreshes (effect space): with trigger.residual_fraction = rho > 0, only the actuators whose
// change is needed: taken in decreasing order of their own effect change (max over the axes of |E_ij du_j|
// over that axis' threshold) until what the others' changes would still do is within rho x the threshold on
// every axis; the others keep the command they hold (no frame goes to them). rho = 0 refreshes all five.
// Allocation-free, O(1) (at most five passes over the 4 x 5 effect).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "svfc/core/conditioning.hpp"
#include "svfc/core/control_allocation.hpp"
#include "svfc/core/controller_config.hpp"
#include "svfc/core/math.hpp"

namespace svfc::core {

/// The law's slopes at zero error on axis i (noise_floor()): d tau_i / d e1_i and d tau_i / d e2_i. O(1).
struct LawSlopes {
  double de1 = 0.0, de2 = 0.0;
};
[[nodiscard]] inline LawSlopes law_slopes(const ControllerConfig& c, std::size_t i) noexcept {
  const double gain = c.event_gain ? 1.0 + c.a_et : 1.0;
  const double chi1 = c.effective_chi1();
  const double reach = c.chi2[i] + c.chi3[i] / c.boundary_layer + chi1 * chi1 / c.varsigma;
  return {gain * c.p[i] * reach, gain * (c.p[i] + reach)};
}

/// The lag compensation's lead: the largest lag over lag_target_s (1 without lag compensation). O(actuators).
[[nodiscard]] inline double lag_lead(const ControllerConfig& c) noexcept {
  double lead = 1.0;
  for (double lag : c.limits.lag_s) {
    if (c.lag_target_s > 0.0 && c.lag_target_s < lag) lead = std::max(lead, lag / c.lag_target_s);
  }
  return lead;
}

/// The standard deviation of the command effect (roll, pitch, yaw rad/s^2, heave m/s^2) that the noise left on
/// the conditioned measurements produces, through the law linearised at zero error and the lag compensation:
///   d tau_i / d e2_i = G (P_i + chi2_i + chi3_i / boundary_layer + chi1^2 / varsigma)   (N, S and the reaching
///   d tau_i / d e1_i = G P_i (chi2_i + chi3_i / boundary_layer + chi1^2 / varsigma)     law; G = 1 + a_et with
///   sigma_i = lead sqrt((d tau_i / d e2_i sigma_rate_i)^2 + (d tau_i / d e1_i sigma_att_i)^2)   event_gain)
///   sigma_heave = lead k_w sigma_w (the heave law's gain on w), lead = max lag / lag_target (1 without lag
///   compensation). The sign switching term has no finite slope: it counts as boundary_layer's. The
///   observer's response to the noise is left out (the rule's kappa covers it: docs/model.md 4.12). O(1).
[[nodiscard]] inline std::array<double, 4> noise_floor(const ControllerConfig& c, const ConditioningGains& g) noexcept {
  const double lead = lag_lead(c);
  std::array<double, 4> out{};
  for (std::size_t i = 0; i < kAxes; ++i) {
    const LawSlopes d = law_slopes(c, i);
    const double a = d.de2 * g.rate_sigma[i], b = d.de1 * g.attitude_sigma[i];
    out[i] = lead * std::sqrt(a * a + b * b);
  }
  out[3] = c.heave.enabled ? lead * c.heave.k_w * g.velocity_sigma : 0.0;
  return out;
}

/// The standard deviation of the command effect (pitch, yaw; rad/s^2) that the conditioned velocity noise adds
/// through a fully saturated flight-path governor (flight_path.hpp: x_r = path + sat(x_d - path) follows the
/// path angle and its filtered rate with weight 1 - slope). The path angle (path pitch for pitch, heading for
/// yaw) moves with the body's v and w as n / V, where n is the conditioned noise of either: white noise sigma_y
/// (sensing.velocity_noise_m_s) through the first-order filter of gain K (conditioning.hpp), of standard
/// deviation sigma_y sqrt(K / (2 - K)). The governor's rate estimate is a first-order filter (alpha = dt /
/// (filter_s + dt)) of the angle's difference over dt: sigma_y alpha K / (dt V) times the root of the sum of the
/// squared impulse response of (1 - z^-1) / ((1 - (1 - K) z^-1) (1 - (1 - alpha) z^-1)). Through the law's slopes
/// (noise_floor()): sigma_i = lead G sqrt((d tau_i / d e1_i sigma_angle)^2 + (d tau_i / d e2_i sigma_rate)^2);
/// 0 on an axis without a governor and without velocity noise. The path angle's attitude share (d chi / d psi =
/// 1) is not added: the governed error psi - chi loses it, and noise_floor() counts it in full. Roll and heave:
/// 0. Cost: the impulse response summed until it has decayed, 60 / min(K, alpha) terms (at most 1e7); at
/// construction.
[[nodiscard]] inline std::array<double, 4> governed_noise(const ControllerConfig& c,
                                                          const ConditioningGains& g) noexcept {
  std::array<double, 4> out{};
  const double sigma_y = c.sensing.velocity_noise_m_s, k = g.k_velocity, v = c.vehicle.speed_m_s, dt = c.dt_s;
  if (!(sigma_y > 0.0) || !(k > 0.0) || !(v > 0.0) || !(c.governor.pitch || c.governor.yaw)) return out;
  const double alpha = dt / (c.governor.filter_s + dt);
  // sum of h_n^2 for h = impulse response of (1 - z^-1) / ((1 - a z^-1)(1 - b z^-1)), a = 1 - K, b = 1 - alpha
  const double a = 1.0 - k, b = 1.0 - alpha;
  double w = 0.0, y = 0.0, sum = 0.0;
  const long n_max = static_cast<long>(std::min(1e7, 60.0 / std::min(k, alpha)) + 2.0);
  for (long n = 0; n < n_max; ++n) {
    const double x = n == 0 ? 1.0 : (n == 1 ? -1.0 : 0.0);
    w = a * w + x;
    y = b * y + w;
    sum += y * y;
  }
  const double sigma_angle = sigma_y * std::sqrt(k / (2.0 - k)) / v;
  const double sigma_rate = sigma_y * alpha * k / (dt * v) * std::sqrt(sum);
  const double lead = lag_lead(c);
  for (std::size_t i = 1; i < kAxes; ++i) {
    if (!(i == 1 ? c.governor.pitch : c.governor.yaw)) continue;
    const LawSlopes d = law_slopes(c, i);
    out[i] = lead * std::hypot(d.de1 * sigma_angle, d.de2 * sigma_rate);
  }
  return out;
}

/// Whole periods of the minimum inter-event time (min_interval_s / dt_s rounded up).
[[nodiscard]] inline std::uint32_t min_interval_periods(const ControllerConfig& c) noexcept {
  return static_cast<std::uint32_t>(std::ceil(c.min_interval_s / c.dt_s - 1e-9));
}

/// The first-order hold's side in the firmware (trigger.hold = first): the command's slope, estimated through
/// a first-order filter of its change per period (time constant trigger.slope_filter_s), sent with each
/// command (within the slew limit), and the command the actuators then have: u_k + slope_k t, within travel.
/// O(5) per call, no allocation.
template <typename T> class FirstOrderHold {
 public:
  explicit FirstOrderHold(const ControllerConfig& c) noexcept
      : active_(c.command_hold == CommandHold::first),
        gain_(T(c.slope_filter_s > 0.0 ? 1.0 - std::exp(-c.dt_s / c.slope_filter_s) : 1.0)) {}
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// This period's command (before the trigger): the slope estimate follows its change.
  void observe(const Vec5<T>& u, T dt) noexcept {
    if (primed_) slope_ += gain_ * ((u - last_) / dt - slope_);
    last_ = u;
    primed_ = true;
  }
  /// A command was sent: it and the slope estimate (within slew_step / dt) are what the actuators extrapolate.
  void sent(const Vec5<T>& u, const Vec5<T>& slew_step, T dt) noexcept {
    u_ = u;
    for (Eigen::Index i = 0; i < 5; ++i) sent_slope_(i) = std::clamp(slope_(i), -slew_step(i) / dt, slew_step(i) / dt);
  }
  /// The command in force t seconds after the last send.
  void in_force(T t, const Vec5<T>& travel, Vec5<T>& out) const noexcept {
    for (Eigen::Index i = 0; i < 5; ++i) out(i) = std::clamp(u_(i) + sent_slope_(i) * t, -travel(i), travel(i));
  }
  void reset() noexcept {
    primed_ = false;
    slope_.setZero();
    sent_slope_.setZero();
  }

 private:
  bool active_;
  T gain_;
  bool primed_ = false;
  Vec5<T> slope_ = Vec5<T>::Zero(), last_ = Vec5<T>::Zero(), u_ = Vec5<T>::Zero(), sent_slope_ = Vec5<T>::Zero();
};

/// What a constrained-flash build has in its place: never active.
template <typename T> class NoHold {
 public:
  explicit NoHold(const ControllerConfig& /*c*/) noexcept {}
  [[nodiscard]] static constexpr bool active() noexcept { return false; }
  void observe(const Vec5<T>& /*u*/, T /*dt*/) noexcept {}
  void sent(const Vec5<T>& /*u*/, const Vec5<T>& /*slew_step*/, T /*dt*/) noexcept {}
  void in_force(T /*t*/, const Vec5<T>& /*travel*/, Vec5<T>& /*out*/) const noexcept {}
  void reset() noexcept {}
};

/// The hold of this build.
template <typename T> using Hold = std::conditional_t<kConstrainedFlash, NoHold<T>, FirstOrderHold<T>>;

/// What governed() needs (CommandTrigger): the configured thresholds, kappa x the two floors, and whether any
/// governed floor is positive. Empty in a constrained-flash build.
template <typename T> struct GovernedFloor {
  Vec4<T> configured = Vec4<T>::Zero(), floor = Vec4<T>::Zero(), governed = Vec4<T>::Zero();
  bool any = false;
};
struct NoGovernedFloor {};

template <typename T> class CommandTrigger {
 public:
  CommandTrigger(const ControllerConfig& c, const Eigen::Matrix<double, 4, 5>& effectiveness) noexcept
      : space_(c.trigger_space),
        enabled_(c.trigger_enabled),
        a_(T(c.a_et)),
        e_(effectiveness.cast<T>()),
        min_periods_(core::min_interval_periods(c)),
        residual_(T(c.residual_fraction)) {
    threshold_ = c.g_effect;
    governed_threshold_ = c.g_effect;
    if constexpr (!kConstrainedFlash) {
      const ConditioningGains g = conditioning_gains(c.sensing, c.dt_s);
      const std::array<double, 4> floor = noise_floor(c, g), gov = governed_noise(c, g);
      const double kappa = c.sensing.trigger_sigmas;
      for (std::size_t i = 0; i < 4; ++i) {
        threshold_[i] = std::max(c.g_effect[i], kappa * floor[i]);
        governed_threshold_[i] = std::max(c.g_effect[i], kappa * std::hypot(floor[i], gov[i]));
        const auto k = static_cast<Eigen::Index>(i);
        gf_.configured(k) = T(c.g_effect[i]);
        gf_.floor(k) = T(kappa * floor[i]);
        gf_.governed(k) = T(kappa * gov[i]);
        gf_.any = gf_.any || gf_.governed(k) > T(0);
      }
    }
    for (std::size_t i = 0; i < 4; ++i) g_effect_(static_cast<Eigen::Index>(i)) = T(threshold_[i]);
    for (std::size_t i = 0; i < kActuators; ++i) g_actuator_(static_cast<Eigen::Index>(i)) = T(c.g_actuator_rad[i]);
  }

  /// True when `u` must be sent; it then becomes the held command (sent()).
  [[nodiscard]] bool update(const Vec5<T>& u, const Mat3<T>& h) noexcept {
    using std::abs;
    bool event = !primed_ || !enabled_;
    if (since_event_ < min_periods_) ++since_event_;
    refreshed_ = 0;
    if (!event && since_event_ >= min_periods_) {
      if (space_ == TriggerSpace::effect) {
        const Vec4<T> delta = effect(u - sent_, h), held = effect(sent_, h);
        for (Eigen::Index i = 0; i < 4; ++i) {
          bound_(i) = a_ * abs(held(i)) + g_effect_(i);
          event = event || abs(delta(i)) > bound_(i);
        }
        if (!kConstrainedFlash && event && residual_ > T(0)) {
          refresh_needed(u, h, delta);
          since_event_ = 0;
          primed_ = true;
          return true;
        }
      } else {
        for (Eigen::Index i = 0; i < 5; ++i)
          event = event || abs(u(i) - sent_(i)) > a_ * abs(sent_(i)) + g_actuator_(i);
      }
    }
    if (event) {
      sent_ = u;
      refreshed_ = 0x1F;
      since_event_ = 0;
    }
    primed_ = true;
    return event;
  }

  /// The actuators the last update() refreshed (bit i: actuator i took the new command); 0 without an event.
  [[nodiscard]] std::uint8_t refreshed() const noexcept { return refreshed_; }

  /// E u: the Euler-axis accelerations (H B u) and the heave acceleration of a command.
  [[nodiscard]] Vec4<T> effect(const Vec5<T>& u, const Mat3<T>& h) const noexcept {
    Vec4<T> out;
    const Vec3<T> body = e_.template topRows<3>() * u;
    out.template head<3>() = h * body;
    out(3) = e_.row(3).dot(u);
    return out;
  }

  /// The command the actuators have now when it is not the last one sent (a first-order hold's extrapolation):
  /// the next update() compares against it.
  void hold(const Vec5<T>& in_force) noexcept { sent_ = in_force; }

  /// Every later update() is an event (Controller::forecast(): the closed loop as if periodic).
  void fire_every_update() noexcept { enabled_ = false; }
  /// The command held: the last one sent to each actuator.
  [[nodiscard]] const Vec5<T>& sent() const noexcept { return sent_; }
  void reset() noexcept {
    primed_ = false;
    sent_.setZero();
    since_event_ = 0;
  }

  /// The flight-path governors' slopes this step (FlightPathGovernor::Output: 1 inside the exact zone, towards 0
  /// when saturated): the pitch and yaw thresholds become max(g, kappa sqrt(floor^2 + ((1 - s) governed)^2)).
  /// Nothing changes without velocity noise or governors (or in a constrained-flash build). O(1).
  void governed(T pitch_share, T yaw_share) noexcept {
    if constexpr (kConstrainedFlash) {
      (void)pitch_share;
      (void)yaw_share;
    } else {
      if (!gf_.any) return;
      using std::hypot;
      const T share[2] = {pitch_share, yaw_share};
      for (Eigen::Index i = 1; i < 3; ++i) {
        const T weight = std::clamp(T(1) - share[i - 1], T(0), T(1));
        g_effect_(i) = std::max(gf_.configured(i), hypot(gf_.floor(i), weight * gf_.governed(i)));
      }
    }
  }

  /// The effect thresholds in force with the governors in their exact zones (the configured ones, raised to the
  /// noise floor's rule), and with both saturated (raised further by governed_noise()).
  [[nodiscard]] const std::array<double, 4>& effect_thresholds() const noexcept { return threshold_; }
  [[nodiscard]] const std::array<double, 4>& governed_effect_thresholds() const noexcept { return governed_threshold_; }
  /// The effect thresholds of the last update() (rad/s^2, rad/s^2, rad/s^2, m/s^2).
  [[nodiscard]] const Vec4<T>& thresholds_now() const noexcept { return g_effect_; }
  [[nodiscard]] std::uint32_t min_interval_periods() const noexcept { return min_periods_; }

 private:
  /// The greedy choice of the header: refresh actuators until the others' residual effect is within
  /// residual_ x bound_ on every axis.
  void refresh_needed(const Vec5<T>& u, const Mat3<T>& h, const Vec4<T>& delta) noexcept {
    using std::abs;
    Eigen::Matrix<T, 4, 5> cols;
    cols.template topRows<3>() = h * e_.template topRows<3>();
    cols.row(3) = e_.row(3);
    const Vec5<T> du = u - sent_;
    Vec4<T> rest = delta;
    const auto over = [this](T x, Eigen::Index i) { return abs(x) > residual_ * bound_(i); };
    for (int pass = 0; pass < 5; ++pass) {
      bool fine = true;
      for (Eigen::Index i = 0; i < 4; ++i) fine = fine && !over(rest(i), i);
      if (fine) break;
      Eigen::Index best = -1;
      T best_score = T(-1);
      for (Eigen::Index j = 0; j < 5; ++j) {
        if (((static_cast<unsigned>(refreshed_) >> static_cast<unsigned>(j)) & 1U) != 0U) continue;
        T score = T(0);
        for (Eigen::Index i = 0; i < 4; ++i) {
          const T x = abs(cols(i, j) * du(j));
          score = std::max(score, bound_(i) > T(0) ? x / bound_(i) : (x > T(0) ? std::numeric_limits<T>::max() : T(0)));
        }
        if (score > best_score) {
          best_score = score;
          best = j;
        }
      }
      refreshed_ = static_cast<std::uint8_t>(refreshed_ | (1U << static_cast<unsigned>(best)));
      rest -= cols.col(best) * du(best);
      sent_(best) = u(best);
    }
  }

  TriggerSpace space_;
  bool enabled_;
  T a_;
  Eigen::Matrix<T, 4, 5> e_;
  Vec4<T> g_effect_;
  Vec5<T> g_actuator_;
  std::uint32_t min_periods_;
  T residual_;
  Vec4<T> bound_ = Vec4<T>::Zero();
  std::uint8_t refreshed_ = 0;
  std::array<double, 4> threshold_{}, governed_threshold_{};
  [[no_unique_address]] std::conditional_t<kConstrainedFlash, NoGovernedFloor, GovernedFloor<T>> gf_{};
  std::uint32_t since_event_ = 0;
  bool primed_ = false;
  Vec5<T> sent_ = Vec5<T>::Zero();
};

}  // namespace svfc::core
