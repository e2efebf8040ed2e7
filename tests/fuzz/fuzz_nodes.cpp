// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the simulator's emulated bus nodes (sim_host/nodes). The input picks the actuator nodes'
// accept limit, timeout and neutral position, then a sequence of operations: valid commands (any value the
// frame carries, in or out of sequence, keepalive or not, any actuator ID and its neighbours), arbitrary
// frames, bit-flipped valid commands, time steps, timeout ticks, and sensor-node samples of arbitrary finite
// states. Invariants:
//   ActuatorNodes::handle  not_for_us exactly for non-actuator IDs (but the nodes' own ACT_FB IDs, spoofed)
//     and error frames, changing nothing; a rejected frame changes nothing but one rejection counter, the
//     one the codec's status, the accept limit, the alive counter (a SequenceCheck per actuator) or a
//     frame on an own ID gives; an accepted command or keepalive is
//     the decoded value and counts once; every command in force is within the accept limit or neutral;
//   ActuatorNodes::tick    exactly the actuators silent for longer than the timeout go to neutral, each
//     counted once; any_neutral() says whether one is;
//   SensorNode::frames     three frames that decode with one alive counter (+1 per sample) and the sample
//     sequence number (+1 per sample), holding the state's quantised values (angles wrapped to (-pi, pi],
//     everything saturated at the frame's range and flagged), equal to last_decoded().
#include <algorithm>
#include <cmath>
#include <string>

#include "fuzz_support.hpp"
#include "svsim/nodes/nodes.hpp"

namespace {

namespace can = svfc::hal::can;
using svfc::Status;
using svfc::fuzz::Input;
using svfc::hal::CanFrame;
using svsim::ActuatorNodes;

const char* name(ActuatorNodes::Outcome o) {
  switch (o) {
    case ActuatorNodes::Outcome::not_for_us:
      return "not_for_us";
    case ActuatorNodes::Outcome::accepted:
      return "accepted";
    case ActuatorNodes::Outcome::keepalive:
      return "keepalive";
    case ActuatorNodes::Outcome::rejected:
      return "rejected";
  }
  return "?";
}

/// The quantised value of x as a sensor field of `width` bits carries it (nearest LSB, saturated at
/// +-(2^(width-1) - 1) LSB).
double quantised(double x, double lsb, unsigned width, bool& saturated) {
  const double r = std::nearbyint(x / lsb);
  const double max = static_cast<double>((1L << (width - 1U)) - 1L);
  if (r > max || r < -max) {
    saturated = true;
    return (r > 0 ? max : -max) * lsb;
  }
  return r * lsb;
}

class Run {
 public:
  Run(const svsim::ActuatorNodeConfig& cfg, const svsim::Vec5& neutral)
      : cfg_(cfg), neutral_(neutral), nodes_(cfg, neutral), command_(neutral) {}

  void run(Input& in) {
    constexpr unsigned kMaxOps = 4000;
    for (unsigned ops = 0; !in.empty() && ops < kMaxOps; ++ops) {
      switch (in.u8() % 8U) {
        case 0:
        case 1:
          handle(command(in));
          break;
        case 2:
          handle(svfc::fuzz::frame_from(in, true));
          break;
        case 3:
          handle(mutated(in));
          break;
        case 4:
          tick();
          break;
        case 5:
        case 6:
          t_ += 1e-5 * in.u16();
          break;
        default:
          sample(in);
          break;
      }
    }
  }

 private:
  CanFrame command(Input& in) {
    const std::uint8_t sel = in.u8();
    const unsigned index = (sel & 0x80U) != 0 ? sel % 8U : sel % 5U;  // 5-7: IDs past the actuators
    // Values of up to 16 of the frame's 24 bits (the codec refuses "not available" itself).
    const std::int16_t raw = in.i16();
    const double v = (sel & 0x40U) != 0
                         ? static_cast<double>(raw == can::kRawNotAvailable ? 0 : raw) * can::kDeflectionLsbRad
                         : static_cast<double>(static_cast<std::int8_t>(raw & 0xFF)) * 0.01;
    const bool keepalive = (sel & 0x20U) != 0;
    const std::uint8_t counter =
        (sel & 0x10U) != 0 ? in.u8() : static_cast<std::uint8_t>((next_[index % 5U]++) & 0x0FU);
    CanFrame f;
    if ((sel & 0x08U) != 0) {  // an ACT_CRV (the predicted hold's curve) of small points and any age
      const double mid = 1e-4 * static_cast<std::int8_t>(in.u8()), end = 1e-4 * static_cast<std::int8_t>(in.u8());
      const double u0 = std::clamp(v, -0.65, 0.65);
      FUZZ_CHECK(can::encode(can::ActuatorCurve{static_cast<std::uint8_t>(index % 5U), u0, mid, end,
                                                static_cast<std::uint8_t>(in.u8() % 64U), keepalive},
                             counter, f) == Status::ok,
                 "curve encode");
      if (index >= 5) {
        f.id = can::kCurveBaseId + index;
        f.data[0] = can::frame_crc(f);
      }
      return f;
    }
    FUZZ_CHECK(can::encode(can::ActuatorCommand{static_cast<std::uint8_t>(index % 5U), v, keepalive}, counter, f) ==
                   Status::ok,
               "command encode");
    if (index >= 5) {
      f.id = can::kActuatorBaseId + index;
      f.data[0] = can::frame_crc(f);
    }
    return f;
  }

