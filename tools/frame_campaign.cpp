// SPDX-License-Identifier: BSD-3-Clause
// svfc_frame_campaign: how many foreign frames does the bus's own protection let through? The firmware's
// ControlNode and the emulated actuator nodes run a genuine closed exchange (a sensor sample every step, the
// node's commands to the actuator nodes), and between the steps each receiver is handed foreign frames of
// one class:
//   random      any 11-bit ID, any DLC 0-8, random payload (noise, a misconfigured node)
//   on-id       a protocol ID (commands, reports, sensor frames) with its exact DLC, random payload (the
//               worst random case: only the CRC-8, the counter, the flags and the value checks remain)
//   crc-valid   as on-id, with a correct CRC-8 (a deliberate forger: the E2E CRC is public, not a secret)
//   replay      a genuine frame recorded 1-1000 steps earlier, re-sent unchanged
// A frame is "accepted" when the receiver took it as genuine: ControlNode counted no rejection for a frame
// it listens to (sensor frames, position reports); an actuator node applied or refreshed its command. After
// an accepted foreign frame the genuine stream is desynchronised (its next counter repeats): that is counted
// as the genuine frames rejected afterwards. The actuator nodes' accept limit is the flyable travel
// (0.349 rad cavitator, 0.436 rad fins), as the runners set it.
// With --auth the same exchange runs with authenticated frames (hal/can/secured.hpp: the firmware's node
// behind a SecuredBus, the nodes' end a SecureLink, after the start-up handshake), and the forger aims at the
// secured layouts (8-byte commands and reports, the three sensor frames and SENS_AUTH 0x114); "crc-valid"
// then means a correct CRC-8 over the plain command in the secured frame's bytes 1-4 (what a forger who knows
// the codec but not the key can do). A frame counts as accepted when it reached the node's logic as genuine.
// The key is a fixed test key (the campaign measures the protocol, not key handling).
// Usage: svfc_frame_campaign [--frames N] [--per-step K] [--seed S] [--auth]   (N per class, default 10^7)
// Prints a Markdown table (docs/reliability.md); progress with rate and time left on stderr when a terminal.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <iterator>
#include <memory>
#include <string>

#include "svfc/app/control_node.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/secoc/cmac.hpp"
#include "svfc/hal/inprocess_bus.hpp"
#include "svsim/nodes/nodes.hpp"

namespace {

namespace can = svfc::hal::can;
using svfc::Status;
using svfc::hal::CanFrame;

/// SplitMix64: the same stream on every platform.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
  }
  std::uint32_t below(std::uint32_t n) { return static_cast<std::uint32_t>(next() % n); }
};

enum class Kind { random, on_id, crc_valid, replay };
constexpr const char* kKindNames[] = {"random", "on-id", "crc-valid", "replay"};
constexpr const char* kKindText[] = {"any ID, DLC 0-8, random payload", "protocol ID, exact DLC, random payload",
                                     "protocol ID, exact DLC, random payload, correct CRC-8",
                                     "a genuine frame 1-1000 steps old, re-sent"};

struct Result {
  std::uint64_t frames = 0, to_firmware = 0, to_nodes = 0;  ///< Offered; of those, on IDs each side listens to.
  std::uint64_t fw_accepted = 0, nodes_accepted = 0;
  std::uint64_t genuine_rejected_fw = 0, genuine_rejected_nodes = 0;  ///< Collateral: desynchronised streams.
  std::uint64_t genuine_samples = 0, genuine_commands = 0;            ///< Genuine traffic taken (it must keep flowing).
  /// With --auth: forged frames whose MAC verified (whatever the node then made of the payload): a 24-bit MAC
  /// lets one in 2^24 through, and such a frame moves the receiver's freshness ahead of the genuine sender.
  std::uint64_t fw_authenticated = 0, nodes_authenticated = 0;
};

