// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the authenticated frame path (hal/can/secured.hpp), both ends. The input picks the bus format
// (classic or CAN FD), then a sequence of operations: genuine commands (firmware -> nodes), genuine position
// reports and samples (nodes -> firmware), arbitrary frames into either end, bit-flipped and replayed genuine
// frames, lost genuine frames, and sync exchanges. Invariants:
//   every accept()   returns ok or one frame rejection of the vocabulary, and the link's rejection count
//                    grows by exactly one for each rejection and not otherwise; at most three frames come
//                    back; a frame that comes back on a secured ID is a plain codec frame (ACT_* 5 bytes with
//                    their CRC-8 correct, the FD sample 20 bytes, the classic sample frames 8 bytes) of the ID
//                    it arrived on (SENS_AUTH releases exactly 0x110, 0x111, 0x112 in order);
//   genuine frames   a genuine command, report or sample reaches the other end exactly as the codec wrote it,
//                    unless a foreign frame verified by chance since the last sync (a MAC collision, 2^-24 for
//                    a command: then that data ID is exempt until the next sync exchange), or the sender has
//                    used up the receiver's window with lost frames since its last accepted one; answers to
//                    (forged) sync requests consume no freshness, so they never count;
//   default-deny     the firmware never hands on a sample frame of the other bus format (the classic ones
//                    and SENS_AUTH on CAN FD, SENS_SAMPLE_FD on classic CAN);
//   sync             after an exchange both ends are synchronised;
//   no crash, no sanitizer report, no unbounded work.
#include <array>
#include <cstdio>
#include <deque>
#include <string>

#include "fuzz_support.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/secoc/cmac.hpp"

namespace {

namespace can = svfc::hal::can;
using svfc::Status;
using svfc::fuzz::Input;
using svfc::hal::CanFrame;

constexpr svfc::hal::secoc::Key kKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                                        0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};

std::string frame_text(const CanFrame& f) {
  char buf[256];
  int n = std::snprintf(buf, sizeof buf, "id 0x%X%s%s len %u:", static_cast<unsigned>(f.id), f.extended ? "x" : "",
                        f.fd ? " fd" : "", static_cast<unsigned>(f.len));
  for (std::size_t i = 0; i < f.len && i < f.data.size() && n > 0 && n < 240; ++i)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), " %02X", f.data[i]);
  return buf;
}

class Run {
 public:
  explicit Run(bool fd)
      : fd_(fd),
        fw_(fw_cmac_, can::SecureLinkConfig{can::LinkRole::firmware, fd, 3, 100000}),
        nodes_(node_cmac_, can::SecureLinkConfig{can::LinkRole::nodes, fd, 4, 100000}) {
    FUZZ_CHECK(fw_cmac_.set_key(kKey) == Status::ok, "key");
    FUZZ_CHECK(node_cmac_.set_key(kKey) == Status::ok, "key");
    sync();
  }

  void run(Input& in) {
    constexpr unsigned kMaxOps = 3000;
    for (unsigned ops = 0; !in.empty() && ops < kMaxOps; ++ops) {
      switch (in.u8() % 9U) {
        case 0:
        case 1:
          genuine_command(in, true);
          break;
        case 2:
          genuine_report(in);
          break;
        case 3:
          genuine_sample(in);
          break;
        case 4:
          foreign(in, fw_);
          break;
        case 5:
          foreign(in, nodes_);
          break;
        case 6:
          flipped_or_replayed(in);
          break;
        case 7:
          genuine_command(in, false);  // lost on the bus
          break;
        default:
          sync();
          break;
      }
    }
  }