  CanFrame mutated(Input& in) {
    CanFrame f = command(in);
    const unsigned flips = 1U + in.u8() % 3U;
    for (unsigned i = 0; i < flips; ++i) {
      const unsigned at = in.u8();
      f.data[(at >> 3U) % 4U] = static_cast<std::uint8_t>(f.data[(at >> 3U) % 4U] ^ (1U << (at & 7U)));
    }
    const std::uint8_t sel = in.u8();
    if ((sel & 0x1U) != 0) f.data[0] = can::frame_crc(f);
    if ((sel & 0x2U) != 0) f.len = static_cast<std::uint8_t>(sel >> 4U);
    if ((sel & 0x4U) != 0) f.extended = true;
    return f;
  }

  void handle(const CanFrame& f) {
    const svsim::ActuatorNodeCounters before = nodes_.counters();
    const ActuatorNodes::Outcome o = nodes_.handle(f, t_);
    const svsim::ActuatorNodeCounters& after = nodes_.counters();
    const std::string what = std::string(name(o)) + " for ID " + std::to_string(f.id) + " len " +
                             std::to_string(f.len) + " at t " + std::to_string(t_);

    ActuatorNodes::Outcome expected = ActuatorNodes::Outcome::not_for_us;
    Status reason = Status::ok;
    can::ActuatorCommand cmd;
    if (!f.error && !f.extended && can::is_feedback_id(f.id)) {
      expected = ActuatorNodes::Outcome::rejected;  // the nodes' own report IDs: a spoofer's frame
      reason = Status::spoofed;
    } else if (can::is_curve_id(f.id) && !f.error) {
      // The protocol's curve (hal/can/protocol.hpp): the quadratic through u0, u0 + mid at T/2, u0 + end at T.
      can::ActuatorCurve cv;
      std::uint8_t c = 0;
      reason = can::decode(f, cv, c);
      if (reason == Status::ok && std::abs(cv.deflection_rad) > cfg_.accept_limit_rad[cv.index])
        reason = Status::out_of_range;
      if (reason == Status::ok) reason = seq_[cv.index].check(c);
      if (reason == Status::ok) {
        seq_[cv.index].commit(c);
        expected = cv.keepalive ? ActuatorNodes::Outcome::keepalive : ActuatorNodes::Outcome::accepted;
        const double span = cfg_.curve_span_s;
        curve_[cv.index] = {true, cv.deflection_rad,
                            span > 0.0 ? (4.0 * cv.delta_mid_rad - cv.delta_end_rad) / span : 0.0,
                            span > 0.0 ? 2.0 * (cv.delta_end_rad - 2.0 * cv.delta_mid_rad) / (span * span) : 0.0,
                            t_ - static_cast<double>(cv.age_periods) * cfg_.curve_period_s};
        cmd = can::ActuatorCommand{cv.index, curve_at(cv.index), cv.keepalive};
      } else {
        expected = ActuatorNodes::Outcome::rejected;
      }
    } else if (can::is_actuator_id(f.id) && !f.error) {
      std::uint8_t c = 0;
      reason = can::decode(f, cmd, c);
      if (reason == Status::ok && std::abs(cmd.deflection_rad) > cfg_.accept_limit_rad[cmd.index])
        reason = Status::out_of_range;
      if (reason == Status::ok) reason = seq_[cmd.index].check(c);
      if (reason == Status::ok) {
        seq_[cmd.index].commit(c);
        curve_[cmd.index].on = false;
        expected = cmd.keepalive ? ActuatorNodes::Outcome::keepalive : ActuatorNodes::Outcome::accepted;
      } else {
        expected = ActuatorNodes::Outcome::rejected;
      }
    }
    FUZZ_CHECK(o == expected, what + ", expected " + name(expected) +
                                  (reason != Status::ok ? std::string(" (") + svfc::to_string(reason) + ")" : ""));
    svfc::RejectCounts rejects = before.rejects;
    std::uint64_t accepted = before.accepted, keepalives = before.keepalives;
    if (o == ActuatorNodes::Outcome::rejected) FUZZ_CHECK(rejects.add(reason), what);
    if (o == ActuatorNodes::Outcome::accepted) ++accepted;
    if (o == ActuatorNodes::Outcome::keepalive) ++keepalives;
    FUZZ_CHECK(after.rejects.count == rejects.count, what + ": rejection counters");
    FUZZ_CHECK(after.accepted == accepted && after.keepalives == keepalives && after.timeouts == before.timeouts,
               what + ": counters");
    if (o == ActuatorNodes::Outcome::accepted || o == ActuatorNodes::Outcome::keepalive) {
      command_(cmd.index) = cmd.deflection_rad;
      live_[cmd.index] = true;
      last_t_[cmd.index] = t_;
    }
    FUZZ_CHECK(nodes_.command_rad() == command_, what + ": the command in force");
    check_limits(what);
  }

