// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/runners/hil.hpp"

#include <poll.h>
#include <sys/resource.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <thread>

#include "firmware_process.hpp"
#include "plant_loop.hpp"
#include "svfc/app/lockstep.hpp"
#include "svfc/core/reference_generator.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/socketcan_bus.hpp"
#include "svfc/histogram.hpp"
#include "svsim/output/traffic.hpp"

namespace svsim {
namespace {

namespace can = svfc::hal::can;
using svfc::app::FrameTag;
using svfc::hal::CanFrame;

double wall_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }
std::uint64_t mono_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
          .count());
}

std::string default_firmware() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "svfc";
  std::string self(buf, static_cast<std::size_t>(n));
  const std::string dir = self.substr(0, self.rfind('/'));
  // svsim lives in build/<preset>/sim_host, svfc in build/<preset>/firmware/app.
  for (const std::string& c : {dir + "/svfc", dir + "/../firmware/app/svfc"}) {
    if (::access(c.c_str(), X_OK) == 0) return c;
  }
  return "svfc";
}

void open_bus(svfc::hal::SocketCanBus& bus, const std::string& ifname, bool can_fd) {
  int err = 0;
  const svfc::Status s = bus.open(ifname.c_str(), &err, svfc::hal::SocketCanOptions{.fd = can_fd});
  if (s == svfc::Status::ok) return;
  std::string hint;
  if (s == svfc::Status::interface_down) {
    hint = "; create it with `ip link add dev " + ifname + " type vcan && ip link set up " + ifname + "`";
  }
  if (s == svfc::Status::not_supported) hint = "; this kernel has no SocketCAN: run through scripts/vcan-vm.sh";
  if (can_fd && err == EPROTONOSUPPORT) hint = "; --can-fd needs the CAN FD MTU: `ip link set " + ifname + " mtu 72`";
  throw BusError("cannot open CAN interface '" + ifname + "': " + svfc::to_string(s) + " (" + std::strerror(err) + ")" +
                 hint);
}

std::string number_text(double x) { return svfc::config::format_number(x); }

/// One malformed frame of kind (n mod 6): wrong DLC, bad CRC, repeated counter, unknown ID, the raw "not
/// available" command, and a sensor frame with a bad CRC. Always invalid: a receiver that accepts one is wrong.
/// Frames one drain of the simulator's socket takes at most: twelve times what a real 1 Mbit/s bus carries
/// in a 1 ms period (about 21 data-less frames), well above the runs' own traffic with any injection.
constexpr std::size_t kDrainBudget = 256;

CanFrame malformed(long n, const CanFrame& last_actuator, const CanFrame& last_sensor) {
  CanFrame f;
  switch (n % 6) {
    case 0:  // wrong DLC on an actuator ID
      f = last_actuator;
      f.len = 3;
      break;
    case 1:  // bad CRC
      f = last_actuator;
      f.data[2] = static_cast<std::uint8_t>(f.data[2] ^ 0x5A);
      break;
    case 2:  // repeated alive counter: an exact copy of the last genuine command
      f = last_actuator;
      break;
    case 3:  // unknown ID
      f.id = 0x555;
      f.len = 8;
      break;
    case 4: {  // the raw "not available" value with a valid CRC
      f = last_actuator;
      f.data[2] = 0x00;  // -2^23 in the 24-bit deflection field
      f.data[3] = 0x00;
      f.data[4] = 0x80;
      f.data[0] = can::frame_crc(f);
      break;
    }
    default:  // a sensor frame with a bad CRC: the firmware must reject it
      f = last_sensor;
      f.data[3] = static_cast<std::uint8_t>(f.data[3] ^ 0x0F);
      break;
  }
  return f;
}

/// A multiset of frame tags still expected (named by the peer, or sent by our own foreign node).
class Expected {
 public:
  void add(const FrameTag& t) { tags_.push_back(t); }
  /// Remove one occurrence; true when it was there.
  bool take(const FrameTag& t) {
    const auto it = std::find(tags_.begin(), tags_.end(), t);
    if (it == tags_.end()) return false;
    tags_.erase(it);
    return true;
  }
  [[nodiscard]] std::size_t size() const { return tags_.size(); }
  void clear() { tags_.clear(); }
  [[nodiscard]] const std::deque<FrameTag>& tags() const { return tags_; }

 private:
  std::deque<FrameTag> tags_;
};

