// SPDX-License-Identifier: BSD-3-Clause
// SamplePacer (firmware/app/include/svfc/app/pacer.hpp): which step a sample or a watchdog expiry runs, and
// which reference time it controls. Every expected value below is worked by hand from the rules in the header,
// for a 1 ms period P: a step is due a period after the last sample (or the last watchdog step) and runs on the
// watchdog half a period later; step indices count whole periods of the loop's clock, at least one more each
// step; the n-th sample after the first controls reference time n P, so origin = k - n.
#include <gtest/gtest.h>

#include <cstdint>

#include "svfc/app/pacer.hpp"

namespace svfc::app {
namespace {

constexpr std::uint64_t kP = 1'000'000;          // 1 ms in ns
constexpr std::uint64_t kStart = 5'000'000'000;  // the clock at start-up

/// kStart + tenths x P / 10 (integer ns, no rounding questions).
constexpr std::uint64_t at(std::uint64_t tenths) { return kStart + tenths * (kP / 10); }

TEST(SamplePacer, BeforeTheFirstSampleTheWatchdogRunsOneStepPerPeriodAndALateLoopSkips) {
  SamplePacer p(kP, kStart);
  EXPECT_EQ(p.watchdog_ns(), at(5));  // step 0 is due at start, runs on the watchdog half a period later
  SamplePacer::Decision d = p.on_watchdog(at(5));
  EXPECT_EQ(d.k, 0u);
  EXPECT_TRUE(d.run);
  EXPECT_FALSE(d.sample);
  EXPECT_EQ(p.watchdog_ns(), at(15));
  EXPECT_EQ(p.on_watchdog(at(15)).k, 1u);
  // Woken late, at 5.2 P (the watchdog was at 2.5 P): one step, index 5 (five whole periods); 2-4 skipped;
  // the next watchdog a period later, not at once.
  d = p.on_watchdog(at(52));
  EXPECT_EQ(d.k, 5u);
  EXPECT_EQ(p.counters().periods_skipped, 3u);
  EXPECT_EQ(p.watchdog_ns(), at(62));
  EXPECT_EQ(p.counters().watchdog_steps, 3u);
  EXPECT_EQ(p.periods(), 6u);
}

TEST(SamplePacer, SamplesRunAtOnceAndControlTheirOwnTimeThroughTheSequencesWrap) {
  SamplePacer p(kP, kStart);
  (void)p.on_watchdog(at(5));   // step 0
  (void)p.on_watchdog(at(15));  // step 1
  // The sensor starts: sequence 200 arrives at 2.3 P. Step 2 (two whole periods), sample 0: origin 2.
  SamplePacer::Decision d = p.on_sample(200, at(23));
  EXPECT_TRUE(d.run);
  EXPECT_TRUE(d.sample);
  EXPECT_EQ(d.k, 2u);
  EXPECT_EQ(d.n, 0u);
  EXPECT_EQ(d.origin, 2u);
  EXPECT_EQ(p.watchdog_ns(), at(38));  // due a period after the sample, watchdog half a period later
  // 300 samples a period apart through the wrap at 256: sample n is step 2 + n, origin stays 2.
  for (std::uint64_t n = 1; n <= 300; ++n) {
    d = p.on_sample(static_cast<std::uint8_t>(200 + n), at(23 + 10 * n));
    ASSERT_TRUE(d.run) << n;
    ASSERT_EQ(d.k, 2 + n) << n;
    ASSERT_EQ(d.n, n) << n;
    ASSERT_EQ(d.origin, 2u) << n;
  }
  EXPECT_EQ(p.counters().sample_steps, 301u);
  EXPECT_EQ(p.counters().periods_skipped, 0u);
}

TEST(SamplePacer, AWatchdogStepRunsTheReferenceOnFromTheHeldSampleAndAnOlderSampleRunsNothing) {
  SamplePacer p(kP, kStart);
  SamplePacer::Decision d = p.on_sample(10, at(3));  // step 0, sample 0
  ASSERT_EQ(d.k, 0u);
  ASSERT_EQ(d.origin, 0u);
  // Sample 1 does not come: at 1.8 P the watchdog runs step 1, origin still 0 (reference time 1 P).
  EXPECT_EQ(p.watchdog_ns(), at(18));
  d = p.on_watchdog(at(18));
  EXPECT_EQ(d.k, 1u);
  EXPECT_EQ(d.origin, 0u);
  EXPECT_FALSE(d.sample);
  // Sample 2 (sequence 12) at 2.35 P: step 2, n = 2.
  d = p.on_sample(12, at(23) + kP / 20);
  EXPECT_EQ(d.k, 2u);
  EXPECT_EQ(d.n, 2u);
  EXPECT_EQ(d.origin, 0u);
  // Sample 1 turns up after it (reordered): older than the last, no step; a repeat of 12 neither.
  EXPECT_FALSE(p.on_sample(11, at(25)).run);
  EXPECT_FALSE(p.on_sample(12, at(26)).run);
  EXPECT_EQ(p.counters().old_samples, 2u);
  EXPECT_EQ(p.counters().sample_steps, 2u);
}

TEST(SamplePacer, ASensorThatLagsIsControlledAtItsOwnTimeNotTheClocks) {
  // Every sample after the first comes 5 periods late (the simulator fell behind): sample n at (n + 5.2) P.
  SamplePacer p(kP, kStart);
  ASSERT_EQ(p.on_sample(0, at(2)).k, 0u);
  // Watchdog steps 1-5 at 1.7, 2.7, ... 5.7 P; then sample 1 at 6.2 P is step 6 and controls time 1 P:
  // origin 6 - 1 = 5. Sample 2 at 7.2 P: step 7, origin 5 again.
  for (std::uint64_t k = 1; k <= 5; ++k) {
    ASSERT_EQ(p.watchdog_ns(), at(7 + 10 * k)) << k;
    ASSERT_EQ(p.on_watchdog(at(7 + 10 * k)).k, k);
  }
  SamplePacer::Decision d = p.on_sample(1, at(62));
  EXPECT_EQ(d.k, 6u);
  EXPECT_EQ(d.n, 1u);
  EXPECT_EQ(d.origin, 5u);
  d = p.on_sample(2, at(72));
  EXPECT_EQ(d.k, 7u);
  EXPECT_EQ(d.origin, 5u);
  EXPECT_EQ(p.counters().watchdog_steps, 5u);
}

TEST(SamplePacer, ASilenceLongerThanHalfTheSequenceIsCountedByTheClock) {
  SamplePacer p(kP, kStart);
  ASSERT_EQ(p.on_sample(0, at(2)).k, 0u);
  for (int i = 0; i < 300; ++i) (void)p.on_watchdog(p.watchdog_ns());  // steps 1-300
  // Sample 301 arrives at 301.2 P: its sequence is 301 mod 256 = 45, which alone would say 45 samples; the
  // 301 periods of silence pick 45 + 256 = 301. Step 301 (the clock), origin 0.
  const SamplePacer::Decision d = p.on_sample(45, at(3012));
  EXPECT_EQ(d.n, 301u);
  EXPECT_EQ(d.k, 301u);
  EXPECT_EQ(d.origin, 0u);
}

TEST(SamplePacer, ASensorClockThatDriftsStillControlsEachSamplesOwnTime) {
  // The sensor's clock 0.5 % slow: sample n at (1.005 n + 0.2) P. The loop's step indices run ahead of the
  // sample count (one whole period every 200 samples), the reference time k - origin stays n.
  SamplePacer p(kP, kStart);
  ASSERT_EQ(p.on_sample(0, at(2)).k, 0u);
  for (std::uint64_t n = 1; n <= 2000; ++n) {
    const SamplePacer::Decision d = p.on_sample(static_cast<std::uint8_t>(n), at(2 + 10 * n + n / 20));
    ASSERT_EQ(d.n, n);
    ASSERT_EQ(d.k - d.origin, n);
    ASSERT_EQ(d.k, (2 + 10 * n + n / 20) / 10) << "the whole periods since start at sample " << n;
  }
  // 0.5 % fast: sample n at (0.995 n + 0.2) P. Two samples can fall in one period; each still runs a step
  // (index + 1), so k = n and origin 0.
  SamplePacer q(kP, kStart);
  ASSERT_EQ(q.on_sample(0, at(2)).k, 0u);
  for (std::uint64_t n = 1; n <= 2000; ++n) {
    const SamplePacer::Decision d = q.on_sample(static_cast<std::uint8_t>(n), at(2 + 10 * n - n / 20));
    ASSERT_EQ(d.k, n);
    ASSERT_EQ(d.origin, 0u);
  }
}

TEST(SamplePacer, PeriodsAreTheStepsRunPlusThePeriodsSkippedFromTheStart) {
  // The loop's first wake-up comes late, at 2.5 P: step 2 (two whole periods), 0 and 1 skipped.
  SamplePacer p(kP, kStart);
  EXPECT_EQ(p.periods(), 0u);
  EXPECT_EQ(p.on_watchdog(at(25)).k, 2u);
  EXPECT_EQ(p.counters().periods_skipped, 2u);
  EXPECT_EQ(p.periods(), 3u);
  // A sample at 3.1 P (step 3), a watchdog step late at 9.4 P (step 9: 4-8 skipped).
  EXPECT_EQ(p.on_sample(0, at(31)).k, 3u);
  EXPECT_EQ(p.on_watchdog(at(94)).k, 9u);
  const std::uint64_t steps = p.counters().sample_steps + p.counters().watchdog_steps;
  EXPECT_EQ(steps, 3u);
  EXPECT_EQ(p.counters().periods_skipped, 7u);
  EXPECT_EQ(p.periods(), steps + p.counters().periods_skipped);
}

TEST(SamplePacer, ARebootedSensorIsTakenUpAgainByTheClockOnceItsNewSequenceContinues) {
  // Samples 0-10 at 0.2 + n periods; the sensor reboots (200 ms) and restarts its sequence at 0: sequence 0 at
  // 210.2 P, 200 periods after sample 10 (at least kResyncPeriods = 128). Its difference 0 - 10 = 246 (mod 256)
  // is more than the clock allows (200 + 2), so it is held until the next sample continues it; sequence 1 at
  // 211.2 P does, and is counted by the clock: n = 10 + 201. A reboot faster than 128 periods is taken up once
  // its sequence passes the old one or 128 periods have passed (its samples are older than the last till then).
  SamplePacer p(kP, kStart);
  for (std::uint64_t n = 0; n <= 10; ++n) ASSERT_EQ(p.on_sample(static_cast<std::uint8_t>(n), at(2 + 10 * n)).n, n);
  EXPECT_FALSE(p.on_sample(0, at(2102)).run) << "one frame alone does not prove a restart";
  const SamplePacer::Decision d = p.on_sample(1, at(2112));
  EXPECT_TRUE(d.run);
  EXPECT_EQ(d.n, 211u);
  EXPECT_EQ(d.k, 211u);
  EXPECT_EQ(p.counters().sequence_restarts, 1u);
  EXPECT_EQ(p.counters().old_samples, 1u);
  // And then on as usual.
  EXPECT_EQ(p.on_sample(2, at(2122)).n, 212u);
  // Within 128 periods a value older than the last is a repeat or reordered, whatever the clock says.
  EXPECT_FALSE(p.on_sample(1, at(2200)).run);
}

TEST(SamplePacer, AStaleRepeatAfterASilenceRunsNothingAndTheSensorResumesItsCount) {
  // Samples 0-10, then 150 periods of silence, then a delayed repeat of sample 7 (its difference to 10 is 253:
  // more than the clock's 150 + 2): no step. Sample 161 follows at 161.2 P: 151 more than 10, within the
  // clock's 151 + 2, counted as 161.
  SamplePacer p(kP, kStart);
  for (std::uint64_t n = 0; n <= 10; ++n) ASSERT_TRUE(p.on_sample(static_cast<std::uint8_t>(n), at(2 + 10 * n)).run);
  EXPECT_FALSE(p.on_sample(7, at(1602)).run);
  const SamplePacer::Decision d = p.on_sample(static_cast<std::uint8_t>(161), at(1612));
  EXPECT_TRUE(d.run);
  EXPECT_EQ(d.n, 161u);
  EXPECT_EQ(p.counters().sequence_restarts, 0u);
}

}  // namespace
}  // namespace svfc::app
