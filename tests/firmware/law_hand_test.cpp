// SPDX-License-Identifier: BSD-3-Clause
// The control law, the observer and one whole Controller::step against values worked out independently of
// the code under test: hand arithmetic (intermediate numbers in the comments, evaluated with 30-digit
// arithmetic), docs/model.md's formulas written out again here, and closed-loop bounds derived analytically.
#include <gtest/gtest.h>

#include <Eigen/LU>  // determinant(), inverse(): defined in the LU module, not in Core
#include <cmath>
#include <string>

#include "law_bounds.hpp"
#include "running_error.hpp"
#include "svfc/core/controller.hpp"

namespace svfc::core {
namespace {

using V3 = Vec3<double>;
using M3 = Mat3<double>;

// ---------------------------------------------------------------------------------------------------------------
// SlidingModeLaw::compute for one hand-computed input (docs/model.md 3.3).
// Gains chosen so that every term has its own number: P = (2, 3, 4), Q = (0.5, 1.5, 2.5), g = 7/5,
// chi2 = (5, 7, 11), chi3 = (0.25, 0.5, 0.75), a_et = 0.2, g_et = 0.04 -> chi1 = g_et / (1 - a_et) = 0.05,
// varsigma = 0.1, boundary layer 0.5. Input: e1 = (0.5, -0.25, 0), e2 = (0.3, 0.2, -0.1), F = (1.5, -2, 0.25),
// z2 = (0.75, -0.5, 1.25). Axis 0 has S > 0, axis 1 S < 0, axis 2 e1 = 0 (terminal terms vanish, sgn(0) = 0).
//
// axis 0: |e1|^g = 0.5^1.4 = 0.378929141628, tanh(0.5) = 0.462117157260, |e1|^(g-1) = 0.5^0.4 = 0.757858283255
//   S = 0.3 + 2 * 0.5 + 0.5 * 0.378929141628 * 0.462117157260 = 1.38755482886596
//   N = P e2 + Q g |e1|^(g-1) tanh(e1) sgn(e1) e2 + Q |e1|^g (1 - tanh^2) e2
//     = 0.6 + 0.0735460562474 + 0.0447011946582 = 0.71824725090557 (as printed, without g: term 2 =
//       0.0525328973196, N = 0.697234091977739)
//   tau_eq = -(1.5 + 0.71824725090557 + 0.75) = -2.96824725090557 (printed N: -2.94723409197774)
//   chi1 tanh(chi1 S / varsigma) = 0.05 tanh(0.693777414433) = 0.030020159858, chi2 S = 6.93777414433
//   sign: tau_st = -(0.030020159858 + 6.93777414433 + 0.25 * 1) = -7.21779430418782
//   boundary: tanh(S / 0.5) = 0.992256884913, tau_st = -7.21585852541606
// axis 1: |e1|^g = 0.143587294375, tanh(-0.25) = -0.244918662404, |e1|^(g-1) = 0.574349177499
//   S = 0.2 - 0.75 + 1.5 * 0.143587294375 * (-0.244918662404) = -0.602750812114603
//   N = 0.6 + 0.0590809095684 + 0.0404922566436 = 0.69957316621198 (printed: 0.682692906335307)
//   tau_eq = -(-2 + 0.69957316621198 - 0.5) = 1.80042683378802 (printed: 1.81730709366469)
//   chi1 tanh(..) = -0.014628539623, chi2 S = -4.2192556848; sign: tau_st = 4.73388422442521;
//   boundary: tanh(S / 0.5) = -0.835325034222, tau_st = 4.65154674153626
// axis 2: S = e2 = -0.1, N = P e2 = -0.4, tau_eq = -(0.25 - 0.4 + 1.25) = -1.1;
//   chi1 tanh(..) = -0.00249791874789, chi2 S = -1.1; sign: tau_st = 1.85249791874789;
//   boundary: tanh(-0.2) = -0.197375320225, tau_st = 1.25052940891657
// tau = gain (tau_eq + tau_st), gain = 1 + a_et = 1.2 (event_gain on) or 1.
struct HandCase {
  NTerm n;
  SwitchingTerm sw;
  bool gain;
  V3 tau;
};
const HandCase kHandCases[] = {
    {NTerm::exact, SwitchingTerm::sign, false, V3(-10.186041555093387, 6.5343110582132311, 0.752497918747894)},
    {NTerm::exact, SwitchingTerm::sign, true, V3(-12.223249866112065, 7.8411732698558773, 0.9029975024974728)},
    {NTerm::exact, SwitchingTerm::boundary_layer, false,
     V3(-10.184105776321635, 6.4519735753242765, 0.150529408916572)},
    {NTerm::exact, SwitchingTerm::boundary_layer, true,
     V3(-12.220926931585962, 7.7423682903891317, 0.1806352906998864)},
    {NTerm::as_printed, SwitchingTerm::sign, false, V3(-10.165028396165557, 6.551191318089904, 0.752497918747894)},
    {NTerm::as_printed, SwitchingTerm::sign, true, V3(-12.198034075398668, 7.8614295817078848, 0.9029975024974728)},
    {NTerm::as_printed, SwitchingTerm::boundary_layer, false,
     V3(-10.163092617393804, 6.4688538352009493, 0.150529408916572)},
    {NTerm::as_printed, SwitchingTerm::boundary_layer, true,
     V3(-12.195711140872565, 7.7626246022411392, 0.1806352906998864)},
};

ControllerConfig hand_gains() {
  ControllerConfig c{};
  c.p = {2.0, 3.0, 4.0};
  c.q = {0.5, 1.5, 2.5};
  c.chi2 = {5.0, 7.0, 11.0};
  c.chi3 = {0.25, 0.5, 0.75};
  c.a_et = 0.2;
  c.g_et = 0.04;
  c.varsigma = 0.1;
  c.boundary_layer = 0.5;
  return c;
}

// Both scalars the firmware flies: double on the host (the paper's bits), float on the board (the float
// branches of the law and the observer, with svfc::model's kernels). Each result is held to the hand value
// within the rounding bound of its scalar (law_bounds.hpp), plus the hand value's own printed precision.
template <typename T> class LawHand : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(LawHand, Scalars);

template <typename T> Vec3<T> as(const V3& v) { return v.cast<T>(); }
template <typename T> V3 back(const Vec3<T>& v) { return v.template cast<double>(); }

/// The hand values' own precision: printed with at least 14 digits after the point, so within 5e-15 of
/// the 30-digit value (or 5e-15 relative above 1).
double literal(double x) { return 5e-15 * std::max(1.0, std::abs(x)); }

TYPED_TEST(LawHand, TauForAHandComputedInputInEveryVariant) {
  using T = TypeParam;
  const V3 e1(0.5, -0.25, 0.0), e2(0.3, 0.2, -0.1), f(1.5, -2.0, 0.25), z2(0.75, -0.5, 1.25);
  for (const HandCase& hc : kHandCases) {
    ControllerConfig c = hand_gains();
    c.n_term = hc.n;
    c.switching = hc.sw;
    c.event_gain = hc.gain;
    ASSERT_EQ(check(c), Status::ok);
    const SlidingModeOutput<T> out = SlidingModeLaw<T>(c).compute(as<T>(e1), as<T>(e2), as<T>(f), as<T>(z2));
    SCOPED_TRACE(::testing::Message() << "n_term " << int(hc.n) << " switching " << int(hc.sw) << " gain " << hc.gain);
    const test::LawMagnitude m = test::law_magnitude(c, e1, e2, f, z2);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(double(out.tau(i)), hc.tau(i),
                  test::rounding_bound<T>(m.tau(i), test::kLawRoundings) + literal(hc.tau(i)))
          << "axis " << i;
    }
    EXPECT_NEAR(double(out.s(0)), 1.38755482886596, test::rounding_bound<T>(m.s(0), test::kSurfaceRoundings) + literal(1.38));
    EXPECT_NEAR(double(out.s(1)), -0.602750812114603, test::rounding_bound<T>(m.s(1), test::kSurfaceRoundings) + literal(0.6));
    EXPECT_EQ(out.s(2), T(-0.1)) << "e1 = 0: S is e2 itself, in T";
  }
}

// The law is linear in F and z2 with slope -(1 + a_et) on every axis: a unit change of either moves tau by
// -1.2 (event gain on). Catches a z2 or F left out, or entering with the wrong sign, in any axis. The bound
// is that of the two results subtracted, each conditioned as its inputs.
TYPED_TEST(LawHand, TauMovesByMinusTheGainPerUnitOfFAndOfZ2) {
  using T = TypeParam;
  ControllerConfig c = hand_gains();
  const SlidingModeLaw<T> law(c);
  const V3 e1(0.5, -0.25, 0.0), e2(0.3, 0.2, -0.1), f(1.5, -2.0, 0.25), z2(0.75, -0.5, 1.25);
  const Vec3<T> base = law.compute(as<T>(e1), as<T>(e2), as<T>(f), as<T>(z2)).tau;
  const test::LawMagnitude m0 = test::law_magnitude(c, e1, e2, f, z2);
  for (int i = 0; i < 3; ++i) {
    const V3 unit = V3::Unit(i);
    const test::LawMagnitude m1 = test::law_magnitude(c, e1, e2, f, z2 + unit);
    const double tol = test::rounding_bound<T>(m0.tau(i) + m1.tau(i), test::kLawRoundings);
    EXPECT_NEAR(double(law.compute(as<T>(e1), as<T>(e2), as<T>(f), as<T>(z2 + unit)).tau(i) - base(i)), -1.2, tol)
        << "z2, axis " << i;
    EXPECT_NEAR(double(law.compute(as<T>(e1), as<T>(e2), as<T>(f + unit), as<T>(z2)).tau(i) - base(i)), -1.2, tol)
        << "F, axis " << i;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// One whole Controller::step (and the two after it) for a hand-worked measurement, with the paper's default
// gains and vehicle. Everything the step computes is written out here from docs/model.md; the numbers in the
// comments are the 30-digit evaluation of the same formulas.

/// docs/model.md 3.1 and 2.4-2.8, written out independently of firmware/model.
struct SheetModel {
  // Parameters (docs/model.md 2.1).
  double rn = 0.0191, r_tail = 0.0508, len = 1.8, lc = 1.09, speed = 75.0, jx = 0.0176, jy = 3.9561, jz = 3.9561;
  double rho = 1000.0, sigma = 0.03, cx0 = 0.82, n_fin = 0.5, rs = 0.10, immersion = 0.5;
  double lf() const { return len - lc; }
  double c1() const { return 0.5 * rho * speed * speed * M_PI * rn * rn * cx0 * (1 + sigma); }
  double c2() const { return 0.5 * rho * speed * speed * M_PI * rn * rn * cx0 * n_fin; }

  static M3 h(double phi, double theta) {
    M3 m;
    m << 1, std::sin(phi) * std::tan(theta), std::cos(phi) * std::tan(theta), 0, std::cos(phi), -std::sin(phi), 0,
        std::sin(phi) / std::cos(theta), std::cos(phi) / std::cos(theta);
    return m;
  }
  /// d/dt of each entry of H by the chain rule (d tan = sec^2, d sec = sec tan).
  static M3 h_dot(double phi, double theta, double phid, double thd) {
    const double s = std::sin(phi), c = std::cos(phi), t = std::tan(theta), sec = 1 / std::cos(theta);
    M3 m;
    m << 0, c * phid * t + s * sec * sec * thd, -s * phid * t + c * sec * sec * thd,  //
        0, -s * phid, -c * phid,                                                      //
        0, c * phid * sec + s * sec * t * thd, -s * phid * sec + c * sec * t * thd;
    return m;
  }
  /// Mplane from the Logvinovich cavity and the planing force ("Cavity at the tail", "Forces and moments").
  V3 mplane(double v, double w, double q, double r) const {
    const double a = std::sqrt(0.82 * (1 + sigma) / sigma), s = 1.92 / sigma - 3, k1 = (len / rn) / s - 1;
    const double cc = 1 - 4.5 * sigma / (1 + sigma), k2 = 1 - cc * std::pow(k1, 40.0 / 17.0);
    const double rc = rn * a * std::sqrt(k2);
    const double rc_dot = (20.0 / 17.0) * a * speed * cc * std::pow(k1, 23.0 / 17.0) / (std::sqrt(k2) * s);
    const double an = (w - lc * q) / speed, bn = (v + lc * r) / speed, ant = std::hypot(an, bn);
    if (ant <= (rc - r_tail) / len) return V3::Zero();
    const double hh = len * ant - (rc - r_tail), aim = ant + rc_dot / speed, ratio = (rc - r_tail) / (hh + rc - r_tail);
    const double f = rho * speed * speed * M_PI * r_tail * r_tail * std::sin(aim) * std::cos(aim) *
                     (1 - ratio * ratio) * (r_tail + hh) / (r_tail + 2 * hh);
    const double phi_im = std::atan2(bn, an), fy = -f * std::sin(phi_im), fz = -f * std::cos(phi_im);
    return V3(0, lf() * fz / jy, -lf() * fy / jz);
  }
  V3 d(const V3& w) const {
    return V3(w.y() * w.z() * (jy - jz) / jx, w.x() * w.z() * (jz - jx) / jy, w.x() * w.y() * (jx - jy) / jz);
  }
  Eigen::Matrix<double, 3, 5> b() const {
    const double g = c2() * immersion;
    Eigen::Matrix<double, 3, 5> m;
    m << 0, g * rs / jx, g * rs / jx, g * rs / jx, g * rs / jx,  //
        c1() * lc / jy, 0, g * lf() / jy, 0, -g * lf() / jy,     //
        0, -g * lf() / jz, 0, g * lf() / jz, 0;
    return m;
  }
};

/// docs/model.md 3.3's law per axis with the paper's gains (P, Q, chi2, chi3, a_et = 0.1, chi1 = 0.01 / 0.9, vs =
/// 0.01).
V3 sheet_tau(const V3& e1, const V3& e2, const V3& f, const V3& z2) {
  const double p[3] = {120, 90, 120}, q = 6, g = 1.4, chi2[3] = {250, 180, 180}, chi3[3] = {1, 0.5, 0.5};
  const double chi1 = 0.01 / 0.9, vs = 0.01;
  V3 tau;
  for (int i = 0; i < 3; ++i) {
    const double x = e1(i), th = std::tanh(x), sg = x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
    const double s = e2(i) + p[i] * x + q * std::pow(std::abs(x), g) * th;
    const double ss = s > 0 ? 1.0 : (s < 0 ? -1.0 : 0.0);
    const double n = p[i] * e2(i) + q * g * std::pow(std::abs(x), g - 1) * th * sg * e2(i) +
                     q * std::pow(std::abs(x), g) * (1 - th * th) * e2(i);
    tau(i) = 1.1 * (-(f(i) + n + z2(i)) - (chi1 * std::tanh(chi1 * s / vs) + chi2[i] * s + chi3[i] * ss));
  }
  return tau;
}

// Measurement phi = 0.01, theta = 0.09, psi = 0.045 rad; p, q, r = 0.5, -0.4, 0.3 rad/s; v = 0.5, w = 2 m/s
// (planing: alpha_n = (2 + 1.09 * 0.4) / 75 = 0.03248, beta_n = (0.5 + 1.09 * 0.3) / 75 = 0.0110267,
// alpha_nt = 0.0343007 > alpha_thr = 0.0218753: h = 0.0223658 m, alpha_im = 0.0782547, F = 1614.92696 N,
// Fp_y = -519.151595, Fp_z = -1529.205908 N, Mplane = (0, -274.446094527, 93.171970515) rad/s^2);
// D = (0, 0.149332676120, 0.199110234827). Reference: the paper's at t = 0.5 s, X1d = (0, 0.1 cos 0.5,
// 0.1 sin 0.5), X1d_dot = (0, -0.1 sin 0.5, 0.1 cos 0.5), X1d_ddot = (0, -0.1 cos 0.5, -0.1 sin 0.5).
// X1_dot = H X2 = (0.526710814184, -0.402979950167, 0.297187865428);
// H (Mplane + D) = (8.178207222402, -275.216742373070, 90.991758271312);
// H_dot X2 = (-0.139402020780, -0.155898535516, -0.223924100842);
// F = H (Mplane + D) + H_dot X2 - X1d_ddot = (8.038805201622, -275.284882652397, 90.815776724330);
// e1 = (0.01, 0.002241743811, -0.002942553860), e2 = (0.526710814184, -0.355037396306, 0.209429609239);
// S = (1.726805904606, -0.153277825734, -0.143681901654); tau(t0) = (-554.365065614297, 368.864242925760,
// -98.542059892680); u = B^+ H^-1 tau = (0.467070414585, 0.392993605201, 0.037520525823, -0.465641158862,
// -0.110168079483) rad.
struct HandStep {
  Measurement<double> m;
  Reference<double> ref;
  HandStep() {
    m.euler_rad = V3(0.01, 0.09, 0.045);
    m.omega_body_rad_s = V3(0.5, -0.4, 0.3);
    m.v_body_m_s = 0.5;
    m.w_body_m_s = 2.0;
    ref.x1d_rad = V3(0.0, 0.1 * std::cos(0.5), 0.1 * std::sin(0.5));
    ref.x1d_dot_rad_s = V3(0.0, -0.1 * std::sin(0.5), 0.1 * std::cos(0.5));
    ref.x1d_ddot_rad_s2 = V3(0.0, -0.1 * std::cos(0.5), -0.1 * std::sin(0.5));
  }
};

TEST(ControllerHand, OneStepFromTheSheetsFormulas) {
  const HandStep hs;
  const SheetModel sm;
  const M3 h = SheetModel::h(0.01, 0.09);
  const V3 x1_dot = h * hs.m.omega_body_rad_s;
  const M3 hd = SheetModel::h_dot(0.01, 0.09, x1_dot.x(), x1_dot.y());
  const V3 f = h * (sm.mplane(0.5, 2.0, -0.4, 0.3) + sm.d(hs.m.omega_body_rad_s)) + hd * hs.m.omega_body_rad_s -
               hs.ref.x1d_ddot_rad_s2;
  // The formulas written here reproduce the 30-digit hand values (so this derivation is the sheet's).
  EXPECT_NEAR(f(0), 8.038805201622, 1e-9);
  EXPECT_NEAR(f(1), -275.284882652397, 1e-9);
  EXPECT_NEAR(f(2), 90.815776724330, 1e-9);
  const V3 e1 = hs.m.euler_rad - hs.ref.x1d_rad, e2 = x1_dot - hs.ref.x1d_dot_rad_s;
  const V3 tau = sheet_tau(e1, e2, f, V3::Zero());
  EXPECT_NEAR(tau(0), -554.365065614297, 1e-9);
  EXPECT_NEAR(tau(1), 368.864242925760, 1e-9);
  EXPECT_NEAR(tau(2), -98.542059892680, 1e-9);
  const Eigen::Matrix<double, 3, 5> b = sm.b();
  const Vec5<double> u = b.transpose() * (b * b.transpose()).inverse() * h.inverse() * tau;
  const double u_hand[5] = {0.467070414585, 0.392993605201, 0.037520525823, -0.465641158862, -0.110168079483};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(u(i), u_hand[i], 1e-11) << i;

  Controller<double> ctl(ControllerConfig{});
  ASSERT_EQ(ctl.config_status(), Status::ok);
  const StepResult<double> r = ctl.step(hs.m, hs.ref);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_TRUE(r.event) << "t = 0 is an event";
  EXPECT_TRUE(r.send);
  EXPECT_EQ(r.z2, V3::Zero()) << "z(0) = (e2(0), 0, 0)";
  // tau ~ 500: 1e-12 relative is a few hundred ulps of the controller's own rounding (tan vs sin/cos, the
  // planing's atan2). Leaving H_dot X2 out of F moves tau by 1.1 * 0.22 here; leaving z2 out is zero at t0
  // (tested two steps later).
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.tau(i), tau(i), 1e-12 * 600) << "axis " << i;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.e1_rad(i), e1(i), 1e-15) << "axis " << i;
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.u_rad(i), u(i), 1e-12) << "actuator " << i;
  EXPECT_EQ(r.eta, r.tau);
}

