// SPDX-License-Identifier: BSD-3-Clause
// The predicted hold (command_curve.hpp, Controller::forecast(); docs/model.md 4.12): the least-squares curve
// against quadratics and lines chosen by hand, and the controller's curve against the commands a periodic
// controller of the same configuration really sends on the same model, fitted here by Eigen's own solver.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/QR>

#include "svfc/core/command_curve.hpp"
#include "svfc/core/controller.hpp"

namespace svfc::core {
namespace {

constexpr double kDt = 1e-3;

Vec5<double> travel() { return (Vec5<double>() << 0.349, 0.436, 0.436, 0.436, 0.436).finished(); }

TEST(CurveFit, RecoversAQuadraticThroughItsStart) {
  // y = u0 + b t + c t^2 sampled at t = k dt, k = 1..40, with b and c chosen per actuator (rad/s, rad/s^2):
  // a quadratic is fitted by itself, so b and c come back to rounding whatever the normal equations' sums.
  const Vec5<double> u0 = (Vec5<double>() << 0.01, -0.2, 0.0, 0.3, -0.05).finished();
  const Vec5<double> b = (Vec5<double>() << 2.0, -1.5, 0.0, 0.25, 9.0).finished();
  const Vec5<double> c = (Vec5<double>() << -30.0, 12.0, 40.0, 0.0, -100.0).finished();
  CurveFit<double> fit;
  fit.start(u0, kDt);
  for (int k = 1; k <= 40; ++k) {
    const double t = k * kDt;
    fit.add(u0 + b * t + c * t * t);
  }
  EXPECT_EQ(fit.samples(), 40U);
  const CommandCurve<double> curve = fit.finish();
  EXPECT_DOUBLE_EQ(curve.span_s, 0.04);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(curve.slope_rad_s(i), b(i), 1e-9) << i;
    EXPECT_NEAR(curve.curvature_rad_s2(i), c(i), 1e-7) << i;
    EXPECT_EQ(curve.u0_rad(i), u0(i));
  }
}

TEST(CurveFit, ALineHasNoCurvatureAndOneSampleFitsTheLineThroughIt) {
  CurveFit<double> fit;
  fit.start(Vec5<double>::Zero(), kDt);
  for (int k = 1; k <= 10; ++k) fit.add(Vec5<double>::Constant(0.5 * k * kDt));  // 0.5 rad/s
  const CommandCurve<double> line = fit.finish();
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(line.slope_rad_s(i), 0.5, 1e-12);
    EXPECT_NEAR(line.curvature_rad_s2(i), 0.0, 1e-9);
  }
  // One sample 0.002 rad above u0 = 0.1, one period later: slope 2 rad/s, no curvature.
  fit.start(Vec5<double>::Constant(0.1), kDt);
  fit.add(Vec5<double>::Constant(0.102));
  const CommandCurve<double> one = fit.finish();
  EXPECT_NEAR(one.slope_rad_s(0), 2.0, 1e-12);
  EXPECT_EQ(one.curvature_rad_s2(0), 0.0);
  EXPECT_DOUBLE_EQ(one.span_s, kDt);
  // No sample: the curve holds u0.
  fit.start(Vec5<double>::Constant(0.1), kDt);
  const CommandCurve<double> none = fit.finish();
  EXPECT_EQ(none.slope_rad_s, Vec5<double>::Zero());
  EXPECT_EQ(none.span_s, 0.0);
}

TEST(CommandCurve, StaysWithinTravelAndHoldsItsEndAfterTheSpan) {
  CommandCurve<double> c;
  c.u0_rad = Vec5<double>::Constant(0.4);
  c.slope_rad_s = Vec5<double>::Constant(1.0);
  c.curvature_rad_s2 = Vec5<double>::Constant(-10.0);
  c.span_s = 0.02;
  Vec5<double> u;
  // t = 0.01: 0.4 + 0.01 - 0.001 = 0.409 (inside the fins' 0.436, beyond the cavitator's 0.349).
  c.at(0.01, travel(), u);
  EXPECT_DOUBLE_EQ(u(0), 0.349);
  EXPECT_NEAR(u(1), 0.409, 1e-15);
  // t = 0.02 and any later time: 0.4 + 0.02 - 0.004 = 0.416.
  for (double t : {0.02, 0.05, 1.0}) {
    c.at(t, travel(), u);
    EXPECT_NEAR(u(3), 0.416, 1e-15) << t;
  }
  // A curve that would leave travel is cut there: 0.4 + 1.0 x 0.2 at t = 0.2 with no curvature.
  c.curvature_rad_s2.setZero();
  c.span_s = 1.0;
  c.at(0.2, travel(), u);
  EXPECT_DOUBLE_EQ(u(4), 0.436);
}