/// The IDs a forger aims at, with their lengths: five commands, five reports, three sensor frames.
struct Target {
  std::uint32_t id;
  std::uint8_t len;
};
constexpr Target kTargets[] = {{0x0A0, 5}, {0x0A1, 5}, {0x0A2, 5}, {0x0A3, 5}, {0x0A4, 5}, {0x0B0, 5}, {0x0B1, 5},
                               {0x0B2, 5}, {0x0B3, 5}, {0x0B4, 5}, {0x110, 8}, {0x111, 8}, {0x112, 8}};
/// The same with authentication: the secured lengths, and the sample's authenticator.
constexpr Target kSecuredTargets[] = {{0x0A0, 8}, {0x0A1, 8}, {0x0A2, 8}, {0x0A3, 8}, {0x0A4, 8},
                                      {0x0B0, 8}, {0x0B1, 8}, {0x0B2, 8}, {0x0B3, 8}, {0x0B4, 8},
                                      {0x110, 8}, {0x111, 8}, {0x112, 8}, {0x114, 8}};
constexpr svfc::hal::secoc::Key kTestKey = {0x60, 0x3d, 0xeb, 0x10, 0x15, 0xca, 0x71, 0xbe,
                                            0x2b, 0x73, 0xae, 0xf0, 0x85, 0x7d, 0x77, 0x81};

/// The IDs the firmware consumes (with authentication also the sample's authenticator SENS_AUTH).
bool firmware_listens(const CanFrame& f, bool auth) {
  return !f.extended &&
         (f.id == can::kSensorAttitudeId || f.id == can::kSensorRatesId || f.id == can::kSensorPsiVelocityId ||
          f.id == can::kSensorSampleFdId || (auth && f.id == can::kSensorAuthId) || can::is_feedback_id(f.id));
}

class Campaign {
 public:
  Campaign(Kind kind, std::uint64_t seed, bool auth) : kind_(kind), rng_{seed}, auth_(auth) {
    svfc::core::ControllerConfig cfg{};
    cfg.limits.travel_rad = {0.349, 0.436, 0.436, 0.436, 0.436};
    if (auth_) {
      (void)fw_cmac_.set_key(kTestKey);
      (void)node_cmac_.set_key(kTestKey);
      fw_link_ = std::make_unique<can::SecureLink>(fw_cmac_, can::SecureLinkConfig{can::LinkRole::firmware, false, 1});
      node_link_ = std::make_unique<can::SecureLink>(node_cmac_, can::SecureLinkConfig{can::LinkRole::nodes, false, 2});
    }
    secured_ = std::make_unique<can::SecuredBus>(*fw_, fw_link_.get());
    node_ = std::make_unique<svfc::app::ControlNode<float>>(cfg, svfc::app::NodeConfig{}, *secured_);
    if (auth_) handshake();
    svsim::ActuatorNodeConfig nc;
    nodes_ = std::make_unique<svsim::ActuatorNodes>(svsim::with_travel_limits(nc, cfg.limits.travel_rad),
                                                    svsim::Vec5::Zero());
  }

