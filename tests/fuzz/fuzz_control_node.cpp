// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the firmware's ControlNode (firmware/app) over an in-process bus, in float (the board's
// scalar) and double. The input first picks a configuration through the firmware's own keys (the paper or
// the flyable profile; actuator travel, slew, safe command, node timing, trigger, gains, the response to
// spoofed frames), which must pass
// config::check() as svfc requires; then a sequence of operations: complete sensor samples with any values
// (in any order, with losses and counter jumps), whole samples as one CAN FD frame (SENS_SAMPLE_FD, any counter,
// bit-flipped, as a classic frame), single sensor frames, actuator position reports (any flags, counters
// in and out of sequence, deflections beyond the travel), arbitrary frames (any ID, flags, length, payload, optionally
// a correct CRC), bit-flipped valid frames, frames handed to on_frame() directly (malformed ones too), control steps at
// increasing step indices (with jumps), bus-off periods and transmit deadlines that have passed. Invariants:
//   - no sanitizer report, no crash, no assertion;
//   - every received frame is accepted, ignored (error frames) or counted under exactly one rejection
//     reason: the node's RejectCounts equal, reason by reason, those of a model written from the protocol's
//     rules (codec status, attitude beyond pi, a position report beyond 1.1 x travel, alive counter per ID,
//     a frame on the node's own IDs spoofed), so
//     RejectCounts.total() is the number of frames rejected; completed samples agree with the model;
//   - every frame the node sends decodes with the codec's own decoder (actuator commands and FC_STATUS
//     only), with +1 alive counters per ID; every command is within the configured travel (half an LSB of
//     quantisation allowed, as the bus carries 1 mrad); the outcome, the node's counters and the frames on
//     the bus agree; FC_STATUS reports the outcome's status, mode, intrusion and the rejected-frame count;
//   - failsafe is silent after its safe command; a command frame that did not leave is retried, so after
//     every step on a bus that takes frames each actuator holds the node's held command; the held command is
//     repeated after keepalive_steps of silence and a status frame goes out on its period whenever the bus takes
//     frames, and at once on the first intrusion after a status frame without one, on a new failed actuator
//     and on every mode the last status frame on the bus did not carry;
//   - poll_bus takes min(kPollBudget, queued) frames per call and counts each call that takes its budget.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "svfc/app/config.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/hal/inprocess_bus.hpp"

namespace {

namespace can = svfc::hal::can;
namespace cfg = svfc::config;
using svfc::Status;
using svfc::fuzz::Input;
using svfc::hal::CanFrame;

const std::vector<cfg::Assignment>& flyable_profile() {
  static const std::vector<cfg::Assignment> list = [] {
    std::vector<cfg::Assignment> out;
    if (std::optional<cfg::Error> e = cfg::read_toml(SVFC_SOURCE_DIR "/profiles/flyable.toml", out)) {
      svfc::fuzz::fail(__FILE__, __LINE__, "read_toml", e->message());
    }
    return out;
  }();
  return list;
}

std::string join(const std::array<double, 5>& v) {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ',';
    s += cfg::format_number(x);
  }
  return s;
}