/// Frame accounting of a run, both directions; sent = received + lost (+ rejected, dropped below).
struct Accounting {
  std::uint64_t fw_sent = 0;         ///< Frames the firmware reported sending (lockstep acknowledgements).
  std::uint64_t fw_received = 0;     ///< Of those, received from the bus.
  std::uint64_t fw_lost_on_bus = 0;  ///< Named but not received within the grace time.
  std::uint64_t fw_late = 0;         ///< Received after their grace time (counted as lost, then found).
  std::uint64_t sensor_generated = 0, sensor_silenced = 0, sensor_sent = 0, sensor_tx_failures = 0;
  std::uint64_t feedback_sent = 0;
  std::uint64_t sensor_missing_at_firmware = 0;  ///< Frames a tick named that svfc never received.
  std::uint64_t foreign_sent = 0, foreign_received = 0, unknown_received = 0, malformed_sent = 0;
  std::uint64_t to_dead_nodes = 0;  ///< Frames for actuator nodes that had died (fault injection).
  std::uint64_t status_frames_received = 0;
  std::uint64_t status_frames_intrusion = 0;  ///< FC_STATUS frames with the intrusion flag set.
  int failed_actuator = 0;                    ///< The last FC_STATUS's ActuatorFailed code (protocol.hpp).
  double failed_actuator_first_s = -1.0;      ///< When an FC_STATUS first reported one (-1: never).
  std::uint64_t drain_budget_hits = 0;        ///< Drains that used their whole budget (a flood).
  std::uint64_t sync_sent = 0, sync_received = 0;  ///< Authentication: freshness-sync frames (both ways).
  long firmware_rejected_last_status = 0;
  std::uint32_t firmware_rejected_last_ack = 0;
  long simulator_deadline_misses = 0;
};

class HilSession {
 public:
  HilSession(const SimConfig& cfg, const Scenario& sc, const HilOptions& opt, const StepSink& sink)
      : cfg_(cfg),
        opt_(opt),
        sink_(sink),
        loop_(cfg, sc, opt.duration_s),
        nodes_(with_curves(for_firmware(opt.actuator_nodes, cfg.firmware.node.keepalive_ms,
                                        cfg.firmware.controller.limits.travel_rad),
                           cfg.firmware.controller.dt_s, cfg.firmware.controller.hold_span_s),
               cfg.actuators.neutral_rad),
        sensor_(cfg.sensor),
        faults_(opt.faults, opt.fault_seed, loop_.dt()),
        auth_(opt.auth, opt.can_fd),
        reference_(cfg.firmware.reference),
        summary_(sc.name, loop_.dt()) {
    // The board's interface exists once the board runs (run()); svfc's is there already.
    if (!opt.board_m7) open_buses(opt.ifname);
    reference_.set_table(cfg.firmware.table_rows.data(), cfg.firmware.table_rows.size());
    summary_.set_travel(loop_.travel_rad());
    set_final_window(summary_, static_cast<double>(loop_.steps()) * loop_.dt());
    last_act_.id = can::kActuatorBaseId;
    last_act_.len = can::kActuatorLen;
    report_path_ = "/tmp/svfc-report-" + std::to_string(::getpid()) + ".json";
  }

  RunSummary run() {
    if (opt_.board_m7) {
      BoardOptions b;
      b.image = opt_.firmware_path;
      b.qemu = opt_.board_qemu;
      b.console_path = opt_.board_console_path;
      b.start_timeout_s = std::max(60.0, opt_.peer_timeout_s);
      const std::unique_ptr<FirmwareProcess> board = FirmwareProcess::start_board(b);
      open_buses(board->can_interface());
      const std::uint64_t t0 = mono_ns();
      run_lockstep(*board);
      wall_s_ = static_cast<double>(mono_ns() - t0) * 1e-9;
      return summarize();
    }
    std::vector<std::string> args{opt_.firmware_path.empty() ? default_firmware() : opt_.firmware_path,
                                  "--can",
                                  opt_.ifname,
                                  "--mode",
                                  opt_.timing == Timing::lockstep ? "lockstep" : "realtime",
                                  "--scalar",
                                  opt_.scalar,
                                  "--peer-timeout",
                                  number_text(opt_.peer_timeout_s),
                                  "--grace",
                                  number_text(opt_.grace_s)};
    if (opt_.timing == Timing::realtime) args.insert(args.end(), {"--report", report_path_});
    if (opt_.timing == Timing::realtime && opt_.rt_priority) args.emplace_back("--rt-priority");
    if (opt_.timing == Timing::lockstep && opt_.spin) args.emplace_back("--spin");
    if (opt_.can_fd) args.emplace_back("--can-fd");
    if (!opt_.firmware_emulator.empty()) args.insert(args.end(), {"--can-rx-options", "optional"});
    if (opt_.auth.enabled) {
      args.insert(args.end(), {"--auth-key", opt_.auth.key_path, "--auth-epoch", opt_.auth.firmware_epoch_path});
    }
    for (const std::string& a : firmware_assignments(cfg_)) args.insert(args.end(), {"--set", a});
    args.insert(args.end(), opt_.firmware_args.begin(), opt_.firmware_args.end());
    FirmwareProcess fw(args, opt_.timing == Timing::lockstep, opt_.firmware_emulator);
    const std::uint64_t t0 = mono_ns();
    if (opt_.timing == Timing::lockstep) run_lockstep(fw);
    else run_realtime(fw);
    wall_s_ = static_cast<double>(mono_ns() - t0) * 1e-9;
    return summarize();
  }

 private:
  /// The simulator's sockets on `ifname`, and the candump log of it.
  void open_buses(const std::string& ifname) {
    ifname_ = ifname;
    open_bus(bus_, ifname, opt_.can_fd);
    if (opt_.inject_every_steps > 0 || has_babble()) open_bus(injector_, ifname, opt_.can_fd);
    epoch_ = std::floor(wall_s());
    if (!opt_.candump_path.empty()) {
      log_ = std::make_unique<CandumpLog>(opt_.candump_path, ifname, epoch_);
      if (!log_->ok()) throw std::runtime_error("cannot write " + opt_.candump_path);
    }
  }