// The same step in both scalars: the sheet's formulas evaluated once more with running error bounds
// (running_error.hpp) for the scalar the controller runs in, from the measurement, the reference and the
// vehicle's constants rounded to it. tau, F and the errors within that bound of the 30-digit hand values.
template <typename T> struct SheetBounds {
  using B = test::Bounded<T>;
  B tau[3], e1[3];
};
template <typename T> SheetBounds<T> sheet_bounds(const HandStep& hs) {
  using B = test::Bounded<T>;
  const auto in = [](double x) { return B::input(x); };
  const SheetModel sm;
  const B phi = in(hs.m.euler_rad.x()), theta = in(hs.m.euler_rad.y()), psi = in(hs.m.euler_rad.z());
  const B w_body[3] = {in(hs.m.omega_body_rad_s.x()), in(hs.m.omega_body_rad_s.y()), in(hs.m.omega_body_rad_s.z())};
  const B v = in(hs.m.v_body_m_s), w = in(hs.m.w_body_m_s);
  const B sp = sin(phi), cp = cos(phi), st = sin(theta), ct = cos(theta);
  const B t = st / ct, sec = B::exact(1.0) / ct;
  const B h[3][3] = {{B::exact(1), sp * t, cp * t}, {B::exact(0), cp, -sp}, {B::exact(0), sp * sec, cp * sec}};
  B x1_dot[3];
  for (int i = 0; i < 3; ++i) x1_dot[i] = h[i][0] * w_body[0] + h[i][1] * w_body[1] + h[i][2] * w_body[2];
  const B phid = x1_dot[0], thd = x1_dot[1];
  const B hd[3][3] = {{B::exact(0), cp * phid * t + sp * sec * sec * thd, -sp * phid * t + cp * sec * sec * thd},
                      {B::exact(0), -sp * phid, -cp * phid},
                      {B::exact(0), cp * phid * sec + sp * sec * t * thd, -sp * phid * sec + cp * sec * t * thd}};
  // Mplane (SheetModel::mplane), sin and cos of the immersion direction as bn / ant and an / ant.
  const B sigma = in(sm.sigma), len = in(sm.len), rn = in(sm.rn), rt = in(sm.r_tail), lc = in(sm.lc), V = in(sm.speed);
  const B a = sqrt(in(0.82) * (B::exact(1) + sigma) / sigma), s = in(1.92) / sigma - B::exact(3);
  const B k1 = (len / rn) / s - B::exact(1);
  const B cc = B::exact(1) - in(4.5) * sigma / (B::exact(1) + sigma);
  const B k2 = B::exact(1) - cc * pow(k1, 40.0 / 17.0);
  const B rc = rn * a * sqrt(k2);
  const B rc_dot = in(20.0 / 17.0) * a * V * cc * pow(k1, 23.0 / 17.0) / (sqrt(k2) * s);
  const B an = (w - lc * w_body[1]) / V, bn = (v + lc * w_body[2]) / V, ant = sqrt(an * an + bn * bn);
  const B hh = len * ant - (rc - rt), aim = ant + rc_dot / V, ratio = (rc - rt) / (hh + rc - rt);
  const B f = in(sm.rho) * V * V * in(M_PI) * rt * rt * sin(aim) * cos(aim) * (B::exact(1) - ratio * ratio) * (rt + hh) /
              (rt + B::exact(2) * hh);
  const B lf = len - lc, jx = in(sm.jx), jy = in(sm.jy), jz = in(sm.jz);
  const B fy = -f * (bn / ant), fz = -f * (an / ant);
  const B mp[3] = {B::exact(0), lf * fz / jy, -(lf * fy) / jz};
  const B d[3] = {w_body[1] * w_body[2] * (jy - jz) / jx, w_body[0] * w_body[2] * (jz - jx) / jy,
                  w_body[0] * w_body[1] * (jx - jy) / jz};
  SheetBounds<T> out;
  const double p_gain[3] = {120, 90, 120}, chi2[3] = {250, 180, 180}, chi3[3] = {1, 0.5, 0.5};
  const double x1d[3] = {hs.ref.x1d_rad.x(), hs.ref.x1d_rad.y(), hs.ref.x1d_rad.z()};
  const double x1d_dot[3] = {hs.ref.x1d_dot_rad_s.x(), hs.ref.x1d_dot_rad_s.y(), hs.ref.x1d_dot_rad_s.z()};
  const double x1d_ddot[3] = {hs.ref.x1d_ddot_rad_s2.x(), hs.ref.x1d_ddot_rad_s2.y(), hs.ref.x1d_ddot_rad_s2.z()};
  const B euler[3] = {phi, theta, psi};
  for (int i = 0; i < 3; ++i) {
    const B fi = h[i][0] * (mp[0] + d[0]) + h[i][1] * (mp[1] + d[1]) + h[i][2] * (mp[2] + d[2]) +
                 (hd[i][0] * w_body[0] + hd[i][1] * w_body[1] + hd[i][2] * w_body[2]) - in(x1d_ddot[i]);
    const B e1 = euler[i] - in(x1d[i]), e2 = x1_dot[i] - in(x1d_dot[i]);
    // sheet_tau's law, term by term (e1 > 0 on axes 0 and 1, < 0 on axis 2: |e1| and sgn carried by hand).
    const double sg = e1.v > 0 ? 1.0 : -1.0;
    const B ax = abs(e1), th = tanh(e1), pw = pow(ax, 1.4);
    const B sv = e2 + in(p_gain[i]) * e1 + in(6.0) * pw * th;
    const B n = in(p_gain[i]) * e2 + in(6.0 * 1.4) * pow(ax, 0.4) * th * B::exact(sg) * e2 +
                in(6.0) * pw * (B::exact(1) - th * th) * e2;
    const B chi1 = in(0.01 / 0.9);
    const B tau_st = chi1 * tanh(chi1 * sv / in(0.01)) + in(chi2[i]) * sv + B::exact(sv.v > 0 ? chi3[i] : -chi3[i]);
    out.tau[i] = in(1.1) * (-(fi + n) - tau_st);
    out.e1[i] = e1;
  }
  return out;
}