  /// One control step of genuine traffic, then `foreign` frames of this campaign's class to both sides.
  void step(unsigned foreign, Result& r) {
    genuine_sample();
    const std::uint32_t fw_rej = node_->counters().rejects.total();
    if (node_->poll_bus()) {
      node_->stamp_sample(k_);
      ++r.genuine_samples;
    }
    r.genuine_rejected_fw += node_->counters().rejects.total() - fw_rej;
    if (auth_) (void)secured_->service();  // the firmware's sync requests, as svfc makes them each step
    (void)node_->step(k_);
    const double t = static_cast<double>(k_) * 1e-3;
    for (CanFrame f; sim_->receive(f) == Status::ok;) {
      if (auth_ && can::is_sync_frame(f)) {  // the sync protocol: answered at once, not a command
        can::SecureLink::Delivery d;
        (void)node_link_->accept(f, d);
        continue;
      }
      remember(f);
      std::size_t n = 0;
      const CanFrame* plain = to_nodes(f, n);
      if (plain == nullptr) {
        ++r.genuine_rejected_nodes;
        continue;
      }
      const svsim::ActuatorNodes::Outcome o = nodes_->handle(*plain, t);
      if (o == svsim::ActuatorNodes::Outcome::rejected) ++r.genuine_rejected_nodes;
      if (o == svsim::ActuatorNodes::Outcome::accepted || o == svsim::ActuatorNodes::Outcome::keepalive)
        ++r.genuine_commands;
    }
    nodes_->tick(t);
    if (auth_) {  // the nodes' sync requests and answers, as the runners send them each step
      CanFrame out[2 * can::SecureLink::kOutboxFrames];
      std::size_t n = node_link_->sync_requests(k_ * 1000U, out, can::SecureLink::kMaxChannels);
      n += node_link_->take_outbox(out + n, std::size(out) - n);
      for (std::size_t i = 0; i < n; ++i) (void)sim_->send(out[i]);
    }
    for (unsigned j = 0; j < foreign; ++j) {
      const CanFrame f = forge();
      ++r.frames;
      if (firmware_listens(f, auth_)) {
        ++r.to_firmware;
        const std::uint32_t before = node_->counters().rejects.total();
        if (!auth_) {
          (void)node_->on_frame(f);
          if (node_->counters().rejects.total() == before) ++r.fw_accepted;
        } else {
          // Through the firmware's link: accepted only if it hands the frame(s) on and the node takes them.
          can::SecureLink::Delivery d;
          if (fw_link_->accept(f, d) == Status::ok && d.n > 0) {
            if (can::is_feedback_id(f.id) || f.id == can::kSensorAuthId) ++r.fw_authenticated;
            for (std::size_t i = 0; i < d.n; ++i) (void)node_->on_frame(d.frames[i]);
            if (node_->counters().rejects.total() == before) ++r.fw_accepted;
          }
        }
      }
      if (can::is_actuator_id(f.id) && !f.extended) {
        ++r.to_nodes;
        std::size_t n = 0;
        const CanFrame* plain = to_nodes(f, n);
        if (auth_ && plain != nullptr) ++r.nodes_authenticated;
        const svsim::ActuatorNodes::Outcome o =
            plain != nullptr ? nodes_->handle(*plain, t) : svsim::ActuatorNodes::Outcome::rejected;
        if (o == svsim::ActuatorNodes::Outcome::accepted || o == svsim::ActuatorNodes::Outcome::keepalive)
          ++r.nodes_accepted;
      }
    }
    ++k_;
  }

 private:
  void genuine_sample() {
    const double x = 0.05 * std::sin(1e-3 * static_cast<double>(k_));
    CanFrame f;
    (void)can::encode(can::SensorAttitude{x, -0.5 * x, static_cast<std::uint8_t>(k_ & 0xFFU), false}, ctr_, f);
    send_genuine(f);
    (void)can::encode(can::SensorRates{0.05 * std::cos(1e-3 * static_cast<double>(k_)), 0.0, 0.0, false}, ctr_, f);
    send_genuine(f);
    (void)can::encode(can::SensorPsiVelocity{0.0, 0.0, 0.0, false}, ctr_, f);
    send_genuine(f);
    ctr_ = static_cast<std::uint8_t>((ctr_ + 1U) & 0x0FU);
  }
  void send_genuine(const CanFrame& f) {
    CanFrame wire = f, auth;
    bool has_auth = false;
    if (auth_) (void)node_link_->protect(wire, auth, has_auth);
    (void)sim_->send(wire);
    remember(wire);
    if (has_auth) {
      (void)sim_->send(auth);
      remember(auth);
    }
  }
  /// A frame for the actuator nodes, through their link with authentication: the plain frame, or null when
  /// the link refused it (or held it). `n` frames at the result.
  const CanFrame* to_nodes(const CanFrame& f, std::size_t& n) {
    if (!auth_) {
      delivery_.frames[0] = f;
      n = 1;
      return delivery_.frames.data();
    }
    if (node_link_->accept(f, delivery_) != Status::ok || delivery_.n == 0) return nullptr;
    n = delivery_.n;
    return delivery_.frames.data();
  }
  /// The start-up handshake of secured.hpp over the in-process bus.
  void handshake() {
    for (int round = 0; round < 4; ++round) {
      (void)secured_->service();
      CanFrame req[can::SecureLink::kMaxChannels];
      for (std::size_t i = 0, n = node_link_->sync_requests(0, req, std::size(req)); i < n; ++i)
        (void)sim_->send(req[i]);
      for (CanFrame f; sim_->receive(f) == Status::ok;) {
        can::SecureLink::Delivery d;
        (void)node_link_->accept(f, d);
      }
      CanFrame out[can::SecureLink::kOutboxFrames];
      for (std::size_t i = 0, n = node_link_->take_outbox(out, std::size(out)); i < n; ++i) (void)sim_->send(out[i]);
      for (CanFrame f; secured_->receive(f) == Status::ok;) {
      }
    }
    if (!(fw_link_->synchronised() && node_link_->synchronised())) {
      std::fprintf(stderr, "svfc_frame_campaign: the authentication handshake failed\n");
      std::exit(1);
    }
  }
  void remember(const CanFrame& f) {
    history_.push_back(f);
    if (history_.size() > 6000) history_.pop_front();  // about 1000 steps of traffic
  }