  void check_limits(const std::string& what) {
    for (Eigen::Index i = 0; i < 5; ++i) {
      const double u = nodes_.command_rad()(i);
      FUZZ_CHECK(u == neutral_(i) || std::abs(u) <= cfg_.accept_limit_rad[static_cast<std::size_t>(i)],
                 what + ": actuator " + std::to_string(i) + " at " + std::to_string(u) + " beyond the accept limit");
    }
  }

  void tick() {
    const std::uint64_t before = nodes_.counters().timeouts;
    nodes_.tick(t_);
    std::uint64_t timeouts = before;
    bool any = false;
    for (std::size_t i = 0; i < 5; ++i) {
      if (live_[i] && t_ - last_t_[i] > cfg_.timeout_s + 1e-9) {
        live_[i] = false;
        command_(static_cast<Eigen::Index>(i)) = neutral_(static_cast<Eigen::Index>(i));
        curve_[i].on = false;
        ++timeouts;
      } else if (live_[i] && curve_[i].on) {
        command_(static_cast<Eigen::Index>(i)) = curve_at(i);
      }
      any = any || !live_[i];
    }
    const std::string what = "tick at " + std::to_string(t_);
    FUZZ_CHECK(nodes_.counters().timeouts == timeouts, what + ": timeouts");
    FUZZ_CHECK(nodes_.command_rad() == command_, what + ": the command in force");
    FUZZ_CHECK(nodes_.any_neutral() == any, what + ": any_neutral");
    check_limits(what);
  }