// ACT_CRV's grids (hal/can/protocol.hpp): 12- and 13-bit fields, largest raw magnitudes 2^11 - 1 = 2047 and
// 2^12 - 1 = 4095, at 1e-4 rad (coarse) and 2.5e-5 rad (fine).
constexpr CurveGrid kCoarse{1e-4, 2047, 4095};
constexpr CurveGrid kFine{2.5e-5, 2047, 4095};

TEST(QuantiseCurve, TheCurveThroughItsGridPointsKeepsTheSlewLimit) {
  // On the grid already (T = 40 ms, b = 1 rad/s, c = 10 rad/s^2: mid = 0.02 + 0.004 = 0.024 rad, end = 0.04 +
  // 0.016 = 0.056 rad, whole multiples of 1e-4): the same curve comes back.
  CommandCurve<double> in;
  in.span_s = 0.04;
  in.slope_rad_s.setConstant(1.0);
  in.curvature_rad_s2.setConstant(10.0);
  const Vec5<double> slew = Vec5<double>::Constant(10.5e-3);  // 10.5 rad/s at 1 ms
  Vec5<double> mid, end;
  CommandCurve<double> q = quantise_curve(in, kCoarse, kCoarse, slew, 1e-3, mid, end);
  EXPECT_NEAR(mid(0), 0.024, 1e-15);
  EXPECT_NEAR(end(0), 0.056, 1e-15);
  EXPECT_NEAR(q.slope_rad_s(0), 1.0, 1e-12);
  EXPECT_NEAR(q.curvature_rad_s2(0), 10.0, 1e-9);
  // Random curves inside the slew region (|b| and |b + 2 c T| <= 10.5 rad/s): the points are on the grid,
  // within one LSB and a half of the exact ones (the nine neighbours), within the fields, and the curve through
  // them keeps both ends of its rate within the slew rate.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> rate(-10.5, 10.5);
  for (int n = 0; n < 20000; ++n) {
    const double b = rate(rng), b_end = rate(rng);
    in.slope_rad_s.setConstant(b);
    in.curvature_rad_s2.setConstant((b_end - b) / (2.0 * in.span_s));
    q = quantise_curve(in, kCoarse, kCoarse, slew, 1e-3, mid, end);
    const double m = b * 0.02 + in.curvature_rad_s2(0) * 0.0004, e = b * 0.04 + in.curvature_rad_s2(0) * 0.0016;
    ASSERT_NEAR(mid(0) / 1e-4, std::nearbyint(mid(0) / 1e-4), 1e-6) << n;
    ASSERT_NEAR(end(0) / 1e-4, std::nearbyint(end(0) / 1e-4), 1e-6) << n;
    ASSERT_LE(std::abs(mid(0)), 0.2047 + 1e-15);
    ASSERT_LE(std::abs(end(0)), 0.4095 + 1e-15);
    if (std::abs(m) < 0.2046 && std::abs(e) < 0.4094) {
      ASSERT_LE(std::abs(mid(0) - m), 1.5e-4 + 1e-12) << n;
      ASSERT_LE(std::abs(end(0) - e), 1.5e-4 + 1e-12) << n;
    }
    const double b_q = q.slope_rad_s(0), end_rate = b_q + 2.0 * q.curvature_rad_s2(0) * in.span_s;
    ASSERT_LE(std::abs(b_q), 10.5 * (1 + 1e-9)) << n;
    ASSERT_LE(std::abs(end_rate), 10.5 * (1 + 1e-9)) << n;
  }
}