 private:
  /// accept() with the counting invariant; returns its status.
  Status take(can::SecureLink& l, const CanFrame& f, can::SecureLink::Delivery& d) {
    const std::uint32_t before = l.counters().rejects.total();
    const Status s = l.accept(f, d);
    const std::uint32_t after = l.counters().rejects.total();
    if (s == Status::ok) {
      FUZZ_CHECK(after == before, "ok counted as a rejection: " + frame_text(f));
    } else {
      FUZZ_CHECK(svfc::is_frame_rejection(s), std::string("not a frame rejection: ") + svfc::to_string(s));
      FUZZ_CHECK(after == before + 1, std::string(svfc::to_string(s)) + " counted " + std::to_string(after - before) +
                                          " times: " + frame_text(f));
      FUZZ_CHECK(d.n == 0, "a rejected frame delivered something");
    }
    FUZZ_CHECK(d.n <= 3, "more than three frames");
    for (std::size_t i = 0; i < d.n; ++i) check_plain(f, d, i, &l == &nodes_);
    (void)l.take_outbox(outbox_.data(), outbox_.size());  // answers go nowhere unless sync() carries them
    return s;
  }

  /// A delivered frame: a verified one is the plain codec frame of its ID; anything else passes unchanged.
  void check_plain(const CanFrame& in, const can::SecureLink::Delivery& d, std::size_t i, bool at_nodes) {
    const CanFrame& g = d.frames[i];
    const bool verified_here = !in.extended && !in.error &&
                               (at_nodes ? can::is_actuator_id(in.id)
                                         : can::is_feedback_id(in.id) ||
                                               (fd_ ? in.id == can::kSensorSampleFdId : in.id == can::kSensorAuthId));
    const bool other_format =
        !in.extended && !in.error &&
        (fd_ ? (in.id >= can::kSensorAttitudeId && in.id <= can::kSensorPsiVelocityId) || in.id == can::kSensorAuthId
             : in.id == can::kSensorSampleFdId);
    FUZZ_CHECK(at_nodes || !other_format, "the other format's sample frame was handed on: " + frame_text(in));
    if (!verified_here) {
      FUZZ_CHECK(d.n == 1 && g.id == in.id && g.len == in.len && g.data == in.data && g.fd == in.fd,
                 "a frame this end does not verify was changed: " + frame_text(in) + " -> " + frame_text(g));
      return;
    }
    if (in.id == can::kSensorAuthId) {
      FUZZ_CHECK(d.n == 3 && g.id == can::kSensorAttitudeId + i && g.len == can::kSensorLen,
                 "SENS_AUTH released something else: " + frame_text(g));
      return;
    }
    FUZZ_CHECK(d.n == 1 && g.id == in.id, "a verified frame changed its ID: " + frame_text(g));
    if (in.id == can::kSensorSampleFdId) {
      FUZZ_CHECK(g.len == can::kSensorSampleFdLen && g.fd, "the FD sample is not 20 bytes: " + frame_text(g));
    } else {
      FUZZ_CHECK(g.len == can::kActuatorLen && g.data[0] == can::frame_crc(g), "not the codec frame: " + frame_text(g));
    }
  }

  void sync() {
    CanFrame req[can::SecureLink::kMaxChannels];
    for (int round = 0; round < 2; ++round) {
      for (can::SecureLink* from : {&fw_, &nodes_}) {
        can::SecureLink& to = from == &fw_ ? nodes_ : fw_;
        const std::size_t n = from->sync_requests(now_us_, req, can::SecureLink::kMaxChannels);
        for (std::size_t i = 0; i < n; ++i) {
          can::SecureLink::Delivery d;
          (void)to.accept(req[i], d);
          CanFrame out[can::SecureLink::kOutboxFrames];
          const std::size_t m = to.take_outbox(out, can::SecureLink::kOutboxFrames);
          const std::uint64_t syncs = from->counters().syncs_accepted;
          for (std::size_t j = 0; j < m; ++j) (void)from->accept(out[j], d);
          if (from->counters().syncs_accepted != syncs) {  // this data ID's receiver has the sender's freshness
            const unsigned bit = bit_of(req[i].id & svfc::hal::kMaxStandardId);
            collided_ &= ~(1U << bit);
            gap_[bit] = 0;
          }
        }
      }
      now_us_ += 200000;  // past the retry time
    }
    // Only receivers that asked were synchronised (after kResyncAfterRejections rejections in a row, or
    // never synchronised): every end is synchronised now, and the others keep their state.
    FUZZ_CHECK(fw_.synchronised() && nodes_.synchronised(), "a sync exchange left an end unsynchronised");
  }