  [[nodiscard]] bool has_babble() const {
    return std::any_of(opt_.faults.begin(), opt_.faults.end(),
                       [](const FaultSpec& s) { return s.kind == FaultKind::babble; });
  }

  void log(double t, const CanFrame& f) {
    if (log_) log_->write(t, f);
  }

  /// Put this step's frames on the bus: the sensor sample through the sensor-direction faults, frames whose
  /// delay ends now, and the foreign node's. Every one is named in `tick_` (lockstep).
  void emit(long k, double t) {
    tick_.step = static_cast<std::uint32_t>(k);
    tick_.frames = 0;
    const auto name = [this](const CanFrame& f) {
      if (tick_.frames < svfc::app::kMaxTickFrames) tick_.tag[tick_.frames++] = svfc::app::tag_of(f);
      else
        throw std::runtime_error("more than " + std::to_string(svfc::app::kMaxTickFrames) +
                                 " frames in one step: lower the babble rate");
    };
    out_.clear();
    // The actuator nodes' position reports first (they leave before the sample: protocol.hpp), through the
    // same faults as every frame towards the firmware; a dead node reports nothing.
    std::uint8_t dead = 0;
    for (int i = 0; i < 5; ++i) {
      if (faults_.actuator_dead(i, k)) dead = static_cast<std::uint8_t>(dead | (1U << i));
    }
    const std::size_t nr =
        nodes_.feedback(k, loop_.feedback_steps(), loop_.position_rad(), loop_.at_travel(), reports_, dead);
    CanFrame wire[2];
    for (std::size_t i = 0; i < nr; ++i) {
      for (std::size_t w = 0, nw = auth_.secure(reports_[i], wire); w < nw; ++w) faults_.process(0, wire[w], k, out_);
    }
    // The sample: three classic frames, or one SENS_SAMPLE_FD frame on a CAN FD bus.
    std::array<CanFrame, 3> frames{};
    const std::size_t nf = sensor_.sample_frames(loop_.state(), opt_.can_fd, frames);
    if (faults_.sensor_silent(k)) {
      acc_.sensor_generated += nf;
      acc_.sensor_silenced += nf;
    } else {
      for (std::size_t i = 0; i < nf; ++i) {
        // Secured before the faults: what the injector loses, corrupts or delays is the wire frame.
        const std::size_t nw = auth_.secure(frames[i], wire);
        acc_.sensor_generated += nw;
        for (std::size_t w = 0; w < nw; ++w) faults_.process(0, wire[w], k, out_);
      }
    }
    faults_.release(0, k, out_);
    // One sendmmsg per batch: a receiver waiting on the bus (svfc in realtime) wakes once per sample, not once
    // per frame.
    out_status_.resize(out_.size());
    for (std::size_t i = 0; i < out_.size(); i += svfc::hal::SocketCanBus::kMaxBatch) {
      const std::size_t n = std::min(svfc::hal::SocketCanBus::kMaxBatch, out_.size() - i);
      (void)bus_.send_batch(&out_[i], n, &out_status_[i]);
    }
    for (std::size_t i = 0; i < out_.size(); ++i) {
      const CanFrame& f = out_[i];
      if (out_status_[i] != svfc::Status::ok) {
        ++acc_.sensor_tx_failures;
        continue;
      }
      if (can::is_feedback_id(f.id)) {
        ++acc_.feedback_sent;
        meter_.record(f, FrameKind::feedback);
      } else {
        ++acc_.sensor_sent;
        meter_.record(f, FrameKind::sensor);
      }
      log(t, f);
      name(f);
    }
    last_sensor_ = frames[0];
    sensor_sent_ns_ = mono_ns();
    // A foreign node: the fault injector's babbler and the malformed-frame injection.
    foreign_out_.clear();
    faults_.babble(k, foreign_out_);
    if (opt_.inject_every_steps > 0 && k > 0 && k % opt_.inject_every_steps == 0) {
      foreign_out_.push_back(malformed(static_cast<long>(acc_.malformed_sent), last_act_, last_sensor_));
      ++acc_.malformed_sent;
    }
    for (const CanFrame& f : foreign_out_) {
      if (injector_.send(f) != svfc::Status::ok) continue;
      ++acc_.foreign_sent;
      meter_.record(f, FrameKind::injected);
      log(t, f);
      name(f);
      foreign_.add(svfc::app::tag_of(f));
    }
  }

