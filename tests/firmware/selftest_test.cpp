// SPDX-License-Identifier: BSD-3-Clause
// The board self-test on the host: it converges, and it stays within the board's relative tolerances of the
// committed reference (selftest_expected.hpp, written by tools/selftest_reference.cpp from the x86-64 float
// build), which the Cortex-M7 image compares itself with. The reference is a change detector: a change of
// the float path that moves the closed loop beyond arithmetic noise fails here, on every architecture,
// before it fails on the board; the reference is regenerated when the float path changes on purpose.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "svfc/selftest/selftest.hpp"
#include "svfc/selftest/selftest_expected.hpp"

namespace svfc::selftest {
namespace {

std::string describe(const Deviation& d, const Tolerances& t) {
  const auto pc = [](float v) { return std::to_string(100.0 * static_cast<double>(v)) + " %"; };
  return "events " + pc(d.events) + " (tolerance " + pc(t.events) + "), rms errors " + pc(d.rms[0]) + " " +
         pc(d.rms[1]) + " " + pc(d.rms[2]) + " (" + pc(t.rms) + "), attitude " + pc(d.attitude) + " of the motion (" +
         pc(t.attitude) + "), largest deflections " + pc(d.max_u) + " (" + pc(t.max_u) + "), finite " +
         (d.finite ? "yes" : "no") + ", held steps equal " + (d.held_steps ? "yes" : "no");
}

TEST(BoardSelftest, ConvergesOnTheHostInFloat) {
  const SelftestResult r = run_selftest<float>();
  ASSERT_TRUE(r.finite);
  EXPECT_EQ(r.held_steps, 0u);
  // Measured (x86-64, float): rms (2.85e-5, 1.11e-5, 2.60e-3) rad, 869 events in 2000 steps. Bounds about 3x
  // over the measured errors (formerly 1e-3, 1e-3: 35x and 90x) and the events within +-20 % (the exact
  // numbers are CommittedReferenceMatchesThisHostBuild's business).
  EXPECT_LT(r.rms_error_after_1s_rad[0], 1e-4f);
  EXPECT_LT(r.rms_error_after_1s_rad[1], 4e-5f);
  EXPECT_LT(r.rms_error_after_1s_rad[2], 5e-3f);
  EXPECT_GT(r.events, 700u);
  EXPECT_LT(r.events, 1040u);
  EXPECT_LT(r.events, kSelftestSteps);
}

TEST(BoardSelftest, StaysWithinTheBoardTolerancesOfTheCommittedReference) {
  const SelftestResult r = run_selftest<float>();
  const std::string d = describe(deviation(r, kSelftestExpected), kBoardTolerances);
  EXPECT_EQ(compare(r, kSelftestExpected), 0) << "the float closed loop deviates from selftest_expected.hpp: " << d;
  std::printf("float (this build) against the reference: %s\n", d.c_str());
}

TEST(BoardSelftest, DetectsAChangedController) {
  // The detector must see real changes of the controller, not only of the arithmetic.
  core::ControllerConfig gains;
  for (double& p : gains.p) p *= 0.8;  // a 20 % smaller surface gain P
  const SelftestResult r1 = run_selftest<float>(kSelftestSteps, gains);
  EXPECT_GT(compare(r1, kSelftestExpected), 0) << describe(deviation(r1, kSelftestExpected), kBoardTolerances);
  core::ControllerConfig trigger;
  trigger.a_et = 0.12;  // a 20 % wider relative trigger threshold
  const SelftestResult r2 = run_selftest<float>(kSelftestSteps, trigger);
  EXPECT_GT(compare(r2, kSelftestExpected), 0) << describe(deviation(r2, kSelftestExpected), kBoardTolerances);
  std::printf("P * 0.8: %s\na_et 0.12: %s\n", describe(deviation(r1, kSelftestExpected), kBoardTolerances).c_str(),
              describe(deviation(r2, kSelftestExpected), kBoardTolerances).c_str());
  SelftestResult broken = kSelftestExpected;
  broken.finite = false;
  EXPECT_GT(compare(broken, kSelftestExpected), 0);
}

TEST(BoardSelftest, DoubleAgreesWithFloatWithinTheBoardTolerances) {
  // The host's double path (libm everywhere) against the float reference (the float kernels): the float path
  // must compute the same controller as closely as the board reproduces the host, so the same tolerances.
  const SelftestResult d = run_selftest<double>();
  EXPECT_EQ(compare(d, kSelftestExpected), 0) << describe(deviation(d, kSelftestExpected), kBoardTolerances);
  std::printf("double against the float reference: %s\n", describe(deviation(d, kSelftestExpected), kBoardTolerances).c_str());
}

}  // namespace
}  // namespace svfc::selftest
