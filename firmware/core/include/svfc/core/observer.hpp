// SPDX-License-Identifier: BSD-3-Clause
// Non-recursive third-order disturbance observer with model reference, per axis (docs/model.md 3.2 "Observer"):
//   z1' = z2 - k1 sig(z1 - e2, a1) + eta + F,  z2' = z3 - k2 sig(z1 - e2, a2),  z3' = -k3 sig(z1 - e2, a3)
// with a_i = i a - (i - 1). z2 converges to H Mf. Forward Euler at the control rate; O(1), no allocation.
// Cost per step: double, 9 pow (the host's bits); float, 3 pow: since a_i = 1 + i (a - 1),
// sig(x, a_i) = x b^i with b = |x|^(a - 1), one pow_pos per axis and products.
#pragma once

#include <type_traits>

#include "svfc/core/controller_config.hpp"
#include "svfc/core/math.hpp"
#include "svfc/model/scalar_math.hpp"

namespace svfc::core {

template <typename T> class Observer {
 public:
  explicit Observer(const ControllerConfig& c) noexcept
      : k1_(T(c.observer_k[0])),
        k2_(T(c.observer_k[1])),
        k3_(T(c.observer_k[2])),
        a1_(T(c.observer_alpha)),
        a2_(T(2.0 * c.observer_alpha - 1.0)),
        a3_(T(3.0 * c.observer_alpha - 2.0)),
        am1_(T(c.observer_alpha - 1.0)) {}

  /// z(0) = (e2(0), 0, 0).
  void reset(const Vec3<T>& e2) noexcept {
    z1_ = e2;
    z2_.setZero();
    z3_.setZero();
  }

  /// One forward-Euler step of length dt with the held control eta, the known dynamics F and e2(t_k).
  void step(const Vec3<T>& e2, const Vec3<T>& eta, const Vec3<T>& f, T dt) noexcept {
    for (Eigen::Index i = 0; i < 3; ++i) {
      const T err = z1_(i) - e2(i);
      T sig1, sig2, sig3;
      if constexpr (std::is_same_v<T, float>) {
        using std::abs;
        const T ax = abs(err);
        const T b = ax > T(0) ? model::pow_pos(ax, am1_) : T(0);  // |err|^(a - 1); sig(0, a_i) = 0
        sig1 = err * b;
        sig2 = sig1 * b;
        sig3 = sig2 * b;
      } else {
        sig1 = sig(err, a1_);
        sig2 = sig(err, a2_);
        sig3 = sig(err, a3_);
      }
      const T dz1 = z2_(i) - k1_ * sig1 + eta(i) + f(i);
      const T dz2 = z3_(i) - k2_ * sig2;
      const T dz3 = -k3_ * sig3;
      z1_(i) += dt * dz1;
      z2_(i) += dt * dz2;
      z3_(i) += dt * dz3;
    }
  }

  /// z1 set to e2 (Controller::coast): on a period flown on the model's own prediction, and at the jump of
  /// e2 when the measurements return, the observer is not kicked by an error it cannot learn from; z2 and
  /// z3 are left as they are (the caller does not step the observer while coasting). O(1).
  void hold(const Vec3<T>& e2) noexcept { z1_ = e2; }

  [[nodiscard]] const Vec3<T>& z1() const noexcept { return z1_; }
  /// z2 advanced by dt along its rate estimate z3, nothing else (Controller::forecast(): the disturbance
  /// extrapolated over a prediction). O(1).
  void extrapolate(T dt) noexcept { z2_ += dt * z3_; }
  /// The disturbance estimate, rad/s^2 in Euler-rate axes (estimates H Mf).
  [[nodiscard]] const Vec3<T>& z2() const noexcept { return z2_; }
  [[nodiscard]] const Vec3<T>& z3() const noexcept { return z3_; }

 private:
  T k1_, k2_, k3_, a1_, a2_, a3_, am1_;
  Vec3<T> z1_ = Vec3<T>::Zero(), z2_ = Vec3<T>::Zero(), z3_ = Vec3<T>::Zero();
};

}  // namespace svfc::core