TYPED_TEST(LawHand, OneControllerStepFromTheSheetsFormulas) {
  using T = TypeParam;
  const HandStep hs;
  const SheetBounds<T> sb = sheet_bounds<T>(hs);
  const double tau_hand[3] = {-554.365065614297, 368.864242925760, -98.542059892680};
  for (int i = 0; i < 3; ++i) {
    // The running evaluation reproduces the hand values (its value is the double one).
    EXPECT_NEAR(sb.tau[i].v, tau_hand[i], 1e-9) << "axis " << i;
  }
  Measurement<T> m;
  m.euler_rad = hs.m.euler_rad.cast<T>();
  m.omega_body_rad_s = hs.m.omega_body_rad_s.cast<T>();
  m.v_body_m_s = T(hs.m.v_body_m_s);
  m.w_body_m_s = T(hs.m.w_body_m_s);
  Reference<T> ref;
  ref.x1d_rad = hs.ref.x1d_rad.cast<T>();
  ref.x1d_dot_rad_s = hs.ref.x1d_dot_rad_s.cast<T>();
  ref.x1d_ddot_rad_s2 = hs.ref.x1d_ddot_rad_s2.cast<T>();
  Controller<T> ctl(ControllerConfig{});
  ASSERT_EQ(ctl.config_status(), Status::ok);
  const StepResult<T> r = ctl.step(m, ref);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_TRUE(r.event);
  for (int i = 0; i < 3; ++i) {
    const double tol_tau = sb.tau[i].e + literal(tau_hand[i]), tol_e1 = sb.e1[i].e + literal(sb.e1[i].v);
    EXPECT_NEAR(double(r.tau(i)), tau_hand[i], tol_tau) << "axis " << i << " (bound " << tol_tau << ")";
    EXPECT_NEAR(double(r.e1_rad(i)), sb.e1[i].v, tol_e1) << "axis " << i;
    this->RecordProperty("tau_error_fraction_of_bound_" + std::to_string(i),
                   std::to_string(std::abs(double(r.tau(i)) - tau_hand[i]) / tol_tau));
  }
}