  /// One frame received from the bus: the firmware's (through the actuator-direction faults), our own
  /// foreign node's, or a stranger's; all of them reach the actuator nodes, as on a real bus.
  void receive(const CanFrame& f, long k, double t, Expected* named) {
    if (auth_.on() && can::is_sync_frame(f)) {  // the authentication's sync protocol, outside the accounting
      on_sync(f, t);
      return;
    }
    log(t, f);
    const FrameTag tag = svfc::app::tag_of(f);
    delivered_.clear();
    if (foreign_.take(tag)) {
      ++acc_.foreign_received;
      delivered_.push_back(f);
    } else {
      const bool named_now = named != nullptr && named->take(tag);
      const bool late = !named_now && late_.take(tag);
      const bool from_firmware = named_now || late || (named == nullptr && is_firmware_id(f));
      if (!from_firmware) {
        ++acc_.unknown_received;
        delivered_.push_back(f);
      } else {
        if (named_now || late) ++acc_.fw_received;
        if (late) ++acc_.fw_late;
        meter_.record(f, kind_of(f));
        if (f.id == can::kFirmwareStatusId) note_status(f, t);
        if (can::is_command_id(f.id) && !saw_command_) {
          saw_command_ = true;
          latency_ns_.add(mono_ns() - sensor_sent_ns_);
        }
        faults_.process(1, f, k, delivered_);
      }
    }
    for (const CanFrame& g : delivered_) to_nodes(g, t, k);
  }

  /// A freshness-sync frame (authentication): requests answered, answers accepted, at once.
  void on_sync(const CanFrame& f, double t) {
    log(t, f);
    meter_.record_sync(f);
    ++acc_.sync_received;
    svfc::hal::can::SecureLink::Delivery d;
    (void)auth_.accept(f, d);
    send_sync(t);
  }
  /// The nodes' sync requests due now and their pending answers.
  void send_sync(double t) {
    CanFrame out[2 * svfc::hal::can::SecureLink::kOutboxFrames];
    const std::size_t n = auth_.sync_frames(mono_ns() / 1000U, out, std::size(out));
    for (std::size_t i = 0; i < n; ++i) {
      if (bus_.send(out[i]) != svfc::Status::ok) continue;
      log(t, out[i]);
      meter_.record_sync(out[i]);
      ++acc_.sync_sent;
    }
  }

  /// Hand the frames queued now to `fn`, at most kDrainBudget of them: the work of one drain is bounded
  /// whatever the bus delivers (a flood), the rest stays queued for the next one, and a drain that uses its
  /// whole budget is counted (can.drain_budget_hits).
  template <typename F> void drain(F&& fn) {
    CanFrame f;
    for (std::size_t n = 0; n < kDrainBudget; ++n) {
      if (bus_.receive(f) != svfc::Status::ok) return;
      fn(f);
    }
    ++acc_.drain_budget_hits;
  }

  /// Lockstep with authentication: instead of waiting for svfc's ready alone, run the start-up handshake
  /// (secured.hpp) until svfc is ready (its receivers synchronised) and the nodes' receivers are too.
  void auth_handshake(FirmwareProcess& fw) {
    const std::uint64_t give_up = mono_ns() + static_cast<std::uint64_t>(opt_.peer_timeout_s * 1e9);
    bool ready = false;
    while (true) {
      drain([this](const CanFrame& f) {
        if (!f.error && can::is_sync_frame(f)) on_sync(f, 0.0);
      });
      send_sync(0.0);
      svfc::app::LockstepAck a;
      if (!ready && fw.try_ack(a, -1)) {
        if (a.step != svfc::app::kLockstepReady) throw std::runtime_error("the firmware did not report ready");
        ready = true;
      }
      if (ready && auth_.handshake_done()) return;
      if (mono_ns() > give_up || (!ready && !fw.alive())) {
        throw DeadPeerError(
            std::string("the authentication handshake did not complete within ") + number_text(opt_.peer_timeout_s) +
            " s (" + (ready ? "svfc is synchronised" : "svfc is not synchronised") + ", the nodes " +
            (auth_.handshake_done() ? "are" : "are not") + "; " +
            std::to_string(auth_.link()->counters().rejects.total()) +
            " sync frames rejected: the same key on both ends?)" + (fw.alive() ? "" : ": " + fw.describe()));
      }
      pollfd p[2] = {{fw.sync_fd(), POLLIN, 0}, {bus_.fd(), POLLIN, 0}};
      (void)::poll(p, 2, 20);
    }
  }

  static bool is_firmware_id(const CanFrame& f) {
    return !f.extended && (can::is_command_id(f.id) || f.id == can::kFirmwareStatusId);
  }
  static FrameKind kind_of(const CanFrame& f) {
    if (f.id == can::kFirmwareStatusId) return FrameKind::status;
    return (f.len > 1 && (static_cast<unsigned>(f.data[1]) >> 4U) & can::kFlagKeepalive) != 0 ? FrameKind::keepalive
                                                                                              : FrameKind::actuator;
  }

  void note_status(const CanFrame& f, double t) {
    can::FirmwareStatus st;
    std::uint8_t c = 0;
    if (can::decode(f, st, c) == svfc::Status::ok) {
      acc_.firmware_rejected_last_status = st.rx_rejected;
      ++acc_.status_frames_received;
      if ((st.mode & can::kModeIntrusion) != 0) ++acc_.status_frames_intrusion;
      acc_.failed_actuator = st.failed_actuator;
      if (st.failed_actuator != can::kNoFailedActuator && acc_.failed_actuator_first_s < 0.0) {
        acc_.failed_actuator_first_s = t;
      }
      last_status_ns_ = mono_ns();
    }
  }

