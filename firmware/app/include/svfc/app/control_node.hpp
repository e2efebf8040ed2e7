// SPDX-License-Identifier: BSD-3-Clause
// The firmware application layer, platform-independent: it connects the controller core to the bus.
// Each control step: take the newest complete sensor sample from the bus (three classic frames with one alive
// counter, or one SENS_SAMPLE_FD frame on a CAN FD bus; either is accepted), run Controller::step(), and put
// actuator frames on the bus only when the event trigger fires, and then only to the actuators whose
// quantised command moved by at least deadband_lsb since the last frame they got (under the predicted hold:
// an ACT_CRV to all five, no deadband); plus, per actuator, a keepalive (its held command, flagged; under the
// predicted hold its curve with the curve's age) when that actuator has been silent for keepalive_steps, or at the
// next step when the last frame to it did not leave (past its transmit deadline: a retry), and a status
// frame every status_steps and at every mode change (below). An actuator that gets no frame holds its last command (the
// actuator nodes go to neutral only after their own timeout, longer than the keepalive period). With the trigger
// disabled every actuator gets a frame every step (the periodic baseline); the safe command and the first command after
// start-up or a recovery go to all five.
//
// Modes (reported in FC_STATUS.Mode and StepOutcome::mode), the failsafe behaviour:
//   normal    a fresh sample and a controller that accepted it: commands flow as above.
//   coasting  (coast_steps > 0) a sample older than sensor_timeout_steps but at most coast_steps old, after a
//             step the controller accepted: the controller steps on its own model's prediction instead
//             (Controller::coast, docs/model.md 5.7) and commands flow as in normal (Status::sample_stale in
//             the outcome, FC_STATUS's SampleStale bit set and CommandHeld clear). Failsafe waits for it.
//   degraded  no fresh sample (older than sensor_timeout_steps, and than coast_steps when coasting is on;
//             Status::sample_stale) or a controller that refused the sample (its status): the last command
//             is held and kept alive.
//   failsafe  degraded for failsafe_steps in a row (or no valid sample since start-up for that long): the
//             node sends the configured safe command once (Status::failsafe; clamped to the travel, like
//             every command), then sends no command and no keepalive at all, so the actuators' own
//             timeouts fire too. Status frames continue.
//   recovery  the first fresh sample the controller accepts after failsafe restarts the controller (its
//             observer and trigger state are stale) and returns to normal; that step is an event.
// Actuator feedback (ACT_FB_*, optional, at each actuator node's own rate): every report is validated (codec,
// +1 alive counter per actuator, a deflection beyond 1.1 x the actuator's travel is out_of_range) and counted.
// With use_feedback, a report that arrived since the last step is that step's measured deflection
// (Measurement::deflection_valid): it replaces the controller's servo-model estimate, which runs open loop in
// between and whenever reports stop (no timeout needed: a stale report is simply not used). Whatever
// use_feedback says, a report that the actuator has gone to neutral on its own timeout (TimedOut) while the
// node holds a command for it, outside failsafe, makes the next step repeat the held command to that actuator
// at once (a keepalive, counted as feedback_resends), unless a frame went to it in the last step (in flight).
// Failed actuators (docs/model.md 5.8; NodeConfig::fault.steps != 0; not in a constrained-flash build): an
// actuator whose reports stop for fault.steps after it has reported (its node fell silent; not while every
// actuator is silent: that is the bus), or whose reports for that long stay more than fault.away_rad from
// where the controller expects it (its servo model, Controller::expected_deflection_rad) and within a
// quarter of fault.away_rad of each other (stuck: a servo slower than its model still moves; not checked
// in failsafe or on a report of its own timeout), is declared failed at its last reported position, once
// and for good: the controller flies without it (Controller::fail_actuators), FC_STATUS carries it
// (ActuatorFailed; a status frame goes out at once, like the intrusion's), actuator_failures() counts it.
// Spoofing (docs/model.md 5.2): no CAN controller or SocketCAN socket receives its own frames, so a frame on
// one of the node's own IDs (ACT_CMD_*, FC_STATUS) comes from another transmitter. It is rejected as
// Status::spoofed, sets FC_STATUS.Mode's intrusion bit until the next status frame (the first one after a
// clean period goes out at once), and with spoof_response = reassert repeats the spoofed actuator's command
// in force at the next step.
// The caller owns the clock and the bus; no heap, no exceptions, O(frames pending) per call.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <type_traits>

#include "svfc/core/controller.hpp"
#include "svfc/core/reference_generator.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can_bus.hpp"