TEST(QuantiseCurve, PointsThatFitTheFineGridGoThereTheOthersToTheCoarseOne) {
  const Vec5<double> slew = Vec5<double>::Constant(10.5e-3);
  Vec5<double> mid, end;
  CommandCurve<double> in;
  in.span_s = 0.04;
  // A line at 0.5 rad/s: mid = 0.01 rad, end = 0.02 rad, both inside the fine fields (0.051175, 0.102375 rad)
  // and whole multiples of 2.5e-5 (400 and 800 LSB).
  in.slope_rad_s.setConstant(0.5);
  in.curvature_rad_s2.setZero();
  (void)quantise_curve(in, kFine, kCoarse, slew, 1e-3, mid, end);
  EXPECT_NEAR(mid(0), 0.01, 1e-15);
  EXPECT_NEAR(end(0), 0.02, 1e-15);
  // A line at 5 rad/s: end = 0.2 rad, beyond the fine field: the coarse grid (2000 LSB of 1e-4).
  in.slope_rad_s.setConstant(5.0);
  (void)quantise_curve(in, kFine, kCoarse, slew, 1e-3, mid, end);
  EXPECT_NEAR(end(0), 0.2, 1e-15);
  EXPECT_NEAR(mid(0), 0.1, 1e-15);
  // Random curves inside the slew region: on the fine grid within 1.5 of its LSB when both exact points round
  // into its fields, else on the coarse grid within 1.5 of that LSB.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> rate(-10.5, 10.5), small(-3.0, 3.0);
  int fine = 0, coarse = 0;
  for (int n = 0; n < 20000; ++n) {
    const double b = n % 2 ? rate(rng) : small(rng), b_end = n % 2 ? rate(rng) : small(rng);
    in.slope_rad_s.setConstant(b);
    in.curvature_rad_s2.setConstant((b_end - b) / (2.0 * in.span_s));
    (void)quantise_curve(in, kFine, kCoarse, slew, 1e-3, mid, end);
    const double m = b * 0.02 + in.curvature_rad_s2(0) * 0.0004, e = b * 0.04 + in.curvature_rad_s2(0) * 0.0016;
    const bool fits = std::abs(std::nearbyint(m / 2.5e-5)) <= 2047 && std::abs(std::nearbyint(e / 2.5e-5)) <= 4095;
    const double lsb = fits ? 2.5e-5 : 1e-4;
    (fits ? fine : coarse)++;
    if (fits || std::abs(mid(0)) > 0.051175 || std::abs(end(0)) > 0.102375) {
      ASSERT_NEAR(mid(0) / lsb, std::nearbyint(mid(0) / lsb), 1e-6) << n;
      ASSERT_NEAR(end(0) / lsb, std::nearbyint(end(0) / lsb), 1e-6) << n;
    } else {
      // A coarse pair inside the fine fields is expressed on the fine grid: the value the frame decodes to.
      ASSERT_EQ(mid(0), std::nearbyint(mid(0) / 2.5e-5) * 2.5e-5) << n;
      ASSERT_EQ(end(0), std::nearbyint(end(0) / 2.5e-5) * 2.5e-5) << n;
    }
    if (std::abs(m) < 0.2046 && std::abs(e) < 0.4094) {
      ASSERT_LE(std::abs(mid(0) - m), 1.5 * lsb + 1e-12) << n;
      ASSERT_LE(std::abs(end(0) - e), 1.5 * lsb + 1e-12) << n;
    }
  }
  EXPECT_GT(fine, 1000);
  EXPECT_GT(coarse, 1000);
}

/// A controller of the flyable kind: boundary-layer law at P = chi2 = 30/40/40, constrained allocation, the
/// effect trigger, the servo model (20 ms, lag compensation to 10 ms) within travel and slew.
ControllerConfig flyable_like(CommandHold hold, double span_s, bool trigger) {
  ControllerConfig c{};
  c.p = {30.0, 40.0, 40.0};
  c.q = {1.0, 1.0, 1.0};
  c.chi2 = {30.0, 40.0, 40.0};
  c.chi3 = {0.05, 0.05, 0.05};
  c.chi1 = 0.0;
  c.switching = SwitchingTerm::boundary_layer;
  c.event_gain = false;
  c.allocation = AllocationMode::constrained;
  c.trigger_space = TriggerSpace::effect;
  c.trigger_enabled = trigger;
  c.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
  c.limits.slew_rad_s = {10.5, 10.5, 10.5, 10.5, 10.5};
  c.limits.lag_s = {0.02, 0.02, 0.02, 0.02, 0.02};
  c.lag_target_s = 0.01;
  c.command_hold = hold;
  c.hold_span_s = span_s;
  return c;
}

/// A state off the reference (a constant zero reference: its extrapolation is exact), rates and attitude error
/// on every axis, small enough that no command reaches one period's slew (0.0105 rad): where the slew limit
/// acts, the curve's command and the periodic one are limited from different commands in force.
Measurement<double> off_reference() {
  Measurement<double> m;
  m.euler_rad = Vec3<double>(2e-4, -1e-4, 5e-5);
  m.omega_body_rad_s = Vec3<double>(1e-3, -5e-4, 2e-4);
  return m;
}

