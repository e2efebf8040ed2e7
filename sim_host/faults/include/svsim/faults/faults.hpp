// SPDX-License-Identifier: BSD-3-Clause
// Fault injection between the simulator's nodes and the bus, seeded and reproducible. Every frame the
// sensor node emits passes through direction `sensor` before it is put on the bus; every frame of the
// firmware the simulator receives passes through direction `actuator` before the actuator nodes see it.
// Faults (each on one direction or both, and on one ID class or all):
//   loss      Bernoulli loss with probability p
//   burst     Gilbert-Elliott loss: good -> bad with p_gb, bad -> good with p_bg per frame, loss
//             probability loss_good / loss_bad in each state
//   delay     deliver `steps` control steps late, plus a uniform jitter of 0..jitter steps
//   dup       deliver twice with probability p
//   reorder   with probability p, hold a frame back behind the next one of the same direction
//   corrupt   flip one uniformly chosen bit of the payload with probability p
//   babble    a foreign node: `rate` random frames per control step (random ID in [id_lo, id_hi], random
//             length and payload), put on the bus by a separate socket
//   silence   the sensor node sends nothing from `at` for `for` seconds
//   death     actuator node `node` (0 cavitator, 1-4 fins) dies at `at`: it applies nothing after that
//             (the surface stays where it is) and never recovers
//   stuck     actuator `node`'s surface stops at `at`: where it is (pos=last, the default) or at neutral
//             (pos=neutral), for the rest of the run; its node still receives and reports (its position)
//   link      the bus is down from `at` for `for` seconds: every frame of both directions is lost
// Random numbers: a SplitMix64 generator with explicit arithmetic (no std:: distribution), so the same seed
// gives the same faults on every platform and library version. Not thread-safe; O(1) per frame, plus the
// delayed-frame queue.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "svfc/hal/can_frame.hpp"

namespace svsim {

enum class FaultDirection { sensor, actuator, both };
enum class FaultIds { all, sensor, actuator, status };
enum class FaultKind { loss, burst, delay, dup, reorder, corrupt, babble, silence, death, link, stuck };

struct FaultSpec {
  FaultKind kind = FaultKind::loss;
  FaultDirection direction = FaultDirection::both;
  FaultIds ids = FaultIds::all;
  double p = 0.0;                                                  ///< loss, dup, reorder, corrupt
  double p_gb = 0.0, p_bg = 1.0, loss_good = 0.0, loss_bad = 1.0;  ///< burst
  long steps = 0, jitter = 0;                                      ///< delay
  double rate = 0.0;                                               ///< babble: frames per control step
  std::uint32_t id_lo = 0x000, id_hi = 0x7FF;                      ///< babble
  double at_s = 0.0, for_s = 0.0;                                  ///< silence, link, death, stuck
  int node = 0;                                                    ///< death, stuck
  bool neutral = false;                                            ///< stuck: pos=neutral
  std::string text;                                                ///< As given, for reports.
};

/// Parse "kind:key=value,key=value" (e.g. "loss:dir=sensor,p=0.05", "link:at=2,for=0.2"). Throws
/// ConfigError naming the option, the key and the reason.
[[nodiscard]] FaultSpec parse_fault(const std::string& text);

/// What the injector did, per direction (index 0 sensor, 1 actuator).
struct FaultCounters {
  std::uint64_t offered[2] = {0, 0};    ///< Frames handed to the injector.
  std::uint64_t delivered[2] = {0, 0};  ///< Frames it passed on (duplicates included).
  std::uint64_t lost[2] = {0, 0};       ///< Dropped by loss, burst or link.
  std::uint64_t silenced = 0;           ///< Sensor frames not emitted (silence).
  std::uint64_t duplicated[2] = {0, 0};
  std::uint64_t delayed[2] = {0, 0};
  std::uint64_t reordered[2] = {0, 0};
  std::uint64_t corrupted[2] = {0, 0};
  std::uint64_t babbled = 0;          ///< Foreign frames put on the bus.
  std::uint64_t pending[2] = {0, 0};  ///< Still held (delayed or reordered) at the end of the run.
};

class FaultInjector {
 public:
  FaultInjector(std::vector<FaultSpec> specs, std::uint64_t seed, double dt_s);

  /// Pass one frame of direction d (0 sensor, 1 actuator) emitted at step k; appends what must be delivered
  /// now to `out` (possibly nothing, possibly a duplicate, possibly earlier held frames).
  void process(int d, const svfc::hal::CanFrame& f, long k, std::vector<svfc::hal::CanFrame>& out);
  /// Frames of direction d whose delay ends at step k.
  void release(int d, long k, std::vector<svfc::hal::CanFrame>& out);
  /// Foreign frames a babbling node puts on the bus at step k.
  void babble(long k, std::vector<svfc::hal::CanFrame>& out);
  /// True when the sensor node is silent at step k.
  [[nodiscard]] bool sensor_silent(long k) const;
  /// True when actuator node i is dead at step k.
  [[nodiscard]] bool actuator_dead(int i, long k) const;
  /// Actuator i's surface is stuck at step k (FaultKind::stuck): 0 no, 1 where it was, 2 at neutral.
  [[nodiscard]] int actuator_stuck(int i, long k) const;
  /// Counters, with `pending` filled in.
  [[nodiscard]] FaultCounters counters() const;
  [[nodiscard]] bool empty() const { return specs_.empty(); }
  [[nodiscard]] const std::vector<FaultSpec>& specs() const { return specs_; }

 private:
  struct Held {
    long due;
    svfc::hal::CanFrame frame;
  };
  [[nodiscard]] bool applies(const FaultSpec& s, int d, const svfc::hal::CanFrame& f) const;
  [[nodiscard]] bool in_window(const FaultSpec& s, long k) const;
  std::uint64_t next();
  double uniform();  ///< [0, 1)

  std::vector<FaultSpec> specs_;
  std::uint64_t state_;
  double dt_s_;
  std::vector<bool> bad_state_;  ///< Gilbert-Elliott state per spec.
  std::deque<Held> held_[2];
  bool reorder_pending_[2] = {false, false};
  svfc::hal::CanFrame reorder_frame_[2]{};
  FaultCounters c_{};
};

}  // namespace svsim