// Three steps with the same measurement: step 1 (t0) as above; its observer step from z(0) = (e2, 0, 0) has
// z1 - e2 = 0, so z2 stays 0 and step 2's tau equals step 1's (no event: |tau - eta| = 0). Step 2's observer
// step sees z1 - e2 = dt (eta + F) and moves z2; step 3's law uses that z2. Observer formulas of docs/model.md 3.2,
// k = (31, 311, 1001), a = (0.9, 0.8, 0.7), forward Euler with dt = 1 ms, written out here.
// Hand values: after step 2, z2 = (0.191744117931, -0.046741693855, 0.006355312142);
// tau(step 3) = (-554.575984144021, 368.915658789001, -98.549050736036); event test at step 3:
// |tau3 - eta| - (0.1 |eta| + 0.01) = (-55.2, -36.8, -9.86) < 0: no event, u held.
TEST(ControllerHand, TheObserversZ2EntersTheLawTwoStepsLater) {
  const HandStep hs;
  const SheetModel sm;
  const M3 h = SheetModel::h(0.01, 0.09);
  const V3 x1_dot = h * hs.m.omega_body_rad_s;
  const V3 f = h * (sm.mplane(0.5, 2.0, -0.4, 0.3) + sm.d(hs.m.omega_body_rad_s)) +
               SheetModel::h_dot(0.01, 0.09, x1_dot.x(), x1_dot.y()) * hs.m.omega_body_rad_s - hs.ref.x1d_ddot_rad_s2;
  const V3 e1 = hs.m.euler_rad - hs.ref.x1d_rad, e2 = x1_dot - hs.ref.x1d_dot_rad_s;
  const V3 tau1 = sheet_tau(e1, e2, f, V3::Zero());
  // The observer by hand.
  V3 z1 = e2, z2 = V3::Zero(), z3 = V3::Zero();
  const auto sig = [](double x, double a) { return x == 0 ? 0.0 : std::copysign(std::pow(std::abs(x), a), x); };
  const auto observe = [&](const V3& eta) {
    for (int i = 0; i < 3; ++i) {
      const double err = z1(i) - e2(i);
      const double d1 = z2(i) - 31 * sig(err, 0.9) + eta(i) + f(i), d2 = z3(i) - 311 * sig(err, 0.8),
                   d3 = -1001 * sig(err, 0.7);
      z1(i) += 1e-3 * d1;
      z2(i) += 1e-3 * d2;
      z3(i) += 1e-3 * d3;
    }
  };
  observe(tau1);
  EXPECT_EQ(z2, V3::Zero());
  observe(tau1);
  EXPECT_NEAR(z2(0), 0.191744117931, 1e-11);
  EXPECT_NEAR(z2(1), -0.046741693855, 1e-11);
  EXPECT_NEAR(z2(2), 0.006355312142, 1e-11);
  const V3 tau3 = sheet_tau(e1, e2, f, z2);
  EXPECT_NEAR(tau3(0), -554.575984144021, 1e-9);
  EXPECT_NEAR(tau3(1), 368.915658789001, 1e-9);
  EXPECT_NEAR(tau3(2), -98.549050736036, 1e-9);

  Controller<double> ctl(ControllerConfig{});
  const StepResult<double> r1 = ctl.step(hs.m, hs.ref);
  const StepResult<double> r2 = ctl.step(hs.m, hs.ref);
  const StepResult<double> r3 = ctl.step(hs.m, hs.ref);
  ASSERT_EQ(r3.status, Status::ok);
  EXPECT_EQ(r2.z2, V3::Zero());
  EXPECT_FALSE(r2.event);
  EXPECT_EQ(r2.tau, r1.tau);
  // z2 ~ 0.2 from differences of z1 ~ 0.5 built over two steps: 1e-12 absolute is ~1000 ulps.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r3.z2(i), z2(i), 1e-12) << "axis " << i;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r3.tau(i), tau3(i), 1e-12 * 600) << "axis " << i;
  // tau3 - tau1 = -1.1 z2 exactly (only z2 changed between them): the sign and the gain of z2 in tau_eq.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r3.tau(i) - r1.tau(i), -1.1 * z2(i), 1e-10) << "axis " << i;
  EXPECT_FALSE(r3.event);
  EXPECT_EQ(r3.u_rad, r1.u_rad);
  EXPECT_EQ(r3.eta, r1.tau);
}

