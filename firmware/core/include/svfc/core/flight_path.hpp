// SPDX-License-Identifier: BSD-3-Clause
// What the flyable profile adds around the attitude law, for the translational dynamics the attitude law
// does not see (docs/flight.md gives the reasoning and the measurements):
//   FlightPathGovernor  keeps the pitch and yaw references within a limit of the body's own flight path
//                       (path pitch gamma and heading chi from the attitude and the body velocity), so the
//                       body never leads its path by more than a fraction of the planing onset; inside half
//                       the limit it is exact (x_r = x_d), beyond it saturates smoothly (C1, tanh). Optional
//                       bank-to-turn guidance owns the roll reference to turn the flight path towards psi_d.
//   HeaveLaw            the body-z acceleration that carries the weight and turns the path with the body:
//                       a_h = -g cos(phi) cos(theta) - V q_ff + p v - k_w (w - w_ref) - k_wi int(w - w_ref),
//                       w_ref = c Lc q (zero cavitator incidence), q_ff the reference's body pitch rate with
//                       the governed share removed (a saturated governor must not make the path chase the
//                       body that chases the path).
// Allocation-free, noexcept, O(1) per step; state is reset() with the controller.
#pragma once

#include <cmath>

#include "svfc/core/controller_config.hpp"
#include "svfc/core/math.hpp"
#include "svfc/core/reference.hpp"
#include "svfc/model/kinematics.hpp"
#include "svfc/model/scalar_math.hpp"