// The reference: a periodic controller of the same configuration (every step sent, no curve), stepped on the
// same sample at k = 0 and then on its own model's prediction (coast()) at k = 1..n, sends the commands y_k that
// the predicted hold's forecast must have flown: its observer's z2 and z3 are 0 after the first step (the error
// z1 - e2 is 0 at the reset), so the forecast's disturbance extrapolation adds nothing and both fly the same
// model from the same state. The curve is then checked against the least-squares fit of y_k - u0 on (t, t^2)
// done here with Eigen's QR (not the closed-form sums of CurveFit), at every step the curve is in force.
void expect_curve_is_the_fit_of_the_periodic_commands(int n) {
  Controller<double> curved(flyable_like(CommandHold::predicted, n * kDt, true));
  Controller<double> periodic(flyable_like(CommandHold::zero, n * kDt, false));
  ASSERT_EQ(curved.config_status(), Status::ok);
  ASSERT_EQ(periodic.config_status(), Status::ok);
  const Reference<double> ref{};
  const StepResult<double> a0 = curved.step(off_reference(), ref);
  const StepResult<double> b0 = periodic.step(off_reference(), ref);
  ASSERT_TRUE(a0.event);
  ASSERT_EQ(a0.u_rad, b0.u_rad) << "the same first command";
  std::vector<Vec5<double>> y;
  for (int k = 1; k <= n; ++k) {
    const StepResult<double>& b = periodic.coast(ref);
    ASSERT_EQ(b.status, Status::ok);
    y.push_back(b.u_rad);
  }
  Eigen::MatrixXd a(n, 2);
  for (int k = 1; k <= n; ++k) {
    a(k - 1, 0) = k * kDt;
    a(k - 1, 1) = k * kDt * k * kDt;
  }
  double moved = 0.0;
  int checked = 0;
  for (int k = 1; k <= n; ++k) {
    const StepResult<double>& r = curved.coast(ref);
    ASSERT_EQ(r.status, Status::ok);
    if (r.event) break;  // a new curve from here on
    ++checked;
    for (int i = 0; i < 5; ++i) {
      Eigen::VectorXd rhs(n);
      for (int j = 0; j < n; ++j) rhs(j) = y[static_cast<std::size_t>(j)](i) - a0.u_rad(i);
      const Eigen::Vector2d bc = a.colPivHouseholderQr().solve(rhs);
      const double t = k * kDt;
      const double expected = std::clamp(a0.u_rad(i) + bc(0) * t + bc(1) * t * t, -travel()(i), travel()(i));
      EXPECT_NEAR(r.u_rad(i), expected, 1e-10) << "k " << k << " actuator " << i;
      moved = std::max(moved, std::abs(r.u_rad(i) - a0.u_rad(i)));
    }
  }
  EXPECT_GE(checked, n / 2) << "the curve was in force for at least half its span";
  EXPECT_GT(moved, 1e-4) << "the curve moves the command: the test compares something";
}

TEST(PredictedHold, OnePeriodsCurveReachesThePeriodicCommandOfTheNextStep) {
  // n = 1: the line through u0 and y_1, so the command in force at k = 1 is y_1 itself; the trigger then sees
  // no difference (the demand is y_1 again) and there is no event.
  Controller<double> curved(flyable_like(CommandHold::predicted, kDt, true));
  Controller<double> periodic(flyable_like(CommandHold::zero, kDt, false));
  const Reference<double> ref{};
  (void)curved.step(off_reference(), ref);
  const Vec5<double> u0 = periodic.step(off_reference(), ref).u_rad;
  const Vec5<double> y1 = periodic.coast(ref).u_rad;
  const StepResult<double>& r = curved.coast(ref);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_FALSE(r.event);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.u_rad(i), y1(i), 1e-12) << i;
  EXPECT_GT((y1 - u0).cwiseAbs().maxCoeff(), 1e-6) << "the command moves in one period";
}

TEST(PredictedHold, TheCurveIsTheLeastSquaresFitOfWhatThePeriodicLoopSends) {
  expect_curve_is_the_fit_of_the_periodic_commands(10);
  expect_curve_is_the_fit_of_the_periodic_commands(40);
}

TEST(PredictedHold, ItsSpanIsCheckedAndTheTauTriggerHasNone) {
  ControllerConfig c = flyable_like(CommandHold::predicted, 0.0, true);
  EXPECT_EQ(Controller<double>(c).config_status(), Status::invalid_config);
  c.hold_span_s = 1.5;
  EXPECT_EQ(Controller<double>(c).config_status(), Status::invalid_config);
  c.hold_span_s = 0.04;
  EXPECT_EQ(Controller<double>(c).config_status(), Status::ok);
  c.trigger_space = TriggerSpace::tau;
  EXPECT_EQ(Controller<double>(c).config_status(), Status::invalid_config);
  // The span is the predicted hold's alone: a control period longer than it is fine under the zero-order hold.
  ControllerConfig z = flyable_like(CommandHold::zero, 0.04, true);
  z.dt_s = 0.05;
  EXPECT_EQ(Controller<double>(z).config_status(), Status::ok);
  z.command_hold = CommandHold::predicted;
  EXPECT_EQ(Controller<double>(z).config_status(), Status::invalid_config) << "a span shorter than one period";
}

