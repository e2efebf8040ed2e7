// SPDX-License-Identifier: BSD-3-Clause
// Attitude reference X1d(t) = offset + A cos(omega t + phase) per axis, with its first two derivatives.
// The paper's references are of this form (theta_d = 0.1 cos t, psi_d = 0.1 sin t). O(1), no allocation;
// float: about 40 Cortex-M7 instructions per moving axis (double libm sin/cos: about 300).
#pragma once

#include <array>
#include <type_traits>

#include "svfc/core/math.hpp"
#include "svfc/model/scalar_math.hpp"

namespace svfc::core {

template <typename T> struct Reference {
  Vec3<T> x1d_rad = Vec3<T>::Zero();
  Vec3<T> x1d_dot_rad_s = Vec3<T>::Zero();
  Vec3<T> x1d_ddot_rad_s2 = Vec3<T>::Zero();
};

struct SinusoidAxis {
  double offset_rad = 0.0;
  double amplitude_rad = 0.0;
  double omega_rad_s = 0.0;
  double phase_rad = 0.0;
};

template <typename T> class SinusoidReference {
 public:
  explicit SinusoidReference(const std::array<SinusoidAxis, 3>& axes) noexcept : axes_(axes) {
    for (std::size_t i = 0; i < 3; ++i) {
      const SinusoidAxis& a = axes[i];
      Coeff& c = coeff_[i];
      c = {T(a.offset_rad),
           T(a.amplitude_rad),
           T(-a.amplitude_rad * a.omega_rad_s),
           T(-a.amplitude_rad * a.omega_rad_s * a.omega_rad_s),
           -1,
           T(0),
           T(1)};
      if (a.amplitude_rad == 0.0) continue;
      for (std::size_t j = 0; j < i; ++j) {  // an earlier moving axis at the same frequency
        if (axes[j].amplitude_rad != 0.0 && axes[j].omega_rad_s == a.omega_rad_s) {
          const double delta = a.phase_rad - axes[j].phase_rad;
          c.base = static_cast<int>(j);
          c.sin_delta = T(std::sin(delta));
          c.cos_delta = T(std::cos(delta));
          break;
        }
      }
    }
  }

  /// The reference at time t (s since the start of the run). Double: cos and sin of the double argument (the
  /// host's bits). Float: the argument omega t + phase reduced to [-pi, pi] in double (t grows without bound),
  /// then one float sin_cos kernel and float products; an axis at the frequency of an earlier one rotates
  /// that axis's sin and cos by the phase difference (4 products), an axis of zero amplitude costs nothing.
  [[nodiscard]] Reference<T> at(double t_s) const noexcept {
    Reference<T> r;
    // sc[c.base] is always written before it is read (the constructor sets base < i only for a moving
    // axis); GCC cannot see that through the run-time index, and zero-filling costs 20 instructions a step.
#pragma GCC diagnostic push
#if !defined(__clang__)  // clang has no such warning (and would warn about the unknown name)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
    [[maybe_unused]] model::SinCos<T> sc[3];
    for (std::size_t i = 0; i < 3; ++i) {
      const SinusoidAxis& a = axes_[i];
      const auto k = static_cast<Eigen::Index>(i);
      if constexpr (std::is_same_v<T, float>) {
        const Coeff& c = coeff_[i];
        if (a.amplitude_rad == 0.0) {
          r.x1d_rad(k) = c.offset;
          continue;
        }
        if (c.base >= 0) {
          const model::SinCos<T>& b = sc[c.base];
          sc[i] = {b.sin * c.cos_delta + b.cos * c.sin_delta, b.cos * c.cos_delta - b.sin * c.sin_delta};
        } else {
          constexpr double kTwoPi = 6.28318530717958647692, kShift = 6755399441055744.0;  // 1.5 * 2^52
          const double arg = a.omega_rad_s * t_s + a.phase_rad;
          const double turns = (arg * (1.0 / kTwoPi) + kShift) - kShift;  // nearest integer
          sc[i] = model::sin_cos(static_cast<T>(arg - turns * kTwoPi));
        }
        r.x1d_rad(k) = c.offset + c.amplitude * sc[i].cos;
        r.x1d_dot_rad_s(k) = c.minus_amplitude_omega * sc[i].sin;
        r.x1d_ddot_rad_s2(k) = c.minus_amplitude_omega2 * sc[i].cos;
      } else {
        using std::cos;
        using std::sin;
        const double arg = a.omega_rad_s * t_s + a.phase_rad;
        r.x1d_rad(k) = T(a.offset_rad + a.amplitude_rad * cos(arg));
        r.x1d_dot_rad_s(k) = T(-a.amplitude_rad * a.omega_rad_s * sin(arg));
        r.x1d_ddot_rad_s2(k) = T(-a.amplitude_rad * a.omega_rad_s * a.omega_rad_s * cos(arg));
      }
    }
#pragma GCC diagnostic pop
    return r;
  }

 private:
  /// The float path's per-axis constants.
  struct Coeff {
    T offset, amplitude, minus_amplitude_omega, minus_amplitude_omega2;
    int base;                ///< Earlier axis at the same frequency (-1: none).
    T sin_delta, cos_delta;  ///< Phase difference to it.
  };
  std::array<SinusoidAxis, 3> axes_;
  std::array<Coeff, 3> coeff_{};
};

/// The paper's Sec. 4 reference: [0, 0.1 cos t, 0.1 sin t] rad.
inline constexpr std::array<SinusoidAxis, 3> kPaperReference{{
    {0.0, 0.0, 0.0, 0.0},
    {0.0, 0.1, 1.0, 0.0},
    {0.0, 0.1, 1.0, -1.57079632679489661923},
}};

}  // namespace svfc::core