  void to_nodes(const CanFrame& f, double t, long k) {
    if (can::is_command_id(f.id) && !f.extended &&
        faults_.actuator_dead(static_cast<int>(can::command_index(f.id)), k)) {
      ++acc_.to_dead_nodes;
      return;
    }
    svfc::hal::can::SecureLink::Delivery d;
    if (auth_.accept(f, d) != svfc::Status::ok) return;  // not authentic or not fresh: counted by the link
    for (std::size_t i = 0; i < d.n; ++i) {
      if (sensor_.judge(d.frames[i])) continue;  // on the sensor node's own IDs: spoofed, counted there
      const ActuatorNodes::Outcome o = nodes_.handle(d.frames[i], t);
      if (o == ActuatorNodes::Outcome::accepted || o == ActuatorNodes::Outcome::keepalive) last_act_ = d.frames[i];
    }
  }

  void finish_step(long k, double t, const svfc::app::LockstepAck* ack, bool event) {
    delivered_.clear();
    faults_.release(1, k, delivered_);
    for (const CanFrame& g : delivered_) to_nodes(g, t, k);
    nodes_.tick(t);
    for (int i = 0; i < 5; ++i) {
      if (faults_.actuator_dead(i, k)) loop_.freeze_actuator(i);
      const int stuck = faults_.actuator_stuck(i, k);
      if (stuck == 1) loop_.freeze_actuator(i);
      if (stuck == 2) loop_.freeze_actuator_at_neutral(i);
    }
    StepRecord rec = loop_.record(t, reference_.at(t).x1d_rad);
    if (ack != nullptr) {
      rec.tau = Vec3(ack->tau[0], ack->tau[1], ack->tau[2]);
      rec.eta = Vec3(ack->eta[0], ack->eta[1], ack->eta[2]);
      rec.z2 = Vec3(ack->z2[0], ack->z2[1], ack->z2[2]);
      for (int i = 0; i < 5; ++i) rec.u_demand_rad(i) = ack->u_demand[i];
      for (int i = 0; i < 4; ++i) rec.achieved(i) = ack->achieved[i];
      rec.flyable_reference_rad = Vec3(ack->x1r[0], ack->x1r[1], ack->x1r[2]);
      if (ack->mode == static_cast<std::uint8_t>(svfc::app::Mode::coasting)) {
        summary_.count_coasting();
      } else if (ack->status != 0) {
        summary_.count_status(svfc::to_string(static_cast<svfc::Status>(ack->status)));
      }
    }
    rec.u_cmd_rad = nodes_.command_rad();
    rec.event = event;
    summary_.add(rec);
    if (sink_) sink_(rec);
    baseline(nodes_.command_rad());
    loop_.advance(t, nodes_.command_rad());
  }

  /// The periodic baseline: the same command sent to every actuator every step, encoded and counted.
  void baseline(const Vec5& u) {
    for (std::uint8_t i = 0; i < 5; ++i) {
      CanFrame f;
      if (can::encode(can::ActuatorCommand{i, u(i), false}, base_ctr_[i], f) == svfc::Status::ok)
        meter_.record_baseline(auth_.secure_baseline(f));
      base_ctr_[i] = static_cast<std::uint8_t>((base_ctr_[i] + 1U) & 0x0FU);
    }
  }

  /// Wait for the acknowledgement of step k (bounded by the peer timeout), then drain the bus into
  /// `pending_rx_`. One blocking recv(2) on the side channel: the firmware sends its frames before the
  /// acknowledgement, so the simulator wakes once per step, not once per frame; frames the bus delivers later
  /// are waited for by name (run_lockstep).
  svfc::app::LockstepAck await_ack(FirmwareProcess& fw, long k) {
    const std::uint64_t give_up = mono_ns() + static_cast<std::uint64_t>(opt_.peer_timeout_s * 1e9);
    svfc::app::LockstepAck a;
    while (!fw.wait_ack(a, k, opt_.spin)) {
      if (mono_ns() > give_up) {
        throw DeadPeerError("the firmware did not answer step " + std::to_string(k) + " within " +
                            number_text(opt_.peer_timeout_s) + " s");
      }
    }
    drain([this](const CanFrame& f) {
      if (!f.error) pending_rx_.push_back(f);
    });
    return a;
  }

