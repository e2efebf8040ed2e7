// SPDX-License-Identifier: BSD-3-Clause
// The arithmetic the board flies. The Cortex-M7 build runs SlidingModeLaw<float> and Observer<float>, whose
// float branches are written differently from the double ones (products of one pow in place of three, divisions
// by constants as products, svfc::model's kernels). Here both run on the same float inputs over dense grids
// and the float result must lie within the float rounding bound of the double one (law_bounds.hpp: the
// condition of each output times gamma_n). The double result stands for the exact one: its own error is
// 2^29 times smaller. Then the limits every command obeys, two-sided: after N silent periods a command may
// move, and does move when demanded, exactly N x slew x dt.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "law_bounds.hpp"
#include "svfc/core/controller.hpp"

namespace svfc::core {
namespace {

using V3 = Vec3<double>;
using V3f = Vec3<float>;

V3 widen(const V3f& v) { return v.cast<double>(); }

/// Values where each term of the law changes character: 0 (the terminal terms vanish), tiny (|e1|^g in
/// libm's subnormal range in float), the boundary layer's and tanh's knees, and large errors.
std::vector<double> grid_values() {
  std::vector<double> v{0.0};
  for (const double a : {1e-30, 1e-12, 1e-8, 1e-5, 1e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1, 0.3, 0.62, 1.0, 2.0, 3.1}) {
    v.push_back(a);
    v.push_back(-a);
  }
  return v;
}

/// Every variant of the law: N as derived or as printed, sign or boundary-layer switching, event gain on or
/// off, at the paper's gains.
std::vector<ControllerConfig> law_variants() {
  std::vector<ControllerConfig> out;
  for (const NTerm n : {NTerm::exact, NTerm::as_printed}) {
    for (const SwitchingTerm sw : {SwitchingTerm::sign, SwitchingTerm::boundary_layer}) {
      for (const bool gain : {true, false}) {
        ControllerConfig c{};
        c.n_term = n;
        c.switching = sw;
        c.event_gain = gain;
        out.push_back(c);
      }
    }
  }
  return out;
}

TEST(FloatPath, SlidingModeLawFollowsTheDoubleOneOverADenseGrid) {
  const std::vector<double> g = grid_values();
  const std::array<double, 3> f_values{0.0, 8.04, -275.3}, z2_values{0.0, 0.19, -4.0};
  std::size_t points = 0, near_switch = 0;
  double worst_ratio = 0.0;
  for (const ControllerConfig& c : law_variants()) {
    ASSERT_EQ(check(c), Status::ok);
    const SlidingModeLaw<float> lf(c);
    const SlidingModeLaw<double> ld(c);
    for (const double e1v : g) {
      for (const double e2v : g) {
        for (const double fv : f_values) {
          for (const double zv : z2_values) {
            // The three axes see rotated combinations, so each axis's gains meet every value.
            const V3f e1(float(e1v), float(-e2v), float(e2v)), e2(float(e2v), float(e1v), float(-e1v));
            const V3f f(float(fv), float(-fv), float(zv)), z2(float(zv), float(fv), float(-zv));
            const SlidingModeOutput<float> of = lf.compute(e1, e2, f, z2);
            const SlidingModeOutput<double> od = ld.compute(widen(e1), widen(e2), widen(f), widen(z2));
            const test::LawMagnitude m = test::law_magnitude(c, widen(e1), widen(e2), widen(f), widen(z2));
            for (int i = 0; i < 3; ++i) {
              const auto k = static_cast<std::size_t>(i);
              const double s_tol = test::rounding_bound<float>(m.s(i), test::kSurfaceRoundings);
              double tol = test::rounding_bound<float>(m.tau(i), test::kLawRoundings);
              // Within S's own rounding of zero, sgn(S) is not determined by the inputs: the two scalars may
              // switch to opposite sides, 2 (1 + a_et) chi3 apart.
              if (c.switching == SwitchingTerm::sign && std::abs(od.s(i)) <= s_tol) {
                tol += 2.0 * (c.event_gain ? 1.0 + c.a_et : 1.0) * c.chi3[k];
                ++near_switch;
              }
              const double dt = std::abs(double(of.tau(i)) - od.tau(i));
              ASSERT_LE(dt, tol) << "axis " << i << " e1 " << e1v << " e2 " << e2v << " F " << fv << " z2 " << zv
                                 << " n_term " << int(c.n_term) << " switching " << int(c.switching);
              ASSERT_LE(std::abs(double(of.s(i)) - od.s(i)), s_tol) << "axis " << i << " e1 " << e1v << " e2 " << e2v;
              worst_ratio = std::max(worst_ratio, dt / tol);
              ++points;
            }
          }
        }
      }
    }
  }
  // 8 variants x 31^2 x 9 points x 3 axes; the bound is not vacuous where it matters: somewhere the float
  // result uses a real fraction of it (a bound 10^6 too loose would let a dropped term through).
  RecordProperty("worst_fraction_of_bound", std::to_string(worst_ratio));
  EXPECT_EQ(points, 8u * 31u * 31u * 9u * 3u);
  EXPECT_GT(worst_ratio, 1e-3);
  EXPECT_LT(near_switch, points / 100) << "the grid is not made of sign-ambiguous points";
}

/// The observer as the board runs it: three steps from several states, float against double on the same
/// float inputs. Each step opens an error |z1 - e2| of at least 5e-4 against |z1| + |e2| below 6.3, a ratio
/// above 8e-5: gamma_40 of float (2.4e-6) is 3 % of it, so the first-order bound of law_bounds.hpp holds.
TEST(FloatPath, ObserverFollowsTheDoubleOneOverADenseGrid) {
  const ControllerConfig c{};
  const std::vector<double> g = grid_values();
  const float dt = 1e-3f;
  std::size_t checked = 0;
  double worst_ratio = 0.0;
  for (const double start : g) {
    for (const double err : g) {
      if (std::abs(err) < 1e-3) continue;  // the error z1 - e2 each step opens (axis 2: half of it)
      Observer<float> of(c);
      Observer<double> od(c);
      const V3f e2_0(float(start), float(-start), float(0.5 * start));
      of.reset(e2_0);
      od.reset(widen(e2_0));
      test::ObserverMagnitude m;
      m.reset(widen(e2_0));
      const V3f eta(float(2.0 * err), -3.0f, float(start)), f(float(-err), 1.5f, 0.25f);
      for (int k = 0; k < 3; ++k) {
        // e2 = z1 - err (rotated per axis): every step sees an error of the grid's size.
        const V3f e2 = (of.z1() - V3f(float(err), float(-err), float(0.5 * err))).eval();
        const V3 z1_before = od.z1();
        of.step(e2, eta, f, dt);
        od.step(widen(e2), widen(eta), widen(f), double(dt));
        m.step(c, z1_before, widen(e2), widen(eta), widen(f), double(dt));
        for (int i = 0; i < 3; ++i) {
          const double t1 = test::rounding_bound<float>(m.z1(i), test::kObserverRoundings),
                       t2 = test::rounding_bound<float>(m.z2(i), test::kObserverRoundings),
                       t3 = test::rounding_bound<float>(m.z3(i), test::kObserverRoundings);
          const double d1 = std::abs(double(of.z1()(i)) - od.z1()(i)), d2 = std::abs(double(of.z2()(i)) - od.z2()(i)),
                       d3 = std::abs(double(of.z3()(i)) - od.z3()(i));
          ASSERT_LE(d1, t1) << "z1, step " << k << " axis " << i << " start " << start << " err " << err;
          ASSERT_LE(d2, t2) << "z2, step " << k << " axis " << i << " start " << start << " err " << err;
          ASSERT_LE(d3, t3) << "z3, step " << k << " axis " << i << " start " << start << " err " << err;
          worst_ratio = std::max({worst_ratio, d1 / t1, d2 / t2, d3 / t3});
          ++checked;
        }
      }
    }
  }
  RecordProperty("worst_fraction_of_bound", std::to_string(worst_ratio));
  EXPECT_GT(checked, 2000u);
  EXPECT_GT(worst_ratio, 1e-3);
}

// ---------------------------------------------------------------------------------------------------------------
// The limits every command obeys, in both scalars, both sides of them. Slew per actuator 2, 3, 4, 5, 6 rad/s
// (distinct, so an index mixup shows), dt = 1 ms, travel 0.4 rad. The measurement carries a large attitude
// error, so the demand lies beyond any slew allowance. Step 0 moves from neutral by one period's slew,
// exactly (the first command after start-up); the next N - 1 steps have the same measurement, so tau is
// nearly the same and no event fires; step N changes the attitude, tau jumps, an event fires, and the command
// moves by N periods' slew exactly: no less (the limit is not stricter than stated) and no more.
template <typename T> class SlewLimit : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(SlewLimit, Scalars);

TYPED_TEST(SlewLimit, AfterNSilentPeriodsTheCommandMovesExactlyNTimesTheSlewAllowance) {
  using T = TypeParam;
  const std::array<double, 5> slew{2.0, 3.0, 4.0, 5.0, 6.0};
  for (const int n : {1, 4, 9}) {
    ControllerConfig c{};
    c.limits.slew_rad_s = slew;
    c.limits.travel_rad = {0.4, 0.4, 0.4, 0.4, 0.4};
    Controller<T> ctl(c);
    ASSERT_EQ(ctl.config_status(), Status::ok);
    Measurement<T> m;
    m.euler_rad = Vec3<T>(T(0.2), T(-0.15), T(0.1));
    Reference<T> ref;
    const StepResult<T> first = ctl.step(m, ref);
    ASSERT_TRUE(first.send);
    Vec5<T> prev = first.u_rad;
    for (int i = 0; i < 5; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double lim = slew[k] * 1e-3;
      // |demand| exceeds one period's allowance on every actuator, else the test would prove nothing.
      ASSERT_GT(std::abs(double(first.u_demand_rad(i))), lim) << "actuator " << i;
      EXPECT_NEAR(std::abs(double(prev(i))), lim, test::rounding_bound<T>(lim, 3)) << "step 0, actuator " << i;
    }
    for (int k = 1; k < n; ++k) {
      const StepResult<T>& r = ctl.step(m, ref);
      ASSERT_FALSE(r.send) << "n " << n << ": an event at silent step " << k << " (the setup must hold the command)";
    }
    m.euler_rad = Vec3<T>(T(-0.25), T(0.2), T(-0.12));  // a new error: tau jumps
    const StepResult<T> r = ctl.step(m, ref);
    ASSERT_TRUE(r.event) << "n " << n;
    for (int i = 0; i < 5; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double allowance = n * slew[k] * 1e-3;
      const double want = double(r.u_demand_rad(i)) - double(prev(i));
      ASSERT_GT(std::abs(want), allowance) << "n " << n << " actuator " << i << ": the demand must exceed the allowance";
      const double moved = double(r.u_rad(i)) - double(prev(i));
      // The move: slew_step (slew x dt rounded to T) x periods, then added to the command in force: 3
      // roundings of |u| + allowance.
      EXPECT_NEAR(moved, std::copysign(allowance, want),
                  test::rounding_bound<T>(std::abs(double(prev(i))) + allowance, 3))
          << "n " << n << " actuator " << i;
    }
  }
}

// Travel, both sides: a command never leaves +-travel, and a demand beyond it is met at travel exactly once
// the slew allowance reaches it.
TYPED_TEST(SlewLimit, TravelIsReachedExactlyAndNeverPassed) {
  using T = TypeParam;
  ControllerConfig c{};
  c.limits.travel_rad = {0.05, 0.1, 0.15, 0.2, 0.25};
  Controller<T> ctl(c);
  Measurement<T> m;
  m.euler_rad = Vec3<T>(T(0.3), T(-0.3), T(0.3));  // demand of several rad on every actuator
  const StepResult<T>& r = ctl.step(m, Reference<T>{});
  ASSERT_TRUE(r.send);
  for (int i = 0; i < 5; ++i) {
    const auto k = static_cast<std::size_t>(i);
    ASSERT_GT(std::abs(double(r.u_demand_rad(i))), c.limits.travel_rad[k]) << i;
    EXPECT_EQ(std::abs(r.u_rad(i)), T(c.limits.travel_rad[k])) << "actuator " << i;
  }
}

}  // namespace
}  // namespace svfc::core