namespace svfc::core {

template <typename T> class FlightPathGovernor {
 public:
  struct Output {
    Reference<T> reference;  ///< The governed (flyable) reference.
    T pitch_share;           ///< d x_r / d x_d of pitch: 1 inside the exact zone.
    T yaw_share;             ///< The same of yaw.
    T path_pitch_rad, path_heading_rad;
  };

  FlightPathGovernor(const GovernorConfig& g, const BankToTurnConfig& btt, double planing_onset_rad, double speed_m_s,
                     double gravity_m_s2, double dt_s) noexcept
      : pitch_(g.pitch),
        yaw_(g.yaw),
        btt_(btt.enabled),
        limit_(T(g.fraction * planing_onset_rad)),
        linear_(T(g.linear)),
        dt_(T(dt_s)),
        filter_(T(dt_s / (g.filter_s + dt_s))),
        speed_(T(speed_m_s)),
        gravity_(T(gravity_m_s2)),
        k_chi_(T(btt.k_chi)),
        chi_rate_max_(T(btt.chi_rate_max)),
        phi_max_(T(btt.phi_max)),
        wn_(T(btt.wn)) {}

  [[nodiscard]] bool active() const noexcept { return pitch_ || yaw_ || btt_; }

  /// The governed reference for attitude (phi, theta, psi) and body velocity (v, w).
  [[nodiscard]] Output apply(const Reference<T>& in, const Vec3<T>& euler_rad, T v_m_s, T w_m_s) noexcept {
    using std::atan;
    using std::atan2;
    using std::sqrt;
    const Mat3<T> r_be = model::body_to_earth(euler_rad.x(), euler_rad.y(), euler_rad.z());
    const Vec3<T> ve = r_be * Vec3<T>(speed_, v_m_s, w_m_s);
    const T gamma = atan2(-ve.z(), sqrt(ve.x() * ve.x() + ve.y() * ve.y()));
    const T chi = atan2(ve.y(), ve.x());
    if (!primed_) {
      gamma_prev_ = gamma;
      chi_prev_ = chi;
      primed_ = true;
    }
    gamma_dot_ += filter_ * (wrap_pi(gamma - gamma_prev_) / dt_ - gamma_dot_);
    chi_dot_ += filter_ * (wrap_pi(chi - chi_prev_) / dt_ - chi_dot_);
    gamma_prev_ = gamma;
    chi_prev_ = chi;
    Output out{in, T(1), T(1), gamma, chi};
    if (btt_) {
      // Turn the path towards psi_d: a heading rate, the bank angle that makes it (tan phi = V chi_dot / g),
      // through a critically damped second-order filter that supplies the roll reference's derivatives.
      const T chi_dot_cmd = clamp(k_chi_ * wrap_pi(in.x1d_rad.z() - chi) + in.x1d_dot_rad_s.z(), chi_rate_max_);
      const T target = clamp(atan(speed_ * chi_dot_cmd / gravity_), phi_max_);
      const T acc = wn_ * wn_ * (target - bank_) - T(2) * wn_ * bank_rate_;
      bank_ += dt_ * bank_rate_;
      bank_rate_ += dt_ * acc;
      out.reference.x1d_rad.x() += bank_;
      out.reference.x1d_dot_rad_s.x() += bank_rate_;
      out.reference.x1d_ddot_rad_s2.x() += acc;
    }
    if (pitch_) out.pitch_share = govern(out.reference, 1, gamma, gamma_dot_);
    if (yaw_) out.yaw_share = govern(out.reference, 2, chi, chi_dot_);
    return out;
  }

  void reset() noexcept {
    primed_ = false;
    gamma_dot_ = chi_dot_ = bank_ = bank_rate_ = T(0);
  }

 private:
  static T wrap_pi(T a) noexcept {
    using std::remainder;
    const T pi = T(3.14159265358979323846);
    return (a <= pi && a >= -pi) ? a : T(remainder(a, T(2) * pi));
  }
  static T clamp(T x, T lim) noexcept { return x > lim ? lim : (x < -lim ? -lim : x); }

  /// x_r = path + sat(x_d - path), with its derivatives; returns the slope d sat / d(x_d - path).
  T govern(Reference<T>& r, Eigen::Index i, T path, T path_dot) const noexcept {
    using std::abs;
    using std::copysign;
    const T d = wrap_pi(r.x1d_rad(i) - path);
    const T a0 = linear_ * limit_, span = limit_ - a0;
    T sat = d, slope = T(1);
    if (abs(d) > a0) {
      const T th = model::tanh_of((abs(d) - a0) / span);
      sat = copysign(a0 + span * th, d);
      slope = T(1) - th * th;
    }
    r.x1d_rad(i) = path + sat;
    r.x1d_dot_rad_s(i) = path_dot + slope * (r.x1d_dot_rad_s(i) - path_dot);
    r.x1d_ddot_rad_s2(i) = slope * r.x1d_ddot_rad_s2(i);
    return slope;
  }

  bool pitch_, yaw_, btt_;
  T limit_, linear_, dt_, filter_, speed_, gravity_;
  T k_chi_, chi_rate_max_, phi_max_, wn_;
  bool primed_ = false;
  T gamma_prev_ = T(0), chi_prev_ = T(0), gamma_dot_ = T(0), chi_dot_ = T(0), bank_ = T(0), bank_rate_ = T(0);
};

template <typename T> class HeaveLaw {
 public:
  HeaveLaw(const HeaveConfig& h, double speed_m_s, double gravity_m_s2, double cavitator_arm_m, double dt_s) noexcept
      : k_w_(T(h.k_w)),
        k_wi_(T(h.k_wi)),
        w_ref_(T(h.w_ref_lc * cavitator_arm_m)),
        ff_(h.feedforward),
        speed_(T(speed_m_s)),
        gravity_(T(gravity_m_s2)),
        dt_(T(dt_s)) {}

  /// The heave demand (m/s^2, body z, down positive). `trig` of the attitude, body rates p, q, the measured
  /// v, w, the governed reference's yaw rate and the un-governed pitch rate (share x theta_d_dot).
  [[nodiscard]] T demand(const model::EulerTrig<T>& trig, const Vec3<T>& omega, T v_m_s, T w_m_s, T theta_rate_ff,
                         T psi_rate_ref) noexcept {
    const T ew = w_m_s - w_ref_ * omega.y();
    integral_ += ew * dt_;
    T a = -k_w_ * ew - k_wi_ * integral_;
    if (ff_) {
      const T q_ff = trig.cos_phi * theta_rate_ff + trig.sin_phi * trig.cos_theta * psi_rate_ref;
      a += -gravity_ * trig.cos_phi * trig.cos_theta - q_ff * speed_ + omega.x() * v_m_s;
    }
    return a;
  }
  void reset() noexcept { integral_ = T(0); }

 private:
  T k_w_, k_wi_, w_ref_;
  bool ff_;
  T speed_, gravity_, dt_;
  T integral_ = T(0);
};

}  // namespace svfc::core
