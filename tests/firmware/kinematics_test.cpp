// SPDX-License-Identifier: BSD-3-Clause
// Euler kinematics (firmware/model kinematics.hpp) against independent derivations: dH/dt against a central
// finite difference of H along a trajectory of (phi, theta), H against docs/model.md 1.3's formula written here,
// H^-1 H = I, R_be orthonormal with det +1, and H consistent with R_be (dR/dt = R [omega]x for
// X1_dot = H omega). None of the expected values comes from the code under test.
#include <gtest/gtest.h>

#include <Eigen/LU>  // determinant(), inverse(): defined in the LU module, not in Core
#include <cmath>

#include "svfc/model/kinematics.hpp"

namespace svfc::model {
namespace {

using M3 = Mat3<double>;
using V3 = Vec3<double>;

constexpr double kHalfPi = 1.57079632679489661923;

/// docs/model.md 3.1: H written out from the sheet, independently of kinematics.hpp.
M3 sheet_h(double phi, double theta) {
  M3 h;
  h << 1.0, std::sin(phi) * std::tan(theta), std::cos(phi) * std::tan(theta),  //
      0.0, std::cos(phi), -std::sin(phi),                                      //
      0.0, std::sin(phi) / std::cos(theta), std::cos(phi) / std::cos(theta);
  return h;
}

/// A smooth attitude trajectory through (phi0, theta0) at t = 0, with its exact rates.
struct Trajectory {
  double phi0, theta0, a_phi, w_phi, a_theta, w_theta;
  [[nodiscard]] double phi(double t) const { return phi0 + a_phi * std::sin(w_phi * t); }
  [[nodiscard]] double theta(double t) const {
    return theta0 + a_theta * std::sin(w_theta * t + 0.3) - a_theta * std::sin(0.3);
  }
  [[nodiscard]] double phi_dot(double t) const { return a_phi * w_phi * std::cos(w_phi * t); }
  [[nodiscard]] double theta_dot(double t) const { return a_theta * w_theta * std::cos(w_theta * t + 0.3); }
};

// Attitudes: level, moderate, all four roll quadrants, a pitch beyond 1 rad, and near the singular pitch
// (cos theta = 0.02 and 0.005, either sign; the controller's singular limit is |cos theta| < 0.01).
const Trajectory kTrajectories[] = {
    {0.0, 0.0, 0.4, 2.0, 0.3, 1.5},
    {0.3, -0.2, 0.2, 3.0, 0.1, 2.0},
    {2.5, 0.4, 0.3, 1.0, 0.2, 4.0},
    {-2.8, -0.6, 0.5, 2.5, 0.05, 1.0},
    {-1.2, 1.1, 0.1, 5.0, 0.02, 3.0},
    {0.7, kHalfPi - 0.02, 0.3, 2.0, 1e-3, 2.0},
    {-0.4, -(kHalfPi - 0.02), 0.3, 2.0, 1e-3, 2.0},
    {1.9, kHalfPi - 0.005, 0.2, 1.0, 2e-4, 1.0},
};

TEST(Kinematics, EulerRateMatrixIsTheSheetsFormula) {
  for (const Trajectory& tr : kTrajectories) {
    for (double t : {0.0, 0.13, -0.41}) {
      const M3 h = euler_rate_matrix(tr.phi(t), tr.theta(t)), ref = sheet_h(tr.phi(t), tr.theta(t));
      // Same formula, possibly different rounding (tan vs sin/cos): relative 1e-13 of |H| (|H| <= 1/|cos theta|).
      EXPECT_LT((h - ref).cwiseAbs().maxCoeff(), 1e-13 * ref.cwiseAbs().maxCoeff()) << tr.phi0 << " " << tr.theta0;
    }
  }
}

// dH/dt from kinematics.hpp against (H(x(t + dt)) - H(x(t - dt))) / 2 dt of the sheet's H, at several points of
// each trajectory. Error budget of the central difference: truncation dt^2/6 |H'''| plus rounding
// eps |H| / dt. Near the singular pitch |H| ~ 1/c, |H'''| ~ 6 theta_dot^3 / c^4 + ..., c = cos theta; the step
// is chosen per trajectory as dt = 1e-5 c (so the trajectory moves theta by much less than c), which keeps
// both terms below 1e-7 of |dH/dt| + |H| |x_dot| (the bound used below, 1e-6, has a 10x margin over that).
TEST(Kinematics, EulerRateMatrixDerivativeMatchesCentralDifferenceAlongTrajectories) {
  for (const Trajectory& tr : kTrajectories) {
    for (double t : {0.0, 0.05, -0.17, 0.29}) {
      const double c = std::abs(std::cos(tr.theta(t)));
      const double dt = 1e-5 * std::min(1.0, c * 10.0);
      const M3 fd = (sheet_h(tr.phi(t + dt), tr.theta(t + dt)) - sheet_h(tr.phi(t - dt), tr.theta(t - dt))) / (2 * dt);
      const M3 hd = euler_rate_matrix_derivative(tr.phi(t), tr.theta(t), tr.phi_dot(t), tr.theta_dot(t));
      const double scale = fd.cwiseAbs().maxCoeff() + sheet_h(tr.phi(t), tr.theta(t)).cwiseAbs().maxCoeff() *
                                                          (std::abs(tr.phi_dot(t)) + std::abs(tr.theta_dot(t)));
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          EXPECT_NEAR(hd(i, j), fd(i, j), 1e-6 * scale)
              << "entry (" << i << "," << j << ") at phi=" << tr.phi(t) << " theta=" << tr.theta(t);
        }
      }
      // The EulerTrig overload is the same function (to rounding: aarch64 contracts products into FMAs
      // differently in the two inlined contexts, measured 4e-18 apart).
      const Eigen::Matrix3d via_trig =
          euler_rate_matrix_derivative(EulerTrig<double>::of(tr.phi(t), tr.theta(t)), tr.phi_dot(t), tr.theta_dot(t));
      EXPECT_LE((via_trig - hd).cwiseAbs().maxCoeff(), 1e-15 * (1.0 + hd.cwiseAbs().maxCoeff()));
    }
  }
}