TEST(PredictedHold, ASlewLimitedCurveStaysWithinSlewAtEveryPeriodAndWithinTravel) {
  // A large error (0.3 rad of pitch, 2 rad/s of roll rate): the law asks for more than the servos can slew, so
  // the forecast's commands sit on the slew limit and the fitted curve must be cut to it. Slew 10.5 rad/s at
  // 1 ms: no period's change beyond 0.0105 rad, from the event's command on, and no command beyond travel.
  Controller<double> c(flyable_like(CommandHold::predicted, 0.04, true));
  Measurement<double> m;
  m.euler_rad = Vec3<double>(0.0, 0.3, 0.0);
  m.omega_body_rad_s = Vec3<double>(2.0, 0.0, 0.0);
  const Reference<double> ref{};
  Vec5<double> last = c.step(m, ref).u_rad;
  double steepest = 0.0;
  for (int k = 1; k <= 40; ++k) {
    const StepResult<double>& r = c.coast(ref);
    ASSERT_EQ(r.status, Status::ok);
    for (int i = 0; i < 5; ++i) {
      steepest = std::max(steepest, std::abs(r.u_rad(i) - last(i)));
      EXPECT_LE(std::abs(r.u_rad(i) - last(i)), 10.5 * kDt * (1 + 1e-9)) << "k " << k << " actuator " << i;
      EXPECT_LE(std::abs(r.u_rad(i)), travel()(i) * (1 + 1e-12)) << "k " << k << " actuator " << i;
    }
    last = r.u_rad;
  }
  EXPECT_GT(steepest, 0.9 * 10.5 * kDt) << "the case reaches the slew limit: the test compares something";
}

TEST(PredictedHold, TheForecastFliesTheReferenceAtConstantAcceleration) {
  // A reference that moves (pitch at 0.4 rad/s accelerating at 2 rad/s^2, yaw at -0.1 rad/s): the forecast
  // must fly r(t) = r0 + t r0' + t^2 r0'' / 2 (exact for this reference), which the periodic controller here is
  // given step by step from that formula. The curve is then the least-squares fit of what it sends.
  const int n = 20;
  Controller<double> curved(flyable_like(CommandHold::predicted, n * kDt, true));
  Controller<double> periodic(flyable_like(CommandHold::zero, n * kDt, false));
  Reference<double> r0;
  r0.x1d_dot_rad_s = Vec3<double>(0.0, 0.4, -0.1);
  r0.x1d_ddot_rad_s2 = Vec3<double>(0.0, 2.0, 0.0);
  const auto at = [&](int k) {
    const double t = k * kDt;
    Reference<double> r = r0;
    r.x1d_rad = t * r0.x1d_dot_rad_s + (t * t / 2.0) * r0.x1d_ddot_rad_s2;
    r.x1d_dot_rad_s = r0.x1d_dot_rad_s + t * r0.x1d_ddot_rad_s2;
    return r;
  };
  Measurement<double> m;
  m.omega_body_rad_s = Vec3<double>(0.0, 0.4, -0.1);  // on the reference's rates, 1e-4 rad off in roll
  m.euler_rad = Vec3<double>(1e-4, 0.0, 0.0);
  const Vec5<double> u0 = curved.step(m, at(0)).u_rad;
  ASSERT_EQ(u0, periodic.step(m, at(0)).u_rad);
  std::vector<Vec5<double>> y;
  for (int k = 1; k <= n; ++k) y.push_back(periodic.coast(at(k)).u_rad);
  Eigen::MatrixXd a(n, 2);
  for (int k = 1; k <= n; ++k) a.row(k - 1) << k * kDt, k * kDt * k * kDt;
  const StepResult<double>& r = curved.coast(at(1));
  ASSERT_FALSE(r.event);
  double moved = 0.0;
  for (int i = 0; i < 5; ++i) {
    Eigen::VectorXd rhs(n);
    for (int j = 0; j < n; ++j) rhs(j) = y[static_cast<std::size_t>(j)](i) - u0(i);
    const Eigen::Vector2d bc = a.colPivHouseholderQr().solve(rhs);
    EXPECT_NEAR(r.u_rad(i), u0(i) + bc(0) * kDt + bc(1) * kDt * kDt, 1e-10) << i;
    moved = std::max(moved, std::abs(bc(0)));
  }
  EXPECT_GT(moved, 1e-3) << "the reference's motion moves the commands";
}

}  // namespace
}  // namespace svfc::core