  CanFrame forge() {
    CanFrame f;
    switch (kind_) {
      case Kind::random:
        f.id = rng_.below(0x800);
        f.len = static_cast<std::uint8_t>(rng_.below(9));
        fill(f);
        break;
      case Kind::on_id:
      case Kind::crc_valid: {
        const Target& t = auth_ ? kSecuredTargets[rng_.below(sizeof kSecuredTargets / sizeof kSecuredTargets[0])]
                                : kTargets[rng_.below(sizeof kTargets / sizeof kTargets[0])];
        f.id = t.id;
        f.len = t.len;
        fill(f);
        if (kind_ == Kind::crc_valid) {
          if (auth_ && t.len == 8 && (can::is_actuator_id(t.id) || can::is_feedback_id(t.id))) {
            CanFrame plain = f;  // a correct CRC over the plain command, where the secured frame has its FV
            plain.len = can::kActuatorLen;
            f.data[0] = can::frame_crc(plain);
          } else {
            f.data[0] = can::frame_crc(f);
          }
        }
        break;
      }
      case Kind::replay:
        f = history_[rng_.below(static_cast<std::uint32_t>(history_.size()))];
        break;
    }
    return f;
  }
  void fill(CanFrame& f) {
    for (std::size_t i = 0; i < f.len; i += 8) {
      const std::uint64_t v = rng_.next();
      for (std::size_t b = 0; b < 8 && i + b < f.len; ++b) f.data[i + b] = static_cast<std::uint8_t>(v >> (8U * b));
    }
  }

  Kind kind_;
  Rng rng_;
  bool auth_;
  svfc::hal::InProcessMedium medium_;
  svfc::hal::InProcessBus* fw_ = medium_.attach();
  svfc::hal::InProcessBus* sim_ = medium_.attach();
  svfc::hal::secoc::HostCmac fw_cmac_, node_cmac_;
  std::unique_ptr<can::SecureLink> fw_link_, node_link_;
  std::unique_ptr<can::SecuredBus> secured_;
  can::SecureLink::Delivery delivery_;
  std::unique_ptr<svfc::app::ControlNode<float>> node_;
  std::unique_ptr<svsim::ActuatorNodes> nodes_;
  std::deque<CanFrame> history_;
  std::uint64_t k_ = 0;
  std::uint8_t ctr_ = 0;
};

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string rate(std::uint64_t n, std::uint64_t of) {
  if (of == 0) return "-";
  char buf[64];
  if (n == 0) std::snprintf(buf, sizeof buf, "0 (< %.1e)", 1.0 / static_cast<double>(of));
  else
    std::snprintf(buf, sizeof buf, "%llu (%.2e)", static_cast<unsigned long long>(n),
                  static_cast<double>(n) / static_cast<double>(of));
  return buf;
}