/// A configuration svfc would run (through its keys and check()), or false.
bool configure(Input& in, cfg::FirmwareConfig& fc) {
  const cfg::Registry<cfg::FirmwareConfig>& keys = cfg::firmware_registry();
  const std::uint8_t sel = in.u8();
  if ((sel & 0x01U) != 0) {
    if (std::optional<cfg::Error> e = keys.apply_all(fc, flyable_profile(), "flyable.toml")) {
      svfc::fuzz::fail(__FILE__, __LINE__, "flyable profile", e->message());
    }
  }
  std::vector<std::string> sets;
  if ((sel & 0x02U) != 0) {
    std::array<double, 5> travel{};
    for (double& t : travel) {
      const unsigned b = in.u8();
      t = b < 128 ? 0.005 + 0.005 * b : b < 250 ? 0.25 * (b - 127) : 32.0;
    }
    sets.push_back("limits.travel_rad=" + join(travel));
  }
  if ((sel & 0x04U) != 0) {
    std::array<double, 5> safe{};
    for (double& s : safe) s = 0.01 * static_cast<std::int8_t>(in.u8());
    sets.push_back("node.safe_command_rad=" + join(safe));
  }
  if ((sel & 0x08U) != 0) {
    std::array<double, 5> slew{};
    for (double& s : slew) s = 0.5 + 0.5 * in.u8();
    sets.push_back("limits.slew_rad_s=" + join(slew));
  }
  if ((sel & 0x10U) != 0) {
    const unsigned timeout = 1U + in.u8() % 50U;
    sets.push_back("node.keepalive_ms=" + std::to_string(1U + in.u8() % 100U));
    sets.push_back("node.status_ms=" + std::to_string(1U + in.u8()));
    sets.push_back("node.sensor_timeout_ms=" + std::to_string(timeout));
    sets.push_back("node.failsafe_ms=" + std::to_string(timeout + in.u8()));
    sets.push_back("node.coast_ms=" + std::to_string(in.u8() % 64U));  // 0: off
  }
  if ((sel & 0x20U) != 0) {
    sets.push_back(std::string("trigger.enabled=") + (in.flag() ? "on" : "off"));
    sets.push_back(std::string("node.actuator_feedback=") + (in.flag() ? "on" : "off"));
    // The failure detection (it needs the constrained allocation): 0 is off.
    const unsigned fault_ms = in.u8() % 32U;
    if (fault_ms != 0) {
      sets.push_back("allocation.mode=constrained");
      sets.push_back("node.actuator_fault_ms=" + std::to_string(fault_ms));
      sets.push_back("node.actuator_fault_rad=" + cfg::format_number(1e-4 * (1U + in.u8())));
    }
  }
  if ((sel & 0x40U) != 0) sets.push_back("controller.chi2=" + cfg::format_number(std::pow(10.0, in.u8() % 7U)));
  if ((sel & 0x80U) != 0) sets.push_back("node.spoof_response=reassert");
  for (const std::string& s : sets) {
    if (keys.apply_assignment(fc, s)) return false;
  }
  return !cfg::check(fc);
}

/// The receive side as the protocol defines it, frame by frame (the oracle for the node's accounting).
struct Model {
  std::array<double, 5> travel_rad{};  ///< Position reports beyond 1.1 x travel are out_of_range.
  can::SequenceCheck fb_seq[5]{};
  std::uint8_t reported = 0;  ///< Bit i: a position report of actuator i was accepted.
  can::SequenceCheck seq[3]{};
  can::SequenceCheck seq_fd{};  ///< SENS_SAMPLE_FD: its own alive counter, each valid frame a whole sample.
  bool got[3]{};
  std::uint8_t ctr[3]{};
  svfc::RejectCounts rejects{};
  std::uint64_t rejected = 0, samples = 0;
  bool intrusion = false;  ///< A frame on one of the node's own IDs since its last status frame.