  /// The bit of a data ID in collided_ / gap_ (commands 0-4, reports 5-9, the sample 10).
  static unsigned bit_of(std::uint32_t data_id) {
    if (can::is_actuator_id(data_id)) return data_id - can::kActuatorBaseId;
    if (can::is_feedback_id(data_id)) return 5U + data_id - can::kFeedbackBaseId;
    return 10U;
  }
  void consumed(std::uint32_t data_id) { ++gap_[bit_of(data_id)]; }

  void genuine_command(Input& in, bool delivered) {
    const auto i = static_cast<std::uint8_t>(in.u8() % can::kActuatorCount);
    CanFrame plain;
    if (can::encode(can::ActuatorCommand{i, static_cast<double>(in.i16()) * 1e-5, in.flag()}, ctr_[i]++ & 0xFU,
                    plain) != Status::ok)
      return;
    CanFrame wire = plain, auth;
    bool has_auth = false;
    FUZZ_CHECK(fw_.protect(wire, auth, has_auth) == Status::ok && !has_auth && wire.len == 8, frame_text(wire));
    remember(wire);
    if (!delivered) {
      consumed(wire.id);
      return;
    }
    expect_delivered(nodes_, wire, {plain}, i);
  }

  void genuine_report(Input& in) {
    const auto i = static_cast<std::uint8_t>(in.u8() % can::kActuatorCount);
    CanFrame plain;
    if (can::encode(can::ActuatorFeedback{i, static_cast<double>(in.i16()) * 1e-5, in.flag(), in.flag()},
                    fb_ctr_[i]++ & 0xFU, plain) != Status::ok)
      return;
    CanFrame wire = plain, auth;
    bool has_auth = false;
    FUZZ_CHECK(nodes_.protect(wire, auth, has_auth) == Status::ok && !has_auth && wire.len == 8, frame_text(wire));
    remember(wire);
    expect_delivered(fw_, wire, {plain}, 5U + i);
  }

  void genuine_sample(Input& in) {
    can::SensorSampleFd m{};
    m.attitude = {static_cast<double>(in.i16()) * 1e-4, static_cast<double>(in.i16()) * 1e-4, in.u8(), false};
    m.rates = {static_cast<double>(in.i16()) * 1e-3, 0.0, 0.0, false};
    m.velocity = {static_cast<double>(in.i16()) * 1e-4, 0.5, -0.5, false};
    const std::uint8_t c = sample_ctr_++ & 0xFU;
    if (fd_) {
      CanFrame plain;
      FUZZ_CHECK(can::encode(m, c, plain) == Status::ok, "encode");
      CanFrame wire = plain, auth;
      bool has_auth = false;
      FUZZ_CHECK(nodes_.protect(wire, auth, has_auth) == Status::ok && wire.len == 32, frame_text(wire));
      remember(wire);
      expect_delivered(fw_, wire, {plain}, 10U);
      return;
    }
    std::array<CanFrame, 3> plain{};
    FUZZ_CHECK(can::encode(m.attitude, c, plain[0]) == Status::ok && can::encode(m.rates, c, plain[1]) == Status::ok &&
                   can::encode(m.velocity, c, plain[2]) == Status::ok,
               "encode");
    CanFrame auth;
    bool has_auth = false;
    for (std::size_t k = 0; k < 3; ++k) {
      CanFrame wire = plain[k];
      FUZZ_CHECK(nodes_.protect(wire, auth, has_auth) == Status::ok && wire.data == plain[k].data, frame_text(wire));
      FUZZ_CHECK(has_auth == (k == 2), "SENS_AUTH after the third frame only");
      remember(wire);
      can::SecureLink::Delivery d;
      FUZZ_CHECK(take(fw_, wire, d) == Status::ok && d.n == 0, "a sample frame was not held");
    }
    remember(auth);
    expect_delivered(fw_, auth, {plain[0], plain[1], plain[2]}, 10U);
  }