// ---------------------------------------------------------------------------------------------------------------
// The observer on its own.

// Two forward-Euler steps from z = (e2_0, 0, 0), e2_0 = (0.5, 0.1, -0.2), dt = 0.01, eta = (1, -2, 0.5),
// F = (-0.4, 0.25, -1), fed e2 = (0.3, 0.35, -0.2) then (0.32, 0.3, -0.15); k = (31, 311, 1001), a = 0.9 ->
// exponents (0.9, 0.8, 0.7). By hand (sig(x, a) = |x|^a sgn x):
// step 1, axis 0: err = 0.2; sig = 0.234923788618, 0.275945932292, 0.324131319339;
//   dz1 = 0 - 31 * 0.234923788618 + 1 - 0.4 = -6.68263744715, dz2 = -311 * 0.275945932292 = -85.8191849429,
//   dz3 = -1001 * 0.324131319339 = -324.455450658 -> z = (0.433173625528543, -0.858191849428876, -3.24455450657891)
// step 1, axis 1: err = -0.25; sig = -0.287174588749, -0.329876977693, -0.378929141628;
//   -> z = (0.17152412251227, 1.02591740062593, 3.79308070769227)
// step 1, axis 2: err = 0: dz1 = eta + F = -0.5 -> z = (-0.205, 0, 0)
// step 2, axis 0: err = 0.113173625528543 -> z = (0.38696701242539, -1.43483493172975, -5.42254378549475)
// step 2, axis 1: err = -0.12847587748773 -> z = (0.213182425935535, 1.66615486450592, 6.17325736825783)
// step 2, axis 2: err = -0.055 -> z = (-0.187212949522306, 0.305527664754684, 1.31428018470659)
TYPED_TEST(LawHand, TwoObserverEulerStepsByHand) {
  using T = TypeParam;
  const ControllerConfig c{};
  Observer<T> obs(c);
  const V3 e2_0(0.5, 0.1, -0.2), e2_1(0.3, 0.35, -0.2), e2_2(0.32, 0.3, -0.15);
  obs.reset(as<T>(e2_0));
  EXPECT_EQ(obs.z1(), as<T>(e2_0));
  EXPECT_EQ(obs.z2(), Vec3<T>::Zero());
  EXPECT_EQ(obs.z3(), Vec3<T>::Zero());
  const V3 eta(1.0, -2.0, 0.5), f(-0.4, 0.25, -1.0);
  test::ObserverMagnitude m;
  m.reset(e2_0);
  const auto expect_state = [&](const V3& z1, const V3& z2, const V3& z3, const char* when) {
    for (int i = 0; i < 3; ++i) {
      SCOPED_TRACE(::testing::Message() << when << ", axis " << i);
      EXPECT_NEAR(double(obs.z1()(i)), z1(i), test::rounding_bound<T>(m.z1(i), test::kObserverRoundings) + literal(z1(i)));
      EXPECT_NEAR(double(obs.z2()(i)), z2(i), test::rounding_bound<T>(m.z2(i), test::kObserverRoundings) + literal(z2(i)));
      EXPECT_NEAR(double(obs.z3()(i)), z3(i), test::rounding_bound<T>(m.z3(i), test::kObserverRoundings) + literal(z3(i)));
    }
  };
  obs.step(as<T>(e2_1), as<T>(eta), as<T>(f), T(0.01));
  m.step(c, e2_0, e2_1, eta, f, 0.01);
  const V3 z1a(0.433173625528543, 0.17152412251227, -0.205), z2a(-0.858191849428876, 1.02591740062593, 0.0),
      z3a(-3.24455450657891, 3.79308070769227, 0.0);
  expect_state(z1a, z2a, z3a, "step 1");
  obs.step(as<T>(e2_2), as<T>(eta), as<T>(f), T(0.01));
  m.step(c, z1a, e2_2, eta, f, 0.01);
  const V3 z1b(0.38696701242539, 0.213182425935535, -0.187212949522306),
      z2b(-1.43483493172975, 1.66615486450592, 0.305527664754684),
      z3b(-5.42254378549475, 6.17325736825783, 1.31428018470659);
  expect_state(z1b, z2b, z3b, "step 2");
}