// Each entry of dH/dt depends on phi_dot and theta_dot separately: a pure roll-rate and a pure pitch-rate
// motion, so that a typo that swaps the two rates in one entry cannot cancel. Attitude phi = 0.6, theta = 0.5
// (no entry of H vanishes there); step 1e-6, tolerance 1e-7 (truncation ~ 1e-12 |H'''|, rounding ~ 1e-10).
TEST(Kinematics, EulerRateMatrixDerivativeSeparatesRollAndPitchRates) {
  const double phi = 0.6, theta = 0.5, h = 1e-6;
  const M3 d_phi = (sheet_h(phi + h, theta) - sheet_h(phi - h, theta)) / (2 * h);
  const M3 d_theta = (sheet_h(phi, theta + h) - sheet_h(phi, theta - h)) / (2 * h);
  const M3 roll_only = euler_rate_matrix_derivative(phi, theta, 1.0, 0.0);
  const M3 pitch_only = euler_rate_matrix_derivative(phi, theta, 0.0, 1.0);
  EXPECT_LT((roll_only - d_phi).cwiseAbs().maxCoeff(), 1e-7) << roll_only << "\n" << d_phi;
  EXPECT_LT((pitch_only - d_theta).cwiseAbs().maxCoeff(), 1e-7) << pitch_only << "\n" << d_theta;
  // Hand values at phi = 0.6, theta = 0.5 for the entry the paper misprints, (1,3) = d(cos phi tan theta):
  // roll: -sin(0.6) tan(0.5) = -0.5646424734 * 0.5463024898 = -0.3084655891;
  // pitch: cos(0.6) / cos^2(0.5) = 0.8253356149 / 0.7701511529 = 1.0716540666.
  EXPECT_NEAR(roll_only(0, 2), -0.3084655891, 1e-9);
  EXPECT_NEAR(pitch_only(0, 2), 1.0716540666, 1e-9);
}

