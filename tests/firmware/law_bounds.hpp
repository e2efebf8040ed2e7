// SPDX-License-Identifier: BSD-3-Clause
// How far the sliding-mode law and the observer may move from the exact result when they run in a scalar T:
// the condition of each output (docs/model.md 3.2 and 3.3 written out term by term, with absolute values),
// times gamma_n of T (rounding_bound.hpp). The tests of the float path and of the double path share them,
// so neither holds a tolerance the other could not derive.
#pragma once

#include <cmath>

#include "rounding_bound.hpp"
#include "svfc/core/controller_config.hpp"
#include "svfc/core/math.hpp"

namespace svfc::test {

using V3d = core::Vec3<double>;

/// Roundings along the longest path of SlidingModeLaw::compute, counted for float in the law's float branch
/// (the double branch has fewer, and its libm calls cost 2 each instead of 6-7): the inputs' own rounding 1;
/// |e1|^g 7 (pow) + 1 (g rounded); tanh 6; Q |e1|^g tanh 2; S's two sums 2: S within 19. N's |e1|^(g-1) =
/// |e1|^g / |e1| 9, times n_factor and |tanh| 8 more, 1 - tanh^2 with tanh's error 2 x 6 weighed by
/// tanh^2 / (1 - tanh^2) (below 1 for |e1| <= 0.66, the largest tanh^2 the grid's bound needs is handled by
/// the magnitude), the sums and e2's product 5: N within 23. tau_eq's sums 2, tau_st's tanh 6 on an argument
/// within 21, the products and sums 4, the gain 2: 32 in all.
inline constexpr int kLawRoundings = 32;
/// S alone: 19, rounded up.
inline constexpr int kSurfaceRoundings = 20;

/// The condition of tau and S per axis: every term of docs/model.md 3.3 in absolute value, and the
/// switching terms' sensitivity to S's own error (chi1^2 / varsigma and chi3 / boundary_layer per unit of S).
struct LawMagnitude {
  V3d tau = V3d::Zero();
  V3d s = V3d::Zero();
};

inline LawMagnitude law_magnitude(const core::ControllerConfig& c, const V3d& e1, const V3d& e2, const V3d& f,
                                  const V3d& z2) {
  const double g = c.gamma1 / c.gamma2, chi1 = c.effective_chi1(), gain = c.event_gain ? 1.0 + c.a_et : 1.0;
  const double n_factor = c.n_term == core::NTerm::exact ? g : 1.0;
  const double switching_slope = c.switching == core::SwitchingTerm::sign ? 0.0 : 1.0 / c.boundary_layer;
  LawMagnitude m;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double ax = std::abs(e1(i)), th = std::abs(std::tanh(e1(i)));
    const double pw = ax > 0 ? std::pow(ax, g) : 0.0, pw_m1 = ax > 0 ? std::pow(ax, g - 1.0) : 0.0;
    const double s_abs = std::abs(e2(i)) + c.p[k] * ax + c.q[k] * pw * th;
    const double n_abs = std::abs(e2(i)) * (c.p[k] + c.q[k] * (n_factor * pw_m1 * th + pw * (1.0 + th * th)));
    const double sensitivity = c.chi2[k] + chi1 * chi1 / c.varsigma + c.chi3[k] * switching_slope;
    m.s(i) = s_abs;
    m.tau(i) = gain * (std::abs(f(i)) + n_abs + std::abs(z2(i)) + chi1 + c.chi3[k] + sensitivity * s_abs);
  }
  return m;
}

/// Roundings of one observer step (Observer::step), counted for float: e2's and z1's rounding into err 2;
/// b = |err|^(a-1) 7 (pow) + 1 (a - 1 rounded); sig1 = err b 1 more, sig2 and sig3 one product more each
/// (so sig3 carries 3 x 8 + 3); k_i sig_i 1, dz's sums 2, dt dz 1 + 1 (dt rounded), z + dt dz 1: 33, and 40
/// to hold the double branch's 3 pow calls too.
inline constexpr int kObserverRoundings = 40;

/// The condition of the observer state after each step: the magnitudes of every term that built z1, z2, z3,
/// with the error carried in by z1 - e2 weighed by its own condition (|z1| + |e2|) / |err|, exponent a_i
/// (d sig(x, a) / sig = a dx / x). Fed with the exact (double) trajectory's values. First order: it holds
/// while gamma_n (|z1| + |e2|) / |err| is small, so the tests keep |err| above 8e-5 (|z1| + |e2|).
struct ObserverMagnitude {
  V3d z1 = V3d::Zero(), z2 = V3d::Zero(), z3 = V3d::Zero();

  void reset(const V3d& e2) {
    z1 = e2.cwiseAbs();
    z2.setZero();
    z3.setZero();
  }

  /// One step: z1_now is the state before the step (exact values), e2, eta, f its inputs.
  void step(const core::ControllerConfig& c, const V3d& z1_now, const V3d& e2, const V3d& eta, const V3d& f,
            double dt) {
    const double a[3] = {c.observer_alpha, 2.0 * c.observer_alpha - 1.0, 3.0 * c.observer_alpha - 2.0};
    for (int i = 0; i < 3; ++i) {
      const double err = z1_now(i) - e2(i), ax = std::abs(err);
      // |sig_i| and the error it inherits from err's: a_i |sig_i| (M_z1 + |e2|) / |err| (first order).
      double sig[3] = {0, 0, 0}, carried[3] = {0, 0, 0};
      for (int j = 0; j < 3; ++j) {
        sig[j] = ax > 0 ? std::pow(ax, a[j]) : 0.0;
        carried[j] = ax > 0 ? a[j] * sig[j] * (z1(i) + std::abs(e2(i))) / ax : 0.0;
      }
      const double k1 = c.observer_k[0], k2 = c.observer_k[1], k3 = c.observer_k[2];
      // Each bounds the state's value after the step too (the triangle inequality).
      const double m1 = z1(i) + dt * (z2(i) + k1 * (sig[0] + carried[0]) + std::abs(eta(i)) + std::abs(f(i)));
      const double m2 = z2(i) + dt * (z3(i) + k2 * (sig[1] + carried[1]));
      const double m3 = z3(i) + dt * k3 * (sig[2] + carried[2]);
      z1(i) = m1;
      z2(i) = m2;
      z3(i) = m3;
    }
  }
};

}  // namespace svfc::test