// Fed with e2 sampled from a known trajectory, e2(t) = (0.3 sin 2t + 0.1, -0.2 cos 3t, 0.05 t^2), and known
// eta(t) = (0.5 cos t, 1, -0.3 t), F = (-0.2, 0.1 sin t, 0): the disturbance the observer must find is
// d(t) = e2_dot - eta - F = (0.6 cos 2t - 0.5 cos t + 0.2, 0.6 sin 3t - 1 - 0.1 sin t, 0.1 t + 0.3 t).
// With exact samples there is no integration error on the plant side; what remains is the observer's own
// forward-Euler lag and chattering at dt = 1 ms.
TEST(ObserverHand, ConvergesOnAKnownSignal) {
  Observer<double> obs(ControllerConfig{});
  const auto e2 = [](double t) { return V3(0.3 * std::sin(2 * t) + 0.1, -0.2 * std::cos(3 * t), 0.05 * t * t); };
  const auto eta = [](double t) { return V3(0.5 * std::cos(t), 1.0, -0.3 * t); };
  const auto f = [](double t) { return V3(-0.2, 0.1 * std::sin(t), 0.0); };
  const auto d = [](double t) {
    return V3(0.6 * std::cos(2 * t) - 0.5 * std::cos(t) + 0.2, 0.6 * std::sin(3 * t) - 1.0 - 0.1 * std::sin(t),
              0.1 * t + 0.3 * t);
  };
  const double dt = 1e-3;
  obs.reset(e2(0.0));
  V3 worst_late = V3::Zero(), worst_z1 = V3::Zero();
  for (int k = 0; k < 3000; ++k) {
    const double t = k * dt;
    obs.step(e2(t), eta(t), f(t), dt);
    // After the step z2 estimates d at about t (Euler lag of one period): compare with d(t + dt).
    if (t >= 1.5) {
      worst_late = worst_late.cwiseMax((obs.z2() - d(t + dt)).cwiseAbs());
      worst_z1 = worst_z1.cwiseMax((obs.z1() - e2(t + dt)).cwiseAbs());
    }
  }
  // Measured (x86-64, double) over t in [1.5, 3] s: |z2 - d| = (1.413e-2, 3.613e-2, 5.000e-5) (axis 2's d is a
  // ramp, which a third-order observer follows with no lag but the sampling), |z1 - e2| = 5.56e-4. Bounds 3x
  // over the measured values, against |d| up to 1.7: the estimate is 2 % of the signal at worst.
  EXPECT_LT(worst_late(0), 3 * 1.413e-2);
  EXPECT_LT(worst_late(1), 3 * 3.613e-2);
  EXPECT_LT(worst_late(2), 3 * 5.000e-5);
  EXPECT_LT(worst_z1.maxCoeff(), 3 * 5.56e-4);
}