// H^-1 H = I to rounding: |H| |H^-1| <= (1 + 2/c) * 2, c = |cos theta|, so the bound is 1e-14 / c.
TEST(Kinematics, InverseTimesHIsIdentityEverywhereAwayFromTheSingularity) {
  for (const Trajectory& tr : kTrajectories) {
    for (double t : {0.0, 0.21}) {
      const double phi = tr.phi(t), theta = tr.theta(t), c = std::abs(std::cos(theta));
      const M3 hi = euler_rate_matrix_inverse(phi, theta);
      EXPECT_LT((hi * euler_rate_matrix(phi, theta) - M3::Identity()).cwiseAbs().maxCoeff(), 1e-14 / c)
          << phi << " " << theta;
      EXPECT_LT((euler_rate_matrix(phi, theta) * hi - M3::Identity()).cwiseAbs().maxCoeff(), 1e-14 / c)
          << phi << " " << theta;
    }
  }
  // At the singular pitch itself H^-1 stays finite (it is H that blows up): theta = pi/2 gives
  // H^-1 = [[1, 0, -1], [0, cos phi, 0], [0, -sin phi, 0]] (the rows of docs/model.md 1.3's inverse with cos theta =
  // 0).
  const M3 hs = euler_rate_matrix_inverse(0.3, kHalfPi);
  EXPECT_TRUE(hs.allFinite());
  EXPECT_NEAR(hs(0, 2), -1.0, 1e-15);
  EXPECT_NEAR(hs(1, 2), 0.0, 1e-15);
  EXPECT_NEAR(hs(2, 1), -std::sin(0.3), 1e-15);
}

TEST(Kinematics, BodyToEarthIsARotation) {
  for (const Trajectory& tr : kTrajectories) {
    for (double psi : {-3.0, -0.7, 0.0, 1.3, 3.1}) {
      const M3 r = body_to_earth(tr.phi0, tr.theta0, psi);
      EXPECT_LT((r.transpose() * r - M3::Identity()).cwiseAbs().maxCoeff(), 1e-15 * 8) << "orthonormal";
      EXPECT_NEAR(r.determinant(), 1.0, 1e-14) << "proper (no reflection)";
    }
  }
  // ZYX by hand: yaw 90 deg maps body x (forward) to earth y (east); pitch +90 deg (nose up) maps body x to earth
  // -z (up, z down); roll +90 deg maps body y (starboard) to earth z (down).
  EXPECT_LT((body_to_earth(0.0, 0.0, kHalfPi) * V3::UnitX() - V3::UnitY()).norm(), 1e-15);
  EXPECT_LT((body_to_earth(0.0, kHalfPi, 0.0) * V3::UnitX() + V3::UnitZ()).norm(), 1e-15);
  EXPECT_LT((body_to_earth(kHalfPi, 0.0, 0.0) * V3::UnitY() - V3::UnitZ()).norm(), 1e-15);
}

// H and R_be belong together: with the Euler rates X1_dot = H omega, the rotation moves as dR/dt = R [omega]x
// (body rates). Central difference with step 1e-6 (truncation ~ 1e-12 |R'''|, rounding ~ 1e-10): 1e-8.
TEST(Kinematics, EulerRatesFromHMoveTheRotationByTheBodyRates) {
  const V3 omegas[] = {V3(0.5, -0.3, 0.2), V3(-1.0, 0.4, 0.8), V3(0.0, 0.0, 1.0)};
  for (const Trajectory& tr : kTrajectories) {
    if (std::abs(std::cos(tr.theta0)) < 0.1) continue;  // the step below would move theta by too much of cos theta
    for (const V3& w : omegas) {
      const V3 x(tr.phi0, tr.theta0, 0.4);
      const V3 xd = sheet_h(x.x(), x.y()) * w;
      const double h = 1e-6;
      const V3 a = x + h * xd, b = x - h * xd;
      const M3 rdot = (body_to_earth(a.x(), a.y(), a.z()) - body_to_earth(b.x(), b.y(), b.z())) / (2 * h);
      M3 skew;
      skew << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
      const M3 expected = body_to_earth(x.x(), x.y(), x.z()) * skew;
      EXPECT_LT((rdot - expected).cwiseAbs().maxCoeff(), 1e-8) << tr.phi0 << " " << tr.theta0 << " w=" << w.transpose();
    }
  }
}

}  // namespace
}  // namespace svfc::model