  void run_lockstep(FirmwareProcess& fw) {
    if (auth_.on()) {
      auth_handshake(fw);
    } else {
      svfc::app::LockstepAck ready = await_ack(fw, -1);
      if (ready.step != svfc::app::kLockstepReady) throw std::runtime_error("the firmware did not report ready");
    }
    pending_rx_.clear();
    const double dt = loop_.dt();
    for (long k = 0; k < loop_.steps(); ++k) {
      const double t = static_cast<double>(k) * dt;
      if (auth_.on()) send_sync(t);  // a receiver that lost its freshness (faults) asks again
      emit(k, t);
      fw.send_tick(tick_);
      const svfc::app::LockstepAck a = await_ack(fw, k);
      if (a.step != static_cast<std::uint32_t>(k)) {
        throw std::runtime_error("lockstep lost: the firmware acknowledged step " + std::to_string(a.step) +
                                 " for step " + std::to_string(k));
      }
      acc_.sensor_missing_at_firmware += a.missing;
      acc_.firmware_rejected_last_ack = a.rx_rejected;
      Expected named;
      for (std::uint32_t i = 0; i < a.frames && i < svfc::app::kMaxAckFrames; ++i) named.add(a.tag[i]);
      acc_.fw_sent += a.frames;
      saw_command_ = false;
      for (const CanFrame& f : pending_rx_) receive(f, k, t, &named);
      pending_rx_.clear();
      const std::uint64_t give_up = mono_ns() + static_cast<std::uint64_t>(opt_.grace_s * 1e9);
      // The grace time is checked after every frame, whatever the queue holds: a flood cannot stall the step.
      while (named.size() > 0) {
        CanFrame f;
        const bool got = bus_.receive(f) == svfc::Status::ok;
        if (got && !f.error) receive(f, k, t, &named);
        if (mono_ns() > give_up) break;
        if (!got) (void)bus_.wait_readable(20000);
      }
      // Whatever the acknowledgement named and never came was lost on the bus; if it turns up later it is
      // counted as late.
      acc_.fw_lost_on_bus += named.size();
      for (const FrameTag& tag : named.tags()) late_.add(tag);
      finish_step(k, t, &a, a.event != 0);
    }
    const std::string how = fw.finish();
    if (!fw.exited_ok()) throw DeadPeerError("the firmware ended badly: " + how);
  }

  void run_realtime(FirmwareProcess& fw) {
    // Wait until the firmware is up (its first status frame), then run on the wall clock.
    const std::uint64_t up_deadline = mono_ns() + static_cast<std::uint64_t>(opt_.peer_timeout_s * 1e9);
    bool up = false;
    while (!up && mono_ns() < up_deadline) {
      if (!fw.alive()) throw DeadPeerError("the firmware exited at start-up: " + fw.describe());
      CanFrame f;
      if (bus_.wait_readable(50000) == svfc::Status::ok && bus_.receive(f) == svfc::Status::ok) {
        up = f.id == can::kFirmwareStatusId && !f.extended;
        if (auth_.on() && can::is_sync_frame(f)) on_sync(f, 0.0);
      }
      if (auth_.on()) send_sync(0.0);
    }
    if (!up) {
      throw DeadPeerError("the firmware sent no status frame within " + number_text(opt_.peer_timeout_s) + " s on " +
                          ifname_);
    }
    last_status_ns_ = mono_ns();
    // Each period: the commands that arrived since the last sample (the firmware answers a sample at once,
    // svfc_main.cpp) drive the plant over the period that sample opened, then the next sample goes out. A
    // firmware that answers within the period is therefore seen as in lockstep, one that is late one period
    // later; the sample is taken at the period's start, as a sensor samples on its own clock.
    const double dt = loop_.dt();
    const auto period = std::chrono::nanoseconds(static_cast<long>(std::llround(dt * 1e9)));
    auto next = std::chrono::steady_clock::now();
    if (auth_.on()) send_sync(0.0);
    emit(0, 0.0);
    for (long k = 0; k < loop_.steps(); ++k) {
      next += period;
      std::this_thread::sleep_until(next);
      const std::uint64_t woke_ns = mono_ns();
      const double t = static_cast<double>(k) * dt;
      bool event = false;
      saw_command_ = false;
      drain([&](const CanFrame& f) {
        if (f.error) return;
        if (is_firmware_id(f) && can::is_command_id(f.id) && kind_of(f) == FrameKind::actuator) event = true;
        receive(f, k, t, nullptr);
      });
      if (!fw.alive()) throw DeadPeerError("the firmware died at step " + std::to_string(k) + ": " + fw.describe());
      if (mono_ns() - last_status_ns_ > static_cast<std::uint64_t>(opt_.peer_timeout_s * 1e9)) {
        throw DeadPeerError("no firmware status frame for " + number_text(opt_.peer_timeout_s) + " s at step " +
                            std::to_string(k));
      }
      finish_step(k, t, nullptr, event);
      if (k + 1 < loop_.steps()) {
        const double t_next = static_cast<double>(k + 1) * dt;
        if (auth_.on()) send_sync(t_next);
        emit(k + 1, t_next);
      }
      sim_compute_ns_.add(mono_ns() - woke_ns);
      if (std::chrono::steady_clock::now() > next + period) ++acc_.simulator_deadline_misses;
    }
    (void)fw.finish();
    std::ifstream rep(report_path_);
    std::string line;
    std::getline(rep, line);
    std::remove(report_path_.c_str());
    realtime_report_ = line.empty() ? nlohmann::json() : nlohmann::json::parse(line, nullptr, false);
    if (realtime_report_.is_discarded()) realtime_report_ = nlohmann::json();
  }