  void expect_delivered(can::SecureLink& to, const CanFrame& wire, std::initializer_list<CanFrame> want, unsigned bit) {
    can::SecureLink::Delivery d;
    const Status s = take(to, wire, d);
    const std::uint64_t window =
        bit == 10U ? (fd_ ? can::kSensorSampleFdProfile : svfc::hal::secoc::kSensorSampleProfile).window
                   : can::kCommandProfile.window;
    const bool exempt = (collided_ & (1U << bit)) != 0 || gap_[bit] + 1 > window;
    if (s == Status::ok) gap_[bit] = 0;
    if (exempt) return;  // a chance collision, or the window used up: nothing to expect
    FUZZ_CHECK(s == Status::ok,
               std::string("a genuine frame was refused: ") + svfc::to_string(s) + " " + frame_text(wire));
    FUZZ_CHECK(d.n == want.size(), "a genuine frame delivered " + std::to_string(d.n));
    std::size_t k = 0;
    for (const CanFrame& w : want) {
      FUZZ_CHECK(d.frames[k].len == w.len && d.frames[k].data == w.data,
                 "delivered " + frame_text(d.frames[k]) + " for " + frame_text(w));
      ++k;
    }
  }

  void foreign(Input& in, can::SecureLink& to) {
    const CanFrame f = svfc::fuzz::frame_from(in, true);
    can::SecureLink::Delivery d;
    if (take(to, f, d) == Status::ok && d.n > 0) note_collision(f, &to == &nodes_);
  }

  void flipped_or_replayed(Input& in) {
    if (history_.empty()) return;
    CanFrame f = history_[in.u8() % history_.size()];
    if (in.flag() && f.len > 0) {
      const unsigned bit = in.u8() % (8U * f.len);
      f.data[bit / 8U] = static_cast<std::uint8_t>(f.data[bit / 8U] ^ (1U << (bit % 8U)));
    }
    can::SecureLink& to = can::is_actuator_id(f.id) ? nodes_ : fw_;
    can::SecureLink::Delivery d;
    if (take(to, f, d) == Status::ok && d.n > 0) note_collision(f, &to == &nodes_);
  }

  /// A foreign (or altered, or replayed) frame got through on a secured data ID: that ID's window may now be
  /// ahead of its sender (or behind a lost genuine frame), so its genuine frames are exempt until a sync.
  void note_collision(const CanFrame& f, bool at_nodes) {
    if (f.extended || f.error) return;
    if (at_nodes && can::is_actuator_id(f.id)) collided_ |= 1U << (f.id - can::kActuatorBaseId);
    if (!at_nodes && can::is_feedback_id(f.id)) collided_ |= 1U << (5U + f.id - can::kFeedbackBaseId);
    if (!at_nodes && (f.id == can::kSensorAuthId || f.id == can::kSensorSampleFdId)) collided_ |= 1U << 10U;
  }

  void remember(const CanFrame& f) {
    history_.push_back(f);
    if (history_.size() > 64) history_.pop_front();
  }

  bool fd_;
  svfc::hal::secoc::PortableCmac fw_cmac_, node_cmac_;
  can::SecureLink fw_, nodes_;
  std::array<CanFrame, can::SecureLink::kOutboxFrames> outbox_{};
  std::deque<CanFrame> history_;
  std::array<std::uint8_t, 5> ctr_{}, fb_ctr_{};
  std::uint8_t sample_ctr_ = 0;
  std::uint64_t now_us_ = 0;
  unsigned collided_ = 0;                ///< Bits 0-4 commands, 5-9 reports, 10 the sample.
  std::array<std::uint64_t, 11> gap_{};  ///< Freshness values each sender used since its receiver's last.
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  Run run(in.flag());
  run.run(in);
  return 0;
}