// ---------------------------------------------------------------------------------------------------------------
// Observer on versus z2 forced to zero, in a double integrator per axis e1'' = tau + d with a constant
// disturbance d = (5, -3, 2) rad/s^2 (F = 0 known, H = I), the paper's gains, event gain off (with it the law
// over-cancels by 10 % and leaves a bias the observer cannot see, docs/model.md 3.3), zero-order hold at
// dt = 1 ms, the plant integrated exactly (constant acceleration over the period).
//
// Without the observer, the steady state has e2 = 0, N = 0 and tau = -d, so the reaching law must supply d:
//   chi2 S + chi3 sgn(S) + chi1 tanh(chi1 S / vs) = d   ->   S = (d - chi3 sgn d - ...) / chi2,
// and on the surface e1 solves P e1 + Q |e1|^g tanh(e1) = S (the terminal term is ~6 e1^2.4, negligible):
//   axis 0: S = (5 - 1 - 0.0111 tanh(1.111 S)) / 250 = 0.01599921 -> e1 = 1.333267e-4 rad (S / 120 = 1.333268e-4)
//   axis 1: S = (-3 + 0.5 - ...) / 180 = -0.01388794 -> e1 = -1.543104e-4 rad (S / 90)
//   axis 2: S = (2 - 0.5 - ...) / 180 = 0.008332762 -> e1 = 6.943968e-5 rad (S / 120)
// (30-digit root finding of both fixed points, Q |e1|^g tanh(e1) included). With the observer, z2 -> d and the steady
// error is only the sgn(S) chattering of the sampled loop.
struct DoubleIntegratorRun {
  V3 e1_final, worst_e1_late, z2_final, worst_z2_err_late;
};
DoubleIntegratorRun double_integrator(bool with_observer) {
  ControllerConfig c{};
  c.event_gain = false;
  const SlidingModeLaw<double> law(c);
  Observer<double> obs(c);
  const V3 d(5.0, -3.0, 2.0);
  const double dt = 1e-3;
  V3 e1(0.1, -0.05, 0.02), e2 = V3::Zero();
  obs.reset(e2);
  DoubleIntegratorRun run{V3::Zero(), V3::Zero(), V3::Zero(), V3::Zero()};
  for (int k = 0; k < 4000; ++k) {
    const V3 z2 = with_observer ? obs.z2() : V3::Zero();
    const V3 tau = law.compute(e1, e2, V3::Zero(), z2).tau;
    obs.step(e2, tau, V3::Zero(), dt);
    const V3 acc = tau + d;
    e1 += dt * e2 + 0.5 * dt * dt * acc;
    e2 += dt * acc;
    if (k >= 3000) {
      run.worst_e1_late = run.worst_e1_late.cwiseMax(e1.cwiseAbs());
      run.worst_z2_err_late = run.worst_z2_err_late.cwiseMax((obs.z2() - d).cwiseAbs());
    }
  }
  run.e1_final = e1;
  run.z2_final = obs.z2();
  return run;
}