  RunSummary summarize() {
    RunSummary s = summary_.finish();
    s.observer_known = opt_.timing == Timing::lockstep;  // z2 comes with the lockstep acknowledgement only
    const long steps = loop_.steps();
    const double duration = static_cast<double>(steps) * loop_.dt();
    const ActuatorNodeCounters& nc = nodes_.counters();
    nlohmann::json rejected = nlohmann::json::object();
    for (std::size_t i = 0; i < svfc::kFrameRejections.size(); ++i) {
      rejected[svfc::to_string(svfc::kFrameRejections[i])] = nc.rejects.count[i];
    }
    const FaultCounters fc = faults_.counters();
    const auto dir = [&fc](int d) {
      return nlohmann::json{{"offered", fc.offered[d]},     {"delivered", fc.delivered[d]},
                            {"lost", fc.lost[d]},           {"duplicated", fc.duplicated[d]},
                            {"delayed", fc.delayed[d]},     {"reordered", fc.reordered[d]},
                            {"corrupted", fc.corrupted[d]}, {"pending_at_end", fc.pending[d]}};
    };
    nlohmann::json fault_specs = nlohmann::json::array();
    for (const FaultSpec& f : opt_.faults) fault_specs.push_back(f.text);
    const double steps_per_s = wall_s_ > 0 ? static_cast<double>(steps) / wall_s_ : 0.0;
    nlohmann::json can = meter_.json(duration, opt_.bitrate_bit_s, opt_.data_bitrate_bit_s);
    can["mode"] = opt_.timing == Timing::lockstep ? "lockstep" : "realtime";
    can["interface"] = ifname_;
    can["injected_malformed"] = acc_.malformed_sent;
    can["actuator_nodes"] = {{"accepted", nc.accepted},
                             {"keepalives", nc.keepalives},
                             {"timeouts_to_neutral", nc.timeouts},
                             {"rejected", rejected},
                             {"rejected_total", nc.rejects.total()},
                             {"frames_to_dead_nodes", acc_.to_dead_nodes}};
    can["accounting"] = {
        {"firmware_to_simulator",
         {{"sent", acc_.fw_sent},
          {"received", acc_.fw_received},
          {"lost_on_bus", acc_.fw_lost_on_bus},
          {"late", acc_.fw_late}}},
        {"simulator_to_firmware",
         {{"generated", acc_.sensor_generated},
          {"silenced", acc_.sensor_silenced},
          {"sent", acc_.sensor_sent},
          {"tx_failures", acc_.sensor_tx_failures},
          {"missing_at_firmware", acc_.sensor_missing_at_firmware},
          {"firmware_rejected", acc_.firmware_rejected_last_ack}}},
        {"foreign", {{"sent", acc_.foreign_sent}, {"received", acc_.foreign_received}}},
        {"unknown_received", acc_.unknown_received},
        {"note",
         "lockstep: firmware sent = received + lost_on_bus (late ones are found again); generated sensor "
         "frames = silenced + the fault injector's lost + sent (minus duplicates)"}};
    can["faults"] = {{"specs", fault_specs},
                     {"seed", opt_.fault_seed},
                     {"sensor", dir(0)},
                     {"actuator", dir(1)},
                     {"babbled", fc.babbled}};
    if (acc_.feedback_sent > 0) can["accounting"]["simulator_to_firmware"]["feedback_sent"] = acc_.feedback_sent;
    can["firmware_rx_rejected_last_status"] = acc_.firmware_rejected_last_status;
    can["firmware_intrusion_status_frames"] = acc_.status_frames_intrusion;
    {
      static constexpr const char* kFailed[8] = {"none", "cavitator", "fin1", "fin2", "fin3", "fin4", "?", "several"};
      can["firmware_failed_actuator"] = {{"last_status", kFailed[acc_.failed_actuator & 7]},
                                         {"first_reported_s", acc_.failed_actuator_first_s}};
    }
    can["drain_budget_hits"] = acc_.drain_budget_hits;
    can["sensor_node"] = {{"spoofed", sensor_.rejects().of(svfc::Status::spoofed)}};
    if (auth_.on()) {
      can["authentication"] = {{"nodes", auth_.json()},
                               {"sync_frames", {{"sent", acc_.sync_sent}, {"received", acc_.sync_received}}}};
    }
    can["sensor_tx_failures"] = acc_.sensor_tx_failures;
    const svfc::hal::BusCounters b = bus_.counters();
    can["simulator_bus"] = {{"tx_dropped", b.tx_dropped},
                            {"rx_overflow", b.rx_overflow},
                            {"rx_error_frames", b.rx_error_frames},
                            {"bus_off_events", b.bus_off_events}};
    can["latency_sensor_to_actuator_us"] = {{"median", static_cast<double>(latency_ns_.quantile(0.5)) * 1e-3},
                                            {"p99", static_cast<double>(latency_ns_.quantile(0.99)) * 1e-3},
                                            {"samples", latency_ns_.count()}};
    if (opt_.timing == Timing::lockstep) can["lockstep_steps_per_s"] = steps_per_s;
    else
      can["realtime"] = {{"simulator_deadline_misses", acc_.simulator_deadline_misses},
                         {"simulator_step_compute_us",
                          {{"median", 1e-3 * static_cast<double>(sim_compute_ns_.quantile(0.5))},
                           {"p99", 1e-3 * static_cast<double>(sim_compute_ns_.quantile(0.99))},
                           {"max", 1e-3 * static_cast<double>(sim_compute_ns_.max())}}},
                         {"simulator_nice", ::getpriority(PRIO_PROCESS, 0)},
                         {"firmware", realtime_report_}};
    s.extra["can"] = can;

    std::ostringstream tx;
    tx.setf(std::ios::fixed);
    tx.precision(2);
    tx << "  CAN traffic on " << ifname_ << " (" << (opt_.timing == Timing::lockstep ? "lockstep" : "realtime") << ", "
       << opt_.bitrate_bit_s / 1e3 << " kbit/s nominal" << (opt_.can_fd ? ", CAN FD" : "")
       << (auth_.on() ? ", authenticated frames" : "") << ")\n"
       << meter_.table(duration, opt_.bitrate_bit_s, opt_.data_bitrate_bit_s) << "    foreign frames      "
       << acc_.foreign_sent << " (" << acc_.malformed_sent << " malformed); rejected by the actuator nodes "
       << nc.rejects.total() << ", by the firmware " << acc_.firmware_rejected_last_ack << "\n";
    const std::uint64_t spoofed_here = sensor_.rejects().of(svfc::Status::spoofed) + nc.rejects.of(svfc::Status::spoofed);
    if (acc_.status_frames_intrusion > 0 || spoofed_here > 0) {
      tx << "    spoofing            the firmware flagged an intrusion in " << acc_.status_frames_intrusion
         << " status frames; frames on the simulator's own IDs: sensor node "
         << sensor_.rejects().of(svfc::Status::spoofed) << ", actuator nodes " << nc.rejects.of(svfc::Status::spoofed)
         << "\n";
    }
    if (!faults_.empty()) {
      tx << "    faults              sensor lost " << fc.lost[0] << " of " << fc.offered[0] << ", firmware frames lost "
         << fc.lost[1] << " of " << fc.offered[1] << ", silenced " << acc_.sensor_silenced << ", babbled " << fc.babbled
         << "\n";
    }
    if (auth_.on()) {
      const svfc::hal::can::SecureLinkCounters& ac = auth_.link()->counters();
      tx << "    authentication      nodes verified " << ac.verified_frames << ", rejected " << ac.rejects.total()
         << " (bad_mac " << ac.rejects.of(svfc::Status::bad_mac) << ", replayed "
         << ac.rejects.of(svfc::Status::replayed) << "); sync frames " << acc_.sync_sent << " sent, "
         << acc_.sync_received << " received\n";
    }
    tx << "    sensor->actuator    median " << static_cast<double>(latency_ns_.quantile(0.5)) * 1e-3 << " us, p99 "
       << static_cast<double>(latency_ns_.quantile(0.99)) * 1e-3 << " us\n";
    if (opt_.timing == Timing::lockstep) tx << "    lockstep            " << steps_per_s << " steps/s\n";
    else tx << "    realtime            " << realtime_report_.dump() << "\n";
    s.extra_text = tx.str();
    return s;
  }