  static bool within_pi(double a) {
    constexpr double kLimit = std::numbers::pi + 0.5 * can::kAttitudeLsbRad;  // pi, encoded, rounds up
    return a <= kLimit && a >= -kLimit;
  }
  void reject(Status s) {
    FUZZ_CHECK(rejects.add(s), std::string("not a frame rejection: ") + svfc::to_string(s));
    ++rejected;
  }
  /// True when the frame completes a sample.
  bool feed(const CanFrame& f) {
    if (f.error) return false;  // error frames are the backend's to count
    int i = -1;
    if (!f.extended && f.id == can::kSensorAttitudeId) i = 0;
    if (!f.extended && f.id == can::kSensorRatesId) i = 1;
    if (!f.extended && f.id == can::kSensorPsiVelocityId) i = 2;
    if (!f.extended && f.id == 0x113) {  // SENS_SAMPLE_FD: CAN FD only, the whole sample in one frame
      can::SensorSampleFd m;
      std::uint8_t c = 0;
      Status s = can::decode(f, m, c);
      if (s == Status::ok &&
          !(within_pi(m.attitude.phi_rad) && within_pi(m.attitude.theta_rad) && within_pi(m.velocity.psi_rad)))
        s = Status::out_of_range;
      if (s == Status::ok) s = seq_fd.check(c);
      if (s != Status::ok) {
        reject(s);
        return false;
      }
      seq_fd.commit(c);
      got[0] = got[1] = got[2] = false;  // a complete sample ends any partial classic one
      ++samples;
      return true;
    }
    if (!f.extended && f.id >= 0x0B0 && f.id <= 0x0B4) {  // ACT_FB_CAV..FIN4: validated, never a sample
      can::ActuatorFeedback fb;
      std::uint8_t c = 0;
      Status s = can::decode(f, fb, c);
      if (s == Status::ok && !(std::abs(fb.deflection_rad) <= 1.1 * travel_rad[fb.index])) s = Status::out_of_range;
      if (s == Status::ok) s = fb_seq[fb.index].check(c);
      if (s != Status::ok) {
        reject(s);
        return false;
      }
      fb_seq[fb.index].commit(c);
      reported = static_cast<std::uint8_t>(reported | (1U << fb.index));
      return false;
    }
    if (i < 0) {
      // The node's own IDs: no controller receives its own frames, so another transmitter sent this one.
      if (!f.extended && (can::is_command_id(f.id) || f.id == can::kFirmwareStatusId)) {
        reject(Status::spoofed);
        intrusion = true;
        return false;
      }
      reject(f.extended ? Status::bad_format : Status::unknown_id);
      return false;
    }
    std::uint8_t c = 0;
    Status s = Status::ok;
    if (i == 0) {
      can::SensorAttitude a;
      s = can::decode(f, a, c);
      if (s == Status::ok && !(within_pi(a.phi_rad) && within_pi(a.theta_rad))) s = Status::out_of_range;
    } else if (i == 1) {
      can::SensorRates r;
      s = can::decode(f, r, c);
    } else {
      can::SensorPsiVelocity v;
      s = can::decode(f, v, c);
      if (s == Status::ok && !within_pi(v.psi_rad)) s = Status::out_of_range;
    }
    const auto k = static_cast<std::size_t>(i);
    if (s == Status::ok) s = seq[k].check(c);
    if (s != Status::ok) {
      reject(s);
      return false;
    }
    seq[k].commit(c);
    got[k] = true;
    ctr[k] = c;
    if (got[0] && got[1] && got[2] && ctr[0] == ctr[1] && ctr[1] == ctr[2]) {
      got[0] = got[1] = got[2] = false;
      ++samples;
      return true;
    }
    return false;
  }
};

std::string counts(const svfc::RejectCounts& r) {
  std::string s;
  for (std::size_t i = 0; i < r.count.size(); ++i) {
    if (r.count[i] != 0)
      s += std::string(svfc::to_string(svfc::kFrameRejections[i])) + "=" + std::to_string(r.count[i]) + " ";
  }
  return s.empty() ? "none" : s;
}

