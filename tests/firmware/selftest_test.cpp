// SPDX-License-Identifier: BSD-3-Clause
// The board self-test on the host: it converges, and the committed reference that the Cortex-M7 image
// compares itself with (selftest_expected.hpp) is what this host build computes.
#include <gtest/gtest.h>

#include "svfc/selftest/selftest.hpp"
#include "svfc/selftest/selftest_expected.hpp"

namespace svfc::selftest {
namespace {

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

TEST(BoardSelftest, CommittedReferenceMatchesThisHostBuild) {
  // Tight tolerances: the same binary arithmetic on every x86-64 host. When the core changes on purpose,
  // regenerate: build/host-release/tools/svfc_selftest_reference >
  // firmware/selftest/include/svfc/selftest/selftest_expected.hpp
  const SelftestResult r = run_selftest<float>();
#if defined(__x86_64__)
  EXPECT_EQ(compare(r, kSelftestExpected, 1e-5f, 0.01f, 1e-6f), 0)
      << "selftest_expected.hpp is stale: events " << r.events << " vs " << kSelftestExpected.events;
#else
  // Another architecture (aarch64 fuses multiply-adds): the reference is x86-64's, so this build is held
  // to the same tolerance as the Cortex-M7 image.
  EXPECT_EQ(compare(r, kSelftestExpected), 0) << "events " << r.events << " vs " << kSelftestExpected.events;
#endif
}

TEST(BoardSelftest, DoubleAgreesWithFloatWithinTheBoardTolerance) {
  // The tolerance the M7 image uses must be wide enough for arithmetic differences: float vs double is a
  // larger difference than M7 float vs x86 float.
  SelftestResult d = run_selftest<double>();
  EXPECT_EQ(compare(d, kSelftestExpected, kAttitudeToleranceRad, 0.25f, 5e-4f), 0) << "events " << d.events;
}

}  // namespace
}  // namespace svfc::selftest