  const SimConfig& cfg_;
  const HilOptions& opt_;
  const StepSink& sink_;
  svfc::hal::SocketCanBus bus_, injector_;
  PlantLoop loop_;
  ActuatorNodes nodes_;
  SensorNode sensor_;
  std::array<CanFrame, 5> reports_{};
  FaultInjector faults_;
  NodeAuth auth_;
  TrafficMeter meter_;
  std::unique_ptr<CandumpLog> log_;
  svfc::core::ReferenceGenerator<double> reference_;
  SummaryBuilder summary_;
  double epoch_ = 0.0, wall_s_ = 0.0;
  std::string
      ifname_;  ///< The interface the simulator speaks on (the board's, named by the slcan driver, or opt_.ifname).
  std::string report_path_;
  nlohmann::json realtime_report_;

  svfc::app::LockstepTick tick_{};
  std::vector<CanFrame> out_, foreign_out_, delivered_, pending_rx_;
  std::vector<svfc::Status> out_status_;
  Expected foreign_, late_;
  CanFrame last_act_{}, last_sensor_{};
  std::uint8_t base_ctr_[5] = {};
  Accounting acc_{};
  svfc::LogHistogram<> latency_ns_;
  svfc::LogHistogram<> sim_compute_ns_;  ///< Realtime: the simulator's work per period (wake-up to next sample out).
  std::uint64_t sensor_sent_ns_ = 0, last_status_ns_ = 0;
  bool saw_command_ = false;
};

}  // namespace

bool enter_realtime_priority() {
  // Nice -20 rather than SCHED_FIFO: the simulator needs most of a CPU, and an RT task that falls behind and
  // catches up without sleeping uses up the kernel's RT budget (sched_rt_runtime_us, 95 %), after which every
  // RT task on the CPU, svfc included, is stopped for the rest of the second (measured in the VM: 50 ms
  // stalls, then a lost vehicle). At nice -20 the plant outweighs a nice-0 hog about 87:1, and svfc (FIFO)
  // still preempts it the moment a sample arrives.
  errno = 0;
  if (::setpriority(PRIO_PROCESS, 0, -20) != 0) {
    std::cerr << "svsim: nice -20 not permitted (" << std::strerror(errno) << "); running at normal priority\n";
    return false;
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    std::cerr << "svsim: mlockall failed: " << std::strerror(errno) << '\n';
  return true;
}

RunSummary run_hil(const SimConfig& cfg, const Scenario& sc, const HilOptions& opt, const StepSink& sink) {
  check_bus_carries(cfg, opt.auth.enabled);
  HilSession session(cfg, sc, opt, sink);
  return session.run();
}

}  // namespace svsim