  void sample(Input& in) {
    svsim::State x = svsim::State::Zero();
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double v = in.value(i >= svsim::kPhi && i <= svsim::kPsi ? 1e-3 : 1e-2);
      x(i) = std::isfinite(v) ? v : 0.0;  // the plant stops before a state becomes non-finite
    }
    const std::uint16_t seq = sensor_.seq();
    const std::array<CanFrame, 3> f = sensor_.frames(x);
    FUZZ_CHECK(sensor_.seq() == static_cast<std::uint16_t>(seq + 1U), "sample sequence number not +1");
    can::SensorAttitude a;
    can::SensorRates r;
    can::SensorPsiVelocity v;
    std::uint8_t c[3] = {0, 0, 0};
    FUZZ_CHECK(f[0].id == can::kSensorAttitudeId && can::decode(f[0], a, c[0]) == Status::ok, "attitude frame");
    FUZZ_CHECK(f[1].id == can::kSensorRatesId && can::decode(f[1], r, c[1]) == Status::ok, "rates frame");
    FUZZ_CHECK(f[2].id == can::kSensorPsiVelocityId && can::decode(f[2], v, c[2]) == Status::ok, "psi/velocity");
    FUZZ_CHECK(c[0] == c[1] && c[1] == c[2], "the sample's frames carry different alive counters");
    FUZZ_CHECK(!sampled_ || c[0] == ((sensor_ctr_ + 1U) & 0x0FU), "sensor alive counter not +1");
    sampled_ = true;
    sensor_ctr_ = c[0];
    FUZZ_CHECK(a.sample_seq == (seq & 0xFFU), "sample_seq (mod 256)");
    bool sat[3] = {false, false, false};
    // Widths of protocol.hpp's table: angles 20 bits, rates 16, v and w 14; psi is in the third frame.
    const double want[8] = {quantised(std::remainder(x(svsim::kPhi), 2 * M_PI), can::kAttitudeLsbRad, 20, sat[0]),
                            quantised(std::remainder(x(svsim::kTheta), 2 * M_PI), can::kAttitudeLsbRad, 20, sat[0]),
                            quantised(std::remainder(x(svsim::kPsi), 2 * M_PI), can::kAttitudeLsbRad, 20, sat[2]),
                            quantised(x(svsim::kP), can::kRateLsbRadS, 16, sat[1]),
                            quantised(x(svsim::kQ), can::kRateLsbRadS, 16, sat[1]),
                            quantised(x(svsim::kR), can::kRateLsbRadS, 16, sat[1]),
                            quantised(x(svsim::kV), can::kVelocityLsbMS, 14, sat[2]),
                            quantised(x(svsim::kW), can::kVelocityLsbMS, 14, sat[2])};
    const double have[8] = {a.phi_rad, a.theta_rad, v.psi_rad, r.p_rad_s, r.q_rad_s, r.r_rad_s, v.v_m_s, v.w_m_s};
    for (std::size_t i = 0; i < 8; ++i) {
      FUZZ_CHECK(have[i] == want[i], "sensor value " + std::to_string(i) + ": " + std::to_string(have[i]) +
                                         ", the quantised state is " + std::to_string(want[i]));
    }
    FUZZ_CHECK(a.saturated == sat[0] && r.saturated == sat[1] && v.saturated == sat[2], "saturated flags");
    const svsim::SensorSample& d = sensor_.last_decoded();
    FUZZ_CHECK(d.attitude.phi_rad == a.phi_rad && d.attitude.theta_rad == a.theta_rad &&
                   d.velocity.psi_rad == v.psi_rad && d.attitude.saturated == a.saturated &&
                   d.rates.p_rad_s == r.p_rad_s && d.rates.q_rad_s == r.q_rad_s && d.rates.r_rad_s == r.r_rad_s &&
                   d.rates.saturated == r.saturated && d.velocity.v_m_s == v.v_m_s && d.velocity.w_m_s == v.w_m_s &&
                   d.attitude.sample_seq == a.sample_seq && d.velocity.saturated == v.saturated,
               "last_decoded() is not what the frames decode to");
  }

  svsim::ActuatorNodeConfig cfg_;
  svsim::Vec5 neutral_;
  ActuatorNodes nodes_;
  svsim::Vec5 command_;
  can::SequenceCheck seq_[5]{};
  bool live_[5]{};
  double last_t_[5]{};
  struct Curve {
    bool on = false;
    double u0 = 0.0, b = 0.0, c = 0.0, t0 = 0.0;
  };
  Curve curve_[5]{};
  /// The curve's value now: s from its start, at most the span, within the accept limit.
  double curve_at(std::size_t i) const {
    const Curve& k = curve_[i];
    const double s = std::clamp(t_ - k.t0, 0.0, cfg_.curve_span_s);
    return std::clamp(k.u0 + k.b * s + k.c * s * s, -cfg_.accept_limit_rad[i], cfg_.accept_limit_rad[i]);
  }
  std::uint8_t next_[5]{};
  double t_ = 0.0;
  svsim::SensorNode sensor_;
  bool sampled_ = false;
  std::uint8_t sensor_ctr_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  svsim::ActuatorNodeConfig cfg;
  const unsigned limit = in.u8();
  cfg.accept_limit_rad.fill(limit < 250 ? 0.01 + 0.01 * limit : limit < 253 ? 32.0 : 40.0);
  if ((limit & 1U) != 0) cfg.accept_limit_rad[1] = 0.436;  // per actuator: one fin at its travel
  cfg.timeout_s = 0.001 * (1U + in.u8());
  cfg = svsim::with_curves(cfg, 1e-3, 0.001 * (in.u8() % 64U));  // the predicted hold's span: 1 to 63 periods
  svsim::Vec5 neutral;
  for (Eigen::Index i = 0; i < 5; ++i) neutral(i) = 0.001 * static_cast<std::int8_t>(in.u8());
  Run(cfg, neutral).run(in);
  return 0;
}