namespace svfc::app {

enum class Mode : std::uint8_t { normal = 0, degraded = 1, failsafe = 2, coasting = 3 };

[[nodiscard]] constexpr const char* to_string(Mode m) noexcept {
  switch (m) {
    case Mode::normal:
      return "normal";
    case Mode::degraded:
      return "degraded";
    case Mode::failsafe:
      return "failsafe";
    case Mode::coasting:
      return "coasting";
  }
  return "unknown";
}

enum class SpoofResponse : std::uint8_t { alarm = 0, reassert = 1 };

/// NodeConfig::fault: the failure detection of the header's "Failed actuators".
struct ActuatorFaultConfig {
  /// How long an actuator may be silent, or away from where it should be, before it is declared failed;
  /// 0: off. Needs the constrained allocation (config_status()).
  std::uint32_t steps = 0;
  /// How far a report may be from where the controller expects the actuator (rad) without counting against it.
  double away_rad = 0.01;
};
/// What a constrained-flash build has in its place: no failure detection.
struct NoActuatorFaultConfig {
  static constexpr std::uint32_t steps = 0;
  static constexpr double away_rad = 0.01;
};

struct NodeConfig {
  std::uint32_t keepalive_steps = 50;       ///< Longest actuator silence (50 ms at 1 kHz).
  std::uint32_t status_steps = 100;         ///< Status frame period (100 ms at 1 kHz).
  std::uint32_t sensor_timeout_steps = 20;  ///< Older samples are not used; the command is held (degraded).
  std::uint32_t failsafe_steps = 100;       ///< Degraded this long: failsafe (100 ms at 1 kHz).
  /// Longest flight on the controller's prediction (coasting), in steps since the last sample; 0: off. Either
  /// way a step without a new sample re-uses the last one for sensor_timeout_steps; then it coasts, or holds.
  /// A constrained-flash build (core::kConstrainedFlash) has no coasting: config_status() refuses a non-zero
  /// value there.
  std::uint32_t coast_steps = 0;
  /// On an event, an actuator gets a frame only when its quantised command (LSB of ACT_CMD, 1e-5 rad) differs
  /// from the last one sent to it by at least this many LSB; 0 sends every actuator on every event.
  std::uint32_t deadband_lsb = 1;
  /// Use the actuators' position reports (ACT_FB) as measured deflections.
  bool use_feedback = false;
  /// Sent once on entering failsafe, clamped to the controller's limits.travel_rad.
  std::array<double, hal::can::kActuatorCount> safe_command_rad{};
  /// What a frame on one of the node's own command IDs (a spoofer) makes it do, beyond counting it and
  /// flagging FC_STATUS: alarm only, or reassert (the spoofed actuator's command in force goes out again at
  /// the next step, outside failsafe). A constrained-flash build (core::kConstrainedFlash) has alarm only:
  /// config_status() refuses reassert there.
  SpoofResponse spoof_response = SpoofResponse::alarm;
  /// Failure detection on the position reports (the header's "Failed actuators"; ActuatorFaultConfig). A
  /// constrained-flash build has none (an empty NoActuatorFaultConfig).
  [[no_unique_address]] std::conditional_t<core::kConstrainedFlash, NoActuatorFaultConfig, ActuatorFaultConfig> fault{};
};

/// What one control step did.
struct StepOutcome {
  Status status = Status::ok;        ///< Controller status, sample_stale, or failsafe (the step it engaged).
  Mode mode = Mode::normal;          ///< The node's mode after the step.
  bool event = false;                ///< Trigger event: new commands (frames to the actuators that changed).
  std::uint8_t actuator_frames = 0;  ///< Command frames sent (event, keepalive or safe command).
  std::uint8_t actuator_mask = 0;    ///< Bit i: a frame (command or keepalive) went to actuator i.
  bool keepalive = false;            ///< At least one keepalive frame went out.
  bool status_frame = false;
  std::uint8_t frames_sent = 0;  ///< All frames put on the bus this step.
  std::uint8_t tx_failures = 0;  ///< send() failures this step (counted; retried at the next step as a keepalive).
};

struct NodeCounters {
  std::uint64_t steps = 0, events = 0, actuator_frames = 0, keepalive_frames = 0, status_frames = 0;
  std::uint64_t samples = 0, stale_steps = 0, held_steps = 0, tx_failures = 0;
  std::uint64_t degraded_steps = 0, failsafe_steps = 0, failsafe_entries = 0, recoveries = 0;
  /// Steps flown on the prediction, and the outages that started one.
  std::uint64_t coast_steps = 0, coast_entries = 0;
  /// Command frames (events and safe commands) and keepalive frames sent, per actuator (0 cavitator, 1-4 fins).
  std::array<std::uint64_t, hal::can::kActuatorCount> command_frames_by_actuator{}, keepalive_frames_by_actuator{};
  /// Event frames not sent because the actuator's quantised command moved by less than deadband_lsb.
  std::uint64_t deadband_skips = 0;
  /// Valid position reports received per actuator, those used as measured deflections, and held commands
  /// repeated because a report said the actuator had timed out to neutral.
  std::array<std::uint64_t, hal::can::kActuatorCount> feedback_frames_by_actuator{};
  std::uint64_t feedback_used = 0, feedback_resends = 0;
  /// Frames received on a command ID (rejects counts them as spoofed, FC_STATUS too), per actuator, and the
  /// commands in force sent again because of them (spoof_response = reassert).
  std::array<std::uint64_t, hal::can::kActuatorCount> spoofed_by_actuator{};
  std::uint64_t spoof_reasserts = 0;
  /// poll_bus() calls that used their whole budget (a flood: frames may have stayed queued).
  std::uint64_t poll_budget_hits = 0;
  RejectCounts rejects{};  ///< Every rejected frame, under its precise reason.
};

/// Frames a node may put on the bus in one step: five commands and a status frame.
inline constexpr std::size_t kMaxStepFrames = hal::can::kActuatorCount + 1;
/// Frames one poll_bus() takes at most. A real 1 Mbit/s bus carries at most about 21 frames per 1 ms period
/// (data-less frames of 47 bits); this is three times that, so only a flood beyond any real bus's rate is
/// ever cut (vcan has no bit rate).
inline constexpr std::size_t kPollBudget = 64;

/// The failure detection's findings (the header's "Failed actuators"): the actuators declared failed (bit i:
/// actuator i), and how many by each sign.
struct ActuatorFailures {
  std::uint8_t failed = 0;
  std::uint32_t silent = 0, stuck = 0;
};

/// What the failure detection keeps (ControlNode::watch_actuators), bit i for actuator i.
struct ActuatorWatch {
  ActuatorFailures found{};
  std::uint8_t fresh = 0;      ///< A report arrived since the last step.
  std::uint8_t timed_out = 0;  ///< One of those said the actuator went to neutral on its own timeout.
  std::uint8_t seen = 0;       ///< It has reported at least once.
  std::uint8_t away = 0;       ///< Its reports are away from where it should be and still, since away_since_step.
  std::array<std::uint64_t, hal::can::kActuatorCount> last_report_step{}, away_since_step{};
  std::array<double, hal::can::kActuatorCount> away_at_rad{};  ///< The report at away_since_step.
  bool new_failure = false;  ///< A failure was declared since the last status frame decision.
  /// Whether a failure was declared since the last call (and clears it).
  bool take_new_failure() noexcept {
    const bool n = new_failure;
    new_failure = false;
    return n;
  }
  /// A valid report of actuator i arrived.
  void report(std::uint8_t i, bool timed_out_report) noexcept {
    fresh = static_cast<std::uint8_t>(fresh | (1U << i));
    if (timed_out_report) timed_out = static_cast<std::uint8_t>(timed_out | (1U << i));
  }
};
/// What a constrained-flash build keeps in its place: nothing.
struct NoActuatorWatch {
  static constexpr ActuatorFailures found{};
  static constexpr bool take_new_failure() noexcept { return false; }
  void report(std::uint8_t, bool) noexcept {}
};

template <typename T> class ControlNode {
 public:
  ControlNode(const core::ControllerConfig& cfg, const NodeConfig& node, hal::CanBus& bus,
              const core::ReferenceConfig& reference = {}) noexcept
      : controller_(cfg),
        node_(node),
        travel_rad_(cfg.limits.travel_rad),
        bus_(bus),
        reference_(reference),
        dt_s_(cfg.dt_s),
        trigger_enabled_(cfg.trigger_enabled) {
    // No command leaves the node outside the actuators' travel, the safe command neither.
    for (std::size_t i = 0; i < hal::can::kActuatorCount; ++i) {
      const double travel = cfg.limits.travel_rad[i];
      node_.safe_command_rad[i] = std::clamp(node_.safe_command_rad[i], -travel, travel);
    }
  }

  /// Follow a reference table (see ReferenceGenerator::set_table); the storage must outlive the node.
  void set_reference_table(const core::ReferenceRow* rows, std::size_t n) noexcept { reference_.set_table(rows, n); }
  /// The controller's, or invalid_config for what a constrained-flash build leaves out (spoof_response
  /// reassert, coasting).
  [[nodiscard]] Status config_status() const noexcept {
    if (core::kConstrainedFlash && (node_.spoof_response != SpoofResponse::alarm || node_.coast_steps != 0)) {
      return Status::invalid_config;
    }
    if constexpr (!core::kConstrainedFlash) {
      if (node_.fault.steps != 0 && (!controller_.reconfigurable() || !(node_.fault.away_rad > 0.0))) {
        return Status::invalid_config;
      }
    }
    return controller_.config_status();
  }

  /// Drain the receive queue, at most `budget` frames; true when a new complete sensor sample has arrived.
  /// The budget bounds the work of one call whatever the bus delivers (a flood): what it leaves stays queued
  /// for the next call, and each call that uses all of it is counted (NodeCounters::poll_budget_hits). O(budget).
  bool poll_bus(std::size_t budget = kPollBudget) noexcept {
    bool fresh = false;
    hal::CanFrame f;
    for (std::size_t n = 0; n < budget; ++n) {
      if (bus_.receive(f) != Status::ok) return fresh;
      fresh = on_frame(f) || fresh;
    }
    ++counters_.poll_budget_hits;
    return fresh;
  }

  /// Handle one received frame (validate, assemble the sample); true when it completed a sample. A rejected
  /// frame changes nothing but its counter.
  bool on_frame(const hal::CanFrame& f) noexcept {
    using namespace hal::can;
    if (f.error) return false;
    // Decode into locals: a frame rejected at any stage (format, length, CRC, counter) changes nothing.
    std::uint8_t ctr = 0;
    Status s = Status::ok;
    std::size_t i = 0;
    SensorAttitude att{};
    SensorRates rate{};
    SensorPsiVelocity vel{};
    if (f.id == kSensorAttitudeId && !f.extended) {
      s = decode(f, att, ctr);
      i = 0;
    } else if (f.id == kSensorRatesId && !f.extended) {
      s = decode(f, rate, ctr);
      i = 1;
    } else if (f.id == kSensorPsiVelocityId && !f.extended) {
      s = decode(f, vel, ctr);
      i = 2;
    } else if (f.id == kSensorSampleFdId && !f.extended) {
      return on_sample_fd(f);
    } else if (is_feedback_id(f.id) && !f.extended) {
      on_feedback(f);
      return false;
    } else if (!f.extended && (is_command_id(f.id) || f.id == kFirmwareStatusId)) {
      on_spoofed(f);
      return false;
    } else {
      (void)counters_.rejects.add(f.extended ? Status::bad_format : Status::unknown_id);
      return false;
    }
    if (s == Status::ok &&
        ((i == 0 && !(within_pi(att.phi_rad) && within_pi(att.theta_rad))) || (i == 2 && !within_pi(vel.psi_rad)))) {
      s = Status::out_of_range;  // an AHRS reports wrapped angles: beyond pi is a broken sensor, not attitude
    }
    if (s == Status::ok) s = seq_[i].check(ctr);
    if (s != Status::ok) {
      (void)counters_.rejects.add(s);
      return false;
    }
    seq_[i].commit(ctr);
    if (i == 0) att_ = att;
    if (i == 1) rate_ = rate;
    if (i == 2) vel_ = vel;
    ctr_[i] = ctr;
    got_[i] = true;
    if (got_[0] && got_[1] && got_[2] && ctr_[0] == ctr_[1] && ctr_[1] == ctr_[2]) {
      complete_sample();
      return true;
    }
    return false;
  }

  /// One control step at step index k (t = k dt). Frames are sent with `tx_deadline_us` (the bus's clock):
  /// a command that cannot leave before the end of its period is dropped, never sent late.
  StepOutcome step(std::uint64_t k, std::uint64_t tx_deadline_us = hal::kNoDeadline) noexcept {
    StepOutcome out;
    sent_count_ = 0;
    attempted_ = 0;
    deadline_us_ = tx_deadline_us;
    ++counters_.steps;
    if constexpr (!core::kConstrainedFlash) {
      if (node_.fault.steps != 0) watch_actuators(watch_, k);
    }
    const bool coasting_on = !core::kConstrainedFlash && node_.coast_steps != 0;
    const bool fresh = have_sample_ && k - sample_step_ <= node_.sensor_timeout_steps;
    bool good = false;
    bool coasted = false;
    if (!fresh && coasting_on && have_good_ && mode_ != Mode::failsafe && k - sample_step_ <= node_.coast_steps) {
      const double t_ref_s = static_cast<double>(k >= origin_step_ ? k - origin_step_ : 0U) * dt_s_;
      // The outage's first coasting step predicts from the sample the last steps re-used, over its age.
      const auto periods = static_cast<std::uint32_t>(mode_ == Mode::coasting ? 1U : k - sample_step_);
      const core::StepResult<T>& r = controller_.coast(reference_.at(t_ref_s), periods);
      coasted = r.status == Status::ok;
      out.status = coasted ? Status::sample_stale : r.status;
      if (coasted) {
        if (mode_ != Mode::coasting) ++counters_.coast_entries;
        ++counters_.coast_steps;
        if (r.send) {
          out.event = r.event;
          if (r.event) ++counters_.events;
          send_command(r.u_rad, !trigger_enabled_ || force_all_, k, out, true);
        }
      } else {
        ++counters_.stale_steps;
      }
    } else if (!fresh) {
      out.status = Status::sample_stale;
      ++counters_.stale_steps;
    } else {
      if (mode_ == Mode::failsafe) controller_.reset();  // recovery: restart from the fresh sample
      if (node_.use_feedback && fb_fresh_ != 0) {
        for (Eigen::Index i = 0; i < 5; ++i) sample_.deflection_rad(i) = T(fb_rad_[static_cast<std::size_t>(i)]);
        sample_.deflection_valid = fb_fresh_;
        counters_.feedback_used += static_cast<std::uint64_t>(std::popcount(fb_fresh_));
      }
      fb_fresh_ = 0;
      const double t_ref_s = static_cast<double>(k >= origin_step_ ? k - origin_step_ : 0U) * dt_s_;
      const core::StepResult<T>& r = controller_.step(sample_, reference_.at(t_ref_s));
      sample_.deflection_valid = 0;
      out.status = r.status;
      good = r.status == Status::ok;
      if (!good) ++counters_.held_steps;
      if (good && r.send) {
        out.event = r.event;
        if (r.event) ++counters_.events;
        send_command(r.u_rad, !trigger_enabled_ || force_all_, k, out, true);
      }
    }
    if (coasted) {
      mode_ = Mode::coasting;
    } else if (good) {
      if (mode_ == Mode::failsafe) ++counters_.recoveries;
      mode_ = Mode::normal;
      last_good_step_ = k;
      have_good_ = true;
    } else {
      const std::uint64_t bad_for = have_good_ ? k - last_good_step_ : k + 1;
      if (mode_ != Mode::failsafe && bad_for >= node_.failsafe_steps) {
        mode_ = Mode::failsafe;
        out.status = Status::failsafe;
        ++counters_.failsafe_entries;
        core::Vec5<T> safe;
        for (std::size_t i = 0; i < hal::can::kActuatorCount; ++i) {
          safe(static_cast<Eigen::Index>(i)) = T(node_.safe_command_rad[i]);
        }
        send_command(safe, true, k, out);
        force_all_ = true;  // the actuators time out to neutral in failsafe: the next command goes to all five
      } else if (mode_ != Mode::failsafe) {
        mode_ = Mode::degraded;
      }
    }
    if (mode_ == Mode::degraded) ++counters_.degraded_steps;
    if (mode_ == Mode::failsafe) ++counters_.failsafe_steps;
    last_status_ = out.status;
    if (mode_ != Mode::failsafe && have_command_) {
      send_keepalives(k, out);
    } else {
      fb_neutral_ = 0;  // failsafe: the actuators are meant to time out
      spoofed_mask_ = 0;
    }
    // The first intrusion since the last status frame raises one at once (within the status period's
    // budget: at most one extra frame per period).
    // A new failed actuator raises one too (at most one per failure: once per actuator and flight), and so
    // does a mode that the last status frame to leave did not carry (every mode change, at the step it happens;
    // again at each step until one leaves), so that every episode of the mode machine reaches the bus.
    const bool failed_now = watch_.take_new_failure();
    const bool raise = ((intrusion_ && !intrusion_reported_) || failed_now || mode_ != status_mode_) && status_sent_;
    // Status on its period, by the clock: a step index that jumps (skipped periods) still gets its frame.
    if (node_.status_steps != 0 && (!status_sent_ || k - last_status_step_ >= node_.status_steps)) {
      send_status(out);
      status_sent_ = true;
      last_status_step_ = k - k % node_.status_steps;
    } else if (node_.status_steps != 0 && raise) {
      send_status(out);
    }
    out.mode = mode_;
    return out;
  }

  /// Mark the sample received now as belonging to step k (the caller's clock).
  void stamp_sample(std::uint64_t k) noexcept { sample_step_ = k; }

  /// The step whose reference time is 0: step k follows the reference at (k - origin) dt. Default 0 (lockstep:
  /// svsim's step 0); the realtime loop sets it to the step of the first complete sample, so the mission clock
  /// starts when the sensors do (docs/model.md 5.6). Steps before the origin are evaluated at t = 0. O(1).
  void set_reference_origin(std::uint64_t k) noexcept { origin_step_ = k; }

  [[nodiscard]] const NodeCounters& counters() const noexcept { return counters_; }
  /// What the failure detection found (none in a constrained-flash build).
  [[nodiscard]] ActuatorFailures actuator_failures() const noexcept { return watch_.found; }
  /// Rejections counted below the node (the authentication layer, hal/can/secured.hpp) that FC_STATUS's
  /// rx_rejected includes; the counts must outlive the node. Null: the node's own only.
  void set_extra_rejects(const RejectCounts* extra) noexcept { extra_rejects_ = extra; }
  [[nodiscard]] const core::StepResult<T>& last_result() const noexcept { return controller_.last(); }
  /// The command the node holds for each actuator: the last one it sent or tried to send (a frame that did
  /// not leave is retried at the next step), repeated by the keepalives. Zero before the first command.
  [[nodiscard]] const core::Vec5<T>& held_command_rad() const noexcept { return held_; }
  [[nodiscard]] const core::Controller<T>& controller() const noexcept { return controller_; }
  /// The sample sequence number of the last complete sample (SENS_ATTITUDE.SampleSeq, modulo 256).
  [[nodiscard]] std::uint16_t last_sample_seq() const noexcept { return sample_seq_; }
  [[nodiscard]] Mode mode() const noexcept { return mode_; }
  /// The frames the last step() put on the bus, in order.
  [[nodiscard]] const hal::CanFrame* sent_frames() const noexcept { return sent_.data(); }
  [[nodiscard]] std::size_t sent_count() const noexcept { return sent_count_; }

 private:
  /// |a| <= pi, with half an LSB for the rounding of the encoded pi.
  static constexpr bool within_pi(double a) noexcept {
    constexpr double kLimit = std::numbers::pi + 0.5 * hal::can::kAttitudeLsbRad;
    return a <= kLimit && a >= -kLimit;
  }

  Status transmit(const hal::CanFrame& f) noexcept {
    const Status s = bus_.send(f, deadline_us_);
    if (s == Status::ok && sent_count_ < sent_.size()) sent_[sent_count_++] = f;
    return s;
  }

  /// New commands: every actuator when `all`, else those whose quantised command moved by >= deadband_lsb.
  /// A frame that fails to leave still counts as sent (held_ and sent_lsb_ take the new value); the next step
  /// repeats it as a keepalive (send_keepalives) unless that step sends the actuator a command of its own.
  /// O(actuators).
  /// Under the predicted hold (Controller::predicted_hold()) the frames are ACT_CRV: the controller's curve
  /// when `event` (the command is its event's, `u` the curve's start), quantised to the frame's grids and handed
  /// back to the controller (Controller::set_curve), or a flat curve (the safe command); every actuator gets
  /// one (no deadband: a new curve changes the actuator's future even where u0 did not move).
  void send_command(const core::Vec5<T>& u, bool all, std::uint64_t k, StepOutcome& out, bool event = false) noexcept {
    hal::CanFrame frames[hal::can::kActuatorCount];
    std::int32_t lsb[hal::can::kActuatorCount];
    bool curved = false;
    core::Vec5<T> mid = core::Vec5<T>::Zero(), end = core::Vec5<T>::Zero();
    if constexpr (!core::kConstrainedFlash) {
      curved = controller_.predicted_hold();
      if (curved && event) {
        constexpr std::int32_t kMid = hal::can::raw_max(hal::can::kCurveMidBits);
        constexpr std::int32_t kEnd = hal::can::raw_max(hal::can::kCurveEndBits);
        controller_.set_curve(core::quantise_curve(controller_.curve(), {hal::can::kCurveFinePointLsbRad, kMid, kEnd},
                                                   {hal::can::kCurvePointLsbRad, kMid, kEnd},
                                                   controller_.slew_step_rad(), T(dt_s_), mid, end));
      }
    }
    for (std::uint8_t i = 0; i < hal::can::kActuatorCount; ++i) {
      Status s = hal::can::deflection_lsb(static_cast<double>(u(i)), lsb[i]);
      if constexpr (!core::kConstrainedFlash) {
        if (curved && s == Status::ok) {
          s = hal::can::encode(hal::can::ActuatorCurve{i, static_cast<double>(u(i)), static_cast<double>(mid(i)),
                                                       static_cast<double>(end(i)), 0, false},
                               act_ctr_[i], frames[i]);
        }
      }
      if (!curved && s == Status::ok) {
        s = hal::can::encode(hal::can::ActuatorCommand{i, static_cast<double>(u(i)), false}, act_ctr_[i], frames[i]);
      }
      if (s != Status::ok) {
        // Not representable (outside the frame's range or not finite): hold the previous command.
        count_tx_failure(out);
        return;
      }
    }
    if constexpr (!core::kConstrainedFlash) {
      if (curved) {
        for (std::size_t i = 0; i < hal::can::kActuatorCount; ++i) {
          curves_.mid[i] = static_cast<double>(mid(static_cast<Eigen::Index>(i)));
          curves_.end[i] = static_cast<double>(end(static_cast<Eigen::Index>(i)));
          curves_.began[i] = k;
        }
      }
    }
    const bool every = all || !have_command_ || node_.deadband_lsb == 0 || curved;
    for (std::uint8_t i = 0; i < hal::can::kActuatorCount; ++i) {
      const std::int64_t moved = static_cast<std::int64_t>(lsb[i]) - static_cast<std::int64_t>(sent_lsb_[i]);
      if (!every && (moved < 0 ? -moved : moved) < static_cast<std::int64_t>(node_.deadband_lsb)) {
        ++counters_.deadband_skips;
        continue;
      }
      attempted_ = static_cast<std::uint8_t>(attempted_ | (1U << i));
      if (transmit_actuator(i, frames[i], k, out)) {
        ++counters_.actuator_frames;
        ++counters_.command_frames_by_actuator[i];
      }
      sent_lsb_[i] = lsb[i];
      held_(i) = u(i);
    }
    have_command_ = true;
    force_all_ = false;
  }

  /// The sample in one CAN FD frame (SENS_SAMPLE_FD): the same checks as the three classic frames (codec,
  /// wrapped angles, its own alive counter), and a valid frame is a complete sample. O(len).
  bool on_sample_fd(const hal::CanFrame& f) noexcept {
    hal::can::SensorSampleFd m{};
    std::uint8_t ctr = 0;
    Status s = hal::can::decode(f, m, ctr);
    if (s == Status::ok &&
        !(within_pi(m.attitude.phi_rad) && within_pi(m.attitude.theta_rad) && within_pi(m.velocity.psi_rad))) {
      s = Status::out_of_range;
    }
    if (s == Status::ok) s = seq_fd_.check(ctr);
    if (s != Status::ok) {
      (void)counters_.rejects.add(s);
      return false;
    }
    seq_fd_.commit(ctr);
    att_ = m.attitude;
    rate_ = m.rates;
    vel_ = m.velocity;
    complete_sample();
    return true;
  }

  /// att_, rate_ and vel_ hold one whole sample: it becomes the measurement of the next step.
  void complete_sample() noexcept {
    sample_.euler_rad = core::Vec3<T>(T(att_.phi_rad), T(att_.theta_rad), T(vel_.psi_rad));
    sample_.omega_body_rad_s = core::Vec3<T>(T(rate_.p_rad_s), T(rate_.q_rad_s), T(rate_.r_rad_s));
    sample_.v_body_m_s = T(vel_.v_m_s);
    sample_.w_body_m_s = T(vel_.w_m_s);
    sample_seq_ = att_.sample_seq;
    have_sample_ = true;
    got_[0] = got_[1] = got_[2] = false;
    ++counters_.samples;
  }

  /// A frame on one of this node's own IDs (the commands, FC_STATUS). No CAN controller or SocketCAN socket
  /// receives its own transmissions, so another transmitter sent it: counted as spoofed (per actuator for the
  /// commands), flagged in FC_STATUS, and with spoof_response = reassert the spoofed actuator's command in
  /// force goes out again at the next step. O(1).
  void on_spoofed(const hal::CanFrame& f) noexcept {
    (void)counters_.rejects.add(Status::spoofed);
    intrusion_ = true;
    if (!hal::can::is_command_id(f.id)) return;
    const auto i = static_cast<std::size_t>(hal::can::command_index(f.id));
    ++counters_.spoofed_by_actuator[i];
    if constexpr (!core::kConstrainedFlash) {
      if (node_.spoof_response == SpoofResponse::reassert) {
        spoofed_mask_ = static_cast<std::uint8_t>(spoofed_mask_ | (1U << i));
      }
    }
  }

  /// The failure detection of the header's "Failed actuators", at the start of step k: the reports since the
  /// last step against where the controller expects each actuator (Controller::expected_deflection_rad: its
  /// servo model, or the held command for ideal servos), each reporting actuator's silence, and a new failure handed to
  /// the controller. O(actuators); a failure costs Controller::fail_actuators() once.
  template <typename Watch> [[gnu::noinline]] void watch_actuators(Watch& w, std::uint64_t k) noexcept {
    const std::uint8_t fresh = w.fresh;
    w.fresh = 0;
    std::uint8_t silent = 0, stuck = 0, reporting = 0;
    for (std::uint8_t i = 0; i < hal::can::kActuatorCount; ++i) {
      const auto bit = static_cast<std::uint8_t>(1U << i);
      if ((w.found.failed & bit) != 0U) continue;
      if ((fresh & bit) != 0U) {
        w.seen = static_cast<std::uint8_t>(w.seen | bit);
        w.last_report_step[i] = k;
        const double expected = static_cast<double>(controller_.expected_deflection_rad()(i));
        const bool away = std::abs(fb_rad_[i] - expected) > node_.fault.away_rad;
        if (!away || !have_command_ || mode_ == Mode::failsafe || (w.timed_out & bit) != 0U) {
          w.away = static_cast<std::uint8_t>(w.away & ~bit);
        } else if ((w.away & bit) == 0U || std::abs(fb_rad_[i] - w.away_at_rad[i]) > 0.25 * node_.fault.away_rad) {
          // Away and still: a surface that moves (a slower servo than the model) starts the count again.
          w.away = static_cast<std::uint8_t>(w.away | bit);
          w.away_since_step[i] = k;
          w.away_at_rad[i] = fb_rad_[i];
        }
      }
      if ((w.seen & bit) == 0U) continue;
      if (k - w.last_report_step[i] >= node_.fault.steps) {
        silent = static_cast<std::uint8_t>(silent | bit);
      } else {
        reporting = static_cast<std::uint8_t>(reporting | bit);
        if ((w.away & bit) != 0U && k - w.away_since_step[i] >= node_.fault.steps) {
          stuck = static_cast<std::uint8_t>(stuck | bit);
        }
      }
    }
    w.timed_out = 0;
    // Every reporting actuator silent at once is the bus or this node's receiver, not the actuators: a
    // silence counts only while another actuator still reports.
    if (reporting == 0) silent = 0;
    if ((silent | stuck) == 0) return;
    w.found.silent += static_cast<std::uint32_t>(std::popcount(silent));
    w.found.stuck += static_cast<std::uint32_t>(std::popcount(stuck));
    w.found.failed = static_cast<std::uint8_t>(w.found.failed | silent | stuck);
    w.new_failure = true;
    core::Vec5<T> at;
    for (Eigen::Index i = 0; i < 5; ++i) at(i) = T(fb_rad_[static_cast<std::size_t>(i)]);
    (void)controller_.fail_actuators(w.found.failed, at);
  }

  /// A position report (ACT_FB): validate, count, keep the deflection for the next step. O(1).
  void on_feedback(const hal::CanFrame& f) noexcept {
    hal::can::ActuatorFeedback fb{};
    std::uint8_t ctr = 0;
    Status s = hal::can::decode(f, fb, ctr);
    // A report beyond the travel stop (10 % allowed for the stop's compliance) is a broken position sensor.
    if (s == Status::ok && !(std::abs(fb.deflection_rad) <= 1.1 * travel_rad_[fb.index])) s = Status::out_of_range;
    if (s == Status::ok) s = fb_seq_[fb.index].check(ctr);
    if (s != Status::ok) {
      (void)counters_.rejects.add(s);
      return;
    }
    fb_seq_[fb.index].commit(ctr);
    ++counters_.feedback_frames_by_actuator[fb.index];
    fb_rad_[fb.index] = fb.deflection_rad;
    fb_fresh_ = static_cast<std::uint8_t>(fb_fresh_ | (1U << fb.index));
    if (fb.timed_out) fb_neutral_ = static_cast<std::uint8_t>(fb_neutral_ | (1U << fb.index));
    watch_.report(fb.index, fb.timed_out);
  }

  /// A keepalive (its held command, flagged; under the predicted hold its curve with its age) to each actuator
  /// not addressed this step and silent for
  /// keepalive_steps, or reported gone to neutral (ACT_FB TimedOut) with no frame to it in the last step, or
  /// whose last frame did not leave (a retry: the held command never reached it). O(actuators).
  void send_keepalives(std::uint64_t k, StepOutcome& out) noexcept {
    const std::uint8_t neutral = fb_neutral_, spoofed = core::kConstrainedFlash ? std::uint8_t{0} : spoofed_mask_;
    fb_neutral_ = 0;
    spoofed_mask_ = 0;
    for (std::uint8_t i = 0; i < hal::can::kActuatorCount; ++i) {
      if ((attempted_ & (1U << i)) != 0U) continue;
      const bool resend = (neutral & (1U << i)) != 0U && k - last_tx_step_[i] > 1;
      const bool reassert = (spoofed & (1U << i)) != 0U;
      if (!resend && !reassert && k - last_tx_step_[i] < node_.keepalive_steps) continue;
      if (resend) ++counters_.feedback_resends;
      if (reassert) ++counters_.spoof_reasserts;
      hal::CanFrame f;
      Status s = Status::ok;
      bool curved = false;
      if constexpr (!core::kConstrainedFlash) {
        curved = controller_.predicted_hold();
        if (curved) {
          // The curve in force, with its age: it lands where the first frame would have been.
          const std::uint64_t age = k - curves_.began[i];
          s = hal::can::encode(
              hal::can::ActuatorCurve{
                  i, static_cast<double>(held_(i)), curves_.mid[i], curves_.end[i],
                  static_cast<std::uint8_t>(age < hal::can::kCurveMaxAge ? age : hal::can::kCurveMaxAge), true},
              act_ctr_[i], f);
        }
      }
      if (!curved)
        s = hal::can::encode(hal::can::ActuatorCommand{i, static_cast<double>(held_(i)), true}, act_ctr_[i], f);
      if (s != Status::ok) {
        count_tx_failure(out);  // cannot happen: held_ was representable when it was sent
        continue;
      }
      if (transmit_actuator(i, f, k, out)) {
        ++counters_.keepalive_frames;
        ++counters_.keepalive_frames_by_actuator[i];
        out.keepalive = true;
      }
    }
  }

  /// One frame that could not be encoded or did not leave, counted in the step's outcome and the node's counters
  /// (out of line: its callers are inlined into step(), which the board's flash budget counts).
  [[gnu::noinline]] void count_tx_failure(StepOutcome& out) noexcept {
    ++out.tx_failures;
    ++counters_.tx_failures;
  }

  /// Send one actuator frame; on success advance its alive counter and its last transmit step; on failure
  /// make its keepalive due at the next step (a retry: the actuator never got the held command; modulo 2^64,
  /// (k + 1) - last = keepalive_steps).
  bool transmit_actuator(std::uint8_t i, const hal::CanFrame& f, std::uint64_t k, StepOutcome& out) noexcept {
    if (transmit(f) != Status::ok) {
      count_tx_failure(out);
      last_tx_step_[i] = k + 1U - node_.keepalive_steps;
      return false;
    }
    act_ctr_[i] = static_cast<std::uint8_t>((act_ctr_[i] + 1U) & 0x0FU);
    last_tx_step_[i] = k;
    ++out.frames_sent;
    ++out.actuator_frames;
    out.actuator_mask = static_cast<std::uint8_t>(out.actuator_mask | (1U << i));
    return true;
  }

  void send_status(StepOutcome& out) noexcept {
    hal::can::FirmwareStatus st;
    st.last_status = last_status_;
    st.mode = static_cast<std::uint8_t>(
        (static_cast<unsigned>(mode_) << hal::can::kModeNodeShift) |
        (trigger_enabled_ ? hal::can::kModeTriggerEnabled : 0U) |
        (last_status_ == Status::sample_stale ? hal::can::kModeSampleStale : 0U) |
        (last_status_ != Status::ok && mode_ != Mode::coasting ? hal::can::kModeHolding : 0U) |
        (intrusion_ ? hal::can::kModeIntrusion : 0U));
    st.failed_actuator = hal::can::failed_actuator_code(watch_.found.failed);
    st.events = static_cast<std::uint16_t>(counters_.events & 0xFFFFU);
    const std::uint32_t rej = counters_.rejects.total() + (extra_rejects_ != nullptr ? extra_rejects_->total() : 0U);
    st.rx_rejected = static_cast<std::uint16_t>(rej > 0xFFFFU ? 0xFFFFU : rej);
    hal::CanFrame f;
    (void)hal::can::encode(st, status_ctr_, f);
    if (transmit(f) == Status::ok) {
      // The flag covers the frames since the last status frame: cleared once reported, re-armed by the next.
      intrusion_reported_ = intrusion_;
      intrusion_ = false;
      status_mode_ = mode_;
      status_ctr_ = static_cast<std::uint8_t>((status_ctr_ + 1U) & 0x0FU);
      ++out.frames_sent;
      ++counters_.status_frames;
      out.status_frame = true;
    } else {
      count_tx_failure(out);
    }
  }

  core::Controller<T> controller_;
  NodeConfig node_;
  std::array<double, hal::can::kActuatorCount> travel_rad_;
  hal::CanBus& bus_;
  core::ReferenceGenerator<T> reference_;
  double dt_s_;
  bool trigger_enabled_;
  NodeCounters counters_{};
  const RejectCounts* extra_rejects_ = nullptr;

  hal::can::SensorAttitude att_{};
  hal::can::SensorRates rate_{};
  hal::can::SensorPsiVelocity vel_{};
  hal::can::SequenceCheck seq_[3]{};
  hal::can::SequenceCheck seq_fd_{};  ///< SENS_SAMPLE_FD's alive counter.
  std::uint8_t ctr_[3]{};
  bool got_[3]{};
  core::Measurement<T> sample_{};
  std::uint16_t sample_seq_ = 0;
  bool have_sample_ = false;
  std::uint64_t sample_step_ = 0;
  std::uint64_t origin_step_ = 0;  ///< set_reference_origin().

  hal::can::SequenceCheck fb_seq_[hal::can::kActuatorCount]{};
  std::array<double, hal::can::kActuatorCount> fb_rad_{};  ///< Each actuator's last reported deflection.
  std::uint8_t fb_fresh_ = 0;    ///< Bit i: a report from actuator i arrived since the last controller step.
  std::uint8_t fb_neutral_ = 0;  ///< Bit i: actuator i reported it went to neutral on its timeout.
  std::uint8_t spoofed_mask_ = 0;  ///< Bit i: a frame on actuator i's command ID arrived (reassert pending).
  bool intrusion_ = false;           ///< A frame on an own ID arrived since the last status frame.
  bool intrusion_reported_ = false;  ///< The last status frame carried the intrusion flag.

  std::uint8_t act_ctr_[hal::can::kActuatorCount]{};
  std::uint8_t status_ctr_ = 0;
  core::Vec5<T> held_ = core::Vec5<T>::Zero();
  /// The predicted hold's frames: each actuator's curve beyond its start (held_: its changes at T/2 and T, as
  /// ACT_CRV carries them) and the step it began.
  struct CurveFrames {
    std::array<double, hal::can::kActuatorCount> mid{}, end{};
    std::array<std::uint64_t, hal::can::kActuatorCount> began{};
  };
  struct NoCurveFrames {};
  [[no_unique_address]] std::conditional_t<core::kConstrainedFlash, NoCurveFrames, CurveFrames> curves_{};
  bool have_command_ = false;
  bool force_all_ = true;  ///< The next command goes to every actuator (start-up, after the safe command).
  std::array<std::int32_t, hal::can::kActuatorCount> sent_lsb_{};       ///< Last command sent, in ACT_CMD LSB.
  /// Step of each one's last frame; after a frame that did not leave, the step that makes its keepalive due next.
  std::array<std::uint64_t, hal::can::kActuatorCount> last_tx_step_{};
  std::uint8_t attempted_ = 0;  ///< Bit i: a command frame for actuator i was attempted this step.
  Status last_status_ = Status::ok;

  bool status_sent_ = false;
  std::uint64_t last_status_step_ = 0;
  Mode mode_ = Mode::normal;
  Mode status_mode_ = Mode::normal;  ///< The mode the last status frame that left carried.
  bool have_good_ = false;
  std::uint64_t last_good_step_ = 0;
  std::uint64_t deadline_us_ = hal::kNoDeadline;
  std::array<hal::CanFrame, kMaxStepFrames> sent_{};
  std::size_t sent_count_ = 0;
  [[no_unique_address]] std::conditional_t<core::kConstrainedFlash, NoActuatorWatch, ActuatorWatch> watch_{};
};

}  // namespace svfc::app