TEST(ObserverHand, ConstantDisturbanceIsEstimatedAndRemovesTheSteadyError) {
  const DoubleIntegratorRun off = double_integrator(false), on = double_integrator(true);
  // Without the observer: the analytic steady error above. The sampled loop's steady state is the continuous
  // fixed point exactly (e2 = 0 and zero acceleration are a fixed point of the exact ZOH update too), so only
  // the literal's 10 digits and the transient's remainder at t = 4 s separate them: measured 3e-10 relative;
  // bound 1e-6 relative.
  const V3 analytic(1.333267249e-4, -1.543103574e-4, 6.943967668e-5);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(off.e1_final(i), analytic(i), 1e-6 * std::abs(analytic(i))) << "axis " << i;
  // With it: z2 -> d and the error is gone. Measured over the last second: |z2 - d| = 0 (to the bit) and
  // |e1| <= 4.6e-21 rad, i.e. rounding noise. Bounds: |z2 - d| < 1e-9 rad/s^2 and |e1| < 1e-12 rad, both far
  // above any platform's rounding (FMA, float contraction) and 1e-8 of the observer-off error: any fraction of
  // d left un-cancelled above 1e-8 (a z2 missing, of the wrong sign, or estimating the wrong quantity) fails.
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(on.worst_z2_err_late(i), 1e-9) << "axis " << i;
    EXPECT_LT(on.worst_e1_late(i), 1e-12) << "axis " << i;
    EXPECT_GT(std::abs(off.e1_final(i)), 1e7 * on.worst_e1_late(i) + 1e-5) << "axis " << i;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Angle wrap: e1 = X1 - X1d is wrapped to (-pi, pi], so an attitude and a reference on either side of +-pi are
// close, not 2 pi apart. psi = 3.1, psi_d = -3.1: 6.2 - 2 pi = -0.0831853071795862; phi = -3.1, phi_d = 3.1:
// +0.0831853071795862.
TEST(ControllerHand, AttitudeErrorWrapsAcrossPi) {
  Controller<double> ctl(ControllerConfig{});
  Measurement<double> m;
  m.euler_rad = V3(-3.1, 0.0, 3.1);
  Reference<double> ref;
  ref.x1d_rad = V3(3.1, 0.0, -3.1);
  const StepResult<double> r = ctl.step(m, ref);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_NEAR(r.e1_rad(0), 0.0831853071795862, 1e-14);
  EXPECT_NEAR(r.e1_rad(2), -0.0831853071795862, 1e-14);
  // The law sees the wrapped error: the same tau as an equivalent attitude that needs no wrap (psi and psi_d
  // shifted by 2 pi together; phi = 3.1 + 0.0831853 against phi_d = 3.1). H only depends on phi through
  // sin and cos, equal for the two phi's to rounding.
  Controller<double> twin(ControllerConfig{});
  Measurement<double> m2;
  m2.euler_rad = V3(-3.1 + 2 * M_PI, 0.0, -3.1 - 0.0831853071795862);
  Reference<double> ref2;
  ref2.x1d_rad = V3(3.1, 0.0, -3.1);
  const StepResult<double> r2 = twin.step(m2, ref2);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.tau(i), r2.tau(i), 1e-9 * (1 + std::abs(r2.tau(i)))) << i;
  // With S = P e1 dominated, |tau| ~ 1.1 chi2 P |e1| ~ 2700, nowhere near the 1.1 * 250 * 120 * 6.2 ~ 2e5 of an
  // unwrapped error.
  EXPECT_LT(r.tau.cwiseAbs().maxCoeff(), 5000.0);
}

// Allocator rank loss: with every fin dry (immersion ratios 0) B keeps only the cavitator column (rank 1);
// with only the top and bottom fins dry the yaw row of B is zero (yaw acts only through fins 1 and 3). Either
// way H B u = eta has no solution and the controller refuses its configuration.
TEST(ControllerHand, RankLossOfTheEffectivenessIsInvalidConfig) {
  for (const auto& im : {std::array<double, 4>{0, 0, 0, 0}, std::array<double, 4>{0, 0.5, 0, 0.5}}) {
    ControllerConfig c{};
    c.vehicle.immersion_ratio = im;
    EXPECT_FALSE(Allocator<double>(c.vehicle).full_rank());
    Controller<double> ctl(c);
    EXPECT_EQ(ctl.config_status(), Status::invalid_config);
    const StepResult<double> r = ctl.step(Measurement<double>{}, Reference<double>{});
    EXPECT_EQ(r.status, Status::invalid_config);
    EXPECT_FALSE(r.send);
    c.allocation = AllocationMode::constrained;
    EXPECT_EQ(Controller<double>(c).config_status(), Status::invalid_config);
  }
  // Only the starboard and port fins dry: roll through fins 1 and 3, pitch through the cavitator, yaw through
  // fins 1 and 3 differentially: rank 3, a valid configuration.
  ControllerConfig ok{};
  ok.vehicle.immersion_ratio = {0.5, 0.0, 0.5, 0.0};
  EXPECT_TRUE(Allocator<double>(ok.vehicle).full_rank());
  EXPECT_EQ(Controller<double>(ok).config_status(), Status::ok);
}

}  // namespace
}  // namespace svfc::core