template <typename T> class Run {
 public:
  Run(Input& in, const cfg::FirmwareConfig& fc)
      : in_(in),
        fc_(fc),
        nc_(cfg::node_config(fc)),
        fw_(medium_.attach()),
        sim_(medium_.attach()),
        node_(fc.controller, nc_, *fw_, fc.reference) {
    medium_.set_time_us(now_us_);
    model_.travel_rad = fc.controller.limits.travel_rad;
  }

  void run() {
    if (node_.config_status() != Status::ok) return;  // svfc refuses to start (exit 2); not a runtime state
    constexpr unsigned kMaxOps = 2000, kMaxSteps = 400;
    unsigned ops = 0;
    while (!in_.empty() && ops++ < kMaxOps && steps_ < kMaxSteps) {
      switch (in_.u8() % 11U) {
        case 0:
        case 1:
          send_sample();
          break;
        case 2: {
          const unsigned kind = in_.u8() % 3U;
          send(sensor_frame(kind, in_.u8()));  // any alive counter
          break;
        }
        case 3:
          send(svfc::fuzz::frame_from(in_, false));
          break;
        case 4:
          send(mutated());
          break;
        case 5:
          direct();
          break;
        case 6:
          bus_off_ = !bus_off_;
          fw_->set_bus_off(bus_off_);
          break;
        case 7:
          send(feedback_frame());
          break;
        case 10:  // (8 and 9 step: the seeds written before this op keep their meaning)
          send(fd_sample());
          break;
        default:
          step();
          break;
      }
    }
    poll();
  }

 private:
  CanFrame sensor_frame(unsigned kind, std::uint8_t counter) {
    CanFrame f;
    const std::uint8_t sel = in_.u8();
    // Attitude mostly within +-0.127 rad (a flyable attitude), otherwise anywhere in +-5.24 rad (the 20-bit
    // field's range at 1e-5 rad, beyond pi); the other values likewise in 1/10 of their LSB's range or all of it.
    const auto raw = [&](bool small, double scale) {
      return small ? static_cast<double>(static_cast<std::int8_t>(in_.u8())) * 100.0
                   : static_cast<double>(in_.i16()) * scale;
    };
    Status s = Status::ok;
    if (kind == 0) {
      double v[3];
      for (double& x : v) x = raw((sel & 0x1U) == 0, 16.0) * can::kAttitudeLsbRad;
      s = can::encode(can::SensorAttitude{v[0], v[1], static_cast<std::uint8_t>(seq_++ & 0xFFU), false}, counter, f);
    } else if (kind == 1) {
      double v[3];
      for (double& x : v) x = raw((sel & 0x2U) == 0, 1.0) * can::kRateLsbRadS;
      s = can::encode(can::SensorRates{v[0], v[1], v[2], false}, counter, f);
    } else {
      const double psi = raw((sel & 0x1U) == 0, 16.0) * can::kAttitudeLsbRad;
      double v[2];
      for (double& x : v) x = raw((sel & 0x4U) == 0, 0.25) * can::kVelocityLsbMS;
      s = can::encode(can::SensorPsiVelocity{psi, v[0], v[1], false}, counter, f);
    }
    FUZZ_CHECK(s == Status::ok, "sensor encode");
    return f;
  }

  /// A whole sample as one SENS_SAMPLE_FD frame: the values of sensor_frame(), its own next counter or any,
  /// sometimes mutated (a bit flipped, the FD flag cleared, a classic length).
  CanFrame fd_sample() {
    const std::uint8_t sel = in_.u8();
    const auto raw = [&](bool small, double scale) {
      return small ? static_cast<double>(static_cast<std::int8_t>(in_.u8())) * 100.0
                   : static_cast<double>(in_.i16()) * scale;
    };
    double v[8];
    for (int i = 0; i < 3; ++i) v[i] = raw((sel & 0x1U) == 0, 16.0) * can::kAttitudeLsbRad;
    for (int i = 3; i < 6; ++i) v[i] = raw((sel & 0x2U) == 0, 1.0) * can::kRateLsbRadS;
    for (int i = 6; i < 8; ++i) v[i] = raw((sel & 0x4U) == 0, 0.25) * can::kVelocityLsbMS;
    const std::uint8_t c = (sel & 0x80U) != 0 ? in_.u8() : fd_ctr_++;
    const can::SensorSampleFd m{{v[0], v[1], static_cast<std::uint8_t>(seq_++ & 0xFFU), false},
                                {v[3], v[4], v[5], false},
                                {v[2], v[6], v[7], false}};
    CanFrame f;
    FUZZ_CHECK(can::encode(m, c, f) == Status::ok, "FD sample encode");
    if ((sel & 0x08U) != 0) {
      const unsigned bit = in_.u8() % 160U;
      f.data[bit / 8U] = static_cast<std::uint8_t>(f.data[bit / 8U] ^ (1U << (bit % 8U)));
    }
    if ((sel & 0x10U) != 0) f.fd = f.brs = false;
    if ((sel & 0x20U) != 0) f.len = 8;
    return f;
  }

  /// A position report: any actuator, a deflection within +-1.27 rad, any flags, its next counter or any.
  CanFrame feedback_frame() {
    const std::uint8_t sel = in_.u8();
    const auto i = static_cast<std::uint8_t>(sel % 5U);
    const double v = 0.01 * static_cast<std::int8_t>(in_.u8());
    const std::uint8_t c = (sel & 0x80U) != 0 ? in_.u8() : fb_ctr_[i]++;
    CanFrame f;
    FUZZ_CHECK(can::encode(can::ActuatorFeedback{i, v, (sel & 0x20U) != 0, (sel & 0x40U) != 0}, c, f) == Status::ok,
               "feedback encode");
    return f;
  }

  void send_sample() {
    const std::uint8_t sel = in_.u8();
    static constexpr unsigned kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    const unsigned* order = kOrders[(sel & 0x7U) % 6U];
    const unsigned lost = (sel & 0x08U) != 0 ? (sel >> 4U) % 3U : 3U;  // sometimes one frame is lost
    for (unsigned j = 0; j < 3; ++j) {
      const CanFrame f = sensor_frame(order[j], counter_);
      if (order[j] != lost) send(f);
    }
    counter_ = static_cast<std::uint8_t>((counter_ + ((sel & 0x80U) != 0 ? 2U : 1U)) & 0x0FU);
  }

  CanFrame mutated() {
    const unsigned kind = in_.u8() % 3U;
    CanFrame f = sensor_frame(kind, in_.u8());
    const unsigned flips = 1U + in_.u8() % 3U;
    for (unsigned i = 0; i < flips; ++i) {
      const unsigned at = in_.u8();
      f.data[(at >> 3U) % 8U] = static_cast<std::uint8_t>(f.data[(at >> 3U) % 8U] ^ (1U << (at & 7U)));
    }
    const std::uint8_t sel = in_.u8();
    if ((sel & 0x1U) != 0) f.data[0] = can::frame_crc(f);
    if ((sel & 0x2U) != 0) f.len = static_cast<std::uint8_t>(sel >> 4U);
    return f;
  }

  void send(const CanFrame& f) {
    const bool room = fw_->pending() < svfc::hal::kInProcessQueueDepth;
    const Status s = sim_->send(f);
    if (!svfc::hal::is_well_formed(f)) {
      FUZZ_CHECK(s == Status::invalid_argument, "a malformed frame was sent");
      return;
    }
    FUZZ_CHECK(s == Status::ok, std::string("sim send: ") + svfc::to_string(s));
    if (room && model_.feed(f)) model_fresh_ = true;
  }

  void compare(const char* when) {
    const svfc::app::NodeCounters& c = node_.counters();
    FUZZ_CHECK(c.rejects.count == model_.rejects.count, std::string(when) + ": the node counted " + counts(c.rejects) +
                                                            ", the protocol says " + counts(model_.rejects));
    FUZZ_CHECK(c.rejects.total() == model_.rejected, "RejectCounts total is not the frames rejected");
    FUZZ_CHECK(c.samples == model_.samples, std::string(when) + ": samples " + std::to_string(c.samples) +
                                                ", the protocol says " + std::to_string(model_.samples));
  }

  bool poll() {
    // In budget-sized calls: each takes min(budget, queued) frames, and counts a budget hit when it takes all
    // its budget.
    bool fresh = false;
    while (true) {
      const std::size_t before = fw_->pending();
      const std::uint64_t hits = node_.counters().poll_budget_hits;
      fresh = node_.poll_bus() || fresh;
      const std::size_t taken = before - fw_->pending();
      FUZZ_CHECK(taken == std::min(before, svfc::app::kPollBudget), "poll_bus took " + std::to_string(taken) +
                                                                       " of " + std::to_string(before) + " frames");
      FUZZ_CHECK(node_.counters().poll_budget_hits == hits + (taken == svfc::app::kPollBudget ? 1U : 0U),
                 "poll_bus budget hits");
      if (taken < svfc::app::kPollBudget) break;
    }
    FUZZ_CHECK(fw_->pending() == 0, "poll_bus left frames in the queue");
    FUZZ_CHECK(fresh == model_fresh_, "poll_bus: a completed sample disagrees with the protocol");
    model_fresh_ = false;
    compare("poll_bus");
    return fresh;
  }

  void direct() {
    if (poll()) node_.stamp_sample(k_);
    const CanFrame f = (in_.u8() & 1U) != 0 ? svfc::fuzz::frame_from(in_, true) : mutated();
    const bool expected = model_.feed(f);
    const bool completed = node_.on_frame(f);
    FUZZ_CHECK(completed == expected, "on_frame: a completed sample disagrees with the protocol");
    compare("on_frame");
    if (completed) node_.stamp_sample(k_);
  }

  void step() {
    // The caller's clock: step indices increase, by one mostly, sometimes by many periods.
    const std::uint8_t b = in_.u8();
    const std::uint64_t delta = b < 200 ? 1U + b % 8U : b < 250 ? 1U + in_.u16() : 1U + in_.u32();
    k_ = started_ ? k_ + delta : delta - 1U;
    started_ = true;
    if (poll()) node_.stamp_sample(k_);
    const std::uint8_t d = in_.u8();
    std::uint64_t deadline = svfc::hal::kNoDeadline;
    if ((d & 0xC0U) == 0xC0U) deadline = now_us_ - 1U;  // already past: nothing may be sent
    if ((d & 0xC0U) == 0x80U) deadline = now_us_ + 1000U;
    const bool tx_ok = !bus_off_ && (deadline == svfc::hal::kNoDeadline || deadline >= now_us_);

    const svfc::app::StepOutcome out = node_.step(k_, deadline);
    ++steps_;
    std::vector<CanFrame> rx;
    for (CanFrame f; sim_->receive(f) == Status::ok;) rx.push_back(f);
    const std::string at =
        "step " + std::to_string(k_) + " (" + svfc::to_string(out.status) + ", " + svfc::app::to_string(out.mode) + ")";

    FUZZ_CHECK(rx.size() == out.frames_sent && node_.sent_count() == rx.size(), at + ": frames on the bus");
    unsigned actuator = 0, keepalive = 0, status = 0;
    for (std::size_t j = 0; j < rx.size(); ++j) {
      const CanFrame& f = rx[j];
      const CanFrame& s = node_.sent_frames()[j];
      FUZZ_CHECK(s.id == f.id && s.len == f.len && s.data == f.data, at + ": sent_frames() is not what was sent");
      if (can::is_command_id(f.id)) {
        // ACT_CMD, or (the predicted hold) ACT_CRV, whose start u0 is the command of this step.
        can::ActuatorCommand cmd;
        std::uint8_t c = 0;
        Status ds = Status::ok;
        if (can::is_curve_id(f.id)) {
          can::ActuatorCurve cv;
          ds = can::decode(f, cv, c);
          FUZZ_CHECK(fc_.controller.command_hold == svfc::core::CommandHold::predicted,
                     at + ": an ACT_CRV frame without the predicted hold");
          cmd = can::ActuatorCommand{cv.index, cv.deflection_rad, cv.keepalive};
        } else {
          ds = can::decode(f, cmd, c);
          FUZZ_CHECK(fc_.controller.command_hold != svfc::core::CommandHold::predicted,
                     at + ": an ACT_CMD frame under the predicted hold");
        }
        FUZZ_CHECK(ds == Status::ok, at + ": a command frame fails the codec's decode: " + svfc::to_string(ds));
        const double travel = fc_.controller.limits.travel_rad[cmd.index];
        FUZZ_CHECK(std::abs(cmd.deflection_rad) <= travel + 0.5 * can::kDeflectionLsbRad + 1e-12,
                   at + ": actuator " + std::to_string(cmd.index) + " commanded " +
                       cfg::format_number(cmd.deflection_rad) + " rad, travel " + cfg::format_number(travel));
        FUZZ_CHECK(!act_seen_[cmd.index] || c == ((act_ctr_[cmd.index] + 1U) & 0x0FU),
                   at + ": actuator alive counter not +1");
        act_seen_[cmd.index] = true;
        act_ctr_[cmd.index] = c;
        delivered_rad_[cmd.index] = cmd.deflection_rad;
        ++actuator;
        if (cmd.keepalive) ++keepalive;
      } else if (f.id == can::kFirmwareStatusId) {
        can::FirmwareStatus st;
        std::uint8_t c = 0;
        const Status ds = can::decode(f, st, c);
        FUZZ_CHECK(ds == Status::ok, at + ": FC_STATUS fails the codec's decode: " + svfc::to_string(ds));
        FUZZ_CHECK(!status_seen_ || c == ((status_ctr_ + 1U) & 0x0FU), at + ": status alive counter not +1");
        status_seen_ = true;
        status_ctr_ = c;
        const std::uint32_t total = node_.counters().rejects.total();
        FUZZ_CHECK(st.last_status == out.status, at + ": FC_STATUS status");
        FUZZ_CHECK(((st.mode & can::kModeNodeMask) >> can::kModeNodeShift) == static_cast<unsigned>(out.mode),
                   at + ": FC_STATUS mode");
        FUZZ_CHECK(((st.mode & can::kModeTriggerEnabled) != 0) == fc_.controller.trigger_enabled, at + ": trigger bit");
        FUZZ_CHECK(((st.mode & can::kModeSampleStale) != 0) == (out.status == Status::sample_stale),
                   at + ": stale bit");
        FUZZ_CHECK(((st.mode & can::kModeHolding) != 0) ==
                       (out.status != Status::ok && out.mode != svfc::app::Mode::coasting),
                   at + ": holding bit");
        FUZZ_CHECK(st.rx_rejected == (total > 0xFFFFU ? 0xFFFFU : total), at + ": FC_STATUS rejected frames");
        FUZZ_CHECK(st.events == (node_.counters().events & 0xFFFFU), at + ": FC_STATUS events");
        FUZZ_CHECK(((st.mode & can::kModeIntrusion) != 0) == model_.intrusion, at + ": intrusion bit");
        FUZZ_CHECK(st.failed_actuator == can::failed_actuator_code(node_.actuator_failures().failed),
                   at + ": FC_STATUS ActuatorFailed");
        ++status;
      } else {
        FUZZ_CHECK(false, at + ": the node sent a frame of ID " + std::to_string(f.id));
      }
    }
    FUZZ_CHECK(actuator == out.actuator_frames && (status != 0) == out.status_frame && status <= 1,
               at + ": the outcome does not count the frames sent");
    FUZZ_CHECK(out.keepalive == (keepalive != 0) || (out.keepalive && !tx_ok), at + ": keepalive flag");
    FUZZ_CHECK(!out.event || out.status == Status::ok || out.mode == svfc::app::Mode::coasting,
               at + ": an event on a refused sample");
    if (out.mode == svfc::app::Mode::coasting) {
      FUZZ_CHECK(nc_.coast_steps != 0 && out.status == Status::sample_stale, at + ": coasting while it is off");
    }
    FUZZ_CHECK(out.mode == node_.mode(), at + ": mode");
    // Failed actuators stay failed, only an actuator that has reported can fail, and the controller flies
    // without exactly those; without the detection none fails.
    const std::uint8_t failed = node_.actuator_failures().failed;
    FUZZ_CHECK((failed & failed_before_) == failed_before_, at + ": a failed actuator came back");
    FUZZ_CHECK((failed & ~model_.reported) == 0, at + ": an actuator failed that never reported");
    FUZZ_CHECK(failed == node_.controller().failed_actuators(), at + ": the controller flies another set");
    FUZZ_CHECK(nc_.fault.steps != 0 || failed == 0, at + ": a failure with the detection off");
    failed_before_ = failed;
    if (out.status == Status::failsafe) FUZZ_CHECK(out.mode == svfc::app::Mode::failsafe, at);
    if (out.mode == svfc::app::Mode::failsafe && out.status != Status::failsafe) {
      FUZZ_CHECK(actuator == 0, at + ": commands in failsafe (after the safe command)");
    }
    if (!tx_ok) FUZZ_CHECK(rx.empty(), at + ": frames sent although the bus takes none");
    // The held command is repeated after keepalive_steps of silence (outside failsafe).
    if (tx_ok && commanded_ && out.mode != svfc::app::Mode::failsafe && k_ - last_command_k_ >= nc_.keepalive_steps) {
      FUZZ_CHECK(actuator == can::kActuatorCount, at + ": silent for keepalive_steps or longer");
    }
    if (actuator != 0) {
      commanded_ = true;
      last_command_k_ = k_;
    }
    // A frame that did not leave is retried at the next step: after a step on a bus that took every frame
    // (outside failsafe), each actuator that has ever been reached holds the node's held command.
    if (tx_ok && out.mode != svfc::app::Mode::failsafe) {
      for (std::size_t i = 0; i < can::kActuatorCount; ++i) {
        const double held = static_cast<double>(node_.held_command_rad()(static_cast<Eigen::Index>(i)));
        FUZZ_CHECK(!act_seen_[i] || std::abs(delivered_rad_[i] - held) <= 0.5 * can::kDeflectionLsbRad + 1e-12,
                   at + ": actuator " + std::to_string(i) + " holds " + cfg::format_number(delivered_rad_[i]) +
                       " rad, the node " + cfg::format_number(held));
      }
    }
    // FC_STATUS on its period (the node's grid of status_steps).
    // Between periods, the first intrusion after a status frame without one raises a status frame at once.
    const bool raise = ((model_.intrusion && !intrusion_reported_) ||
                        node_.actuator_failures().failed != failed_at_status_ || out.mode != status_mode_) &&
                       status_due_seen_;
    const bool due = !status_due_seen_ || k_ - status_grid_k_ >= nc_.status_steps;
    if (due) {
      status_due_seen_ = true;
      status_grid_k_ = k_ - k_ % nc_.status_steps;
    }
    FUZZ_CHECK((status != 0) == ((due || raise) && tx_ok), at + ": status frame off its period");
    failed_at_status_ = node_.actuator_failures().failed;
    if (status != 0) {
      intrusion_reported_ = model_.intrusion;
      model_.intrusion = false;
      status_mode_ = out.mode;
    }

    actuator_total_ += actuator;
    keepalive_total_ += keepalive;
    status_total_ += status;
    tx_failures_ += out.tx_failures;
    const svfc::app::NodeCounters& c = node_.counters();
    FUZZ_CHECK(c.steps == steps_, "steps counter");
    FUZZ_CHECK(c.actuator_frames + c.keepalive_frames == actuator_total_ && c.keepalive_frames == keepalive_total_,
               at + ": actuator frame counters");
    FUZZ_CHECK(c.status_frames == status_total_, at + ": status frame counter");
    FUZZ_CHECK(c.tx_failures == tx_failures_, at + ": tx failure counter");
    FUZZ_CHECK(c.events <= c.steps && c.stale_steps + c.held_steps <= c.steps, at + ": step counters");
    compare("step");

    if ((d & 0x20U) != 0) {  // time moves on (transmit deadlines are judged by the medium's clock)
      now_us_ += 1U + in_.u16();
      medium_.set_time_us(now_us_);
    }
  }

  Input& in_;
  const cfg::FirmwareConfig& fc_;
  const svfc::app::NodeConfig nc_;
  svfc::hal::InProcessMedium medium_;
  svfc::hal::InProcessBus* fw_;
  svfc::hal::InProcessBus* sim_;
  svfc::app::ControlNode<T> node_;
  Model model_;
  bool model_fresh_ = false;

  std::uint64_t now_us_ = 1'000'000;
  bool bus_off_ = false;
  std::uint8_t counter_ = 0;
  std::uint8_t fb_ctr_[can::kActuatorCount]{};
  std::uint8_t fd_ctr_ = 0;  // SENS_SAMPLE_FD's alive counter (mod 16 in the frame)
  std::uint16_t seq_ = 0;
  std::uint64_t k_ = 0;
  bool started_ = false;
  std::uint64_t steps_ = 0;

  bool act_seen_[can::kActuatorCount]{};
  std::uint8_t act_ctr_[can::kActuatorCount]{};
  double delivered_rad_[can::kActuatorCount]{};  ///< The last command each actuator got over the bus.
  svfc::app::Mode status_mode_ = svfc::app::Mode::normal;  ///< The mode of the last FC_STATUS on the bus.
  bool status_seen_ = false;
  std::uint8_t status_ctr_ = 0;
  std::uint8_t failed_before_ = 0;     ///< The failed actuators after the last step.
  std::uint8_t failed_at_status_ = 0;  ///< The failed actuators at the last status decision.
  bool commanded_ = false;
  std::uint64_t last_command_k_ = 0;
  bool status_due_seen_ = false;
  bool intrusion_reported_ = false;
  std::uint64_t status_grid_k_ = 0;
  std::uint64_t actuator_total_ = 0, keepalive_total_ = 0, status_total_ = 0, tx_failures_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const bool use_float = (in.u8() & 1U) != 0;
  cfg::FirmwareConfig fc{};
  if (!configure(in, fc)) return 0;  // a configuration svfc refuses (the config targets fuzz those)
  // The medium's receive queues are large (kInProcessQueueDepth frames per endpoint): on the heap.
  if (use_float) {
    std::make_unique<Run<float>>(in, fc)->run();
  } else {
    std::make_unique<Run<double>>(in, fc)->run();
  }
  return 0;
}
