// SPDX-License-Identifier: BSD-3-Clause
// Realtime pacing of the control loop by the sensor, watched by a clock (docs/model.md 5.6). Flight stacks run
// their rate loop on the IMU's samples (PX4's rate controller on each new angular-rate sample, ArduPilot's
// loop on the INS sample), not on a free-running timer whose phase drifts against the sensor's: such a timer
// adds up to one period of transport delay, and a delay of two periods is more than the flyable profile
// tolerates (docs/reliability.md 1).
//
// The rules, for a loop of period P:
//   - A new complete sample runs a step at once. A step is due every period: when no new sample has come half
//     a period after a step was due (P after the last sample, or P after the last watchdog step), a watchdog
//     step runs on the held sample (the node's staleness and failsafe rules take over from there). Before the
//     first sample the watchdog alone paces the loop.
//   - Step indices follow the loop's own clock: each step's index is the number of whole periods since start,
//     at least one more than the last step's. Indices never run are skipped periods (never a burst: a loop
//     that wakes late runs one step). Staleness, keepalive, status and failsafe count in these indices.
//   - The reference follows the sensor: a sample step controls the sample's own time, n P after the first
//     sample, n unwrapped from the 8-bit SampleSeq: the signed difference to the last sample's; after a silence
//     of kResyncPeriods (128) or more, the largest count congruent mod 256 that the clock allows (its periods
//     plus two), or, when even the difference exceeds that and the next sample continues the new sequence
//     (+1), the clock's count (the sequence restarted: a sensor reboot; one such frame alone is a stale
//     repeat). The
//     caller sets the node's reference origin to k - n (ControlNode::set_reference_origin), so a watchdog step
//     that follows runs the reference on from the held sample's time. Within kResyncPeriods of the last
//     sample, a sample whose sequence is not newer than the last one's (a repeat, or reordered by the bus) runs
//     no step; a restarted sensor is therefore taken up again kResyncPeriods after its last accepted sample.
// No heap, no exceptions, O(1) per call. The caller owns the clock (ns, monotonic) and the bus.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace svfc::app {

class SamplePacer {
 public:
  /// A sample that comes this many periods or more after the last accepted one is counted by the clock (half
  /// the sequence's range: below it the signed difference is exact, whatever the two clocks do; a simulator
  /// that falls behind and catches up compresses its samples in time, which only the difference survives).
  static constexpr std::uint64_t kResyncPeriods = 128;
  /// What to do now: run step `k` (run) following the reference from step `origin` on (origin = k - n for the
  /// n-th sample after the first; on a watchdog step the origin stays).
  struct Decision {
    std::uint64_t k = 0;
    bool run = false;
    bool sample = false;  ///< A sample step: `n` is the sample's index since the first, `origin` = k - n.
    std::uint64_t n = 0;
    std::uint64_t origin = 0;
  };
  struct Counters {
    std::uint64_t sample_steps = 0, watchdog_steps = 0, old_samples = 0, periods_skipped = 0, sequence_restarts = 0;
  };

  /// period_ns > 0; start_ns: the clock at start-up (step indices count whole periods from it).
  SamplePacer(std::uint64_t period_ns, std::uint64_t start_ns) noexcept
      : period_(period_ns), start_(start_ns), due_(start_ns) {}

  /// The time at which the next step runs on the clock if no new sample has come by then.
  [[nodiscard]] std::uint64_t watchdog_ns() const noexcept { return due_ + period_ / 2; }

  /// The number of periods the loop has run: steps run plus periods skipped (0 before any step).
  [[nodiscard]] std::uint64_t periods() const noexcept { return stepped_ ? last_ + 1 : 0; }

  /// A new complete sample with sequence `seq` (SampleSeq, 8 bits) arrived at `now_ns`.
  [[nodiscard]] Decision on_sample(std::uint8_t seq, std::uint64_t now_ns) noexcept {
    Decision d;
    if (!have_sample_) {
      have_sample_ = true;
      n_ = 0;
    } else {
      const std::uint64_t gap = now_ns > last_sample_ns_ ? now_ns - last_sample_ns_ : 0;
      const auto delta = static_cast<std::int8_t>(static_cast<std::uint8_t>(seq - seq_));
      if (gap < kResyncPeriods * period_) {
        if (delta <= 0) {  // a repeat or an older sample: nothing new to control
          ++counters_.old_samples;
          return d;
        }
        n_ += static_cast<std::uint64_t>(delta);
      } else {
        // A silence: the clock bounds how many samples the sensor can have taken since the last one (two periods
        // of jitter allowed); take the largest count congruent to the sequence's difference within that bound
        // (fewer: samples lost, or a sensor slower than the clock). When even the difference itself is beyond
        // it, the sequence has restarted (the sensor rebooted): the clock's count is taken.
        const double elapsed = static_cast<double>(gap) / static_cast<double>(period_);
        const double limit = elapsed + 2.0;
        double m = static_cast<double>(static_cast<std::uint8_t>(seq - seq_));
        if (m > limit) {
          // Not a count the clock allows: a restarted sequence, or one stale frame (a delayed repeat). Only a
          // second sample that continues it (+1) proves a restart; until then nothing runs.
          const bool continues = restart_pending_ && static_cast<std::uint8_t>(seq - restart_seq_) == 1U;
          restart_pending_ = !continues;
          restart_seq_ = seq;
          if (!continues) {
            ++counters_.old_samples;
            return d;
          }
          m = std::round(elapsed);
          ++counters_.sequence_restarts;
        } else {
          m += 256.0 * std::floor((limit - m) / 256.0);
        }
        n_ += static_cast<std::uint64_t>(std::max(1.0, m));
      }
    }
    seq_ = seq;
    restart_pending_ = false;
    last_sample_ns_ = now_ns;
    d.k = next_index(now_ns);
    d.run = true;
    d.sample = true;
    d.n = n_;
    origin_ = d.k >= n_ ? d.k - n_ : 0;
    d.origin = origin_;
    ++counters_.sample_steps;
    ran(d.k);
    due_ = now_ns + period_;  // the next sample is due a period after this one
    return d;
  }

  /// The watchdog expired (now_ns >= watchdog_ns()) with no new sample: run the next step on the held sample.
  [[nodiscard]] Decision on_watchdog(std::uint64_t now_ns) noexcept {
    Decision d;
    d.k = next_index(now_ns);
    d.run = true;
    d.origin = origin_;
    ++counters_.watchdog_steps;
    ran(d.k);
    // The next step is due a period after this one was; a loop that woke late does not catch up.
    due_ += period_;
    if (due_ + period_ / 2 <= now_ns) due_ = now_ns + period_ / 2;
    return d;
  }

  [[nodiscard]] const Counters& counters() const noexcept { return counters_; }

 private:
  [[nodiscard]] std::uint64_t next_index(std::uint64_t now_ns) const noexcept {
    const std::uint64_t clock = now_ns > start_ ? (now_ns - start_) / period_ : 0;
    return stepped_ ? std::max(last_ + 1, clock) : clock;
  }
  void ran(std::uint64_t k) noexcept {
    const std::uint64_t first = stepped_ ? last_ + 1 : 0;  // the index this step would have had on time
    if (k > first) counters_.periods_skipped += k - first;
    last_ = k;
    stepped_ = true;
  }

  std::uint64_t period_, start_, due_;
  bool stepped_ = false, have_sample_ = false, restart_pending_ = false;
  std::uint64_t last_ = 0, n_ = 0, origin_ = 0, last_sample_ns_ = 0;
  std::uint8_t seq_ = 0, restart_seq_ = 0;
  Counters counters_{};
};

}  // namespace svfc::app