int usage(const char* why) {
  std::fprintf(stderr,
               "svfc_frame_campaign: %s\nusage: svfc_frame_campaign [--frames N] [--per-step K] [--seed S] [--auth]\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t frames = 10000000, seed = 2026;
  unsigned per_step = 10;
  bool auth = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--auth") {
      auth = true;
      continue;
    }
    if (i + 1 >= argc) return usage(("option " + a + " needs a value").c_str());
    char* end = nullptr;
    const unsigned long long v = std::strtoull(argv[++i], &end, 10);
    if (end == argv[i] || *end != '\0' || v == 0) return usage((a + ": expected a positive whole number").c_str());
    if (a == "--frames") frames = v;
    else if (a == "--per-step" && v <= 1000) per_step = static_cast<unsigned>(v);
    else if (a == "--seed") seed = v;
    else return usage(("unknown option or value out of range: " + a).c_str());
  }
  const bool tty = ::isatty(2) != 0;
  std::printf(
      "Foreign frames against the firmware (ControlNode) and the actuator nodes%s, %llu per class, %u per "
      "control step between genuine traffic, seed %llu (`svfc_frame_campaign --frames %llu --per-step %u "
      "--seed %llu%s`):\n\n",
      auth ? " with authenticated frames" : "", static_cast<unsigned long long>(frames), per_step,
      static_cast<unsigned long long>(seed), static_cast<unsigned long long>(frames), per_step,
      static_cast<unsigned long long>(seed), auth ? " --auth" : "");
  std::printf(
      "| class | frames | of which for the firmware | accepted by the firmware (rate) | of which for the actuator "
      "nodes | accepted by the actuator nodes (rate) | genuine frames rejected afterwards (firmware / nodes) | "
      "genuine samples / commands taken |%s\n",
      auth ? " MAC verified (firmware / nodes) |" : "");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|%s\n", auth ? "---:|" : "");
  for (int c = 0; c < 4; ++c) {
    Campaign camp(static_cast<Kind>(c), seed + static_cast<std::uint64_t>(c), auth);
    Result r;
    const double t0 = now_s();
    double shown = t0;
    while (r.frames < frames) {
      camp.step(static_cast<unsigned>(std::min<std::uint64_t>(per_step, frames - r.frames)), r);
      const double t = now_s();
      if (tty && t - shown > 0.5) {
        shown = t;
        const double done = static_cast<double>(r.frames) / static_cast<double>(frames);
        const double per_s = static_cast<double>(r.frames) / (t - t0);
        const int bar = static_cast<int>(30.0 * done);
        std::fprintf(stderr, "\r%-9s [%-30.*s] %5.1f %%  %.2e frames/s  %4.0f s left ", kKindNames[c], bar,
                     "##############################", 100.0 * done, per_s,
                     (static_cast<double>(frames - r.frames)) / per_s);
      }
    }
    if (tty) std::fprintf(stderr, "\r%-80s\r", "");
    std::printf("| %s: %s | %llu | %llu | %s | %llu | %s | %llu / %llu | %llu / %llu |", kKindNames[c], kKindText[c],
                static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.to_firmware),
                rate(r.fw_accepted, r.to_firmware).c_str(), static_cast<unsigned long long>(r.to_nodes),
                rate(r.nodes_accepted, r.to_nodes).c_str(), static_cast<unsigned long long>(r.genuine_rejected_fw),
                static_cast<unsigned long long>(r.genuine_rejected_nodes),
                static_cast<unsigned long long>(r.genuine_samples),
                static_cast<unsigned long long>(r.genuine_commands));
    if (auth) {
      std::printf(" %llu / %llu |", static_cast<unsigned long long>(r.fw_authenticated),
                  static_cast<unsigned long long>(r.nodes_authenticated));
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}
